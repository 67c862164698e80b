"""The 1D mesh handed to gmsh from a file gives gmsh's own mesh, node for node and triangle for triangle.

pfcmc.meshing.mesher.mesh_graph computes the nodes of every transfinite curve itself (pfcmc.meshing.mesher._transfinite_nodes,
gmsh's arithmetic) and gmsh reads them from one MSH file (curve_mesh="import"), instead of letting gmsh
mesh each transfinite curve (curve_mesh="gmsh"). The reference here is always gmsh itself:

- the nodes of random transfinite lines (lengths 1e-3..10 mm, far from the origin, where the finite
  difference noise of gmsh's curve speed is largest and its integration bisects deeper) equal gmsh's
  own 1D nodes bit for bit, and differ from exact fractions of the segment (so the test can fail);
- the whole 2D mesh of the fidelity window and of a small grid (and, marked slow, of the full
  window at the standard preset) is identical between the two routes: the same size fields, the same
  boundary nodes and numbering give gmsh the same input;
- bad choices raise ConfigError.
"""
from __future__ import annotations


import numpy as np
import pytest

from pfcmc.errors import ConfigError
import gmsh as _gmsh

from pfcmc.meshing.mesher import (MeshParams, _speed_by_reciprocal, _transfinite_nodes, gmsh_session, import_verified,
                        mesh_graph, split_for_sizes)
from pfcmc.meshing.graph import build_geometry, connected_faces, face_segments, subgraph
from _meshes import FAST, grid
from _meshes import deposit_pile

# the import route is used only for the gmsh versions whose arithmetic was checked
pytestmark = pytest.mark.skipif(not import_verified(_gmsh.__version__),
                                reason=f"gmsh {_gmsh.__version__}: curve-mesh import not verified, not used")


def test_import_route_only_for_verified_versions():
    assert import_verified("4.15.2") and import_verified("4.11.0") and import_verified("4.13.1")
    assert not import_verified("4.16.0") and not import_verified("4.10.5") and not import_verified("5.0.0")


def _gmsh_lines(a, b, n_el):
    """gmsh's own 1D mesh of transfinite geo lines a -> b: (curve index, parameter, xy) per interior node."""
    with gmsh_session() as gmsh:
        geo = gmsh.model.geo
        for i, (p, q) in enumerate(zip(a.tolist(), b.tolist())):
            geo.addPoint(p[0], p[1], 0.0, 0.0, 2 * i + 1)
            geo.addPoint(q[0], q[1], 0.0, 0.0, 2 * i + 2)
            geo.addLine(2 * i + 1, 2 * i + 2, i + 1)
        geo.synchronize()
        for i, n in enumerate(n_el.tolist()):
            gmsh.model.mesh.setTransfiniteCurve(i + 1, n + 1)
        gmsh.model.mesh.generate(1)
        prec = gmsh.option.getNumber("Mesh.LcIntegrationPrecision")
        reciprocal = _speed_by_reciprocal(gmsh.__version__)
        out = [gmsh.model.mesh.getNodes(1, i + 1, returnParametricCoord=True) for i in range(len(a))]
    c = np.concatenate([np.full(len(o[0]), i) for i, o in enumerate(out)])
    u = np.concatenate([o[2] for o in out])
    xy = np.concatenate([o[1].reshape(-1, 3)[:, :2] for o in out])
    return c, u, xy, prec, reciprocal


def test_transfinite_nodes_equal_gmsh_bit_for_bit():
    rng = np.random.default_rng(7)
    m = 300
    a = rng.uniform(0.0, 150.0, (m, 2))
    length = 10.0 ** rng.uniform(-3, 1, m)
    ang = rng.uniform(0, 2 * np.pi, m)
    b = a + length[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1)
    n_el = rng.integers(2, 13, m)
    c, u, xy, prec, reciprocal = _gmsh_lines(a, b, n_el)
    box = np.vstack([a, b])
    lc_model = float(np.linalg.norm(box.max(0) - box.min(0)))
    c2, u2, xy2 = _transfinite_nodes(a, b, n_el, lc_model, prec, reciprocal)
    assert np.array_equal(c, c2)
    assert np.array_equal(u, u2)
    assert np.array_equal(xy, xy2)
    # gmsh's nodes are not the exact fractions j / n: equality above is not trivially met
    exact = np.concatenate([np.arange(1, n) / n for n in n_el])
    assert np.mean(u != exact) > 0.5
    assert all(len(x) == 0 for x in _transfinite_nodes(a[:0], b[:0], n_el[:0], lc_model, prec))
    # the other rounding of the speed (the other gmsh versions') gives other nodes
    assert not np.array_equal(u, _transfinite_nodes(a, b, n_el, lc_model, prec, not reciprocal)[1])
    assert [_speed_by_reciprocal(v) for v in ("4.11.1", "4.13.1", "4.14.0", "4.15.2", "5.0.0")] == [
        False, False, True, True, True]


def _graph(packing, params):
    g = build_geometry(packing, params.film, params.closing_eff, params.film_margin, params.cleaning.snap,
                       params.cleaning.min_face_area, params.edge_snap_eff, params.sizes.bridge_gap)
    keep = connected_faces(g, face_segments(g), tol=1e-9 * max(g.size))
    return split_for_sizes(subgraph(g, keep), params)


def assert_same_mesh(graph, params):
    new = mesh_graph(graph, params, curve_mesh="import")
    old = mesh_graph(graph, params, curve_mesh="gmsh")
    for x, y in zip(new[:3], old[:3]):
        assert np.array_equal(x, y)
    return new


def test_fidelity_window_identical_to_gmsh_1d():
    params = MeshParams()
    g = _graph(deposit_pile(0, window=(30.0, 45.0)), params)
    pts = assert_same_mesh(g, params)[0]
    # the window has curves of several elements, so the computed nodes were used
    assert len(pts) > len(np.unique(g.segments)) + 1000


def test_grid_identical_and_mesh_unchanged():
    params = MeshParams(closing=0.0, sizes=FAST)
    assert_same_mesh(_graph(grid(), params), params)


@pytest.mark.slow
def test_full_window_standard_identical_to_gmsh_1d():
    from pfcmc.fem.presets import preset

    # gmsh's mortar: the comparison is of the two 1D routes, and only the imported one can hand the
    # mortar to the constrained Delaunay triangulation (tests/meshing/test_mortar_cdt.py)
    params = preset("standard")[0].replaced(mesher={"min_angle": 0.0, "mortar": "gmsh"})
    assert_same_mesh(_graph(deposit_pile(0), params), params)


def test_neck_keeps_gmsh_1d_and_bad_choices_raise():
    params = MeshParams(closing=0.0, sizes={**FAST, "neck": 0.5})
    g = _graph(grid(), params)
    with pytest.raises(ConfigError, match="curve_mesh"):
        mesh_graph(g, params, curve_mesh="import")
    with pytest.raises(ConfigError, match="curve_mesh"):
        mesh_graph(g, MeshParams(sizes=FAST), curve_mesh="file")
    # auto with necks: gmsh grades the curves near the necks itself, as before
    auto = mesh_graph(g, params)
    ref = mesh_graph(g, params, curve_mesh="gmsh")
    assert all(np.array_equal(x, y) for x, y in zip(auto[:3], ref[:3]))
