"""Master curves: the sigmoid fit against curves of known parameters, and the study's (temperature,
frequency) grid mapped onto reduced-frequency solves."""
from __future__ import annotations

import numpy as np
import pytest

from pfcmc.analysis import mastercurve as mc
from pfcmc.fem.shift import EXAMPLE_SHIFT, reduced_frequencies
from pfcmc.study.runner import plan, run
from _study_fakes import fake_table, study_dict

TRUE = dict(delta=1.2, alpha=2.6, beta=-0.9, gamma=-0.55)  # a typical asphalt-mixture sigmoid (log10 MPa)
T_GRID = [-10.0, 4.4, 21.1, 37.8, 54.4]
F_GRID = [0.1, 0.5, 1.0, 5.0, 10.0, 25.0]


def test_fit_recovers_a_known_sigmoid_and_its_errors_cover_the_noise():
    fr = reduced_frequencies(EXAMPLE_SHIFT, T_GRID, F_GRID)
    y = mc.sigmoid(np.log10(fr), **TRUE)
    exact = mc.fit(fr, 10 ** y)
    for p in mc.PARAMS:
        assert exact[p] == pytest.approx(TRUE[p], rel=1e-5, abs=1e-6)
    assert exact["rmse"] < 1e-8
    # with 1 % noise on |E*| the errors are of the right size: every parameter within 4 standard errors
    rng = np.random.default_rng(3)
    noisy = mc.fit(fr, 10 ** y * (1 + 0.01 * rng.standard_normal(y.shape)))
    for p in mc.PARAMS:
        assert abs(noisy[p] - TRUE[p]) < 4 * noisy[f"{p}_se"]
    assert 0.002 < noisy["rmse"] < 0.01  # 1 % in |E*| is 0.0043 in log10


def test_too_few_points_give_nan_not_a_guess():
    r = mc.fit([1.0, 10.0, 100.0], [100.0, 200.0, 300.0])
    assert all(np.isnan(r[p]) for p in mc.PARAMS)


def test_study_grid_is_solved_at_reduced_frequencies_and_stored_over_temperature(tmp_path):
    """Each (T, f) is the solve at f a_T(T): the stored |E*| is the fake solve's at that frequency, the
    distinct reduced frequencies are what the solve stage is asked for, and the dims are named."""
    shift = {"model": "wlf", "C1": 19.0, "C2": 92.0, "T_ref": 25.0}
    d = study_dict(fem={"preset": "draft", "frequencies": [1.0, 10.0], "temperatures": [4.4, 25.0, 37.8],
                        "shift": shift})
    p = plan(d)
    fr = reduced_frequencies(EXAMPLE_SHIFT, [4.4, 25.0, 37.8], [1.0, 10.0])
    assert p.samples[0].frequencies == tuple(sorted(fr.ravel().tolist()))
    ds = run(d, tmp_path / "o", jobs=1, stages=fake_table())
    assert ds["E_abs"].dims == ("set", "replicate", "temperature", "frequency")
    np.testing.assert_allclose(ds["reduced_frequency"].values, fr)
    assert ds["temperature"].attrs["units"] == "degree_Celsius" and ds["reduced_frequency"].attrs["units"] == "Hz"
    # the fake solve: 1000 (1 + log10 f) (1 + 0.01 n), n stones in the window
    E = ds["E_abs"].isel(set=0, replicate=0).values
    ratio = E / (1 + np.log10(fr))
    assert np.allclose(ratio, ratio[1, 0])
    # the reference temperature row is the plain frequencies
    np.testing.assert_allclose(ds["reduced_frequency"].sel(temperature=25.0).values, [1.0, 10.0])
    assert "master_delta" in ds.data_vars and ds["master_delta"].dims == ("set", "replicate")


def test_without_temperatures_the_study_is_what_it_was():
    d = study_dict()
    p = plan(d)
    assert "temperatures" not in p.sets[0].resolved["fem"] and "shift" not in p.sets[0].resolved["fem"]
    assert p.samples[0].frequencies == (4.0, 10.0)


def test_report_of_a_master_curve_study_fits_exports_and_bounds_the_failure_probability(tmp_path):
    """Samples that follow a known sigmoid (scaled per window): the stored fits recover its shape, the
    design table CSV holds every (T, f) with the curve's value, and P_f at a requirement above every
    window is 1 with its interval."""
    import pandas as pd

    from pfcmc.report import ReportParams, write_report
    from _study_fakes import FAKE_SIGMOID

    shift = {"model": "wlf", "C1": 19.0, "C2": 92.0, "T_ref": 25.0}
    d = study_dict(fem={"preset": "draft", "frequencies": F_GRID, "temperatures": "aashto", "shift": shift},
                   parameters={"method": "list", "sets": [{"deposition.friction": 0.4}]}, replicates=3)
    ds = run(d, tmp_path / "o", jobs=1, stages=fake_table(master=True))
    np.testing.assert_allclose(ds["master_alpha"].values, FAKE_SIGMOID[1], rtol=1e-4)
    np.testing.assert_allclose(ds["master_gamma"].values, FAKE_SIGMOID[3], rtol=1e-4)
    assert np.all(ds["master_rmse"].values < 1e-6)
    md = write_report(ds, tmp_path / "rep", ReportParams(figures=True, delta=False, e_required=1e9))
    text = md.read_text()
    assert "## Master curves" in text and (tmp_path / "rep" / "fig_master_curves.png").exists()
    lines = (tmp_path / "rep" / "design_table_set0.csv").read_text().splitlines()
    assert lines[0].startswith("# ") and "[MPa]" in lines[0] and "[degree C]" in lines[0]
    tab = pd.read_csv(tmp_path / "rep" / "design_table_set0.csv", comment="#")
    assert len(tab) == 5 * 6
    fr = reduced_frequencies(EXAMPLE_SHIFT, T_GRID, F_GRID).ravel()
    E = ds["E_abs"].isel(set=0).values.reshape(3, -1)  # (replicate, T x f)
    np.testing.assert_allclose(tab["E_mean_MPa"].values, E.mean(axis=0), rtol=1e-4)
    np.testing.assert_allclose(tab["reduced_frequency_Hz"].values, fr, rtol=1e-5)  # written to 6 digits
    assert "E_required_MPa" in text.split("## Master curves")[1]
    # every window is below 1e9 MPa: k = n = 3, P_f = 1, Clopper-Pearson lower bound (0.025)^(1/3)
    pf = mc.failure_probability(ds, 21.1, 10.0, 1e9, EXAMPLE_SHIFT)
    assert (pf["k"], pf["n"], pf["pf"], pf["pf_hi"]) == (3, 3, 1.0, 1.0)
    assert pf["pf_lo"] == pytest.approx(0.025 ** (1 / 3), rel=1e-9)
    assert mc.failure_probability(ds, 21.1, 10.0, 1.0, EXAMPLE_SHIFT)["k"] == 0


def test_laboratory_points_at_several_temperatures_sit_at_their_reduced_frequencies_on_the_curves(tmp_path, capsys):
    """Lab points at grid conditions: their reduced frequency is the WLF law's, worked by hand, and the
    median fitted curve there is the median of the FE points there (the fake windows follow a sigmoid
    exactly); a bad points file is a one-line error naming its field."""
    import pandas as pd

    from pfcmc.analysis.lab import LabPoints
    from pfcmc.cli import main
    from pfcmc.report import ReportParams, write_report

    shift = {"model": "wlf", "C1": 19.0, "C2": 92.0, "T_ref": 25.0}
    d = study_dict(fem={"preset": "draft", "frequencies": F_GRID, "temperatures": "aashto", "shift": shift},
                   parameters={"method": "list", "sets": [{"deposition.friction": 0.4}]}, replicates=3)
    out = tmp_path / "o"
    ds = run(d, out, jobs=1, stages=fake_table(master=True))
    T, f = (4.4, 21.1, 54.4), (10.0, 1.0, 25.0)
    pts = LabPoints(T, f, (9000.0, 3000.0, 100.0), (500.0, 0.0, 10.0))
    md = write_report(ds, tmp_path / "rep", ReportParams(figures=True, delta=False, lab_points=pts)).read_text()
    assert "Laboratory points at their reduced frequencies" in md
    by_hand = [fi * 10 ** (-19.0 * (Ti - 25.0) / (92.0 + Ti - 25.0)) for Ti, fi in zip(T, f)]
    np.testing.assert_allclose(pts.reduced_frequency(EXAMPLE_SHIFT), by_hand, rtol=1e-12)
    E = ds["E_abs"].isel(set=0)
    fe_median = [float(np.median(E.sel(temperature=Ti, frequency=fi).values)) for Ti, fi in zip(T, f)]
    section = md.split("Laboratory points at their reduced frequencies")[1]
    rows = [ln for ln in section.splitlines() if ln.startswith("|") and "---" not in ln][1:4]
    got = [float(r.split("|")[6]) for r in rows]  # temperature, frequency, mean, std, reduced f, set0_E
    np.testing.assert_allclose(got, fe_median, rtol=1e-3)
    assert "nan" in rows[1].split("|")[8].lower()  # no z where the lab gives no spread
    assert (tmp_path / "rep" / "fig_master_curves.png").exists()

    bad = tmp_path / "bad.yaml"
    bad.write_text("temperature: [4.4, 21.1]\nfrequency: [10, 10]\nmean: [900, 300]\nstd: [50, -5]\n")
    capsys.readouterr()
    assert main(["report", str(out), "--no-delta", "--no-figures", "--lab-points", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lab_points.std" in err[0] and "-5" in err[0]
    with pytest.raises(Exception, match="equal, non-empty lengths"):
        LabPoints((4.4,), (10.0, 1.0), (1.0,), (1.0,))
    assert pd.DataFrame(pts.to_frame()).shape == (3, 4)


def test_pfcmc_run_of_a_master_curve_study_draws_its_summary_at_the_reference_temperature(tmp_path, capsys):
    """The CLI's summary figure reads |E*| over (set, replicate, frequency): a master-curve study's
    (temperature, frequency) grid is drawn at the mortar's reference temperature, rc 0, no traceback."""
    import yaml

    from pfcmc.analysis.data import reference_temperature
    from pfcmc.cli import main

    shift = {"model": "wlf", "C1": 19.0, "C2": 92.0, "T_ref": 21.1}
    # more frequencies than temperatures: read as (set, replicate, frequency), the grid's axes are crossed
    d = study_dict(fem={"preset": "draft", "frequencies": [0.5, 1.0, 5.0, 10.0], "temperatures": [4.4, 21.1, 37.8],
                        "shift": shift},
                   parameters={"method": "list", "sets": [{"deposition.friction": 0.4}]}, replicates=2)
    f = tmp_path / "mc.yaml"
    f.write_text(yaml.safe_dump(d))
    out = tmp_path / "o"
    rc = main(["run", str(f), "--out", str(out), "--jobs", "1", "--no-progress", "--stages",
               "_study_fakes:fake_table_master"])
    assert rc == 0, capsys.readouterr().err
    assert (out / "fake.png").exists() or list(out.glob("*.png"))
    import xarray as xr

    ds = xr.load_dataset(out / "fake.nc")
    ref = reference_temperature(ds)
    assert ref.attrs["reference_temperature"] == 21.1 and "temperature" not in ref["E_abs"].dims
    np.testing.assert_array_equal(ref["E_abs"].values, ds["E_abs"].sel(temperature=21.1).values)


def _curves_dataset(X):
    """A study Dataset holding only fitted master curves: one set, the replicates' parameters X (n, 4)."""
    import xarray as xr

    return xr.Dataset({f"master_{p}": (("set", "replicate"), X[None, :, k]) for k, p in enumerate(mc.PARAMS)})


def test_fitted_failure_probability_matches_the_normal_law_it_was_drawn_from():
    """Curves whose only random parameter is delta ~ N(mu, s): log10 |E*| at f_r is delta + a constant, so
    P(|E*| < E_req) = Phi((log10 E_req - const - mu) / s) exactly. 400 replicates drawn from that law: the
    fitted probability is within the sampling error of the true one and its bootstrap interval covers it,
    including a probability (about 1e-3) far below what the count of 400 replicates resolves."""
    from scipy import stats

    rng = np.random.default_rng(3)
    n, mu, s = 400, TRUE["delta"], 0.05
    X = np.tile([TRUE[p] for p in mc.PARAMS], (n, 1))
    X[:, 0] = rng.normal(mu, s, n)
    ds = _curves_dataset(X)
    T, f = 21.1, 10.0
    lf = np.log10(reduced_frequencies(EXAMPLE_SHIFT, [T], [f])[0, 0])
    rest = mc.sigmoid(lf, 0.0, TRUE["alpha"], TRUE["beta"], TRUE["gamma"])
    for z in (0.0, -1.0, -3.1):
        e_req = 10 ** (mu + z * s + rest)
        truth = stats.norm.cdf(z)
        r = mc.fitted_failure_probability(ds, T, f, e_req, EXAMPLE_SHIFT, n_boot=100, seed=1)
        assert r["n"] == n and r["pf_fit_lo"] <= truth <= r["pf_fit_hi"]
        # the fit's own error: the mean and sd of 400 normal draws, carried through Phi
        assert abs(r["pf_fit"] - truth) < 4 * stats.norm.pdf(z) * np.hypot(1.0, z / np.sqrt(2)) / np.sqrt(n) + 2e-3
    assert mc.failure_probability(ds, T, f, 10 ** (mu - 3.1 * s + rest), EXAMPLE_SHIFT)["k"] <= 3
    with pytest.raises(Exception, match="at least 5 fitted curves"):
        mc.fitted_failure_probability(_curves_dataset(X[:3]), T, f, 1e3, EXAMPLE_SHIFT)
