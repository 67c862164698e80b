"""Mesh sizing options (bridge_grading, smoothing): sizes honoured, validation, conformity, convergence.

Distances to the bridges are measured with shapely on the constructed stones
(independently of the mesher's own gap and size computations); |E*| at the
new sizing is compared with a finer mesh of the same geometry (convergence),
never with a number taken from the code.
"""
from __future__ import annotations


import numpy as np
import pytest
import shapely

from pfcmc.errors import ConfigError
from pfcmc.meshing.mesher import (PHASE_AGGREGATE, PHASE_MORTAR, MeshParams, bridge_classes, element_edges, face_segments,
                        mesh, split_for_sizes)
from pfcmc.meshing.graph import build_geometry, connected_faces, subgraph
from _meshes import FAST, T, packing

# the sizing proposed for a leaner `standard` (results/bench_fidelity.md):
# bridges 0.08 mm, stone boundaries 0.25 mm growing at 0.5 away from the
# bridges, 1 mm free faces, stone interiors growing at 2
LEAN = dict(h_bridge=0.08, h_mortar=0.25, h_stone=4.0, grading=2.0, bridge_grading=0.5, h_free=1.0)


def _bridge_points(p):
    """Points of the stone boundaries closer than 2 t to another stone (shapely), as one geometry."""
    stones = [shapely.Polygon(q) for q in p.polygons]
    parts = []
    for i, a in enumerate(stones):
        others = shapely.union_all([s for j, s in enumerate(stones) if j != i])
        parts.append(shapely.intersection(a.boundary, others.buffer(2 * T, quad_segs=32)))
    return shapely.union_all(parts)


def _stone_interface_edges(m):
    """Element edges shared by a stone element and a mortar element: (lengths, midpoints)."""
    edges, te, count = element_edges(m.triangles)
    ph = np.zeros((len(edges), 2), np.int64) - 1
    for k in range(3):
        e = te[:, k]
        first = ph[e, 0] < 0
        ph[e[first], 0] = m.phase[first]
        ph[e[~first], 1] = m.phase[~first]
    sel = (count == 2) & (np.sort(ph, axis=1) == [PHASE_AGGREGATE, PHASE_MORTAR]).all(axis=1)
    e = edges[sel]
    pts = m.points
    return np.linalg.norm(pts[e[:, 1]] - pts[e[:, 0]], axis=1), 0.5 * (pts[e[:, 0]] + pts[e[:, 1]])


@pytest.fixture(scope="module")
def vtf():
    """A slab with a kinked top face, a triangle whose apex points at that face
    0.05 mm away (a vertex-to-face bridge), a slab on the triangle. The slab's
    top-face ends (x < 1, x > 5) are whole geometry segments 2 mm or more
    from the apex: free faces the size law may coarsen."""
    low = [[-0.5, -0.5], [6.5, -0.5], [6.5, 1.9], [5.0, 2.0], [1.0, 2.0], [-0.5, 1.9]]
    tri = [[3.0, 2.05], [5.0, 4.0], [1.0, 4.0]]
    top = [[-0.5, 4.05], [6.5, 4.05], [6.5, 6.5], [-0.5, 6.5]]
    return packing([low, tri, top], (0.0, 0.0, 6.0, 6.0))


def test_bridge_grading_bounds_the_stone_boundary_sizes(vtf):
    """Along the stone boundaries an element edge at distance d from the nearest
    bridge point is at most ~(h_bridge + bridge_grading * d) (the 1D split
    rounds the piece count, up to 1.25x), and never above h_free far away."""
    mp = MeshParams(sizes={**FAST, "h_free": 1.5, "bridge_grading": 0.25})
    m = mesh(vtf, mp)
    L, mid = _stone_interface_edges(m)
    br = _bridge_points(vtf)
    d = shapely.distance(shapely.points(mid), br)
    bound = np.minimum(mp.sizes.h_bridge + mp.sizes.bridge_grading * d, mp.sizes.h_free) * 1.25 + 1e-9
    assert np.all(L <= bound), (L[L > bound], d[L > bound])
    # not vacuous: the slow growth keeps the edges near the bridges finer than
    # the default growth (grading 1) does
    m_fast = mesh(vtf, mp.replaced(sizes={"bridge_grading": None}))
    L1, mid1 = _stone_interface_edges(m_fast)
    d1 = shapely.distance(shapely.points(mid1), br)
    band = lambda L_, d_: np.max(L_[(d_ > 0.3) & (d_ < 0.8)])  # noqa: E731
    assert band(L, d) < band(L1, d1)
    assert m.n_elements > m_fast.n_elements


def test_free_stone_face_sizes_honoured(vtf):
    """Far from every bridge the stone boundary edges are at most h_free (+ the 1D rounding)."""
    mp = MeshParams(sizes={**FAST, "h_free": 1.0, "bridge_grading": 0.5})
    m = mesh(vtf, mp)
    L, mid = _stone_interface_edges(m)
    d = shapely.distance(shapely.points(mid), _bridge_points(vtf))
    far = d > (mp.sizes.h_free - mp.sizes.h_bridge) / mp.sizes.bridge_grading
    assert np.any(far)
    assert L[far].max() <= 1.25 * mp.sizes.h_free
    assert L[far].max() > 1.5 * mp.sizes.h_mortar  # and they did coarsen


def test_stone_interior_sizes_follow_bridge_grading(vtf):
    """Inside the stones an element's longest edge is bounded by the 2D field
    (h_bridge + bridge_grading * distance to the bridge), with the slack of an
    isotropic mesher honouring a size field (1.6x)."""
    mp = MeshParams(sizes={**FAST, "h_free": 1.5, "bridge_grading": 0.25})
    m = mesh(vtf, mp)
    p = m.points[m.triangles]
    longest = np.max(np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2), axis=1)
    cen = p.mean(axis=1)
    st = m.phase == PHASE_AGGREGATE
    # distance of the element's farthest vertex-to-bridge: the field at the
    # element is at most its value at its farthest point
    d = np.max(np.stack([shapely.distance(shapely.points(p[st, k]), _bridge_points(vtf)) for k in range(3)]), axis=0)
    bound = 1.6 * np.minimum(mp.sizes.h_bridge + mp.sizes.bridge_grading * d, mp.sizes.h_stone)
    assert np.all(longest[st] <= bound), np.max(longest[st] / bound)
    assert np.any(cen[st, 1] > 0)  # the stones were meshed at all


def test_graded_split_merges_free_pieces_only(vtf):
    """graded_split: same faces and areas, fewer pieces, every ring edge still a
    segment, no bridge piece merged, pieces within the coarse size, and the
    stone-boundary sizes still bounded by the growth from the bridges."""
    mp = MeshParams(sizes={**FAST, "h_free": 1.0, "bridge_grading": 0.5})
    mg = mp.replaced(sizes={"graded_split": True})
    g = build_geometry(vtf, mp.film, mp.closing_eff, mp.film_margin, mp.cleaning.snap, mp.cleaning.min_face_area, mp.edge_snap_eff,
                       mp.sizes.bridge_gap)
    g = subgraph(g, connected_faces(g, face_segments(g), tol=1e-9 * max(g.size)))
    g0, g1 = split_for_sizes(g, mp), split_for_sizes(g, mg)
    assert np.allclose(np.sort(g0.face_areas()), np.sort(g1.face_areas()), rtol=1e-12)
    assert len(g1.segments) < len(g0.segments)
    face_segments(g1)  # raises KeyError if a ring edge is no segment
    L1 = np.linalg.norm(g1.points[g1.segments[:, 1]] - g1.points[g1.segments[:, 0]], axis=1)
    assert L1.max() <= mp.sizes.h_free * (1 + 1e-9)
    c0, _ = bridge_classes(g0.on_stone, g0.gap, mp)
    c1, _ = bridge_classes(g1.on_stone, g1.gap, mg)
    L0 = np.linalg.norm(g0.points[g0.segments[:, 1]] - g0.points[g0.segments[:, 0]], axis=1)
    assert L1[c1 >= 0].sum() == pytest.approx(L0[c0 >= 0].sum(), rel=1e-9)  # bridge pieces untouched
    m = mesh(vtf, mg)
    L, mid = _stone_interface_edges(m)
    d = shapely.distance(shapely.points(mid), _bridge_points(vtf))
    assert np.all(L <= 1.25 * np.minimum(mp.sizes.h_bridge + mp.sizes.bridge_grading * d, mp.sizes.h_free) + 1e-9)
    assert sum(m.phase_areas().values()) == pytest.approx(sum(mesh(vtf, mp).phase_areas().values()), rel=1e-9)


def test_sizing_params_validation():
    for bad in (0.0, -1.0, 2.5, "x", float("nan")):
        with pytest.raises(ConfigError):
            MeshParams(sizes={"bridge_grading": bad})
    for bad in (-1, 11, 1.5, True, "1"):
        with pytest.raises(ConfigError):
            MeshParams(mesher={"smoothing": bad})
    for bad in (1, "yes", None):
        with pytest.raises(ConfigError):
            MeshParams(sizes={"graded_split": bad})
    assert MeshParams(sizes={"grading": 0.7}).sizes.bridge_grading_eff == 0.7
    assert MeshParams(sizes={"grading": 0.7, "bridge_grading": 0.3}).sizes.bridge_grading_eff == 0.3


def test_delaunay_without_smoothing_is_conforming_same_areas(vtf):
    """algorithm 5 + smoothing 0 (the cheaper gmsh settings): same geometry
    (phase areas equal to 1e-9), conforming (no edge in more than two
    elements, boundary edges only on face outlines), quality gate passed."""
    base = MeshParams(sizes=LEAN)
    m0 = mesh(vtf, base)
    m1 = mesh(vtf, base.replaced(mesher={"algorithm": 5, "smoothing": 0}))
    a0, a1 = m0.phase_areas(), m1.phase_areas()
    assert a0.keys() == a1.keys()
    for k in a0:
        assert a1[k] == pytest.approx(a0[k], rel=1e-9)
    _, _, count = element_edges(m1.triangles)
    assert count.max() <= 2
    assert m1.min_angle() >= base.mesher.min_angle
    assert np.all(m1.element_areas() > 0)


@pytest.fixture(scope="module")
def lean_vs_fine(vtf):
    from pfcmc.fem.modulus import FemParams, solve

    fine = MeshParams(sizes={"h_bridge": 0.02, "h_mortar": 0.125, "h_stone": 2.0, "grading": 0.5})
    out = {}
    for name, mp in (("lean", MeshParams(sizes=LEAN)), ("fine", fine),
                     ("lean_fast", MeshParams(sizes=LEAN, mesher={"algorithm": 5, "smoothing": 0}))):
        m = mesh(vtf, mp)
        out[name] = (solve(m, [10.0], FemParams(order=2)).E_abs[0], m.n_elements)
    return out


def test_lean_sizing_converges_towards_the_finer_mesh(lean_vs_fine):
    """The lean sizing is stiffer than the finer mesh (a conforming
    displacement FE solution converges from above) by less than 1 %, with
    fewer elements. (On the 30 x 45 mm fidelity window it is +1.5 % from the
    L2 reference; this one-bridge case converges faster: +0.02 % when
    written, the finer mesh itself 0.03 % above a mesh twice finer.)"""
    E_lean, n_lean = lean_vs_fine["lean"]
    E_fine, n_fine = lean_vs_fine["fine"]
    assert n_lean < n_fine
    assert E_lean >= E_fine * (1 - 1e-4)
    assert (E_lean - E_fine) / E_fine < 0.01


def test_cheaper_gmsh_settings_keep_the_error(lean_vs_fine):
    """Delaunay without smoothing changes |E*| by less than 0.1 % (+0.03 % when written;
    +0.07 % on the fidelity window) and stays above the finer mesh."""
    E_lean, _ = lean_vs_fine["lean"]
    E_fast, _ = lean_vs_fine["lean_fast"]
    E_fine, _ = lean_vs_fine["fine"]
    assert abs(E_fast - E_lean) <= 1e-3 * E_lean
    assert E_fast >= E_fine * (1 - 1e-4)
