"""Node-block assembly by the mesh's own pair structure: no sort of element entries.

Why
---
The scalar assembly (:func:`pfcmc.elasticity.assemble_stiffness`) writes
every element's upper-triangle entries as COO triples and lets SciPy sort and
sum them: on the full 100 x 150 mm window at ``standard`` (P3, 170k
elements) that is 17 M triples for the stones alone and most of the
assembly's time.
On a conforming triangulation the *distinct* node pairs are known in
advance, by kind, so every element entry can be given its pair's number by
arithmetic alone; the element blocks are then summed by ``np.add.at``.
Only the pattern itself (one entry per distinct pair: a quarter of the
scalar entries, two thirds of the element pairs) goes through one CSR
sort, shared by both phases.

The distinct pairs of nodes sharing a triangle, ``q = order - 1`` nodes per
edge (edge ``f``'s node ``j`` is the ``j``-th from its first vertex,
``facets[0, f]``), are:

==================  ==================================  ============
kind                pair                                number
==================  ==================================  ============
diagonal            a node with itself                  ``n_nodes``
vertex-vertex       the two vertices of an edge         ``n_edges``
vertex-edge node    an edge's vertex and its nodes      ``2 q n_edges``
opposite vertex     a vertex and the opposite edge's    ``3 q n_el``
edge-edge (same)    two nodes of one edge               ``q(q-1)/2 n_edges``
edge-edge (cross)   nodes of two edges of one element   ``3 q^2 n_el``
==================  ==================================  ============

Each pair is counted once: two elements share at most one edge, so a pair
of the last two kinds and of the opposite-vertex kind lies in one element
only, and the others are numbered by their edge. This holds for a
conforming, manifold triangulation without duplicate triangles (what
:mod:`pfcmc.mesh` makes); the CSR conversion checks it (a repeated pair is
refused and the caller assembles the scalar way).

Blocks: the 2 x 2 block of nodes ``(a, b)`` is stored once, in the row of
the node with the lower reduced number; an element's ``(b, a)``
contribution is the transpose of its ``(a, b)`` block (element matrices are
symmetric), so its diagonal entries are the same and only the two
off-diagonal entries swap.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .elasticity import _P2_EDGES, element_node_blocks, vector_dofs

log = logging.getLogger(__name__)

_OPPOSITE = (2, 0, 1)  # the vertex not on local edge k
_CROSS = {(0, 1): 0, (0, 2): 1, (1, 2): 2}  # pairs of local edges


@dataclass(frozen=True)
class PairPattern:
    """The node-block pattern of one mesh in reduced node numbers, and where every element pair goes.

    ``indptr``, ``indices`` (int32): block CSR of the upper triangle (sorted,
    every row led by its diagonal block); ``pos`` (ne, npl) int32: the block
    of each element's local pair ``(a, b)``, ``a <= b`` in
    ``np.triu_indices(nloc)`` order (``n_blocks``: a node is removed, a slot
    past the end that is dropped); ``flip`` (ne,
    npl) bool: the pair is stored as ``(b, a)``.
    """

    indptr: np.ndarray
    indices: np.ndarray
    pos: np.ndarray
    flip: np.ndarray
    n_blocks: int


def _pair_ids(triangles, t2f, facets, q: int, nv: int, nodes: np.ndarray):
    """Number of every element's local pair (the table in the module docstring) and both nodes of every pair.

    Returns ``(ids (ne, npl) int64, first (npairs,), second (npairs,))``.
    """
    ne = len(triangles)
    nf = facets.shape[1]
    nn = nv + q * nf
    b_vv = nn
    b_ve = b_vv + nf
    b_vo = b_ve + 2 * q * nf
    b_ee = b_vo + 3 * q * ne
    nsame = q * (q - 1) // 2
    b_ex = b_ee + nsame * nf
    npairs = b_ex + 3 * q * q * ne
    t = np.arange(ne)

    def vertex_or_edge(i):  # local node -> ("v", vertex) or ("e", edge k, position p)
        return ("v", i) if i < 3 else ("e", (i - 3) // q, (i - 3) % q)

    J = np.ascontiguousarray(((nodes[:, 3:] - nv) % q).T) if q else None  # edge node nv + q f + j: its j

    def glob_j(k, p):  # global j of the local position p on local edge k
        return J[k * q + p]

    nloc = 3 + 3 * q
    iu, ju = np.triu_indices(nloc)
    ids = np.empty((ne, len(iu)), np.int64)
    for c, (i, j) in enumerate(zip(iu, ju)):
        if i == j:
            ids[:, c] = nodes[:, i]
            continue
        a, b = vertex_or_edge(i), vertex_or_edge(j)
        if a[0] == "v" and b[0] == "v":
            k = _P2_EDGES.index(tuple(sorted((a[1], b[1]))))
            ids[:, c] = b_vv + t2f[k]
        elif a[0] == "v":  # i < j: vertices come first
            k, p = b[1], b[2]
            f = t2f[k]
            jj = glob_j(k, p)
            if a[1] in _P2_EDGES[k]:
                e = (triangles[:, a[1]] != facets[0, f]).astype(np.int64)
                ids[:, c] = b_ve + (2 * f + e) * q + jj
            else:
                ids[:, c] = b_vo + (3 * t + k) * q + jj
        elif a[1] == b[1]:  # two nodes of one edge
            k = a[1]
            j1, j2 = glob_j(k, a[2]), glob_j(k, b[2])
            lo, hi = np.minimum(j1, j2), np.maximum(j1, j2)
            ids[:, c] = b_ee + t2f[k] * nsame + lo * (2 * q - lo - 1) // 2 + (hi - lo - 1)
        else:  # nodes of two edges
            (k1, p1), (k2, p2) = sorted(((a[1], a[2]), (b[1], b[2])))
            ids[:, c] = b_ex + ((3 * t + _CROSS[(k1, k2)]) * q + glob_j(k1, p1)) * q + glob_j(k2, p2)

    # both nodes of every pair, by kind (same order as the numbers above)
    first = np.empty(npairs, np.int64)
    second = np.empty(npairs, np.int64)
    first[:nn] = second[:nn] = np.arange(nn)
    first[b_vv:b_ve], second[b_vv:b_ve] = facets[0], facets[1]
    if q:
        f, e, j = np.meshgrid(np.arange(nf), np.arange(2), np.arange(q), indexing="ij")
        first[b_ve:b_vo] = facets[e.ravel(), f.ravel()]
        second[b_ve:b_vo] = nv + q * f.ravel() + j.ravel()
        tt, k, j = np.meshgrid(t, np.arange(3), np.arange(q), indexing="ij")
        opp = np.asarray(_OPPOSITE)[k.ravel()]
        first[b_vo:b_ee] = triangles[tt.ravel(), opp]
        second[b_vo:b_ee] = nv + q * t2f[k.ravel(), tt.ravel()] + j.ravel()
        if nsame:
            j1, j2 = np.triu_indices(q, 1)
            f = np.repeat(np.arange(nf), nsame)
            first[b_ee:b_ex] = nv + q * f + np.tile(j1, nf)
            second[b_ee:b_ex] = nv + q * f + np.tile(j2, nf)
        kp = np.array(sorted(_CROSS, key=_CROSS.get))  # edge-pair number -> its two local edges
        tt, c, j1, j2 = np.meshgrid(t, np.arange(3), np.arange(q), np.arange(q), indexing="ij")
        tt, c, j1, j2 = tt.ravel(), c.ravel(), j1.ravel(), j2.ravel()
        first[b_ex:] = nv + q * t2f[kp[c, 0], tt] + j1
        second[b_ex:] = nv + q * t2f[kp[c, 1], tt] + j2
    return ids, first, second


def pair_pattern(triangles, t2f, facets, order: int, n_vertices: int, node_map: np.ndarray) -> PairPattern | None:
    """The node-block pattern of a triangulation (:class:`PairPattern`), or None if a pair repeats.

    ``triangles`` (ne, 3), ``t2f`` (3, ne) and ``facets`` (2, nf) as in
    :func:`pfcmc.elasticity.vector_dofs`; ``node_map`` (n_nodes,): reduced
    node number of every scalar node (vertices, then ``order - 1`` per
    edge), -1 where the node is removed.
    """
    q = order - 1
    tri = np.asarray(triangles, np.int64)
    t2f = np.asarray(t2f, np.int64)
    facets = np.asarray(facets, np.int64)
    nodes = vector_dofs(n_vertices, tri, t2f, order, facets)[:, 0::2] // 2  # local nodes, the assembly's numbering
    ids, first, second = _pair_ids(tri, t2f, facets, q, n_vertices, nodes)
    del tri
    r1, r2 = node_map[first], node_map[second]
    del first, second
    keep = (r1 >= 0) & (r2 >= 0)
    nb = int(node_map.max()) + 1 if len(node_map) else 0
    kept = np.flatnonzero(keep)
    lo, hi = np.minimum(r1[kept], r2[kept]), np.maximum(r1[kept], r2[kept])
    del r1, r2
    C = sp.coo_matrix((np.arange(1, len(kept) + 1, dtype=np.int64), (lo, hi)), shape=(nb, nb)).tocsr()
    del lo, hi
    if C.nnz != len(kept):  # a pair counted twice: not a conforming manifold mesh, or repeated triangles
        log.debug("node pairs repeat (%d distinct of %d): scalar assembly", C.nnz, len(kept))
        return None
    if np.any(np.diff(C.indptr) == 0) or not np.array_equal(C.indices[C.indptr[:-1]], np.arange(nb)):
        return None  # a kept node in no element
    at = np.full(len(keep), C.nnz, np.int32)  # pair number -> block position (past the end: dropped)
    at[kept[C.data - 1]] = np.arange(C.nnz, dtype=np.int32)
    pos = at[ids]
    del at, ids
    red = node_map[nodes]
    iu, ju = np.triu_indices(nodes.shape[1])
    flip = red[:, iu] > red[:, ju]
    return PairPattern(C.indptr.astype(np.int32), C.indices.astype(np.int32), pos, flip, int(C.nnz))


def _oriented(c00, c01, c10, c11, flip):
    """Element pair blocks as stored: transposed where the pair is stored as ``(b, a)`` (``flip``).

    A symmetric element matrix's ``(b, a)`` block is the transpose of its
    ``(a, b)`` block: the diagonal entries stay, the off-diagonal ones swap.
    """
    return c00, np.where(flip, c10, c01), np.where(flip, c01, c10), c11


def _restrict(pattern: PairPattern, touched: np.ndarray, sums):
    """The blocks a phase touches: ``(indptr, indices, data 4 x (nblk,))`` from its sums over the whole pattern."""
    before = np.zeros(len(touched) + 1, np.int32)  # touched blocks before each position
    np.cumsum(touched, out=before[1:])
    return before[pattern.indptr], pattern.indices[touched], [d[:-1][touched] for d in sums]


def assemble_blocks(points, triangles, t2f, facets, order: int, node_map: np.ndarray, phases,
                    thickness: float = 1.0, chunk: int = 5000):
    """Stiffness of each phase as node blocks: ``[(indptr, indices, data), ...]``, or None (see below).

    ``phases``: ``[(element mask, lam, mu), ...]`` (scalar Lame parameters);
    the element pair blocks by :func:`pfcmc.elasticity.element_node_blocks`
    (P3: bubble condensed), ``chunk`` elements at a time. The result of each
    phase is the upper triangle of ``P^T K P`` in 2 x 2 blocks (what
    :class:`pfcmc.linsolve.NodeBlocks` holds), the same matrix as
    :func:`pfcmc.elasticity.assemble_stiffness` up to the order of summation.
    None when the node pairs repeat (:func:`pair_pattern`).
    """
    n_vertices = len(points)
    pat = pair_pattern(triangles, t2f, facets, order, n_vertices, node_map)
    if pat is None:
        return None
    out = []
    nbk = pat.n_blocks
    for mask, lam, mu in phases:
        el = np.flatnonzero(mask)
        sums = [np.zeros(nbk + 1) for _ in range(4)]  # the last slot collects pairs of removed nodes
        touched = np.zeros(nbk + 1, bool)
        for s in range(0, len(el), chunk):
            e = el[s: s + chunk]
            blocks = _oriented(*element_node_blocks(points, triangles[e], order, lam, mu, thickness), pat.flip[e])
            pos = pat.pos[e].ravel().astype(np.intp)  # 1-D intp: NumPy's fast path of add.at (8x the 2-D one)
            touched[pos] = True
            for dst, c in zip(sums, blocks):
                np.add.at(dst, pos, c.ravel())
        out.append(_restrict(pat, touched[:-1], sums))
        del sums
    return out
