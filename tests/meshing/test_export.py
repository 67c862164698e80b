"""Export round trips through meshio (VTU, XDMF, Abaqus .inp)."""
from __future__ import annotations

import re

import meshio
import numpy as np
import pytest

from pfcmc.errors import ConfigError
from pfcmc.meshing.export import write_abaqus, write_meshio
from pfcmc.fem.materials import paper_aggregate, paper_mortar
from pfcmc.meshing.mesher import PHASE_AGGREGATE, MeshParams, mesh
from pfcmc.deposition.packing import DepositionDiagnostics, Packing

DIAG = DepositionDiagnostics(steps=0, simulated_time=0.0, dt=0.0, max_overlap=0.0, residual_speed=0.0, settled=True)


@pytest.fixture(scope="module")
def small_mesh():
    s, g = 3.0, 0.05
    polys = [np.array([[x, y], [x + s, y], [x + s, y + s], [x, y + s]]) for x in (0.0, s + g) for y in (0.0, s + g)]
    p = Packing(polygons=polys, particle_ids=np.arange(4), window=(0.0, 0.0, 2 * s + g, 2 * s + g),
                film=0.06, box_width=2 * s + g, diagnostics=DIAG)
    return mesh(p.translated(10.0, 20.0), MeshParams(sizes={"h_bridge": 0.06, "h_mortar": 0.3, "h_stone": 1.5, "grading": 1.0}))


@pytest.mark.parametrize("suffix", [".vtu", ".xdmf"])
def test_meshio_round_trip(tmp_path, small_mesh, suffix):
    m = small_mesh
    vm = np.linspace(0.0, 1.0, m.n_elements)
    path = write_meshio(m, tmp_path / f"m{suffix}", cell_data={"von_mises": vm})
    r = meshio.read(path)
    np.testing.assert_allclose(r.points[:, :2], m.points, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(r.cells_dict["triangle"], m.triangles)
    np.testing.assert_array_equal(r.cell_data["phase"][0].ravel(), m.phase)
    np.testing.assert_array_equal(r.cell_data["particle"][0].ravel(), m.particle)
    np.testing.assert_allclose(r.cell_data["von_mises"][0].ravel(), vm)


def test_meshio_rejects_bad_input(tmp_path, small_mesh):
    with pytest.raises(ConfigError):
        write_meshio(small_mesh, tmp_path / "m.txt")
    with pytest.raises(ConfigError):
        write_meshio(small_mesh, tmp_path / "m.vtu", cell_data={"x": np.zeros(3)})


def test_abaqus_round_trip_and_deck(tmp_path, small_mesh):
    m = small_mesh
    path = write_abaqus(m, tmp_path / "m.inp", plane="stress", thickness=100.0, aggregate=paper_aggregate(),
                        mortar=paper_mortar(), frequencies=[4.0, 10.0, 16.0], pressure=0.119)
    r = meshio.read(path, file_format="abaqus")
    np.testing.assert_allclose(r.points[:, :2], m.points, atol=1e-9)
    np.testing.assert_array_equal(r.cells_dict["triangle"], m.triangles)
    text = path.read_text()
    assert "TYPE=CPS3" in text
    # element sets hold the stone / mortar elements
    n_stone = int(np.sum(m.phase == PHASE_AGGREGATE))
    stone_ids = _set_ids(text, "ELSET", "STONE")
    assert len(stone_ids) == n_stone
    assert np.all(m.phase[np.array(stone_ids) - 1] == PHASE_AGGREGATE)
    # top surface faces cover the whole (fully coated) top edge of the window
    w = m.window[2] - m.window[0]
    length = 0.0
    for k in (1, 2, 3):
        ids = _set_ids(text, "ELSET", f"TOP_S{k}")
        for e in ids:
            a, b = m.triangles[e - 1][k - 1], m.triangles[e - 1][k % 3]
            assert abs(m.points[a, 1] - m.window[3]) < 1e-9 and abs(m.points[b, 1] - m.window[3]) < 1e-9
            length += np.linalg.norm(m.points[a] - m.points[b])
    assert length == pytest.approx(w, rel=1e-9)
    # Prony ratios g_i sum with g_inf to one (relative moduli)
    block = text.split("*VISCOELASTIC, TIME=PRONY\n")[1].split("*")[0].strip().splitlines()
    mort = paper_mortar()
    g = np.array([float(x.split(",")[0]) for x in block])
    assert g.sum() + mort.G_inf / (mort.G_inf + sum(mort.G)) == pytest.approx(1.0, rel=1e-12)
    assert len(_set_ids(text, "NSET", "BOTTOM")) == len(m.bottom_nodes())


def _set_ids(text, kind, name):
    mt = re.search(rf"\*{kind}, {kind}={name}\n(.*?)(?=\n\*)", text, re.S)
    if mt is None:
        return []
    return [int(x) for x in mt.group(1).replace("\n", ",").split(",") if x.strip()]


def test_abaqus_quadratic_triangles(tmp_path, small_mesh):
    """order=2: CPE6 with a node at every edge midpoint (Abaqus order: corners, then edges 1-2, 2-3, 3-1)."""
    m = small_mesh
    path = write_abaqus(m, tmp_path / "q.inp", plane="strain", order=2)
    r = meshio.read(path, file_format="abaqus")
    tri6 = r.cells_dict["triangle6"]
    np.testing.assert_array_equal(tri6[:, :3], m.triangles)
    p = r.points[:, :2]
    for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        np.testing.assert_allclose(p[tri6[:, 3 + k]], 0.5 * (p[tri6[:, a]] + p[tri6[:, b]]), atol=1e-12)
    # shared edges share their midside node: vertices plus one node per edge
    n_edges = len({tuple(sorted(e)) for t in m.triangles.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))})
    assert len(p) == m.n_nodes + n_edges
    text = path.read_text()
    assert "TYPE=CPE6" in text
    # the bottom node set holds the midside nodes of the bottom edges too
    bottom = np.array(_set_ids(text, "NSET", "BOTTOM")) - 1
    assert np.all(np.abs(p[bottom, 1] - m.window[1]) < 1e-9)
    assert len(bottom) == int(np.sum(np.abs(p[:, 1] - m.window[1]) < 1e-9)) > len(m.bottom_nodes())
    with pytest.raises(ConfigError):
        write_abaqus(m, tmp_path / "x.inp", order=3)
