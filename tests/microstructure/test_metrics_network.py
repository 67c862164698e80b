"""Graph-level CN / FA (pfcmc.microstructure.network), reusable for 3D packings."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pfcmc.errors import ConfigError
from pfcmc.microstructure.metrics import network_metrics


def naive_floating(n, pairs, bottom, top, count_boundary=True):
    """Independent reference: repeated full sweeps + breadth-first search."""
    edges = {tuple(sorted(map(int, p))) for p in pairs}
    alive = set(range(n))
    changed = True
    while changed:
        changed = False
        for v in sorted(alive):
            d = sum(1 for a, b in edges if (a == v and b in alive) or (b == v and a in alive))
            if count_boundary:
                d += int(bottom[v]) + int(top[v])
            if d < 2:
                alive.discard(v)
                changed = True
    adj = {v: set() for v in alive}
    for a, b in edges:
        if a in alive and b in alive:
            adj[a].add(b)
            adj[b].add(a)
    def reached(seeds):  # every vertex connected to a seed
        out, todo = set(seeds), list(seeds)
        while todo:
            v = todo.pop()
            for w in adj[v] - out:
                out.add(w)
                todo.append(w)
        return out

    seen = reached([v for v in alive if bottom[v]])
    backbone = seen if any(top[v] for v in seen) else set()
    # keep only the part of the bottom-connected set that is connected to top
    if backbone:
        backbone = reached([v for v in seen if top[v]]) & seen
    return np.array([v not in backbone for v in range(n)])


def cubic_lattice(k):
    idx = np.arange(k**3).reshape(k, k, k)
    pairs = []
    for ax in range(3):
        a = np.take(idx, range(k - 1), axis=ax).ravel()
        b = np.take(idx, range(1, k), axis=ax).ravel()
        pairs.append(np.column_stack([a, b]))
    z = np.indices((k, k, k))[2].ravel()
    return np.concatenate(pairs), z == 0, z == k - 1


def test_simple_cubic_sphere_lattice_3d():
    k = 4
    pairs, bottom, top = cubic_lattice(k)
    r = network_metrics(k**3, pairs, bottom, top)
    deg = r["degree"].reshape(k, k, k)
    assert np.all(deg[1:-1, 1:-1, 1:-1] == 6)
    assert r["FA"] == 0.0 and r["percolates"]
    assert r["CN"] == pytest.approx(2 * 3 * k * k * (k - 1) / k**3)
    assert r["CN"] == r["CN_all"]


def test_tree_attached_to_a_backbone_is_floating_and_order_does_not_matter():
    # 0-1-2 column bottom..top; 3-4-5 a branch hanging from 1; 6 isolated
    pairs = np.array([[0, 1], [1, 2], [1, 3], [3, 4], [4, 5], [2, 1]])  # duplicate (2, 1)
    bottom = np.array([1, 0, 0, 0, 0, 0, 0], bool)
    top = np.array([0, 0, 1, 0, 0, 0, 0], bool)
    r = network_metrics(7, pairs, bottom, top)
    assert r["floating"].tolist() == [False, False, False, True, True, True, True]
    assert r["n_contacts"] == 5 and r["n_backbone_contacts"] == 2
    assert r["FA"] == pytest.approx(100 * 4 / 7)
    assert r["CN"] == pytest.approx(2 * 2 / 3)
    perm = np.random.default_rng(0).permutation(len(pairs))
    r2 = network_metrics(7, pairs[perm][:, ::-1], bottom, top)
    assert np.array_equal(r["floating"], r2["floating"])


def test_loop_not_linked_to_both_edges_is_floating():
    # a ring of 4 touching only the bottom: every node has 2+ contacts but no load path
    pairs = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    r = network_metrics(4, pairs, np.array([1, 0, 0, 0], bool), np.zeros(4, bool))
    assert not r["pruned"].any() and r["floating"].all() and not r["percolates"]
    assert math.isnan(r["CN"])


def test_cluster_on_the_bottom_only_floats_beside_a_load_path():
    # 0-1-2 column bottom..top; 3-4-5 triangle resting on the bottom (3) only
    pairs = np.array([[0, 1], [1, 2], [3, 4], [4, 5], [5, 3]])
    bottom = np.array([1, 0, 0, 1, 0, 0], bool)
    top = np.array([0, 0, 1, 0, 0, 0], bool)
    r = network_metrics(6, pairs, bottom, top)
    assert r["floating"].tolist() == [False, False, False, True, True, True]
    assert r["percolates"]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("count_boundary", [True, False])
def test_random_graphs_match_naive_reference(seed, count_boundary):
    rng = np.random.default_rng(seed)
    n = 40
    m = rng.integers(20, 80)
    pairs = rng.integers(0, n, size=(m, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    bottom = rng.random(n) < 0.3
    top = rng.random(n) < 0.3
    r = network_metrics(n, pairs, bottom, top, count_boundary=count_boundary)
    ref = naive_floating(n, pairs, bottom, top, count_boundary)
    assert np.array_equal(r["floating"], ref)
    assert r["FA"] == pytest.approx(100 * ref.mean())


def test_adding_contacts_never_increases_floating():
    rng = np.random.default_rng(11)
    n = 60
    allp = rng.integers(0, n, size=(200, 2))
    allp = allp[allp[:, 0] != allp[:, 1]]
    bottom, top = rng.random(n) < 0.1, rng.random(n) < 0.1
    prev = None
    for m in range(0, len(allp) + 1, 10):
        fl = network_metrics(n, allp[:m], bottom, top)["floating"]
        if prev is not None:
            assert np.all(fl <= prev)  # floating set shrinks (superset of edges)
        prev = fl


def test_network_bad_input():
    b = np.zeros(3, bool)
    with pytest.raises(ConfigError, match="pairs"):
        network_metrics(3, [[0, 3]], b, b)
    with pytest.raises(ConfigError, match="pairs"):
        network_metrics(3, [[1, 1]], b, b)
    with pytest.raises(ConfigError, match="touches_top"):
        network_metrics(3, [[0, 1]], b, np.zeros(2, bool))
    with pytest.raises(ConfigError, match="n"):
        network_metrics(0, [], np.zeros(0, bool), np.zeros(0, bool))
    # no contacts at all is valid input: everything floats
    r = network_metrics(3, np.zeros((0, 2), int), b, b)
    assert r["FA"] == 100.0 and r["n_contacts"] == 0


def test_complete_small_graphs_exhaustive():
    # every graph on 4 nodes with node 0 on the bottom and node 3 on the top
    n = 4
    allpairs = list(itertools.combinations(range(n), 2))
    bottom = np.array([1, 0, 0, 0], bool)
    top = np.array([0, 0, 0, 1], bool)
    for mask in range(1 << len(allpairs)):
        pairs = np.array([p for k, p in enumerate(allpairs) if mask >> k & 1], dtype=int).reshape(-1, 2)
        r = network_metrics(n, pairs, bottom, top)
        assert np.array_equal(r["floating"], naive_floating(n, pairs, bottom, top))
