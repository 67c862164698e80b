"""The Box2D scene (bench-only second engine) builds the pymunk stage's scene.

- Fans split a convex polygon into convex pieces of at most the vertex limit
  that tile it exactly.
- Grown fixtures: the union of the grown convex pieces of a concave stone is
  the stone's film shell to within the chord sag of the round joins
  (Hausdorff distance), an independent shapely construction.
- Two squares stacked on the floor rest the pymunk pile's spacing apart
  (2 t - slop, the target of the fixture growth) and the lower one t from the
  floor; a stone on the floor keeps its true mass (not the grown fixtures').
- Small random piles deposit in both engines with core overlaps inside the
  tolerance and 3-seed mean band packing fractions within 0.05 of each other.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

B = pytest.importorskip("Box2D")

from pfcmc import geometry as geo  # noqa: E402
from pfcmc.aggregates.aggregate_set import AggregateSet  # noqa: E402
from pfcmc.deposition.decompose import convex_pieces  # noqa: E402
from pfcmc.deposition.engine import DepositParams, deposit  # noqa: E402
from deposit_sets import random_set  # noqa: E402
from pfcmc.bench.box2d_scene import deposit_box2d, effective_growth, fans, grown_pieces  # noqa: E402


def _is_convex(v):
    d = np.roll(v, -1, axis=0) - v
    cr = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cr > -1e-12))


@pytest.mark.parametrize("n,maxv", [(5, 8), (8, 8), (9, 8), (20, 8), (33, 5), (17, 16)])
def test_fans_tile_a_convex_polygon(n, maxv):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    poly = np.c_[np.cos(a), 0.6 * np.sin(a)]
    parts = fans(poly, maxv)
    assert all(3 <= len(p) <= maxv and _is_convex(p) for p in parts)
    assert sum(abs(geo.signed_area(p)) for p in parts) == pytest.approx(abs(geo.signed_area(poly)), rel=1e-12)
    u = shapely.union_all([shapely.Polygon(p) for p in parts])
    assert u.symmetric_difference(shapely.Polygon(poly)).area < 1e-12


def test_grown_pieces_make_the_film_shell():
    t = 0.3
    stone = geo.ccw(np.array([[0, 0], [4, 0], [4, 1], [1.5, 1.2], [1, 3.5], [0, 3]], float))
    pieces = convex_pieces(stone)
    assert len(pieces) >= 2
    grown = [f for p in pieces for f in grown_pieces(p, t, 8)]
    assert all(len(f) <= 8 and _is_convex(f) for f in grown)
    union = shapely.union_all([shapely.Polygon(f) for f in grown])
    shell = shapely.Polygon(stone).buffer(t, quad_segs=64)
    sag = t * (1 - math.cos(3 * math.pi / 16))  # 2 chords per quarter circle, GEOS rounds their count: <= 67.5 deg
    assert union.hausdorff_distance(shell) < sag + 1e-3
    assert union.within(shell.buffer(1e-3))  # the fine shell is inscribed too


def _stack(t):
    sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    v = (sq + [0.25, 0.0], sq + [0.25, 4.5])
    return AggregateSet(vertices=v, size=np.array([4.0, 4.0]), size_class=np.zeros(2, np.int64),
                        box=(4.5, 10.0), AI=np.zeros(2), FI=np.zeros(2), meta={})


def test_stacked_squares_rest_at_the_pymunk_spacing():
    t = 0.06
    dep = DepositParams(film=t, box={"width": 4.5, "window": (4.5, 1.0), "floor_margin": 0.0},
                        settling={"max_time": 0.5}, engine={"dt": 2.5e-4})
    pk = deposit_box2d(_stack(t), dep)
    assert pk.diagnostics.settled
    lo, hi = (np.asarray(p) for p in pk.polygons)
    slop = 0.1 * t / 2
    gap = lo[:, 1].min() - hi[:, 1].max() if lo[:, 1].min() > hi[:, 1].min() else hi[:, 1].min() - lo[:, 1].max()
    # target 2 t - slop; single precision and the skins' solver tolerance: 5 um
    assert gap == pytest.approx(2 * t - slop, abs=0.005)
    bottom = min(lo[:, 1].min(), hi[:, 1].min())
    assert t - 0.5 * slop - 0.005 < bottom < t + 0.02
    # the pymunk stage on the same scene rests at the same spacing
    pm = deposit(_stack(t), dep)
    a, b = (np.asarray(p) for p in pm.polygons)
    gap_pm = b[:, 1].min() - a[:, 1].max()
    assert gap == pytest.approx(gap_pm, abs=0.006)


def test_growth_formula_uses_the_engine_constants():
    g = effective_growth(0.06, 0.003, B)
    assert g == pytest.approx(0.06 - B.b2_polygonRadius + B.b2_linearSlop / 2 - 0.0015)
    assert effective_growth(0.0, 0.0, B) == 0.0


@pytest.mark.slow
def test_small_pile_both_engines():
    """Both engines make piles of the same density: the stone area fraction of the band from the floor to
    3 mm under the free surface (the deposit benchmark's ``phi_band``; the stone area over the box up to the
    free surface is no density: a few stones stand above a 40 mm box's surface, and it reached 1.05-1.17
    for one seed). Seed-to-seed spread of one 60-stone pile's band fraction is 0.019-0.023 (measured over
    five seeds, both engines), so the 3-seed means differ by 0.017 (one standard deviation) by chance:
    compare them to 0.05."""
    dep = DepositParams(box={"width": 40.0, "window": (40.0, 2.0), "floor_margin": 0.0}, settling={"max_time": 1.0})
    out = {"box2d": [], "pymunk": []}
    for seed in (1, 2, 3):
        aggs = random_set(60, seed, box_width=40.0, concave=True)
        for name, f in (("box2d", deposit_box2d), ("pymunk", deposit)):
            pk = f(aggs, dep)
            d = pk.diagnostics
            assert d.max_overlap <= dep.tolerance(d.min_width)
            assert d.max_wall_penetration <= dep.tolerance(d.min_width)
            band = shapely.box(0.0, 0.0, dep.box.width, d.surface - 3.0)
            out[name].append(shapely.union_all(geo.to_shapely(pk.polygons)).intersection(band).area / band.area)
    phi = {k: float(np.mean(v)) for k, v in out.items()}
    assert 0.4 < phi["box2d"] < 0.9 and 0.4 < phi["pymunk"] < 0.9
    assert phi["box2d"] == pytest.approx(phi["pymunk"], abs=0.05)
