"""Mesh stage: conformity, areas against independent shapely geometry, connectivity, quality."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from pfcmc.microstructure import coating
from pfcmc.errors import ConfigError, MeshError
from pfcmc.meshing.mesher import PHASE_AGGREGATE, PHASE_MORTAR, MeshParams, connected_elements, element_edges, mesh
from _meshes import FAST, T, grid, packing, square

# coarse but valid sizes: fast tests
@pytest.fixture(scope="module")
def grid_mesh():
    return mesh(grid(), MeshParams(closing=0.0, sizes=FAST))


def test_conforming_and_boundary_matches_geometry(grid_mesh):
    m = grid_mesh
    edges, te, count = element_edges(m.triangles)
    assert count.max() == 2  # no edge shared by 3 elements: conforming, no overlap
    bnd = edges[count == 1]
    # every boundary edge lies on the window outline (the grid is fully coated: no air)
    p = m.points[bnd]
    xmin, ymin, xmax, ymax = m.window
    on_win = np.all((np.abs(p[..., 0] - xmin) < 1e-9) | (np.abs(p[..., 0] - xmax) < 1e-9), axis=1) | np.all(
        (np.abs(p[..., 1] - ymin) < 1e-9) | (np.abs(p[..., 1] - ymax) < 1e-9), axis=1)
    assert on_win.all()
    # boundary length equals the window perimeter
    L = np.linalg.norm(p[:, 1] - p[:, 0], axis=1).sum()
    assert L == pytest.approx(2 * (xmax - xmin + ymax - ymin), rel=1e-9)
    # stone/mortar interface edges are shared by one stone and one mortar element (shared nodes)
    inner = np.flatnonzero(count == 2)
    flat = te.ravel()
    tri = np.repeat(np.arange(m.n_elements), 3)
    order = np.argsort(flat, kind="stable")
    fe, ft = flat[order], tri[order]
    first = np.searchsorted(fe, inner)
    ph = m.phase
    mixed = ph[ft[first]] != ph[ft[first + 1]]
    iface = edges[inner[mixed]]
    Li = np.linalg.norm(m.points[iface[:, 1]] - m.points[iface[:, 0]], axis=1).sum()
    # interface = stone perimeters minus the parts on the window edge
    assert Li == pytest.approx(9 * 16.0 - 2 * (3 * 4.0) * 2, rel=1e-9)


def test_phase_areas_match_shapely(grid_mesh):
    p = grid()
    ids, stones = p.window_polygons()
    win = p.window_polygon()
    a = grid_mesh.phase_areas()
    assert a[PHASE_AGGREGATE] == pytest.approx(sum(s.area for s in stones), rel=1e-12)
    assert a[PHASE_MORTAR] == pytest.approx(coating.mortar(stones, T, win).area, rel=1e-3)
    # gap 0.05 < 2 t: the films bridge every neighbour, mortar fills the gaps (area known exactly)
    assert a[PHASE_MORTAR] == pytest.approx(win.area - 9 * 16.0, rel=1e-9)


def test_ccw_no_inverted_min_angle(grid_mesh):
    m = grid_mesh
    assert np.all(m.element_areas() > 0)
    assert m.min_angle() > 10.0
    assert set(np.unique(m.particle[m.phase == PHASE_AGGREGATE])) == set(range(9))
    assert np.all(m.particle[m.phase == PHASE_MORTAR] == -1)


def test_particle_ids_per_element_inside_their_stone(grid_mesh):
    m = grid_mesh
    p = grid()
    polys = shapely.polygons([np.asarray(q) for q in p.polygons])
    c = m.points[m.triangles].mean(axis=1)
    st = m.phase == PHASE_AGGREGATE
    inside = shapely.contains_xy(polys[m.particle[st]], c[st, 0], c[st, 1])
    assert inside.all()


def test_bridge_elements_fine_stone_coarse(grid_mesh):
    m = grid_mesh
    a = m.element_areas()
    h = np.sqrt(2 * a)
    # bridges (gap 0.05) get at most ~h_bridge; stones grow to much larger elements
    assert np.median(h[m.phase == PHASE_MORTAR]) < 2 * FAST["h_bridge"]
    assert h[m.phase == PHASE_AGGREGATE].max() > 10 * FAST["h_bridge"]


def test_floating_island_and_hinge_dropped():
    t = T
    # column of two stones bridged to bottom and top; a floating stone far away;
    # a stone linked to the column only through one corner (a hinge, zero-width contact)
    col = [square(0, 0, 4), square(0, 4.05, 4)]
    floating = [square(6, 3, 1.5)]
    # window: x 0..8, y 0..8.05 (top of the column)
    p = packing(col + floating, (0.0, 0.0, 8.0, 8.05))
    m = mesh(p, MeshParams(film_margin=None, sizes=FAST))
    assert set(np.unique(m.particle[m.particle >= 0])) == {0, 1}
    assert list(m.dropped_particles) == [2]
    assert m.dropped_area == pytest.approx(shapely.buffer(shapely.Polygon(floating[0]), t, quad_segs=4).area, rel=1e-3)


def test_hinge_is_not_a_connection():
    # bottom triangle and top triangle sharing only the vertex (1, 1)
    pts = np.array([[0, 0], [2, 0], [1, 1], [0, 2], [2, 2], [1.5, 1.0]], float)
    tri = np.array([[0, 1, 2], [3, 2, 4]])
    assert not connected_elements(pts, tri, 0.0, 2.0, 1e-12).any()
    # a third triangle sharing an edge with each closes the path
    tri2 = np.array([[0, 1, 2], [2, 1, 5], [2, 5, 4], [3, 2, 4]])
    assert connected_elements(pts, tri2, 0.0, 2.0, 1e-12).all()


def test_nothing_links_raises():
    p = packing([square(0, 0, 2), square(0, 3, 2)], (0.0, 0.0, 2.0, 5.0))
    with pytest.raises(MeshError):
        mesh(p, MeshParams(sizes=FAST))


def test_translation_invariance_of_areas():
    p = grid(n=2, m=2, gap=0.08)
    m0 = mesh(p, MeshParams(sizes=FAST))
    m1 = mesh(p.translated(123.456, -7.89), MeshParams(sizes=FAST))
    a0, a1 = m0.phase_areas(), m1.phase_areas()
    assert a1[0] == pytest.approx(a0[0], rel=1e-9)
    assert a1[1] == pytest.approx(a0[1], rel=1e-6)
    assert m1.n_elements == pytest.approx(m0.n_elements, rel=0.02)


def test_closing_fills_cusps_only_near_bridges():
    # two squares at gap 0.1 < 2t (bridged) and a third at gap 0.15 > 2t (films do not overlap)
    polys = [square(0, 0, 3), square(3.1, 0, 3), square(6.25, 0, 3)]
    p = packing(polys, (0.0, 0.0, 9.25, 3.0))
    ids, stones = p.window_polygons()
    win = p.window_polygon()
    base = coating.mortar(stones, T, win).area
    m_open = mesh(p, MeshParams(closing=0.0, sizes=FAST, mesher={"min_angle": 0.0}))
    m_closed = mesh(p, MeshParams(closing=0.5 * T, sizes=FAST, mesher={"min_angle": 0.0}))
    # the 0.03 mm air gap between the films of stones 1 and 2 stays open
    # (an unrestricted closing of radius 0.03 would fill it: an invented contact)
    for m in (m_open, m_closed):
        c = m.points[m.triangles].mean(axis=1)
        assert not np.any((c[:, 0] > 6.1 + T + 1e-3) & (c[:, 0] < 6.25 - T - 1e-3))
    # closing adds a little mortar (cusps at the bridge ends), never removes any
    assert m_closed.phase_areas()[1] >= m_open.phase_areas()[1] - 1e-9
    assert m_open.phase_areas()[1] <= base * (1 + 1e-9)


def test_film_margin_keeps_bridges_removes_free_coating():
    p = grid(n=2, m=2, gap=0.05)
    full = mesh(p, MeshParams(sizes=FAST))
    trim = mesh(p, MeshParams(film_margin=0.2, sizes=FAST))
    assert trim.phase_areas()[1] <= full.phase_areas()[1] + 1e-9
    assert trim.phase_areas()[0] == pytest.approx(full.phase_areas()[0], rel=1e-12)
    # a single stone with only free coating (in a wider window) loses its free film
    q = packing([square(0, 0, 4), square(0, 4.05, 4)], (-1.0, 0.0, 5.0, 8.05))
    f1 = mesh(q, MeshParams(sizes=FAST)).phase_areas()[1]
    f2 = mesh(q, MeshParams(film_margin=0.2, sizes=FAST)).phase_areas()[1]
    assert f2 < 0.5 * f1


def test_overlapping_stones_are_de_overlapped():
    polys = [square(0, 0, 2), square(1.9, 0, 2)]  # 0.1 mm overlap
    p = packing(polys, (0.0, 0.0, 3.9, 2.0))
    m = mesh(p, MeshParams(contact_gap=0.0, sizes=FAST))  # the overlap removal alone (the layer: test_contact_layer)
    assert m.phase_areas()[0] == pytest.approx(shapely.union_all([shapely.Polygon(q) for q in polys]).area, rel=1e-9)


def test_params_validation():
    with pytest.raises(ConfigError):
        MeshParams(sizes={"h_bridge": -1})
    with pytest.raises(ConfigError):
        MeshParams(sizes={"h_bridge": 1.0, "h_mortar": 0.5})
    with pytest.raises(ConfigError):
        MeshParams(film_margin=0.0)
    with pytest.raises(ConfigError):
        MeshParams(mesher={"algorithm": 3})


@pytest.mark.slow
def test_random_skeleton_full_checks():
    from pfcmc.bench.mesh import voronoi_packing

    p = voronoi_packing(60, window=(0.0, 0.0, 30.0, 45.0), seed=3)
    m = mesh(p, MeshParams(sizes=FAST))
    edges, te, count = element_edges(m.triangles)
    assert count.max() == 2
    assert np.all(m.element_areas() > 0)
    assert m.min_angle() >= MeshParams().mesher.min_angle


def test_window_off_the_snap_grid_keeps_exact_edges():
    # window 6.05 mm is not a multiple of the 4 um snap grid: edges must stay exact
    p = grid(n=2, m=2, s=3.0, gap=0.05, x0=0.0013, y0=-0.0021)
    m = mesh(p, MeshParams(sizes=FAST))
    xmin, ymin, xmax, ymax = p.window
    assert m.points[:, 0].min() == xmin and m.points[:, 0].max() == xmax
    assert m.points[:, 1].min() == ymin and m.points[:, 1].max() == ymax
    assert sum(m.phase_areas().values()) == pytest.approx((xmax - xmin) * (ymax - ymin), rel=1e-9)
    assert len(m.bottom_nodes()) > 2 and len(m.top_nodes()) > 2


@pytest.mark.parametrize("cls", ["pfcmc.meshing.mesher:MeshParams", "pfcmc.fem.modulus:FemParams",
                                 "pfcmc.deposition.engine:DepositParams"])
def test_grouped_params_field_names_are_unique_and_flat_changes_find_their_group(cls):
    """Every field name of a grouped parameter object belongs to one place only, so that a flat
    configuration (``{h_bridge: 0.03, min_angle: 0}``) names each knob unambiguously; replaced_flat puts a
    change where replaced with the group's mapping does, and an unknown name is refused by name."""
    import importlib

    from pfcmc.errors import ConfigError

    mod, name = cls.split(":")
    P = getattr(importlib.import_module(mod), name)
    p = P()
    names = [f.name for f in dataclasses.fields(P) if f.name not in P.GROUPS]
    for g, gcls in P.GROUPS.items():
        names += [f.name for f in dataclasses.fields(gcls)]
    assert len(names) == len(set(names))
    g, gcls = next(iter(P.GROUPS.items()))
    f = dataclasses.fields(gcls)[0]
    v = getattr(getattr(p, g), f.name)
    new = 1.5 * v if isinstance(v, float) else v  # larger: a bigger box, h_bridge still <= h_mortar
    assert p.replaced_flat(**{f.name: new}) == p.replaced(**{g: {f.name: new}})
    with pytest.raises(ConfigError, match="no_such_knob"):
        p.replaced_flat(no_such_knob=1)


def test_mesh_params_flat_and_nested_agree_on_a_preset():
    from pfcmc.fem.presets import preset

    mp = preset("standard")[0]
    q = mp.replaced_flat(h_bridge=0.3, min_angle=0.0, snap=2e-3, film_margin=1.0)
    assert (q.sizes.h_bridge, q.mesher.min_angle, q.cleaning.snap, q.film_margin) == (0.3, 0.0, 2e-3, 1.0)
    assert q.sizes.h_stone == mp.sizes.h_stone and q.mesher.algorithm == mp.mesher.algorithm
    assert MeshParams.from_dict(dataclasses.asdict(q)) == q
