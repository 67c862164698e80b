"""Presets, Richardson estimate of the fidelity study, stress map, `pfcmc solve`."""
import numpy as np
import pytest

from pfcmc.bench.fidelity import richardson
from pfcmc.errors import ConfigError
from pfcmc.fem.modulus import FemParams, solve
from pfcmc.meshing.mesher import MeshParams
from pfcmc.fem.presets import PRESETS, preset
from _fe_meshes import checkerboard


def test_presets_are_ordered_by_fidelity():
    assert set(PRESETS) == {"draft", "standard", "fine", "reference"}
    for name, (mp, fp) in PRESETS.items():
        assert isinstance(mp, MeshParams) and isinstance(fp, FemParams)
    chain = [PRESETS[k] for k in ("draft", "standard", "fine", "reference")]
    # never coarser, never lower order, as fidelity rises
    for a, b in zip(chain, chain[1:]):
        sa, sb = a[0].sizes, b[0].sizes
        assert sb.h_bridge <= sa.h_bridge and sb.h_mortar <= sa.h_mortar and sb.h_stone <= sa.h_stone
        assert b[1].order >= a[1].order
    with pytest.raises(ConfigError):
        preset("best")


@pytest.mark.parametrize("p", [1.0, 2.0, 3.5])
def test_richardson_recovers_power_law_limit(p):
    E, C = 1500.0, 300.0
    e = [E + C * h**p for h in (0.4, 0.2, 0.1)]
    est, order = richardson(*e)
    assert order == pytest.approx(p, rel=1e-9)
    assert est == pytest.approx(E, rel=1e-9)


def test_richardson_refuses_non_monotone_sequences():
    est, _ = richardson(10.0, 9.0, 9.5)
    assert np.isnan(est)


def test_stress_map_draws_every_element(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from pfcmc.plots.fem import stress_map

    m = checkerboard(0, nx=6, ny=9)
    r = solve(m, [10.0], fields=True)
    ax = stress_map(m, r, 0)
    pc = [c for c in ax.collections if hasattr(c, "get_array") and c.get_array() is not None][0]
    assert len(pc.get_array()) == m.n_elements
    with pytest.raises(ConfigError):
        stress_map(m, solve(m, [10.0]), 0)


def test_cli_solve_on_saved_mesh(tmp_path, capsys):
    from pfcmc.cli import main

    m = checkerboard(1, nx=6, ny=9)
    f = tmp_path / "m.npz"
    np.savez(f, points=m.points, triangles=m.triangles, phase=m.phase, particle=m.particle, window=np.array(m.window))
    out = tmp_path / "e.csv"
    assert main(["solve", "--mesh", str(f), "--preset", "draft", "--frequencies", "10", "--csv", str(out)]) == 0
    import pandas as pd

    df = pd.read_csv(out)
    direct = solve(m, [10.0], PRESETS["draft"][1]).E_abs[0]
    assert df["E_abs_MPa"].iloc[0] == pytest.approx(direct, rel=1e-9)


def test_bench_tables_name_the_library_versions():
    """Tables record the versions that change deposits and timings (piles differ across pymunk versions)."""
    from importlib.metadata import version

    from pfcmc.bench import _versions_line

    line = _versions_line()
    for lib in ("pymunk", "numpy", "gmsh", "scipy"):
        assert f"{lib} {version(lib)}" in line


def test_route_warning_names_the_presets_chosen_on_bare_stones():
    from pfcmc.fem.presets import route_warning

    assert route_warning("standard", 0.0) is None and route_warning("fine", 0.06) is None
    msg = route_warning("standard", 0.06)
    assert "fem.preset" in msg and "deposition.film" in msg and "'fine'" in msg
