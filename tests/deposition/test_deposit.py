"""Deposition stage: decomposition, materials, scene physics, hard cases, determinism."""
from __future__ import annotations

import hashlib
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymunk
import pytest
import shapely

from pfcmc import geometry as geo
from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.deposition.decompose import convex_pieces, is_convex
from pfcmc.deposition.engine import (
    DepositParams,
    PileTooShort,
    _space,
    add_particle,
    add_walls,
    core_overlaps,
    deposit,
    free_surface,
    min_width,
    time_step,
)
from deposit_sets import random_set
from pfcmc.errors import ConfigError, GeometryError
from pfcmc.units import GRAVITY_MM_S2


def _concave(rng, n=12):
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.3, 1.0, n)
    return np.c_[r * np.cos(ang), r * np.sin(ang)] * 5.0


# ---------------------------------------------------------------- decomposition
@pytest.mark.parametrize("seed", range(20))
def test_convex_pieces_tile_the_polygon(seed):
    v = _concave(np.random.default_rng(seed))
    poly = shapely.Polygon(v)
    pieces = convex_pieces(v)
    assert all(is_convex(p) for p in pieces)
    sp = [shapely.Polygon(p) for p in pieces]
    union = shapely.union_all(sp)
    assert poly.symmetric_difference(union).area < 1e-9 * poly.area
    # no two pieces overlap: areas add up to the polygon's
    assert abs(sum(p.area for p in sp) - poly.area) < 1e-9 * poly.area
    # pieces add no vertex
    allv = {tuple(x) for x in v}
    assert all(tuple(x) in allv for p in pieces for x in p)


def test_convex_polygon_is_one_piece_and_lshape_two():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert len(convex_pieces(sq)) == 1
    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    assert len(convex_pieces(ell)) == 2  # an L needs exactly two convex pieces
    with pytest.raises(GeometryError):
        convex_pieces(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float))  # bow tie


def test_concave_body_collides_as_the_true_shape():
    """A small disk dropped into the notch of a U must fall below the hull's top."""
    p = DepositParams(film=0.0, friction=0.0, restitution=0.0)
    space = _space(p, 20, 0.001)
    u = np.array([[0, 0], [10, 0], [10, 10], [7, 10], [7, 3], [3, 3], [3, 10], [0, 10]], float)
    body, _, k = add_particle(space, u, p, body_type=pymunk.Body.STATIC)
    assert k >= 3
    disk = pymunk.Body(1e-6, 1e-6)
    disk.position = (5.0, 8.0)
    c = pymunk.Circle(disk, 1.0)
    space.add(disk, c)
    for _ in range(2000):
        space.step(1e-4)
    assert disk.position.y < 5.0  # rests on the notch floor (y = 3 + 1), not on the hull top


# ---------------------------------------------------------------- mass, moment
def test_mass_and_moment_of_true_concave_shape():
    rng = np.random.default_rng(3)
    v = geo.ccw(_concave(rng))
    p = DepositParams(density=2650.0, thickness=2.0)
    space = _space(p, 10, 0.01)
    body, local, _ = add_particle(space, v, p)
    rho = 2650.0 * 1e-9 * 2.0  # kg/mm^2
    poly = shapely.Polygon(v)
    assert body.mass == pytest.approx(rho * poly.area, rel=1e-12)
    assert body.mass < rho * poly.convex_hull.area * 0.999  # not the hull
    # moment about the centroid, independently: sum over triangles of a fine triangulation
    c = np.array(poly.centroid.coords[0])
    J = 0.0
    for t in shapely.get_parts(shapely.constrained_delaunay_triangles(poly)):
        a, b, d = np.asarray(t.exterior.coords)[:3] - c
        area = abs((b[0] - a[0]) * (d[1] - a[1]) - (d[0] - a[0]) * (b[1] - a[1])) / 2
        # triangle polar moment about the origin: area/6 * (|a|^2+|b|^2+|d|^2 + a.b + b.d + d.a)
        J += area / 6 * (a @ a + b @ b + d @ d + a @ b + b @ d + d @ a)
    assert body.moment == pytest.approx(rho * J, rel=1e-9)
    np.testing.assert_allclose(body.position, c, atol=1e-9)


def test_min_width_of_rectangle_and_disk():
    r = np.array([[0, 0], [5, 0], [5, 2], [0, 2]], float)
    th = 0.3
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    assert min_width(r @ rot.T) == pytest.approx(2.0, rel=1e-12)
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    assert min_width(np.c_[np.cos(a), np.sin(a)]) == pytest.approx(2.0, rel=2e-3)


# ---------------------------------------------------------------- pair materials
@pytest.mark.parametrize("phi,e", [(0.0, 0.3), (0.35, 0.3), (0.7, 0.5)])
def test_every_pair_gets_study_friction_and_restitution(phi, e):
    p = DepositParams(friction=phi, restitution=e, film=0.06, box={"width": 20.0, "window": (20.0, 150.0)})
    space = _space(p, 10, 0.003)
    add_walls(space, p, 50.0)
    sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    a, _, _ = add_particle(space, sq + [0.5, 0.0], p)  # touches floor and left wall
    b, _, _ = add_particle(space, sq + [0.5, 4.05], p)  # sits on a
    for _ in range(5):
        space.step(1e-4)
    seen = []
    for body in (a, b):
        body.each_arbiter(lambda arb: seen.append((arb.friction, arb.restitution)))
    assert len(seen) >= 3  # floor, wall and stone-stone contacts
    for f, r in seen:
        assert f == pytest.approx(phi, abs=1e-12)
        assert r == pytest.approx(e, abs=1e-12)


def _block_on_incline(phi, theta_deg, T=0.2, dt=1e-4):
    """Square stone on the floor with gravity tilted by theta: incline without a rotated wall."""
    p = DepositParams(friction=phi, restitution=0.0, box={"width": 1000.0})
    space = _space(p, 20, 0.003)
    add_walls(space, p, 10.0)
    th = math.radians(theta_deg)
    space.gravity = (GRAVITY_MM_S2 * math.sin(th), -GRAVITY_MM_S2 * math.cos(th))
    sq = np.array([[0, 0], [6, 0], [6, 2], [0, 2]], float)  # flat: does not tip
    body, _, _ = add_particle(space, sq + [500.0, p.film], p)
    x0 = body.position.x
    for _ in range(int(round(T / dt))):
        space.step(dt)
    return body.position.x - x0, body.velocity.x


@pytest.mark.parametrize("phi", [0.35, 0.7])
def test_incline_slip_at_tan_theta_equals_phi(phi):
    crit = math.degrees(math.atan(phi))
    dx_stick, _ = _block_on_incline(phi, crit - 2.0)
    assert abs(dx_stick) < 0.01  # mm in 0.2 s: sticks below the friction angle
    T = 0.2
    th = crit + 5.0
    dx_slip, v = _block_on_incline(phi, th, T=T)
    a = GRAVITY_MM_S2 * (math.sin(math.radians(th)) - phi * math.cos(math.radians(th)))
    assert v == pytest.approx(a * T, rel=0.02)  # Coulomb sliding: a = g (sin - Phi cos)
    assert dx_slip == pytest.approx(0.5 * a * T * T, rel=0.03)


@pytest.mark.parametrize("e", [0.3, 0.6])
def test_bounce_height_ratio_is_e_squared(e):
    p = DepositParams(friction=0.0, restitution=e, box={"width": 100.0})
    space = _space(p, 10, 0.003)
    add_walls(space, p, 200.0)
    d = 4.0
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    h0 = 40.0  # gap between the contact shell and the floor
    body, _, _ = add_particle(space, 0.5 * d * np.c_[np.cos(a), np.sin(a)] + [50.0, h0 + d / 2 + p.film], p,
                              disk=True, diameter=d)
    dt = 2e-5
    gap = lambda: body.position.y - d / 2 - p.film  # noqa: E731
    bounced, peak = False, 0.0
    for _ in range(int(0.3 / dt)):
        space.step(dt)
        if body.velocity.y > 0:
            bounced = True
        if bounced:
            peak = max(peak, gap())
            if body.velocity.y < 0:
                break
    assert bounced
    assert peak / h0 == pytest.approx(e * e, rel=0.03)


# ---------------------------------------------------------------- geometry helpers
def test_core_overlaps_depth_of_two_squares():
    a = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    b = a + [1.7, 0.5]
    c = a + [10, 0]
    pairs, depth = core_overlaps([a, b, c])
    assert pairs.tolist() == [[0, 1]]
    assert depth[0] == pytest.approx(0.3, abs=1e-12)


@pytest.mark.parametrize("d", [0.001, 0.01, 0.1])
def test_core_overlaps_depth_of_a_stone_in_a_notch(d):
    """A square pushed d into both faces of an L-shaped stone's notch overlaps it in a bent sliver d thick
    (the hull of the sliver is 2 mm wide); a square pushed d into one face, a straight one."""
    ell = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]], float)
    sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    _, both = core_overlaps([ell, sq + (1 - d)])
    _, one = core_overlaps([ell, sq + [1 - d, 1.5]])
    assert both[0] == pytest.approx(d, rel=1e-9) and one[0] == pytest.approx(d, rel=1e-9)


def test_free_surface_is_lowest_column_top():
    polys = [np.array([[0, 0], [50, 0], [50, 30], [0, 30]], float),
             np.array([[50, 0], [100, 0], [100, 20], [50, 20]], float)]
    assert free_surface(polys, 100.0) == pytest.approx(20.0)


def test_time_step_bounds_displacement():
    p = DepositParams()
    for w, h in [(1.18, 300.0), (0.5, 50.0), (2.0, 0.0)]:
        dt = time_step(w, h, p)
        v = math.sqrt(2 * GRAVITY_MM_S2 * h)
        assert v * dt <= p.engine.courant * w * (1 + 1e-12)
        assert 0.5 * GRAVITY_MM_S2 * dt * dt < p.engine.courant * w


def test_params_validation():
    for kw in [dict(friction=-0.1), dict(restitution=1.0), dict(density=0), dict(drop_height=-1),
               dict(box={"window": (200.0, 150.0)}), dict(film=-0.01), dict(engine={"courant": 0}),
               dict(engine={"iterations": 0}), dict(sizing={"max_attempts": 0}),
               dict(settling={"sample_every": 1.0}), dict(box={"width": 50, "depth": 3}), dict(box=(100.0, 150.0)),
               dict(engine={"adaptive_dt": True}, friction=0.0)]:
        with pytest.raises(ConfigError):
            DepositParams().replaced(**kw)
        with pytest.raises(ConfigError):
            DepositParams(**kw)
    with pytest.raises(ConfigError, match="deposit.boxx"):
        DepositParams().replaced(boxx={"width": 50})


def test_params_groups_round_trip_and_change_one_field():
    """asdict and from_dict are inverses; replaced changes the named group field and keeps the others."""
    from dataclasses import asdict

    p = DepositParams(friction=0.2, box={"width": 60.0, "window": (50.0, 40.0)}, settling={"max_time": 1.5})
    assert DepositParams.from_dict(asdict(p)) == p
    q = p.replaced(box={"floor_margin": 4.0})
    assert q.box.floor_margin == 4.0 and q.box.width == 60.0 and q.box.window == (50.0, 40.0)
    assert q.settling == p.settling and q.friction == 0.2 and p.box.floor_margin == 10.0


# ---------------------------------------------------------------- scenes
def _check_pile(aggs, params, pk):
    d = pk.diagnostics
    tol = params.tolerance(d.min_width)
    allv = np.concatenate(pk.polygons)
    assert allv[:, 0].min() >= -tol and allv[:, 0].max() <= params.box.width + tol
    assert allv[:, 1].min() >= -tol
    assert d.max_overlap <= tol
    assert d.max_wall_penetration <= tol
    _, depth = core_overlaps(pk.polygons)  # independent of the stored figure
    assert (depth.max() if len(depth) else 0.0) <= tol
    assert np.isfinite(d.kinetic_energy) and np.isfinite(d.max_speed_run)
    # settled means it: the windowed mean speed is below the threshold
    if d.settled:
        assert d.residual_speed < d.settle_speed
    else:
        assert d.simulated_time >= params.settling.max_time - d.dt
    # stones moved rigidly: areas and vertex distances preserved
    for v0, v1 in zip(aggs.vertices, pk.polygons):
        assert geo.area(v1) == pytest.approx(geo.area(v0), rel=1e-9)
        np.testing.assert_allclose(np.linalg.norm(v1 - v1[0], axis=1), np.linalg.norm(v0 - v0[0], axis=1),
                                   rtol=0, atol=1e-9)
    # each stone moves less than a fraction of the smallest width per step
    assert d.max_speed_run * d.dt < d.min_width


def _params(W, **kw):
    """A W mm wide box with a 4 mm window 2 mm up, 1 s cap; ``kw``: DepositParams.replaced changes."""
    return DepositParams(box={"width": W, "window": (W, 4.0), "floor_margin": 2.0},
                         settling={"max_time": 1.0}).replaced(**kw)


@pytest.mark.parametrize(
    "case",
    [
        dict(name="phi0", params=dict(friction=0.0)),
        dict(name="phi0.7", params=dict(friction=0.7)),
        dict(name="dh50", params=dict(drop_height=50.0)),
        dict(name="slivers", params={}, set=dict(elong=3.6, sizes=np.linspace(1.18, 6.0, 40))),
        dict(name="concave", params={}, set=dict(concave=True)),
        dict(name="coated", params=dict(film=0.06)),
        dict(name="coated phi0", params=dict(film=0.06, friction=0.0)),
    ],
    ids=lambda c: c["name"],
)
def test_hard_cases_small(case):
    W = 30.0
    aggs = random_set(40, 11, box_width=W, **case.get("set", {}))
    params = _params(W, **case["params"])
    pk = deposit(aggs, params)
    _check_pile(aggs, params, pk)
    assert pk.window == (0.0, 2.0, W, 6.0)


def test_big_stone_beside_fine_grains():
    W = 30.0
    sizes = np.r_[19.0, np.full(60, 1.18), np.full(10, 4.0)]
    aggs = random_set(len(sizes), 5, box_width=W, sizes=sizes)
    params = _params(W, friction=0.4, box={"window": (W, 3.0)})  # the bare pile's lowest column top is at 5.3 mm
    pk = deposit(aggs, params)
    _check_pile(aggs, params, pk)


def test_disk_mode_frictionless():
    W = 30.0
    aggs = random_set(40, 2, box_width=W, disk=True)
    params = _params(W, friction=0.0)
    pk = deposit(aggs, params)
    _check_pile(aggs, params, pk)
    # discs settle with the true disc geometry: centres of touching discs ~ r_i + r_j + 2 t apart
    c = np.array([v.mean(axis=0) for v in pk.polygons])
    r = aggs.size / 2
    dd = np.linalg.norm(c[:, None] - c[None], axis=2) - r[:, None] - r[None] - 2 * params.film
    np.fill_diagonal(dd, np.inf)
    assert dd.min() > -params.tolerance(aggs.size.min())


def test_initial_overlap_and_out_of_box_are_errors():
    sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float) + [1, 1]
    mk = lambda vs: AggregateSet(tuple(vs), np.ones(len(vs)), np.zeros(len(vs), int), (10, 10),  # noqa: E731
                                 np.zeros(len(vs)), np.zeros(len(vs)))
    with pytest.raises(GeometryError):
        deposit(mk([sq, sq + [1, 0]]), _params(10.0))
    with pytest.raises(GeometryError):
        deposit(mk([sq + [8.5, 0]]), _params(10.0))


def test_short_pile_error_says_by_how_much():
    W = 30.0
    aggs = random_set(20, 4, box_width=W)
    params = DepositParams(box={"width": W, "window": (W, 100.0), "floor_margin": 5.0}, settling={"max_time": 1.0})
    with pytest.raises(PileTooShort) as ei:
        deposit(aggs, params)
    err = ei.value
    assert err.shortfall == pytest.approx(105.0 - err.surface)
    assert f"{err.shortfall:.2f}" in str(err)
    assert 0 < err.surface < 105.0


# ---------------------------------------------------------------- determinism
_SNIPPET = """
import hashlib, numpy as np
from pfcmc.deposition.engine import deposit, DepositParams
from deposit_sets import random_set
pk = deposit(random_set(30, 7, box_width=25.0, concave=True), DepositParams(box={"width": 25.0, "window": (25.0, 5.0),
             "floor_margin": 1.0}, settling={"max_time": 0.5}))
h = hashlib.sha256()
for p in pk.polygons:
    h.update(np.ascontiguousarray(p).tobytes())
print(h.hexdigest(), pk.diagnostics.steps)
"""


def test_bit_identical_across_processes():
    here = str(Path(__file__).parents[1])  # deposit_sets, the tests' own sets
    outs = [subprocess.run([sys.executable, "-c", _SNIPPET], capture_output=True, text=True, check=True,
                           cwd=here).stdout for _ in range(2)]
    assert outs[0] == outs[1]
    assert len(outs[0].split()[0]) == 64


def test_same_inputs_same_positions_in_process():
    aggs = random_set(25, 9, box_width=25.0)
    params = _params(25.0)
    a, b = deposit(aggs, params), deposit(aggs, params)
    h = [hashlib.sha256(b"".join(np.ascontiguousarray(p).tobytes() for p in x.polygons)).hexdigest() for x in (a, b)]
    assert h[0] == h[1]
    assert a.diagnostics.steps == b.diagnostics.steps


# ---------------------------------------------------------------- physics trend
def _packing_fraction(pk, lo, hi):
    """Stone area fraction in the band lo < y < hi across the box (independent of the engine)."""
    band = shapely.box(0, lo, pk.box_width, hi)
    u = shapely.union_all(geo.to_shapely(pk.polygons))
    return u.intersection(band).area / band.area


def test_packing_fraction_falls_as_friction_rises():
    W = 30.0
    phis = (0.0, 0.7)
    res = {phi: [] for phi in phis}
    for seed in range(3):
        aggs = random_set(60, 100 + seed, box_width=W, sizes=np.random.default_rng(seed).uniform(2.0, 4.5, 60))
        for phi in phis:
            pk = deposit(aggs, _params(W, friction=phi, settling={"max_time": 0.8}))
            s = pk.diagnostics.surface
            res[phi].append(_packing_fraction(pk, 3.0, s - 3.0))
    m0, m7 = np.mean(res[0.0]), np.mean(res[0.7])
    assert m0 > m7 + 0.01, res
