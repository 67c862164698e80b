"""mesh.mesher.mortar = "cdt": the mortar faces are the constrained Delaunay triangulation of their 1D
nodes (GEOS), the stones are gmsh's as before. Checked against the gmsh-only mesh of the same window:
the stones' elements are the same, the mortar covers the same area on the same boundary, and a face
whose triangulation fails its checks is meshed by gmsh instead."""
from dataclasses import replace

import numpy as np
import pytest

from pfcmc.bench.mesh import voronoi_packing
from pfcmc.errors import ConfigError
from pfcmc.fem.presets import PRESETS
from pfcmc.meshing import mesher as M
from pfcmc.meshing.graph import PHASE_AGGREGATE, PHASE_MORTAR
from pfcmc.meshing.params import MesherParams


def _params(mortar):
    mp = PRESETS["standard"][0]
    return replace(mp, film=0.06, mesher=replace(mp.mesher, min_angle=0.0, mortar=mortar))


@pytest.fixture(scope="module", params=[3, 5])
def pair(request):
    p = voronoi_packing(60, window=(0.0, 0.0, 30.0, 40.0), seed=request.param)
    return M.mesh(p, _params("gmsh")), M.mesh(p, _params("cdt"))


def _tri_keys(m, sel):
    """Each selected element as its sorted corner coordinates (rounded to 1e-9 mm)."""
    c = np.round(m.points[m.triangles[sel]], 9)
    c = c[np.arange(len(c))[:, None], np.lexsort((c[..., 1], c[..., 0]))]
    return set(map(bytes, c.reshape(len(c), -1)))


def _outline(m, sel):
    """Edges used by exactly one selected element: the selection's outline, as coordinate pairs."""
    t = m.triangles[sel]
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    u, n = np.unique(e, axis=0, return_counts=True)
    xy = np.round(m.points[u[n == 1]], 9).reshape(-1, 4)
    return set(map(bytes, np.where((xy[:, :2] > xy[:, 2:]).any(1, keepdims=True), xy[:, [2, 3, 0, 1]], xy)))


def test_the_mortar_faces_are_triangulated_outside_gmsh(pair):
    g, c = pair
    assert g.info["faces_cdt"] == 0 and c.info["faces_cdt"] >= 1


def test_the_stones_are_gmsh_s_elements(pair):
    g, c = pair
    assert _tri_keys(c, c.phase == PHASE_AGGREGATE) == _tri_keys(g, g.phase == PHASE_AGGREGATE)


def test_the_mortar_covers_the_same_area_on_the_same_boundary(pair):
    g, c = pair
    assert c.phase_areas()[PHASE_MORTAR] == pytest.approx(g.phase_areas()[PHASE_MORTAR], rel=1e-12)
    assert _outline(c, c.phase == PHASE_MORTAR) == _outline(g, g.phase == PHASE_MORTAR)
    assert np.array_equal(c.dropped_particles, g.dropped_particles)


def test_no_node_is_added_inside_the_mortar(pair):
    """Every node of a mortar element lies on the mortar's outline (the 1D mesh): none inside."""
    _, c = pair
    t = c.triangles[c.phase == PHASE_MORTAR]
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    u, n = np.unique(e, axis=0, return_counts=True)
    assert set(np.unique(t)) <= set(np.unique(u[n == 1]))


def test_a_face_whose_triangulation_fails_its_checks_goes_to_gmsh(monkeypatch):
    import shapely

    p = voronoi_packing(60, window=(0.0, 0.0, 30.0, 40.0), seed=3)
    g = M.mesh(p, _params("gmsh"))
    real = shapely.constrained_delaunay_triangles

    def drop_one(poly):  # a triangulation with one triangle missing: fails the area check
        parts = shapely.get_parts(real(poly))
        return shapely.geometrycollections(list(parts[1:]))

    monkeypatch.setattr(shapely, "constrained_delaunay_triangles", drop_one)
    c = M.mesh(p, _params("cdt"))
    assert c.info["faces_cdt"] == 0
    assert c.n_elements == g.n_elements and np.array_equal(c.triangles, g.triangles)


def test_a_face_geos_refuses_goes_to_gmsh(monkeypatch):
    import shapely

    p = voronoi_packing(60, window=(0.0, 0.0, 30.0, 40.0), seed=3)
    g = M.mesh(p, _params("gmsh"))

    def refuse(poly):
        raise shapely.errors.GEOSException("TopologyException: refused for the test")

    monkeypatch.setattr(shapely, "constrained_delaunay_triangles", refuse)
    c = M.mesh(p, _params("cdt"))
    assert c.info["faces_cdt"] == 0 and np.array_equal(c.triangles, g.triangles)


def test_an_unknown_mortar_mesher_is_refused_by_name():
    with pytest.raises(ConfigError, match="mesh.mesher.mortar.*'gmsh' or 'cdt'"):
        MesherParams(mortar="triangle")
