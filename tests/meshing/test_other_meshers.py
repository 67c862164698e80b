"""The comparison meshers of the mesh benchmark get the stage's geometry and 1D mesh: their meshes
cover the same faces (stone and mortar areas equal to gmsh's), keep every boundary node of the 1D mesh
and no other on it, and an unknown mesher or option is refused by name before anything is meshed."""
from dataclasses import replace

import numpy as np
import pytest

from pfcmc.bench.mesh import voronoi_packing
from pfcmc.bench.meshers import boundary_mesh, field_sizes, graph_mesher
from pfcmc.errors import ConfigError
from pfcmc.fem.presets import PRESETS
from pfcmc.meshing.mesher import mesh


@pytest.fixture(scope="module")
def case():
    p = voronoi_packing(40, window=(0.0, 0.0, 30.0, 30.0), seed=3)
    mp = replace(PRESETS["standard"][0], film=0.06, mesher=replace(PRESETS["standard"][0].mesher, min_angle=0.0))
    return p, mp, mesh(p, mp)


@pytest.mark.parametrize("name", ["triangle", "cgal"])
def test_another_mesher_covers_the_same_faces(case, name):
    pytest.importorskip({"triangle": "meshpy.triangle", "cgal": "CGAL.CGAL_Mesh_2"}[name])
    p, mp, ref = case
    m = mesh(p, mp, graph_mesher=graph_mesher(name))
    a, b = ref.phase_areas(), m.phase_areas()
    for k in (0, 1):
        assert b[k] == pytest.approx(a[k], rel=1e-9)
    assert set(np.unique(m.particle[m.particle >= 0])) == set(np.unique(ref.particle[ref.particle >= 0]))
    # every element counter-clockwise and of positive area (the stage's orientation rule)
    q = m.points[m.triangles]
    sa = (q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1]) - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1])
    assert np.all(sa > 0)


def test_triangle_keeps_the_stage_boundary_nodes(case):
    """Triangle is run with no Steiner point on a segment: the nodes on the window's bottom edge are
    the 1D mesh's, those of gmsh's mesh (to round-off: gmsh places its nodes with its own arithmetic)."""
    pytest.importorskip("meshpy.triangle")
    p, mp, ref = case
    m = mesh(p, mp, graph_mesher=graph_mesher("triangle"))
    a, b = np.sort(ref.points[ref.bottom_nodes(), 0]), np.sort(m.points[m.bottom_nodes(), 0])
    assert len(a) == len(b) and np.allclose(a, b, rtol=0, atol=1e-9)


def test_field_sizes_is_the_threshold_law():
    nodes = np.array([[0.0, 0.0], [10.0, 0.0]])
    groups = [(np.array([True, False]), 0.5, 2.0), (np.array([False, True]), 0.25, 1.0)]
    xy = np.array([[0.0, 1.0], [10.0, 1.0], [5.0, 0.0], [0.0, 100.0]])
    # min(h_stone, 0.5 + 2 d0, 0.25 + d1)
    assert np.allclose(field_sizes(xy, nodes, groups, 8.0), [2.5, 1.25, 5.25, 8.0])


def test_boundary_mesh_divides_each_segment_uniformly():
    class G:
        points = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [9.0, 9.0]])

    class CS:
        seg = np.array([[0, 1], [1, 2]])
        n_el = np.array([3, 2])

    pts, used, edges = boundary_mesh(G, CS)
    assert list(used) == [0, 1, 2] and len(edges) == 5
    length = np.linalg.norm(pts[edges[:, 1]] - pts[edges[:, 0]], axis=1)
    assert np.allclose(length, [1, 1, 1, 2, 2])


def test_an_unknown_mesher_or_option_is_refused_by_name():
    with pytest.raises(ConfigError, match="mesher.*one of"):
        graph_mesher("netgen")
    with pytest.raises(ConfigError, match="mesher_options.*min_angle"):
        graph_mesher("triangle", {"aspect": 0.1})
    assert graph_mesher("gmsh") is None
