"""`pfcmc measure` and the contact-network picture."""
from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

from pfcmc import geometry as geo
from pfcmc.cli import main
from pfcmc.microstructure.metrics import MetricsParams, measure_polygons


def grid(k=4, side=5.0, gap=0.1):
    p = side + gap
    polys = [shapely.box(c * p, r * p, c * p + side, r * p + side) for r in range(k) for c in range(k)]
    return polys, (0.0, 0.0, k * p - gap, k * p - gap)


def test_measure_cli_reads_a_packing_file_and_prints_json(tmp_path, capsys):
    polys, win = grid()
    coords, offsets = geo.to_ragged([np.asarray(g.exterior.coords)[:-1] for g in polys])
    f = tmp_path / "p.npz"
    np.savez(f, coords=coords, offsets=offsets, window=np.array(win))
    assert main(["measure", str(f), "--json", "--film", "0.06"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = measure_polygons(polys, win, MetricsParams(film=0.06)).values
    assert out["CN"]["value"] == pytest.approx(ref["CN"]) and out["CN"]["units"] == "1"
    assert out["n_contacts"]["value"] == 2 * 4 * 3


def test_measure_cli_reads_a_saved_packing(tmp_path, capsys):
    from pfcmc.deposition.packing import DepositionDiagnostics, Packing

    polys, win = grid(3)
    pk = Packing(polygons=tuple(np.asarray(g.exterior.coords)[:-1] for g in polys), particle_ids=np.arange(9),
                 window=win, film=0.07, box_width=win[2], diagnostics=DepositionDiagnostics(1, 0.1, 0.1, 0.0, 0.0, True),
                 size=np.ones(9), AI=np.zeros(9), FI=np.zeros(9))
    f = pk.save(tmp_path / "pk.npz")
    assert main(["measure", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the packing's own film is used when --film is not given
    ref = measure_polygons(polys, win, MetricsParams(film=0.07)).values
    assert out["AV"]["value"] == pytest.approx(ref["AV"]) and out["n_contacts"]["value"] == 12


def test_measure_cli_bad_file_is_a_clean_error(tmp_path, capsys):
    f = tmp_path / "bad.npz"
    np.savez(f, coords=np.zeros((3, 2)))
    assert main(["measure", str(f)]) == 2
    assert "coords, offsets, window" in capsys.readouterr().err


def test_network_picture_draws_every_contact(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from pfcmc.plots.metrics import draw_contact_network, save_network_png

    polys, win = grid()
    polys.append(shapely.box(25, 5, 27, 7))  # an isolated (floating) stone beside the grid
    win = (0.0, 0.0, 30.0, win[3])
    m = measure_polygons(polys, win, MetricsParams(film=0.06))
    assert m.floating.tolist() == [False] * 16 + [True]
    fig, ax = plt.subplots()
    draw_contact_network(m, ax=ax)
    segs = sum(len(c.get_segments()) for c in ax.collections if isinstance(c, LineCollection)
               and c.get_linestyle()[0][1] is None)
    assert segs == m.values["n_contacts"]
    # widths grow with contact length
    lc = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert max(np.max(c.get_linewidths()) for c in lc) > 1.0
    plt.close(fig)
    p = save_network_png(m, tmp_path / "net.png")
    assert p.exists() and p.stat().st_size > 1000


def test_measure_cli_film_from_binder(capsys):
    from pfcmc.microstructure.coating import film_thickness_from_binder

    assert main(["measure", "--demo", "40", "--binder", "6.5"]) == 0
    out = capsys.readouterr().out
    assert f"{film_thickness_from_binder():.4f} mm" in out and "film 0.0342" in out


def test_tolerance_sensitivity_plot_shows_the_table():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pfcmc.microstructure.metrics import contact_tolerance_sensitivity
    from pfcmc.plots.metrics import plot_tolerance_sensitivity

    polys, win = grid(4, 5.0, 0.13)  # gap 0.13 > 2t: contacts only from tol 0.01 on
    df = contact_tolerance_sensitivity((polys, win), [0.0, 0.02], MetricsParams(film=0.06))
    assert df["n_contacts"].tolist() == [0, 24] and df["FA_pct"].tolist() == [100.0, 0.0]
    ax, ax2 = plot_tolerance_sensitivity(df)
    (cn,), (fa,) = ax.get_lines(), ax2.get_lines()
    assert np.allclose(cn.get_xdata(), [0.0, 0.02]) and np.allclose(fa.get_ydata(), df["FA_pct"])
    plt.close(ax.figure)
