"""Node-block assembly: element blocks summed straight into each phase's 2 x 2 node blocks.

Why
---
The scalar assembly (:func:`pfcmc.fem.elasticity.assemble_stiffness`) writes
every element's upper-triangle entries as COO triples and lets SciPy sort and
sum them: on the full 100 x 150 mm window at ``standard`` (P3, 170k
elements) that is 17 M triples for the stones alone and most of the
assembly's time. When both DOFs of every node are kept or removed together
(a fixed bottom, no platen tie) the matrix is a matrix of 2 x 2 node blocks,
a quarter of the entries with one index each.

How
---
For each phase (the stones, the unit-modulus mortar): the block pattern of
its elements' upper triangle is built row by row from the node-element
incidence (:func:`pfcmc.fem.linalg.node_blocks.pattern`: one block per pair of reduced nodes
sharing an element of the phase, rows sorted, each led by its diagonal
block); the element pair blocks (:func:`pfcmc.fem.elasticity.element_node_block_array`,
P3: bubble condensed) are added into it in element order, each found by
binary search in its row (:func:`pfcmc.fem.linalg.node_blocks.accumulate`). The result is the
upper triangle of ``P^T K P`` in 2 x 2 blocks (what
:class:`pfcmc.fem.linalg.solvers.NodeBlocks` holds), equal bit for bit to summing the
same element blocks in the same order, and to the scalar assembly up to the
order of summation (tests/test_linsolve.py). Any triangulation qualifies:
a repeated triangle or a non-manifold vertex only adds blocks to rows.

Blocks: the block of nodes ``(a, b)`` is stored once, in the row of the
node with the lower reduced number; an element's ``(b, a)`` contribution is
the transpose of its ``(a, b)`` block (element matrices are symmetric), so
its diagonal entries are the same and the two off-diagonal entries swap.
"""
from __future__ import annotations

import logging

import numpy as np

from . import node_blocks as _blocks
from ..elasticity import element_node_block_array, vector_dofs

log = logging.getLogger(__name__)


def element_nodes(n_vertices: int, triangles, t2f, facets, order: int) -> np.ndarray:
    """Scalar nodes of every element ``(ne, nloc)`` in the assembly's local order (vertices, then edge nodes)."""
    return vector_dofs(n_vertices, triangles, t2f, order, facets)[:, 0::2] // 2


def phase_blocks(red: np.ndarray, nb: int, element_blocks, chunk: int = 5000):
    """``(indptr, indices, data (nblk, 2, 2))`` of the elements whose reduced nodes are ``red`` (ne, nloc).

    ``element_blocks(s)`` gives the pair blocks ``(len(s), npair, 4)`` of the
    elements ``s`` (a slice of ``red``'s rows), ``npair`` the local upper
    pairs in ``np.triu_indices(nloc)`` order; ``chunk`` elements at a time,
    so the temporaries stay small.
    """
    red = np.ascontiguousarray(red, np.int32)
    indptr, indices = _blocks.pattern(red, int(nb))
    data = np.zeros((len(indices), 4))
    iu, ju = (np.ascontiguousarray(a, np.int64) for a in np.triu_indices(red.shape[1]))
    for s in range(0, len(red), chunk):
        sl = slice(s, s + chunk)
        B = np.ascontiguousarray(element_blocks(sl))
        e, c = _blocks.accumulate(red[sl], B, iu, ju, indptr, indices, data)
        if e >= 0:  # pragma: no cover - the pattern holds every pair of its own elements
            raise RuntimeError(f"element {s + e} pair {c} is outside its phase's block pattern")
    if len(indices) >= 2**31:  # the int32 indices of the compiled loops and of PARDISO's input
        raise ValueError(f"{len(indices)} node blocks in one phase: at most 2**31 - 1 (int32 indices)")
    return indptr.astype(np.int32), indices, data.reshape(-1, 2, 2)


def assemble_blocks(points, triangles, t2f, facets, order: int, node_map: np.ndarray, phases,
                    thickness: float = 1.0, chunk: int = 5000):
    """Stiffness of each phase as node blocks: ``[(indptr, indices, data), ...]``, or None (see below).

    ``phases``: ``[(element mask, lam, mu), ...]`` (scalar Lame parameters);
    ``node_map`` (n_nodes,): reduced node of every scalar node (vertices,
    then ``order - 1`` per edge), -1 where removed, one node per reduced
    number. None when a kept node lies in no element (its rows would be
    empty: the caller's scalar route reports the singular system).
    """
    nodes = element_nodes(len(points), triangles, t2f, facets, order)
    red = node_map[nodes].astype(np.int32)
    del nodes
    nb = int(node_map.max()) + 1 if len(node_map) else 0
    used = np.zeros(nb, bool)
    used[red[red >= 0]] = True
    if not used.all():
        log.debug("%d kept nodes in no element: scalar assembly", int(nb - used.sum()))
        return None
    out = []
    for mask, lam, mu in phases:
        el = np.flatnonzero(mask)
        tri = triangles[el]

        def element_blocks(sl, tri=tri, lam=lam, mu=mu):
            return element_node_block_array(points, tri[sl], order, lam, mu, thickness)

        out.append(phase_blocks(red[el], nb, element_blocks, chunk))
    return out
