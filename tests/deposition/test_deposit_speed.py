"""Speed-ups of the deposition stage keep its results: decomposition, broadphase.

- The plain-Python Hertel-Mehlhorn merge gives exactly the pieces of an
  independent numpy implementation of the same algorithm (written here); the
  fewest-pieces search tiles exactly, never needs more pieces, and reaches the
  proven lower bound where Hertel-Mehlhorn does not.
- Chipmunk's spatial hash finds the same contacting pairs as its bounding-box
  tree on the same scene, and piles deposited with either have the same
  packing fraction within seed-to-seed noise, with core overlaps inside the
  tolerance.
"""
from __future__ import annotations

import numpy as np
import pytest
import shapely

from pfcmc import geometry as geo
from pfcmc.deposition.decompose import convex_pieces
from pfcmc.deposition.engine import (
    DepositParams,
    _space,
    add_particle,
    deposit,
    hash_cell_size,
    use_broadphase,
)
from deposit_sets import random_set

from _pile_compare import assert_same_packing
from pfcmc.errors import ConfigError, GeometryError


# ---------------------------------------------------------------- reference decomposition
def _ref_convex(v, eps=1e-12):
    d = np.roll(v, -1, axis=0) - v
    cr = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cr >= -eps * float(np.ptp(v, axis=0).max()) ** 2))


def _ref_pieces(v):
    """First-fit Hertel-Mehlhorn on the constrained Delaunay triangles, numpy tests, linear search."""
    v = geo.ccw(np.asarray(v, float))
    if _ref_convex(v):
        return [v]
    idx_of = {tuple(map(float, p)): i for i, p in enumerate(v)}
    pieces = []
    for t in shapely.get_parts(shapely.constrained_delaunay_triangles(shapely.Polygon(v))):
        idx = [idx_of[tuple(map(float, p))] for p in np.asarray(t.exterior.coords)[:3]]
        a = geo.signed_area(v[idx])
        if a < 0:
            idx = idx[::-1]
        if a != 0:
            pieces.append(idx)
    changed = True
    while changed:
        changed = False
        for p, a in enumerate(pieces):
            for k in range(len(a)):
                i, j = a[k], a[(k + 1) % len(a)]
                for q, b in enumerate(pieces):
                    if q != p and i in b and j in b and b[(b.index(j) + 1) % len(b)] == i:
                        ka, kb = a.index(j), b.index(i)
                        cand = (a[ka:] + a[:ka])[:-1] + (b[kb:] + b[:kb])[:-1]
                        if _ref_convex(v[cand]):
                            pieces[p] = cand
                            del pieces[q]
                            changed = True
                            break
                if changed:
                    break
            if changed:
                break
    return [v[i] for i in pieces]


@pytest.mark.parametrize("seed", range(4))
def test_fast_decomposition_equals_reference(seed):
    aggs = random_set(60, seed, box_width=60.0, concave=True, elong=1.0 + seed * 0.8)
    n_concave = 0
    for v in aggs.vertices:
        if not shapely.Polygon(v).is_valid:  # a star with an angular gap > pi can cross itself
            continue
        got, ref = convex_pieces(v), _ref_pieces(v)
        n_concave += len(ref) > 1
        assert len(got) == len(ref)
        for g, r in zip(got, ref):
            np.testing.assert_array_equal(g, r)
    assert n_concave > 10  # the sets exercise the merge, not only the convex shortcut


# ---------------------------------------------------------------- broadphase
def test_hash_cell_default_is_mean_shell_extent():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    vs = [sq * 2.0, sq * np.array([4.0, 1.0])]  # extents 2 and 4
    assert hash_cell_size(vs, DepositParams(film=0.1)) == pytest.approx(3.0 + 0.2)
    assert hash_cell_size(vs, DepositParams(engine={"hash_cell": 7.5})) == 7.5


@pytest.mark.parametrize("kw", [dict(broadphase="grid"), dict(hash_cell=0.0), dict(hash_cell=float("nan"))])
def test_broadphase_validation(kw):
    with pytest.raises(ConfigError, match="deposit.engine"):
        DepositParams(engine=kw)


def _arbiter_pairs(polys, params):
    """Body-index pairs in contact after one tiny step of a weightless scene."""
    space = _space(params, 10, 0.003, 1e-6)
    space.gravity = (0.0, 0.0)
    bodies = [add_particle(space, v, params)[0] for v in polys]
    n_shapes = len(space.shapes)
    use_broadphase(space, params, hash_cell_size(polys, params), n_shapes)
    ids = {b: i for i, b in enumerate(bodies)}
    space.step(1e-9)
    pairs = set()
    for b in bodies:
        b.each_arbiter(lambda arb: pairs.add(tuple(sorted(ids[s.body] for s in arb.shapes))))
    return pairs


def test_hash_and_tree_find_the_same_contacts():
    aggs = random_set(50, 3, box_width=30.0, concave=True)
    pk = deposit(aggs, DepositParams(box={"width": 30.0, "window": (30.0, 4.0), "floor_margin": 2.0},
                                     settling={"max_time": 0.8}, engine={"broadphase": "tree"}))
    tree = _arbiter_pairs(pk.polygons, DepositParams(engine={"broadphase": "tree"}))
    hashed = _arbiter_pairs(pk.polygons, DepositParams(engine={"broadphase": "hash"}))
    assert len(tree) > 50  # a settled pile: many contacts
    assert hashed == tree


def test_hash_keeps_packing_fraction_and_overlaps():
    """Same sets, both broadphases: packing fractions agree within noise, overlaps in tolerance."""
    assert_same_packing("engine", "broadphase", ("tree", "hash"))


# ---------------------------------------------------------------- fewest pieces
def _reflex(v):
    v = geo.ccw(np.asarray(v, float))
    d = np.roll(v, -1, axis=0) - v
    cr = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return int((cr < -1e-12 * float(np.ptp(v, axis=0).max()) ** 2).sum())


def test_min_pieces_tile_and_beat_hertel_mehlhorn():
    from pfcmc.deposition.decompose import is_convex, min_convex_pieces

    proven_better = 0
    for seed in range(4):
        aggs = random_set(60, 50 + seed, box_width=60.0, concave=True, elong=1.0 + seed * 0.8)
        for v in aggs.vertices:
            poly = shapely.Polygon(v)
            if not poly.is_valid:
                continue
            pieces = min_convex_pieces(v)
            sp = [shapely.Polygon(p) for p in pieces]
            assert all(is_convex(p) for p in pieces)
            assert poly.symmetric_difference(shapely.union_all(sp)).area < 1e-9 * poly.area
            assert abs(sum(s.area for s in sp) - poly.area) < 1e-9 * poly.area  # no overlap
            allv = {tuple(x) for x in geo.ccw(np.asarray(v, float))}
            assert all(tuple(x) in allv for p in pieces for x in p)
            hm = len(convex_pieces(v))
            r = _reflex(v)
            # lower bound: each chord resolves at most two reflex vertices (Chazelle): ceil(r/2) + 1 pieces
            lower = int(np.ceil(r / 2)) + 1 if r else 1
            assert lower <= len(pieces) <= hm
            proven_better += len(pieces) == lower < hm  # provably optimal where Hertel-Mehlhorn is not
    assert proven_better >= 1


def test_min_pieces_known_optima():
    from pfcmc.deposition.decompose import min_convex_pieces

    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    assert len(min_convex_pieces(ell)) == 2
    u = np.array([[0, 0], [10, 0], [10, 10], [7, 10], [7, 3], [3, 3], [3, 10], [0, 10]], float)
    assert len(min_convex_pieces(u)) == 3  # two reflex corners facing each other across the notch
    star = np.array([[np.cos(a) * (1.0 if i % 2 == 0 else 0.4), np.sin(a) * (1.0 if i % 2 == 0 else 0.4)]
                     for i, a in enumerate(np.linspace(0, 2 * np.pi, 10, endpoint=False))])
    # a five-pointed star: 5 reflex vertices, lower bound ceil(5/2) + 1 = 4 pieces, reached by diagonals
    assert len(min_convex_pieces(star)) == 4
    with pytest.raises(GeometryError):
        min_convex_pieces(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float))
