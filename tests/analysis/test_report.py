"""`pfcmc report` on synthetic study results: files, units on axes, graceful skips."""
from __future__ import annotations

import re

import numpy as np
import pytest

from pfcmc.analysis import data, regression
from pfcmc.analysis.synthetic import synthetic_study
from pfcmc.cli import main
from pfcmc.errors import StudyError
from pfcmc.report import ReportParams, find_dataset, write_report

FAST = ReportParams(n_boot=10, delta=False, figures=False)
FIGS = ("fig_modulus_vs_metrics.png", "fig_cn_vs_av.png", "fig_modulus_pdf.png", "fig_reliability.png",
        "fig_convergence.png", "fig_calibration.png", "fig_gallery.png", "fig_stress_map.png",
        "fig_particle_AI.png", "fig_particle_FI.png", "fig_modulus_by_set.png")


def _write(ds, folder):
    folder.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(folder / f"{folder.name}.nc")
    return folder


def test_cli_report_tables_only(tmp_path):
    res = _write(synthetic_study(failed=[(0, 1)], seed=1), tmp_path / "quick")
    assert main(["report", str(res), "--no-delta", "--no-figures", "--n-boot", "10"]) == 0
    md = (res / "report" / "report.md").read_text()
    for section in ("## Regressions", "## Fitted distributions", "## Reliability", "## Calibration", "## Sensitivity"):
        assert section in md
    assert "35 of 36" in md
    assert not list((res / "report").glob("*.png"))


@pytest.mark.slow
def test_cli_report_writes_summary_and_every_linked_figure(tmp_path):
    res = _write(synthetic_study(failed=[(0, 1)], seed=1), tmp_path / "quick")
    assert main(["report", str(res), "--n-boot", "10"]) == 0
    md = (res / "report" / "report.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert set(FIGS) <= set(links)
    for ln in links:
        assert (res / "report" / ln).stat().st_size > 1000
    assert "delta method" in md


def test_metrics_only_study_skips_modulus_sections(tmp_path):
    ds = synthetic_study(with_modulus=False, seed=2)
    md = write_report(ds, tmp_path / "rep", FAST).read_text()
    assert "No |E*| in this study" in md
    assert "## Reliability" not in md and "## Calibration" not in md
    assert "CN | AV" in md.replace("  ", " ") or "| CN " in md  # CN ~ AV regression still reported
    assert "Generated aggregates: AI and FI" in md


def test_study_without_outlines_or_stress_notes_it(tmp_path):
    ds = synthetic_study(seed=3).drop_vars(["particle_stress"])
    md = write_report(ds, tmp_path / "a", FAST).read_text()
    assert "no stress map" in md
    ds = ds.drop_vars(["vertex_x", "vertex_y"])
    md = write_report(ds, tmp_path / "b", FAST).read_text()
    assert "no gallery" in md


def test_figure_axes_carry_units_from_attrs():
    from pfcmc.plots import report as plots

    ds = synthetic_study(seed=4)
    ds["ACL"].attrs.update(units="mm", long_name="average contact length")
    reg = regression.paper_regressions(ds)
    fig = plots.modulus_vs_metrics(ds, reg)
    xl = [ax.get_xlabel() for ax in fig.axes if ax.get_visible()]
    yl = {ax.get_ylabel() for ax in fig.axes if ax.get_visible()}
    assert "average contact length [mm]" in xl and "air-void content [%]" in xl
    assert yl == {"dynamic modulus |E*| [MPa]"}
    plots.close(fig)
    fig = plots.fitted_pdfs(ds.E_abs.values.ravel(), data.label(ds, "E_abs"))
    assert fig.axes[0].get_ylabel() == "probability density [1/MPa]"
    plots.close(fig)
    fig = plots.stress_map(ds, 0, 0)
    assert any("[MPa]" in ax.get_ylabel() for ax in fig.axes)  # colour bar
    plots.close(fig)


def test_per_set_pdfs_only_for_sets_with_enough_samples():
    from pfcmc.plots import report as plots

    ds = synthetic_study(frictions=(0.0, 0.4), drop_heights=(0.0, 10.0), n_replicates=6, failed=[(0, 0), (0, 1)], seed=7)
    fig = plots.modulus_pdfs_by_set(ds, 10.0, min_samples=5)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(shown) == 3  # set 0 has 4 done samples only
    assert all(ax.get_xlabel() == "dynamic modulus |E*| [MPa]" for ax in shown)
    plots.close(fig)


def test_gallery_draws_the_stored_outlines():
    from pfcmc.plots import report as plots

    ds = synthetic_study(seed=5, n_particles=10)
    polys, idx = data.sample_outlines(ds, 2, 1)
    assert len(polys) == 10 and np.all(ds.particle_set.values[idx] == 2)
    fig = plots.gallery(ds, [(2, 1)])
    coll = fig.axes[0].collections[0]
    np.testing.assert_allclose(coll.get_paths()[0].vertices[:-1], polys[0])
    assert fig.axes[0].get_xlim() == (0.0, 100.0)
    plots.close(fig)


def test_find_dataset(tmp_path):
    res = _write(synthetic_study(), tmp_path / "s1")
    assert find_dataset(res) == res / "s1.nc"
    assert find_dataset(res / "s1.nc") == res / "s1.nc"
    with pytest.raises(StudyError):
        find_dataset(tmp_path / "missing")
    assert main(["report", str(tmp_path / "missing")]) == 2


def test_cli_lab_table_option_changes_the_target(tmp_path):
    res = _write(synthetic_study(seed=6), tmp_path / "s2")
    lab = tmp_path / "lab.yaml"
    lab.write_text("frequency: [4, 10, 16]\nmean: [2000, 2100, 2200]\nstd: [50, 50, 50]\n")
    assert main(["report", str(res), "--no-delta", "--no-figures", "--n-boot", "0", "--lab", str(lab),
                 "--out", str(tmp_path / "o")]) == 0
    md = (tmp_path / "o" / "report.md").read_text()
    assert re.search(r"\|\s+10\s+\|\s+2100\s+\|\s+50\s+\|", md)
    assert re.search(r"\|\s+1294\s+\|", md) is None  # the paper's table is not used
    assert main(["report", str(res), "--lab", str(tmp_path / "nope.yaml")]) == 2
