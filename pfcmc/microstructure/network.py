"""Contact-network (graph) metrics: coordination number and floating aggregates.

Graph level only, no geometry: nodes are aggregates (2D polygons or 3D spheres),
edges are contacts, plus two virtual boundary nodes, the bottom and the top
platen (the window's bottom and top edges, or the faces of a 3D box). Reused
by the 2D metrics (:mod:`pfcmc.microstructure.metrics`) and by the 3D sphere packings of the
section-2 experiment.

Definitions (the paper, "Microstructure metrics"):

* **topological floating aggregates** (FA): aggregates with fewer than two
  contacts, removed repeatedly (a 2-core pruning: removing one may leave a
  neighbour with fewer than two), plus every aggregate left outside the
  clusters that link the bottom platen to the top platen (a cluster holding
  both a bottom- and a top-touching aggregate; a cluster resting on the
  bottom platen alone carries none of the load applied on top). FA in % of
  all aggregates.
* **CN** = 2 x (contacts between non-floating aggregates) / (non-floating
  aggregates). Platen contacts are not aggregate-aggregate contacts and are
  not counted in CN.

Assumption (``count_boundary``, default True): a contact with a platen counts
as one contact in the "fewer than two contacts" rule. A stone pressed between
the bottom platen and one stone above transmits load just as a stone between
two stones does; the platens are rigid bodies of the test. With
``count_boundary=False`` only stone-stone contacts count (a vertical chain
touching both platens is then floating too).
"""
from __future__ import annotations

import logging

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import ConfigError

log = logging.getLogger(__name__)


def _check_inputs(n, pairs, touches_bottom, touches_top):
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ConfigError("n", n, "an integer number of aggregates >= 1")
    n = int(n)
    p = np.asarray(pairs)
    if p.size == 0:
        p = np.zeros((0, 2), dtype=np.int64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ConfigError("pairs", f"array of shape {p.shape}", "an (m, 2) integer array of aggregate indices")
    if not np.issubdtype(p.dtype, np.integer):
        if not np.all(np.equal(np.mod(p, 1), 0)):
            raise ConfigError("pairs", "non-integer values", "integer aggregate indices")
        p = p.astype(np.int64)
    p = p.astype(np.int64)
    if p.size and (p.min() < 0 or p.max() >= n):
        raise ConfigError("pairs", f"indices in [{p.min()}, {p.max()}]", f"indices in [0, {n - 1}]")
    if np.any(p[:, 0] == p[:, 1]):
        raise ConfigError("pairs", "a self contact (i, i)", "pairs of two different aggregates")
    flags = []
    for name, t in (("touches_bottom", touches_bottom), ("touches_top", touches_top)):
        t = np.asarray(t, dtype=bool)
        if t.shape != (n,):
            raise ConfigError(name, f"array of shape {t.shape}", f"a boolean array of shape ({n},)")
        flags.append(t)
    return n, p, flags[0], flags[1]


def unique_pairs(pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted, de-duplicated undirected pairs and, for each input row, its row in the result."""
    p = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    if len(p) == 0:
        return p, np.zeros(0, np.int64)
    u, inv = np.unique(p, axis=0, return_inverse=True)
    return u, inv.reshape(-1)


def prune_2core(n: int, pairs: np.ndarray, extra_degree: np.ndarray) -> np.ndarray:
    """Mask of nodes removed by repeated removal of nodes with degree < 2.

    ``pairs`` are unique undirected edges; ``extra_degree`` (n,) adds contacts
    with nodes that are never removed (the platens). O(n + m).
    """
    deg = np.bincount(pairs.ravel(), minlength=n).astype(np.int64) + np.asarray(extra_degree, np.int64)
    # CSR adjacency
    if len(pairs):
        src = np.concatenate([pairs[:, 0], pairs[:, 1]])
        dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
        order = np.argsort(src, kind="stable")
        dst = dst[order]
        start = np.zeros(n + 1, np.int64)
        np.cumsum(np.bincount(src, minlength=n), out=start[1:])
    else:
        dst = np.zeros(0, np.int64)
        start = np.zeros(n + 1, np.int64)
    removed = np.zeros(n, dtype=bool)
    stack = list(np.flatnonzero(deg < 2))
    removed[stack] = True
    deg_l = deg.tolist()
    rem_l = removed.tolist()
    start_l = start.tolist()
    dst_l = dst.tolist()
    while stack:
        v = stack.pop()
        for k in range(start_l[v], start_l[v + 1]):
            w = dst_l[k]
            if not rem_l[w]:
                deg_l[w] -= 1
                if deg_l[w] < 2:
                    rem_l[w] = True
                    stack.append(w)
    return np.array(rem_l, dtype=bool)


def network_metrics(
    n: int,
    pairs,
    touches_bottom,
    touches_top,
    count_boundary: bool = True,
) -> dict:
    """CN, FA and the floating mask of a contact graph (2D or 3D).

    Parameters
    ----------
    n : int
        Number of aggregates (>= 1).
    pairs : (m, 2) int array
        Aggregate-aggregate contacts (indices in [0, n)); duplicates and order
        do not matter.
    touches_bottom, touches_top : (n,) bool
        Contact with the bottom / top platen (window edge, box face).
    count_boundary : bool
        Whether a platen contact counts in the "fewer than two contacts" rule
        (see module docstring).

    Returns
    -------
    dict with
        ``CN`` [1] coordination number of the non-floating aggregates (nan if none),
        ``CN_all`` [1] 2 x all contacts / all aggregates,
        ``FA`` [%] topological floating aggregates,
        ``floating`` (n,) bool, ``pruned`` (n,) bool (fewer-than-two rule only),
        ``degree`` (n,) int stone-stone contacts of each aggregate,
        ``pairs`` (m', 2) the unique contacts, ``backbone_pairs`` (m',) bool
        (both ends non-floating), ``n_contacts``, ``n_backbone_contacts``,
        ``n_floating``, ``percolates`` (bool: a cluster links bottom to top).
    """
    n, p, tb, tt = _check_inputs(n, pairs, touches_bottom, touches_top)
    p, _ = unique_pairs(p)
    extra = (tb.astype(np.int64) + tt.astype(np.int64)) if count_boundary else np.zeros(n, np.int64)
    pruned = prune_2core(n, p, extra)
    alive = ~pruned
    # clusters of the surviving aggregates; the load-path clusters are those
    # holding both a bottom- and a top-touching aggregate (a cluster resting on
    # the bottom platen only carries no load from the top)
    keep = alive[p[:, 0]] & alive[p[:, 1]] if len(p) else np.zeros(0, bool)
    g = coo_matrix((np.ones(int(keep.sum())), (p[keep, 0], p[keep, 1])), shape=(n, n))
    _, label = connected_components(g, directed=False)
    nl = int(label.max()) + 1
    has_b = np.bincount(label, weights=(alive & tb), minlength=nl) > 0
    has_t = np.bincount(label, weights=(alive & tt), minlength=nl) > 0
    backbone = alive & has_b[label] & has_t[label]
    percolates = bool(backbone.any())
    floating = ~backbone
    bpairs = backbone[p[:, 0]] & backbone[p[:, 1]] if len(p) else np.zeros(0, bool)
    nb = int(backbone.sum())
    nbc = int(bpairs.sum())
    if not percolates:
        log.info("no contact cluster links the bottom to the top: every aggregate is floating")
    return {
        "CN": 2.0 * nbc / nb if nb else float("nan"),
        "CN_all": 2.0 * len(p) / n,
        "FA": 100.0 * float(floating.sum()) / n,
        "floating": floating,
        "pruned": pruned,
        "degree": np.bincount(p.ravel(), minlength=n).astype(np.int64),
        "pairs": p,
        "backbone_pairs": bpairs,
        "n_contacts": int(len(p)),
        "n_backbone_contacts": nbc,
        "n_floating": int(floating.sum()),
        "percolates": percolates,
    }
