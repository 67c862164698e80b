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
order of summation (tests/fem/test_linsolve.py). Any triangulation qualifies:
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


def tie_vertical(indptr, indices, data, top: np.ndarray):
    """The node-block upper triangle of ``P^T K P`` for a rigid platen: the vertical DOF of every block
    in ``top`` tied to one master DOF, kept in 2 x 2 blocks.

    ``(indptr, indices, data)``: node blocks of a symmetric ``K`` (upper triangle, rows sorted, each led
    by its diagonal block, diagonal blocks whole; ``data`` (nblk, 2, 2) is overwritten); ``top``: the
    block numbers of the tied nodes. The result has one more block, ``nb`` (the master), whose first DOF
    ``2 nb`` is the common vertical displacement and whose second is a dummy. The vertical slot of each
    tied block becomes a dummy too: its row and column are zero but for a positive diagonal (the block's
    own vertical stiffness, or the master's for the master's dummy; 1 where that is zero), so the system
    stays positive definite and its solution is exactly that of the scalar reduction with zero dummies.
    Every entry that involved a tied vertical DOF goes to the master's column:
    ``(K_red)_{x,U} = sum_i K_{x, y_i}`` and ``(K_red)_{U,U} = sum_{i,j} K_{y_i, y_j}``.
    """
    indptr = np.asarray(indptr, np.int64)
    indices = np.asarray(indices)
    data = np.asarray(data, float).reshape(-1, 2, 2)
    nb = len(indptr) - 1
    counts = np.diff(indptr)
    is_top = np.zeros(nb, bool)
    is_top[np.asarray(top, np.int64)] = True
    tr = np.flatnonzero(is_top & (counts > 0))  # tied rows held in this phase
    k = np.flatnonzero(np.repeat(is_top, counts) | is_top[indices])  # blocks in a tied row or column
    a = np.searchsorted(indptr, k, side="right") - 1
    b = indices[k].astype(np.int64)
    # scalar upper-triangle entries of those blocks (a diagonal block's lower entry is the mirror)
    ii, jj = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
    r = (2 * a[:, None] + ii).ravel()
    c = (2 * b[:, None] + jj).ravel()
    v = data[k].reshape(-1)
    keep = ~np.repeat(a == b, 4) | np.tile(ii <= jj, len(k))
    r, c, v = r[keep], c[keep], v[keep]
    tied = np.zeros(2 * nb + 1, bool)
    tied[2 * np.flatnonzero(is_top) + 1] = True
    moved = tied[r] | tied[c]
    U = 2 * nb
    R, C = np.where(tied[r], U, r)[moved], np.where(tied[c], U, c)[moved]
    w = v[moved] * np.where((r[moved] != c[moved]) & (R == C), 2.0, 1.0)  # K_{y_i y_j} and its mirror
    x = np.minimum(R, C)  # the other end of every moved entry is the master (the largest number)
    colM = np.bincount(x, weights=w, minlength=U + 1)
    rw = np.unique(x[x < U] // 2)  # block rows that couple to the master
    # the tied slots become dummies: zero rows and columns, the old diagonal kept as the pivot
    dk = indptr[:-1][tr]  # the tied rows' diagonal blocks (each leads its row)
    pivot = data[dk, 1, 1].copy()
    data[k[is_top[a]], 1, :] = 0.0
    data[k[is_top[b]], :, 1] = 0.0
    data[dk, 1, 1] = np.where(pivot > 0, pivot, 1.0)
    # one master-column block at the end of each row in rw, then the master's own row
    at = indptr[rw + 1]
    mblocks = np.zeros((len(rw), 2, 2))
    mblocks[:, 0, 0] = colM[2 * rw]
    mblocks[:, 1, 0] = colM[2 * rw + 1]
    kuu = colM[U]
    n_new = len(indices) + len(rw) + 1
    if n_new >= 2**31:
        raise ValueError(f"{n_new} node blocks in one phase: at most 2**31 - 1 (int32 indices)")
    new_data = np.empty((n_new, 2, 2))
    new_indices = np.empty(n_new, np.int32)
    src = 0
    for j, e in enumerate(at):  # the old blocks in segments, each followed by its row's master block
        new_data[src + j:e + j] = data[src:e]
        new_indices[src + j:e + j] = indices[src:e]
        new_data[e + j] = mblocks[j]
        new_indices[e + j] = nb
        src = e
    new_data[src + len(at):n_new - 1] = data[src:]
    new_indices[src + len(at):n_new - 1] = indices[src:]
    new_data[-1] = [[kuu, 0.0], [0.0, kuu if kuu > 0 else 1.0]]
    new_indices[-1] = nb
    add = np.zeros(nb, np.int64)
    add[rw] = 1
    new_indptr = np.r_[0, np.cumsum(np.r_[counts + add, 1])]
    return new_indptr.astype(np.int32), new_indices, new_data
