"""Metrics of hand-built windows with known answers."""
from __future__ import annotations

import math
import pickle

import numpy as np
from scipy.integrate import trapezoid
import pytest
import shapely
import shapely.affinity

from pfcmc.bench.metrics import voronoi_stones
from pfcmc.errors import ConfigError, GeometryError
from pfcmc.microstructure.metrics import (
    SCALARS,
    MetricsParams,
    axial_mean,
    contact_tolerance_sensitivity,
    measure,
    measure_polygons,
    mechanical_floating,
)
from pfcmc.deposition.packing import DepositionDiagnostics, Packing

T = 0.06  # film, mm


def square_grid(k, side=10.0, gap=0.1):
    """k x k squares, row-major (index = row * k + col), window = grid bounds."""
    p = side + gap
    polys = [shapely.box(c * p, r * p, c * p + side, r * p + side) for r in range(k) for c in range(k)]
    return polys, (0.0, 0.0, k * p - gap, k * p - gap)


def disk(cx, cy, r, n=64):
    a = 2 * np.pi * np.arange(n) / n
    return shapely.Polygon(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]))


def hex_disks(rows, cols, r=2.0, gap=0.02):
    d = 2 * r + gap
    polys, centres = [], []
    for j in range(rows):
        for i in range(cols):
            x = i * d + (d / 2 if j % 2 else 0.0)
            y = j * d * math.sqrt(3) / 2
            polys.append(disk(x, y, r))
            centres.append((x, y))
    return polys, np.array(centres)


def same(a: dict, b: dict) -> bool:
    """Equal scalar dicts, nan equal to nan."""
    return a.keys() == b.keys() and all(
        (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a
    )


def angdiff(a, b):
    """Distance of two axial angles, degree in [0, 90]."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


# ---------------------------------------------------------------- networks
def test_square_grid_interior_cn_4_and_analytic_contact_length():
    k, L, g = 5, 10.0, 0.1
    polys, win = square_grid(k, L, g)
    m = measure_polygons(polys, win, MetricsParams(film=T))
    deg = m.degree.reshape(k, k)
    assert np.all(deg[1:-1, 1:-1] == 4)
    assert np.all(deg[0, 1:-1] == 3) and deg[0, 0] == 2
    # diagonal gap g sqrt 2 = 0.141 > 2t: no corner contacts
    assert m.values["n_contacts"] == 2 * k * (k - 1)
    # every square is on a load path (columns reach both edges)
    assert m.values["FA"] == 0.0 and m.values["percolates"] == 1
    assert m.values["CN"] == pytest.approx(2 * 2 * k * (k - 1) / k**2)
    # parallel faces: L + 2 sqrt(t^2 - g^2 / 4) (films' rounded ends overlap)
    expect = L + 2 * math.sqrt(T**2 - g**2 / 4)
    assert np.allclose(m.contacts.length, expect, rtol=1e-3)
    assert m.values["ACL"] == pytest.approx(expect * 2 * k * (k - 1) / k**2, rel=1e-3)
    assert np.allclose(np.sort(np.unique(np.round(m.contacts.normal, 9))), [0.0, 90.0])
    assert np.allclose(m.contacts.gap, g)
    # as many horizontal as vertical normals: isotropic fabric
    assert m.values["fabric_anisotropy"] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(m.fabric, np.eye(2) / 2)


def test_touching_square_grid_without_gap_counts_corner_contacts():
    # exactly touching squares (gap 0): the corner neighbours' films merge
    # too (documented: a corner-to-corner contact is a contact)
    polys, win = square_grid(4, 10.0, 0.0)
    m = measure_polygons(polys, win, MetricsParams(film=T))
    assert np.all(m.degree.reshape(4, 4)[1:-1, 1:-1] == 8)
    face = m.contacts.length[np.isclose(m.contacts.length, 10 + 2 * T, rtol=1e-3)]
    assert len(face) == 2 * 4 * 3
    # touching faces: normal from the bridge axis, still exactly 0 / 90
    on_face = np.isclose(m.contacts.length, 10 + 2 * T, rtol=1e-3)
    assert all(min(angdiff(a, 0), angdiff(a, 90)) < 1e-6 for a in m.contacts.normal[on_face])


def test_hexagonal_disks_interior_cn_6_and_lens_length():
    rows, cols, r, gap = 7, 7, 2.0, 0.02
    polys, c = hex_disks(rows, cols, r, gap)
    win = (c[:, 0].min() - r, c[:, 1].min() - r, c[:, 0].max() + r, c[:, 1].max() + r)
    m = measure_polygons(polys, win, MetricsParams(film=T))
    interior = (np.arange(len(polys)) // cols % (rows - 1) != 0) & (np.arange(len(polys)) % cols != 0) & (
        np.arange(len(polys)) % cols != cols - 1
    )
    assert interior.sum() > 10
    assert np.all(m.degree[interior] == 6)
    # lens chord of two circles R + t at centre distance 2R + gap (64-gons: gap varies slightly)
    R = r
    lens = 2 * math.sqrt((R + T) ** 2 - (R + gap / 2) ** 2)
    assert np.allclose(m.contacts.length, lens, rtol=0.06)
    # normals along the three lattice directions 0, 60, 120 degrees
    assert all(min(angdiff(a, 0), angdiff(a, 60), angdiff(a, 120)) < 1.0 for a in m.contacts.normal)


def test_horizontal_chain_is_all_floating():
    polys = [shapely.box(i * 5.05, 10, i * 5.05 + 5, 15) for i in range(8)]
    m = measure_polygons(polys, (0, 0, 50, 30), MetricsParams(film=T))
    assert m.values["n_contacts"] == 7
    assert m.floating.all() and m.values["FA"] == 100.0
    assert math.isnan(m.values["CN"]) and math.isnan(m.values["ACL"])
    assert m.values["CN_all"] == pytest.approx(2 * 7 / 8)


def test_vertical_column_between_edges_depends_on_boundary_rule():
    polys = [shapely.box(10, i * 5.05, 15, i * 5.05 + 5) for i in range(6)]
    win = (0, 0, 30, 6 * 5.05 - 0.05)
    m = measure_polygons(polys, win, MetricsParams(film=T))
    assert m.touches_bottom[0] and m.touches_top[-1] and m.touches_bottom.sum() == 1
    assert m.values["FA"] == 0.0 and m.values["CN"] == pytest.approx(2 * 5 / 6)
    # all normals vertical: theta_N = 90, fabric fully anisotropic (a = 2)
    assert m.values["theta_N"] == pytest.approx(90.0)
    assert m.values["fabric_anisotropy"] == pytest.approx(2.0)
    assert m.values["fabric_direction"] == pytest.approx(90.0)
    m2 = measure_polygons(polys, win, MetricsParams(film=T, count_boundary=False))
    assert m2.values["FA"] == 100.0


def test_isolated_aggregate_is_floating():
    m = measure_polygons([shapely.box(5, 5, 10, 10)], (0, 0, 20, 20), MetricsParams(film=T))
    assert m.values["FA"] == 100.0 and m.values["n_contacts"] == 0 and m.values["percolates"] == 0


def test_dangling_stones_pruned_repeatedly_but_loop_kept():
    # column (bottom to top) with a two-stone side branch: the branch is FA
    col = [shapely.box(10, i * 5.05, 15, i * 5.05 + 5) for i in range(4)]
    branch = [shapely.box(15.05, 6, 20.05, 9), shapely.box(20.1, 6, 25.1, 9)]
    m = measure_polygons(col + branch, (0, 0, 40, 4 * 5.05 - 0.05), MetricsParams(film=T))
    assert list(m.floating) == [False] * 4 + [True, True]
    assert m.values["FA"] == pytest.approx(100 * 2 / 6)
    assert m.values["n_backbone_contacts"] == 3


# ---------------------------------------------------------------- geometry
@pytest.mark.parametrize("gap", [0.0, 0.03, 0.1, 0.119])
def test_two_squares_bridge_length_normal_and_tilt(gap):
    L = 8.0
    a = shapely.box(0, 0, L, L)
    b = shapely.box(0, L + gap, L, 2 * L + gap)
    p = MetricsParams(film=T, quad_segs=32)
    win = (-5, -5, 20, 30)
    m = measure_polygons([a, b], win, p)
    assert m.values["n_contacts"] == 1
    expect = L + 2 * math.sqrt(T**2 - gap**2 / 4)
    assert m.contacts.length[0] == pytest.approx(expect, rel=1e-4)
    assert m.contacts.normal[0] == pytest.approx(90.0, abs=1e-6)
    # the pair turned by 30 degrees: the normal turns to 120
    rot = [shapely.affinity.rotate(g, 30, origin=(0, 0)) for g in (a, b)]
    mr = measure_polygons(rot, (-30, -5, 20, 30), p)
    assert angdiff(mr.contacts.normal[0], 120.0) < 1e-6
    assert mr.contacts.length[0] == pytest.approx(expect, rel=1e-4)


def test_gap_just_above_two_films_is_no_contact_but_tolerance_makes_one():
    a, b = shapely.box(0, 0, 5, 5), shapely.box(5.13, 0, 10, 5)
    win = (-1, -1, 11, 6)
    assert measure_polygons([a, b], win, MetricsParams(film=T)).values["n_contacts"] == 0
    m = measure_polygons([a, b], win, MetricsParams(film=T, contact_tol=0.02))
    assert m.values["n_contacts"] == 1
    h = T + 0.01
    assert m.contacts.length[0] == pytest.approx(5 + 2 * math.sqrt(h**2 - 0.13**2 / 4), rel=1e-3)


def test_overlapping_stones_normal_from_bridge_and_union_area():
    # deposition may leave small penetrations: the normal is the bridge's minor axis
    a, b = shapely.box(0, 0, 6, 6), shapely.box(0, 5.98, 6, 12)
    m = measure_polygons([a, b], (-1, -1, 7, 13), MetricsParams(film=T))
    assert m.contacts.gap[0] == 0.0
    assert angdiff(m.contacts.normal[0], 90.0) < 1e-6
    # areas 36 + 36.12 overlap by 0.12: the union is the 6 x 12 box
    assert m.area.sum() == pytest.approx(72.12)
    assert m.values["stone_fraction"] == pytest.approx(100 * 72 / (8 * 14))


@pytest.mark.parametrize("angle", [0.0, 37.0, 90.0, 151.0])
def test_overlapping_disks_normal_along_the_centre_line(angle):
    # gap 0 (penetration 0.01 mm): no shortest line, normal = minor axis of the lens-shaped bridge
    r, d = 3.0, 5.99
    u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    a, b = disk(0, 0, r, 256), disk(*(d * u), r, 256)
    m = measure_polygons([a, b], (-5, -5, 10, 10), MetricsParams(film=T))
    assert m.contacts.gap[0] == 0.0
    assert angdiff(m.contacts.normal[0], angle) < 0.2
    # bridge point at the middle of the centre line
    assert np.allclose(m.contacts.point[0], d * u / 2, atol=1e-3)


def test_edge_contacts_gap_and_length():
    L, g = 6.0, 0.05
    s = shapely.box(2, 10 - g - L, 2 + L, 10 - g)  # top face at gap g below the top edge
    m = measure_polygons([s], (0, 0, 12, 10), MetricsParams(film=T, quad_segs=32))
    assert m.touches_top[0] and not m.touches_bottom[0]
    assert m.contacts.edge_gap[0] == pytest.approx(g)
    assert m.contacts.edge_length[0] == pytest.approx(L + 2 * math.sqrt(T**2 - g**2), rel=1e-4)
    # moved 0.02 mm down: gap 0.07 > t, the film no longer reaches the edge
    m2 = measure_polygons([shapely.affinity.translate(s, 0, -0.02)], (0, 0, 12, 10), MetricsParams(film=T))
    assert not m2.touches_top[0] and len(m2.contacts.edge_stone) == 0


def test_air_voids_of_a_coated_square_and_a_film_from_outside():
    s, W = 10.0, 40.0
    p = MetricsParams(film=T, quad_segs=64)
    m = measure_polygons([shapely.box(15, 15, 25, 25)], (0, 0, W, W), p)
    coated = s * s + 4 * s * T + math.pi * T**2  # Minkowski sum with a disk
    assert m.values["AV"] == pytest.approx(100 * (1 - coated / W**2), rel=1e-7)
    assert m.values["stone_fraction"] == pytest.approx(100 * s * s / W**2)
    assert m.values["mortar_fraction"] == pytest.approx(100 * (coated - s * s) / W**2, rel=1e-4)
    # a stone just outside the left edge (gap e < t) puts film inside the window
    e = 0.03
    out = shapely.box(-10, 10, -e, 20)
    m2 = measure_polygons([shapely.box(15, 15, 25, 25), out], (0, 0, W, W), p)
    x = np.linspace(0, T - e, 20001)
    corner = trapezoid(np.sqrt(np.maximum(T**2 - (x + e) ** 2, 0)), x)
    extra = 10 * (T - e) + 2 * corner
    assert m2.values["AV"] == pytest.approx(100 * (1 - (coated + extra) / W**2), rel=1e-7)
    assert m2.values["n_aggregates"] == 1


def test_stone_cut_by_window_edge_into_two_pieces_keeps_its_id():
    u = shapely.Polygon([(0, 0), (9, 0), (9, 9), (6, 9), (6, 3), (3, 3), (3, 9), (0, 9)])  # a U
    other = shapely.box(20, 2, 24, 6)
    m = measure_polygons([other, u], (-1, -1, 30, 6), MetricsParams(film=T))
    # the window's top edge at y=6 cuts the U below its prongs' tops: still one piece
    assert m.values["n_aggregates"] == 2
    m = measure_polygons([other, shapely.affinity.rotate(u, 180, origin=(4.5, 4.5))], (-1, -1, 30, 5),
                         MetricsParams(film=T))
    # rotated U (opening down, prongs y 0..6) cut at y=5: two prongs inside -> two pieces of particle 1
    assert m.values["n_aggregates"] == 3
    assert sorted(m.particle.tolist()) == [0, 1, 1]


# ---------------------------------------------------------------- invariances
@pytest.fixture(scope="module")
def random_window():
    rng = np.random.default_rng(7)
    win = (0.0, 0.0, 40.0, 60.0)
    return voronoi_stones(120, win, T, rng, void=0.1), win


def test_translation_leaves_every_metric_unchanged(random_window):
    stones, win = random_window
    p = MetricsParams(film=T)
    m0 = measure_polygons(stones, win, p)
    dx, dy = 13.7, -5.2
    moved = [shapely.affinity.translate(g, dx, dy) for g in stones]
    m1 = measure_polygons(moved, (win[0] + dx, win[1] + dy, win[2] + dx, win[3] + dy), p)
    assert m0.values["n_contacts"] > 50 and 0 < m0.values["FA"] < 100
    for k in SCALARS:
        a, b = m0.values[k], m1.values[k]
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9, abs=1e-9), k
    assert np.array_equal(m0.floating, m1.floating)


@pytest.mark.parametrize("axis", ["x", "y"])
def test_mirror_image_mirrors_theta_n_and_keeps_the_rest(random_window, axis):
    # x -> -x keeps the bottom/top edges; y -> -y swaps them (FA is symmetric in them)
    stones, win = random_window
    p = MetricsParams(film=T)
    m0 = measure_polygons(stones, win, p)
    fx, fy = (-1.0, 1.0) if axis == "x" else (1.0, -1.0)
    mir = [shapely.affinity.scale(g, fx, fy, origin=(0, 0)) for g in stones]
    w = (win[2] * -1, win[1], -win[0], win[3]) if axis == "x" else (win[0], -win[3], win[2], -win[1])
    m1 = measure_polygons(mir, w, p)
    for k in ("CN", "FA", "ACL", "AV", "n_contacts", "fabric_anisotropy", "n_floating"):
        assert m1.values[k] == pytest.approx(m0.values[k], rel=1e-9), k
    assert angdiff(m1.values["theta_N"], 180.0 - m0.values["theta_N"]) < 1e-6


def test_rotation_by_90_turns_theta_n_by_90():
    # elongated Voronoi cells (points stretched in x), all neighbours in contact,
    # so every stone is on a load path in both orientations
    rng = np.random.default_rng(3)
    n, win = 150, (0.0, 0.0, 60.0, 60.0)
    pts = np.column_stack([rng.uniform(0, 60, n), rng.uniform(0, 60, n)])
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(pts), extend_to=shapely.box(*win)))
    cells = shapely.intersection(cells, shapely.box(*win))
    cells = [shapely.affinity.scale(c, 1.0, 0.4, origin=(0, 0)) for c in cells]  # flatten: normals ~ vertical
    win = (0.0, 0.0, 60.0, 24.0)
    stones = list(shapely.buffer(np.array(cells, dtype=object), -0.02, join_style="mitre"))
    p = MetricsParams(film=T)
    m0 = measure_polygons(stones, win, p)
    rot = [shapely.affinity.rotate(g, 90, origin=(0, 0)) for g in stones]
    m1 = measure_polygons(rot, (-24.0, 0.0, 0.0, 60.0), p)
    assert m0.values["FA"] == 0.0 and m1.values["FA"] == 0.0
    assert m0.values["fabric_anisotropy"] > 0.1
    assert angdiff(m1.values["theta_N"], m0.values["theta_N"] + 90.0) < 1e-6
    assert angdiff(m1.values["fabric_direction"], m0.values["fabric_direction"] + 90.0) < 1e-6
    for k in ("CN", "ACL", "fabric_anisotropy", "AV", "n_contacts"):
        assert m1.values[k] == pytest.approx(m0.values[k], rel=1e-9), k


def test_contacts_match_brute_force_distances(random_window):
    stones, win = random_window
    tol = 0.01
    m = measure_polygons(stones, win, MetricsParams(film=T, contact_tol=tol))
    s = np.array(m.stones, dtype=object)
    i, j = np.triu_indices(len(s), 1)
    d = shapely.distance(s[i], s[j])
    brute = {(a, b) for a, b, dd in zip(i, j, d) if dd <= 2 * T + tol}
    assert {(int(a), int(b)) for a, b in m.contacts.pairs} == brute


def _bridge_extent_by_sampling(a, b, h, point, n, reach):
    """Extent along the tangent of {p: d(p, a) <= h, d(p, b) <= h}, sampled
    (coarse pass, then fine passes around both ends)."""
    t = np.array([-n[1], n[0]])

    def inside(ss, nn):
        pts = point + ss.ravel()[:, None] * t + nn.ravel()[:, None] * n
        g = shapely.points(pts)
        keep = (shapely.distance(g, a) <= h) & (shapely.distance(g, b) <= h)
        return ss.ravel()[keep], nn.ravel()[keep]

    s0, n0 = inside(*np.meshgrid(np.arange(-reach, reach, 0.01), np.linspace(-3 * h, 3 * h, 41)))
    ends = []
    for k, pick in ((np.argmin(s0), np.min), (np.argmax(s0), np.max)):
        e, ne = s0[k], n0[k]
        sf, _ = inside(*np.meshgrid(np.arange(e - 0.02, e + 0.02, 0.0002), np.arange(ne - 0.025, ne + 0.025, 0.0002)))
        ends.append(pick(sf))
    return ends[1] - ends[0]


def test_bridge_length_matches_point_sampling_of_the_films(random_window):
    # independent of buffer/intersection: points within h of both stones,
    # their extent along the tangent
    stones, win = random_window
    tol = 0.02
    p = MetricsParams(film=T, contact_tol=tol, quad_segs=64)
    m = measure_polygons(stones, win, p)
    h = T + tol / 2
    s = np.asarray(m.stones, dtype=object)
    rng = np.random.default_rng(0)
    for k in rng.choice(m.contacts.m, 3, replace=False):
        a, b = s[m.contacts.i[k]], s[m.contacts.j[k]]
        nrm = np.radians(m.contacts.normal[k])
        n = np.array([np.cos(nrm), np.sin(nrm)])
        reach = float(np.hypot(*np.ptp(shapely.get_coordinates(a), axis=0))) + 0.5
        ref = _bridge_extent_by_sampling(a, b, h, m.contacts.point[k], n, reach)
        assert m.contacts.length[k] == pytest.approx(ref, abs=0.002)


def test_tolerance_sensitivity_is_monotone(random_window):
    stones, win = random_window
    df = contact_tolerance_sensitivity((stones, win), [0.0, 0.02, 0.05, 0.1], MetricsParams(film=T))
    assert list(df["contact_tol_mm"]) == [0.0, 0.02, 0.05, 0.1]
    # a larger tolerance adds contacts and never removes any: FA can only fall
    assert np.all(np.diff(df["n_contacts"]) >= 0) and df["n_contacts"].iloc[-1] > df["n_contacts"].iloc[0]
    assert np.all(np.diff(df["FA_pct"]) <= 0)


def test_axial_mean_is_not_the_arithmetic_mean():
    assert angdiff(axial_mean([10.0, 170.0])[0], 0.0) < 1e-9
    assert axial_mean([80.0, 100.0])[0] == pytest.approx(90.0)
    assert axial_mean([0.0, 90.0])[1] == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------- packing, FEM layer, records
def test_measure_packing_equals_measure_polygons():
    polys, win = square_grid(3, 5.0, 0.1)
    verts = [np.asarray(g.exterior.coords)[:-1] for g in polys]
    pk = Packing(polygons=tuple(verts), particle_ids=np.arange(9), window=win, film=T, box_width=20.0,
                 diagnostics=DepositionDiagnostics(0, 0.0, 1e-3, 0.0, 0.0, True))
    a, b = measure(pk, MetricsParams(film=T)), measure_polygons(polys, win, MetricsParams(film=T))
    assert same(a.values, b.values)
    assert np.array_equal(a.particle, np.arange(9))
    m2 = measure(pk.translated(3.0, 4.0), MetricsParams(film=T))
    assert m2.values["CN"] == a.values["CN"]


def test_mechanical_floating_layer():
    polys, win = square_grid(3, 5.0, 0.1)
    m = measure_polygons(polys, win, MetricsParams(film=T))
    assert math.isnan(m.values["FA_mech"]) and m.floating_mech is None
    stress = np.ones(9)
    stress[[2, 5]] = 0.01
    mm = mechanical_floating(m, stress)
    assert mm.values["FA_mech"] == pytest.approx(100 * 2 / 9)
    assert list(np.flatnonzero(mm.floating_mech)) == [2, 5]
    assert m.floating_mech is None  # the input is not modified
    # dict input: missing particles carry no stress
    md = mechanical_floating(m, {i: 1.0 for i in range(8)})
    assert list(np.flatnonzero(md.floating_mech)) == [8]
    with pytest.raises(ConfigError):
        mechanical_floating(m, -stress)
    with pytest.raises(ConfigError):
        mechanical_floating(m, stress, threshold=1.5)
    # an array shorter than the particle ids: the stones beyond are not in the mesh
    assert list(np.flatnonzero(mechanical_floating(m, np.ones(7)).floating_mech)) == [7, 8]
    # a FEM result (duck-typed Modulus): per-particle von Mises at one frequency
    from types import SimpleNamespace

    mod = SimpleNamespace(particle_ids=np.arange(1, 9), particle_von_mises=np.array([np.ones(8), np.zeros(8)]))
    assert list(np.flatnonzero(mechanical_floating(m, mod).floating_mech)) == [0]
    assert mechanical_floating(m, mod, frequency_index=1).values["FA_mech"] == 100.0


def test_scalars_carry_units_and_metrics_pickle():
    polys, win = square_grid(3, 5.0, 0.1)
    m = measure_polygons(polys, win, MetricsParams(film=T))
    sc = m.scalars()
    for k in ("AV", "CN", "FA", "ACL", "theta_N", "fabric_anisotropy", "fabric_direction", "n_aggregates",
              "n_contacts"):
        assert k in sc
    assert sc["AV"][1] == "%" and sc["ACL"][1] == "mm" and sc["theta_N"][1] == "degree" and sc["CN"][1] == "1"
    m2 = pickle.loads(pickle.dumps(m))
    assert same(m2.values, m.values) and m2.CN == m.CN
    df = m.contact_table()
    assert len(df) == m.values["n_contacts"] and "length_mm" in df
    ag = m.aggregate_table()
    assert len(ag) == 9 and ag["degree"].sum() == 2 * m.values["n_contacts"]
    assert ag["area_mm2"].sum() == pytest.approx(9 * 25.0)


# ---------------------------------------------------------------- bad input
def test_bad_input_gives_clear_errors():
    good = [shapely.box(0, 0, 1, 1)]
    with pytest.raises(GeometryError, match="no stones"):
        measure_polygons([], (0, 0, 1, 1))
    with pytest.raises(GeometryError, match="no stone inside the window"):
        measure_polygons(good, (5, 5, 10, 10))
    with pytest.raises(GeometryError, match="invalid"):
        measure_polygons([shapely.Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])], (0, 0, 1, 1))
    with pytest.raises(GeometryError, match="Polygon"):
        measure_polygons([shapely.LineString([(0, 0), (1, 1)])], (0, 0, 1, 1))
    with pytest.raises(GeometryError, match="window"):
        measure_polygons(good, (0, 0, 0, 1))
    for bad in (0.0, -0.06, float("nan")):
        with pytest.raises(ConfigError, match="film"):
            MetricsParams(film=bad)
    with pytest.raises(ConfigError, match="contact_tol"):
        MetricsParams(contact_tol=-0.01)
    with pytest.raises(ConfigError, match="quad_segs"):
        MetricsParams(quad_segs=0)
    with pytest.raises(ConfigError, match="tolerances"):
        contact_tolerance_sensitivity((good, (0, 0, 1, 1)), [-1.0])
