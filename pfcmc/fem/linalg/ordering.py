"""Fill-reducing ordering of the FEM system from the mesh: nested dissection of its vertex graph.

Why
---
The sparse Cholesky factorisation (PARDISO, :mod:`pfcmc.fem.linalg.solvers`) costs
most of a sample's solve, and its cost depends on the elimination order.
PARDISO's own minimum-degree ordering of the 2 x 2 node-block graph (635k
block nodes, 5.2 M blocks on the full 100 x 150 mm window at ``standard``)
takes 0.37 s of its 1.27 s analysis and leads to a factorisation of 1.7 s.
A nested-dissection order factorises the same matrix in 1.0 s with less fill
(67.5 M instead of 69.7 M entries) and a 0.69 s analysis: dissection orders
eliminate independent subdomains first and separators last, so the factor's
supernodes are large dense blocks. METIS's nested dissection of the whole
block graph takes 4.2 s (pymetis) and PARDISO's internal METIS 1.8 s; that
of the mesh's *vertex* graph (100k vertices, 268k edges) takes 0.45 s, and
the higher-order nodes follow from it by the rule below (``pfcmc bench
studies/bench_sweep.yaml``; README, "Frequency sweep").

The rule (why the composed order is a valid dissection)
-------------------------------------------------------
METIS orders the vertices so that every separator ``S`` comes after the two
parts ``D1``, ``D2`` it separates (no mesh edge joins ``D1`` and ``D2``). An
edge node (P2, P3) is coupled to the nodes of the one or two triangles of
its edge. It is placed at the position of the *earlier* of its edge's two
vertices (just before that vertex). For an edge with a vertex in ``D1``
that position lies in ``D1``'s range, and its triangles' third vertices lie
in ``D1`` or ``S`` (a vertex in ``D2`` would make a mesh edge from ``D1`` to
``D2``), so the node is coupled to nothing in ``D2``: eliminating it inside
``D1`` creates no fill across the separator. An edge with both vertices in
``S`` may border both parts; it lands in ``S``'s range, with the separator.
The same holds at every level of the recursion, so the node order is a
nested dissection of the node graph whose separators are the vertex
separators and the edge nodes along them.

METIS is deterministic here (its default seed): the same mesh gives the
same order.
"""
from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp

log = logging.getLogger(__name__)


def available() -> bool:
    """Whether the nested-dissection ordering can be computed here (pymetis importable)."""
    try:
        import pymetis  # noqa: F401
    except ImportError:
        return False
    return True


def vertex_dissection(n_vertices: int, facets: np.ndarray) -> np.ndarray:
    """Position of every vertex in METIS's nested-dissection order of the graph of mesh edges ``facets`` (2, nf)."""
    import pymetis

    f = np.asarray(facets, np.int64)
    G = sp.coo_matrix((np.ones(2 * f.shape[1], np.int8), (np.r_[f[0], f[1]], np.r_[f[1], f[0]])),
                      shape=(n_vertices, n_vertices)).tocsr()
    adj = pymetis.CSRAdjacency(adj_starts=G.indptr.astype(np.int32), adjacent=G.indices.astype(np.int32))
    order, _ = pymetis.nested_dissection(adj)  # order[new] = old vertex
    pos = np.empty(n_vertices, np.int64)
    pos[np.asarray(order, np.int64)] = np.arange(n_vertices)
    return pos


def node_order(n_vertices: int, facets: np.ndarray, order: int, node_map: np.ndarray) -> np.ndarray:
    """Elimination order of the reduced nodes (int32, ``out[new] = old``): the module docstring's rule.

    ``facets`` (2, nf) the mesh edges; scalar nodes are the vertices, then
    ``order - 1`` per edge (edge ``f``'s ``j``-th at ``n_vertices + (order -
    1) f + j``); ``node_map`` (n_nodes,): reduced node of each (-1: removed).
    Ties (an edge's nodes and its earlier vertex) keep the edge nodes first,
    in edge order.
    """
    pos = vertex_dissection(n_vertices, facets)
    q = order - 1
    f = np.asarray(facets, np.int64)
    keys = [2 * pos + 1]  # a vertex after the edge nodes placed at its position
    if q:
        keys.append(np.repeat(2 * np.minimum(pos[f[0]], pos[f[1]]), q))
    key = np.concatenate(keys)
    node_map = np.asarray(node_map)
    if len(node_map) != len(key):
        raise ValueError(f"node_map has {len(node_map)} nodes, the mesh {len(key)} (order {order})")
    kept = node_map >= 0
    nb = int(node_map.max()) + 1 if kept.any() else 0
    red_key = np.empty(nb, np.int64)
    red_key[node_map[kept]] = key[kept]
    return np.argsort(red_key, kind="stable").astype(np.int32)
