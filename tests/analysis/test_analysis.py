"""Analysis on synthetic data with known answers.

Regressions recover known slopes; fits recover known laws; Clopper-Pearson
covers at its nominal rate; calibration finds the known best pair. Every
expected value comes from the generating model or an independent computation,
never from the code under test.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from pfcmc.analysis import calibration, data, distributions, regression, reliability, sensitivity
from pfcmc.analysis.lab import PAPER_FREQUENCIES, PAPER_MEAN, PAPER_SPECIMENS, LabTable, paper_lab
from pfcmc.analysis.synthetic import synthetic_study
from pfcmc.errors import ConfigError


# ----------------------------------------------------------------------------- data layout
def test_synthetic_layout_matches_runner_contract():
    ds = synthetic_study(failed=[(0, 1)])
    assert set(ds.dims) >= {"set", "replicate", "frequency", "particle"}
    assert ds["E_abs"].dims == ("set", "replicate", "frequency")
    assert ds["friction"].dims == ("set",) and ds["drop_height"].dims == ("set",)
    assert data.varied_parameters(ds) == ["friction", "drop_height"]
    for v in ("AV", "CN", "FA", "FA_mech", "ACL", "theta_N", "E_abs", "particle_AI", "status"):
        assert "units" in ds[v].attrs and "long_name" in ds[v].attrs
    tab = data.sample_table(ds, frequency=10.0)
    assert len(tab) == ds.sizes["set"] * ds.sizes["replicate"] - 1  # the failed sample is excluded
    assert not ((tab.set == 0) & (tab.replicate == 1)).any()
    assert data.label(ds, "E_abs") == "dynamic modulus |E*| [MPa]"


def test_netcdf_round_trip_keeps_analysis(tmp_path):
    import xarray as xr

    ds = synthetic_study(failed=[(2, 0)])
    ds.to_netcdf(tmp_path / "s.nc")
    back = xr.load_dataset(tmp_path / "s.nc")
    a = data.sample_table(ds, 4.0)
    b = data.sample_table(back, 4.0)
    np.testing.assert_allclose(a.E_abs.to_numpy(), b.E_abs.to_numpy())


# ----------------------------------------------------------------------------- regression
def test_linear_fit_matches_normal_equations():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 10, 30)
    y = 2.0 - 0.7 * x + rng.normal(0, 0.5, 30)
    fit = regression.linear_fit(x, y, conf=0.9)
    sxx = np.sum((x - x.mean()) ** 2)
    b = np.sum((x - x.mean()) * (y - y.mean())) / sxx
    a = y.mean() - b * x.mean()
    s2 = np.sum((y - a - b * x) ** 2) / (x.size - 2)
    se = np.sqrt(s2 / sxx)
    t = stats.t.ppf(0.95, x.size - 2)
    assert fit.slope == pytest.approx(b, rel=1e-10)
    assert fit.intercept == pytest.approx(a, rel=1e-10)
    assert fit.slope_lo == pytest.approx(b - t * se, rel=1e-9)
    assert fit.slope_hi == pytest.approx(b + t * se, rel=1e-9)
    assert fit.r2 == pytest.approx(np.corrcoef(x, y)[0, 1] ** 2, rel=1e-10)


def test_mean_response_band():
    rng = np.random.default_rng(26)
    x = np.linspace(0, 1, 20)
    fit = regression.linear_fit(x, 1.0 + 3.0 * x + rng.normal(0, 1.0, x.size), conf=0.9)
    lo, hi = fit.band(np.array([x.mean(), 0.0]))
    s = fit.resid_sd
    t = stats.t.ppf(0.95, 18)
    assert (hi[0] - lo[0]) / 2 == pytest.approx(t * s / np.sqrt(20))
    assert (hi[1] - lo[1]) / 2 == pytest.approx(fit.intercept_hi - fit.intercept, rel=1e-9)  # at x = 0: intercept CI
    # the band at x0 covers the true mean response at the nominal rate
    hit = 0
    for _ in range(300):
        f = regression.linear_fit(x, 1.0 + 3.0 * x + rng.normal(0, 1.0, x.size), conf=0.9)
        a, b = f.band(0.8)
        hit += a <= 1.0 + 3.0 * 0.8 <= b
    assert abs(hit / 300 - 0.9) < 3.5 * np.sqrt(0.09 / 300)


def test_slope_interval_covers_at_nominal_rate():
    rng = np.random.default_rng(2)
    x = np.linspace(0, 1, 15)
    trials, hit = 400, 0
    for _ in range(trials):
        fit = regression.linear_fit(x, 1.0 + 3.0 * x + rng.normal(0, 1.0, x.size), conf=0.9)
        hit += fit.slope_lo <= 3.0 <= fit.slope_hi
    sd = np.sqrt(0.9 * 0.1 / trials)
    assert abs(hit / trials - 0.9) < 3.5 * sd


def test_regression_recovers_known_slopes_of_synthetic_study():
    slopes = {"AV": -30.0, "ACL": 120.0, "theta_N": 2.0}
    ds = synthetic_study(n_replicates=25, noise=20.0, curvature=0.0, slopes=slopes, seed=3)
    tab = regression.paper_regressions(ds)
    for f in (4.0, 10.0, 16.0):
        for p, b in slopes.items():
            r = tab[(tab.response == "E_abs") & (tab.predictor == p) & (tab.frequency == f)].iloc[0]
            assert abs(r.slope - b) < 3.0 * r.slope_se, (f, p, r.slope)
            assert r.p_value < 1e-3
            assert r.slope_units == f"MPa/{ds[p].attrs['units']}"
    cn = tab[(tab.response == "CN") & (tab.predictor == "AV")].iloc[0]
    assert abs(cn.slope + 0.1) < 3 * cn.slope_se


def test_multivariate_recovers_coefficients_and_reduces_to_univariate():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(200, 3))
    beta = np.array([5.0, 1.0, -2.0, 0.0])
    y = beta[0] + X @ beta[1:] + rng.normal(0, 0.3, 200)
    mf = regression.multivariate_fit(X, y, ("a", "b", "c"))
    assert np.all(np.abs(mf.coef - beta) < 3.5 * mf.se)
    assert mf.p_value[3] > 1e-3 and mf.p_value[1] < 1e-10
    one = regression.multivariate_fit(X[:, :1], y, ("a",))
    uni = regression.linear_fit(X[:, 0], y)
    assert one.coef[1] == pytest.approx(uni.slope, rel=1e-9)
    assert one.se[1] == pytest.approx(uni.slope_se, rel=1e-9)
    assert one.r2 == pytest.approx(uni.r2, rel=1e-9)


def test_regression_input_errors():
    with pytest.raises(ConfigError):
        regression.linear_fit([1, 2], [1, 2])
    with pytest.raises(ConfigError):
        regression.linear_fit([1, 1, 1], [1, 2, 3])
    with pytest.raises(ConfigError):
        regression.linear_fit([1, 2, 3], [1, 2, 3], conf=1.5)
    with pytest.raises(ConfigError):
        regression.multivariate_fit(np.column_stack([np.arange(5.0), 2 * np.arange(5.0)]), np.arange(5.0))


def test_metrics_only_study_has_no_modulus_regressions():
    ds = synthetic_study(with_modulus=False)
    tab = regression.paper_regressions(ds)
    assert set(tab.response) == {"CN"}
    assert regression.multivariate_table(ds).empty


# ----------------------------------------------------------------------------- distributions
@pytest.mark.parametrize(
    "family,dist,check",
    [
        ("normal", stats.norm(1500.0, 120.0), lambda p: (p[0], p[1])),
        ("lognormal", stats.lognorm(0.25, 0.0, 1500.0), lambda p: (p[0], p[2])),
        ("weibull", stats.weibull_min(9.0, 0.0, 1600.0), lambda p: (p[0], p[2])),
        ("gamma", stats.gamma(30.0, 0.0, 50.0), lambda p: (p[0], p[2])),
    ],
)
def test_fit_recovers_known_parameters(family, dist, check):
    x = dist.rvs(size=4000, random_state=np.random.default_rng(5))
    fit = distributions.fit_one(x, family)
    true = check(dist.args)
    got = check(fit.params)
    np.testing.assert_allclose(got, true, rtol=0.06)
    assert fit.loglik == pytest.approx(np.sum(fit.dist.logpdf(x)))
    assert fit.aic == pytest.approx(4 - 2 * fit.loglik)


@pytest.mark.parametrize(
    "family,dist",
    [("normal", stats.norm(10.0, 2.0)), ("lognormal", stats.lognorm(0.7, 0.0, 2.0)),
     ("weibull", stats.weibull_min(1.3, 0.0, 2.0)), ("gamma", stats.gamma(2.5, 0.0, 1.0))],
)
def test_aic_ranks_the_true_family_first(family, dist):
    x = dist.rvs(size=3000, random_state=np.random.default_rng(6))
    fits = distributions.fit_all(x)
    assert fits[0].family == family
    assert [f.aic for f in fits] == sorted(f.aic for f in fits)


def test_anderson_darling_matches_scipy():
    x = np.random.default_rng(7).normal(0.2, 1.1, 60)
    mine = distributions.anderson_darling(x, stats.norm(0.0, 1.0).cdf)
    ref = stats.goodness_of_fit(stats.norm, x, known_params={"loc": 0.0, "scale": 1.0}, statistic="ad",
                                n_mc_samples=9, rng=np.random.default_rng(0)).statistic
    assert mine == pytest.approx(ref, rel=1e-9)


def test_bootstrap_gof_rejects_wrong_family_and_keeps_right_one():
    x = stats.lognorm(1.0).rvs(size=150, random_state=np.random.default_rng(8))
    wrong = distributions.fit_one(x, "normal", n_boot=60, seed=1)
    right = distributions.fit_one(x, "lognormal", n_boot=60, seed=1)
    assert wrong.ad_p_boot < 0.05 and wrong.ks_p_boot < 0.05
    assert right.ad_p_boot > 0.05
    # with parameters fitted, the plain KS p-value is optimistic: never below the bootstrap one here
    assert right.ks_p >= right.ks_p_boot - 0.05


def test_positive_families_skipped_on_non_positive_data():
    x = np.random.default_rng(9).normal(0.0, 1.0, 100)
    fams = {f.family for f in distributions.fit_all(x)}
    assert fams == {"normal"}
    with pytest.raises(ConfigError):
        distributions.fit_one(x, "gamma")
    with pytest.raises(ConfigError):
        distributions.fit_one([1.0, 2.0], "normal")


def test_shape_fits_identify_generating_laws():
    ds = synthetic_study(n_particles=400, ai=(0.1, 0.02), fi=(0.35, 1.4), seed=10)
    # each aggregate counted once although it recurs in all 12 sets (common random numbers)
    assert data.particle_values(ds, "particle_AI").size == 3 * 400
    assert data.particle_values(ds, "particle_AI", unique=False).size == 12 * 3 * 400
    tab = distributions.shape_fits(ds)
    ai = tab[tab.variable == "particle_AI"].sort_values("rank")
    fi = tab[tab.variable == "particle_FI"].sort_values("rank")
    assert ai.iloc[0].family == "normal"
    assert fi.iloc[0].family == "lognormal"
    fit = distributions.fit_one(data.particle_values(ds, "particle_FI"), "lognormal")
    assert fit.params[0] == pytest.approx(0.35, rel=0.05) and fit.params[2] == pytest.approx(1.4, rel=0.05)


def test_modulus_fits_skip_small_sets_and_pool():
    ds = synthetic_study(n_replicates=3)
    tab = distributions.modulus_fits(ds, 10.0, min_samples=5)
    assert set(tab.set) == {"all"}
    ds = synthetic_study(n_replicates=6)
    tab = distributions.modulus_fits(ds, 10.0, min_samples=5)
    assert len(set(tab.set)) == ds.sizes["set"] + 1


# ----------------------------------------------------------------------------- reliability
def test_clopper_pearson_matches_scipy_binomtest():
    for k, n in [(0, 10), (3, 20), (10, 10), (17, 250)]:
        lo, hi = reliability.clopper_pearson(k, n, 0.9)
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.9, method="exact")
        assert float(lo) == pytest.approx(ci.low, abs=1e-12)
        assert float(hi) == pytest.approx(ci.high, abs=1e-12)


@pytest.mark.parametrize("n,p", [(20, 0.1), (36, 0.3), (100, 0.02)])
def test_clopper_pearson_covers_true_pf_at_nominal_rate(n, p):
    conf = 0.95
    # exact coverage by summing the binomial pmf over the k whose interval covers p
    ks = np.arange(n + 1)
    lo, hi = reliability.clopper_pearson(ks, np.full(n + 1, n), conf)
    exact = float(stats.binom.pmf(ks, n, p)[(lo <= p) & (p <= hi)].sum())
    assert exact >= conf  # Clopper-Pearson is conservative for every (n, p)
    # Monte Carlo over repeated draws agrees with the exact coverage
    trials = 3000
    k = np.random.default_rng(11).binomial(n, p, trials)
    lo, hi = reliability.clopper_pearson(k, np.full(trials, n), conf)
    cover = np.mean((lo <= p) & (p <= hi))
    assert abs(cover - exact) < 4 * np.sqrt(exact * (1 - exact) / trials) + 1e-3
    assert cover >= conf - 3 * np.sqrt(conf * (1 - conf) / trials)


def test_reliability_index_and_samples_needed():
    assert reliability.reliability_index(0.5) == pytest.approx(0.0)
    assert reliability.reliability_index(stats.norm.cdf(-2.0)) == pytest.approx(2.0)
    assert reliability.samples_needed(0.1, 0.1) == 900
    # the estimator's CoV at that n is the target
    pf = np.random.default_rng(12).binomial(900, 0.1, 4000) / 900
    assert pf.std() / 0.1 == pytest.approx(0.1, rel=0.05)
    assert reliability.cov_pf(0.1, 900) == pytest.approx(0.1)


def test_samples_for_mean_reaches_the_target_half_width():
    rng = np.random.default_rng(23)
    pilot = rng.normal(1500.0, 150.0, 400)
    n = reliability.samples_for_mean(pilot, rel_halfwidth=0.01, conf=0.95)
    assert n == pytest.approx((1.96 * 0.1 / 0.01) ** 2, rel=0.15)  # CoV 0.1
    x = rng.normal(1500.0, 150.0, int(n))
    half = stats.norm.ppf(0.975) * x.std(ddof=1) / np.sqrt(n)
    assert half / x.mean() == pytest.approx(0.01, rel=0.15)


def test_failure_probability_from_best_fit_matches_true_law():
    mu, sd, e_req = 1500.0, 120.0, 1300.0
    x = np.random.default_rng(13).normal(mu, sd, 3000)
    r = reliability.failure_probability(x, e_req)
    true = stats.norm.cdf((e_req - mu) / sd)
    assert r["pf_lo"] <= true <= r["pf_hi"]
    assert r["pf_fit"] == pytest.approx(true, rel=0.1)
    assert r["beta_fit"] == pytest.approx(-stats.norm.ppf(true), abs=0.05)
    assert r["k"] == int(np.sum(x < e_req))


def test_convergence_running_estimates():
    x = np.random.default_rng(14).normal(1000.0, 100.0, 50)
    c = reliability.convergence(x, 950.0)
    np.testing.assert_allclose(c["mean"], np.cumsum(x) / np.arange(1, 51))
    assert c["mean_hi"].iloc[-1] - c["mean"].iloc[-1] == pytest.approx(
        stats.t.ppf(0.975, 49) * x.std(ddof=1) / np.sqrt(50))
    lo, hi = reliability.clopper_pearson(np.sum(x < 950.0), 50)
    assert c.pf_lo.iloc[-1] == pytest.approx(float(lo)) and c.pf_hi.iloc[-1] == pytest.approx(float(hi))


def test_reliability_table_counts():
    ds = synthetic_study(failed=[(1, 2)])
    rel = reliability.reliability_table(ds, e_required=1600.0)
    e = ds["E_abs"].sel(frequency=10.0).values
    done = ds["status"].values == "done"
    pooled = rel[(rel.frequency == 10.0) & (rel.set == "all")].iloc[0]
    assert pooled.n == done.sum()
    assert pooled.k == np.sum(e[done] < 1600.0)
    one = rel[(rel.frequency == 10.0) & (rel.set == "1")].iloc[0]
    assert one.n == 2 and one.friction == 0.0 and one.drop_height == 10.0
    default = reliability.reliability_table(ds)
    assert default[default.frequency == 4.0].e_required.iloc[0] == pytest.approx(1294.0 - 118.0)


# ----------------------------------------------------------------------------- sensitivity
def test_first_order_index_analytic_cases():
    a, b = np.meshgrid([0.0, 1.0, 2.0], [0.0, 10.0], indexing="ij")
    a, b = np.repeat(a.ravel(), 4), np.repeat(b.ravel(), 4)
    y = 3.0 * a  # depends on a only
    assert sensitivity.first_order_index(a, y)["S"] == pytest.approx(1.0)
    assert sensitivity.first_order_index(b, y)["S"] == pytest.approx(0.0, abs=1e-12)
    y = 3.0 * a + 0.2 * b  # additive, balanced design: S_a + S_b = 1
    s = sensitivity.first_order_index(a, y)["S"] + sensitivity.first_order_index(b, y)["S"]
    assert s == pytest.approx(1.0)
    # noise only: the plain index is biased up, epsilon^2 corrects it towards 0
    rng = np.random.default_rng(15)
    e2 = [sensitivity.first_order_index(a, rng.normal(size=a.size))["epsilon2"] for _ in range(200)]
    s1 = [sensitivity.first_order_index(a, rng.normal(size=a.size))["S"] for _ in range(200)]
    assert np.mean(e2) < np.mean(s1) and np.mean(e2) < 0.08


def test_delta_skips_tiny_samples_with_note():
    d = sensitivity.delta_indices(np.arange(16.0).reshape(8, 2), np.arange(8.0), ["a", "b"])
    assert d.delta.isna().all() and d.note.str.contains("skipped").all()


def test_sensitivity_table_finds_the_active_parameter():
    # |E*| depends on friction only (drop-height curvature switched off by a huge scale)
    ds = synthetic_study(n_replicates=4, scales=(0.2, 1e6), slopes={}, noise=10.0, best=(0.0, 0.0), seed=16)
    tab = sensitivity.sensitivity_table(ds, outputs=("E_abs",), frequency=10.0, delta=False)
    s = tab.set_index("parameter")
    assert s.loc["friction", "S"] > 0.9
    assert s.loc["drop_height", "epsilon2"] < 0.05


def test_a_categorical_parameter_gets_the_grouped_index_and_no_delta():
    # the same study, its friction given as names of the levels (a shape kind, a loading): the grouped
    # index does not care about the labels; the delta method, which needs numbers, is skipped for it only
    ds = synthetic_study(n_replicates=10, scales=(0.2, 1e6), slopes={}, noise=10.0, best=(0.0, 0.0), seed=16)
    ref = sensitivity.sensitivity_table(ds, outputs=("E_abs",), frequency=10.0, delta=False).set_index("parameter")
    names = np.array([f"level-{v}" for v in ds["friction"].values], dtype=object)
    cat = ds.assign_coords(friction=("set", names))
    tab = sensitivity.sensitivity_table(cat, outputs=("E_abs",), frequency=10.0, delta=True).set_index("parameter")
    assert tab.loc["friction", "S"] == pytest.approx(ref.loc["friction", "S"], rel=1e-12)
    assert np.isnan(tab.loc["friction", "delta"]) and "categorical" in tab.loc["friction", "note"]
    assert np.isfinite(tab.loc["drop_height", "delta"])  # the numeric parameter keeps its delta index


@pytest.mark.slow
def test_salib_delta_ranks_the_active_parameter_first():
    ds = synthetic_study(n_replicates=10, scales=(0.2, 1e6), slopes={}, noise=10.0, best=(0.0, 0.0), seed=21)
    tab = sensitivity.sensitivity_table(ds, outputs=("E_abs",), frequency=10.0, delta=True, num_resamples=10)
    s = tab.set_index("parameter")
    assert s.loc["friction", "delta"] > s.loc["drop_height", "delta"]
    assert s.loc["friction", "S1_delta"] > 0.5


# ----------------------------------------------------------------------------- lab and calibration
def test_paper_lab_table():
    lab = paper_lab()
    np.testing.assert_allclose(PAPER_SPECIMENS.mean(axis=0), PAPER_MEAN, atol=1.0)
    assert lab.frequency == PAPER_FREQUENCIES and lab.std == (118.0, 148.0, 176.0)
    assert lab.mean_at(10.0) == pytest.approx(1579.0)
    assert lab.mean_at(np.sqrt(4.0 * 10.0)) == pytest.approx((1294.0 + 1579.0) / 2)
    fs = LabTable.from_specimens(PAPER_FREQUENCIES, PAPER_SPECIMENS)
    np.testing.assert_allclose(fs.std, PAPER_SPECIMENS.std(axis=0, ddof=1))
    with pytest.raises(ConfigError):
        LabTable((4.0, 10.0), (1.0, 2.0), (1.0, -1.0))
    with pytest.raises(ConfigError):
        LabTable((10.0, 4.0), (1.0, 2.0), (1.0, 1.0))


def _noise_free_misfit(ds, best, curvature, scales, lab):
    """Independent computation of the synthetic model's misfit per set."""
    phi, dh = ds.friction.values, ds.drop_height.values
    g = curvature * (((phi - best[0]) / scales[0]) ** 2 + ((dh - best[1]) / scales[1]) ** 2)
    f = ds.frequency.values
    z = (lab.mean_at(f)[None, :] * g[:, None]) / lab.std_at(f)[None, :]
    return np.mean(z ** 2, axis=1)


def test_agreement_ranking_finds_the_best_set():
    best, curv, scales = (0.45, 8.0), 0.15, (0.35, 7.5)
    ds = synthetic_study(n_replicates=4, best=best, curvature=curv, scales=scales, slopes={}, noise=5.0, seed=17)
    ag = calibration.agreement_table(ds)
    m = _noise_free_misfit(ds, best, curv, scales, paper_lab())
    assert ag.iloc[0].set == int(np.argmin(m))
    # inside flags agree with an independent computation of z at 10 Hz
    e = ds.E_abs.sel(frequency=10.0).mean("replicate").values
    inside = np.abs(e - 1579.0) <= 148.0
    got = ag.set_index("set").loc[np.arange(ds.sizes["set"]), "inside_10Hz"].to_numpy(bool)
    np.testing.assert_array_equal(got, inside)
    e_all = ds.E_abs.sel(frequency=10.0).values
    frac = np.mean(np.abs(e_all - 1579.0) <= 148.0, axis=1)
    np.testing.assert_allclose(ag.set_index("set").loc[np.arange(ds.sizes["set"]), "frac_inside_10Hz"], frac)
    assert list(ag["rank"]) == list(range(1, len(ag) + 1))
    assert ag.inside_all.is_monotonic_decreasing


def test_fit_surface_is_exact_on_quadratics():
    rng = np.random.default_rng(18)
    P = np.column_stack([np.repeat([0.0, 0.35, 0.4, 0.7], 3), np.tile([0.0, 10.0, 15.0], 4)])
    f = lambda p: 3.0 + 2.0 * p[:, 0] - 0.1 * p[:, 1] + 5.0 * p[:, 0] ** 2 + 0.02 * p[:, 1] ** 2 + 0.3 * p[:, 0] * p[:, 1]  # noqa: E731
    s = calibration.fit_surface(P, f(P), ("a", "b"))
    Q = np.column_stack([rng.uniform(0, 0.7, 20), rng.uniform(0, 15, 20)])
    np.testing.assert_allclose(s(Q), f(Q), rtol=1e-9)
    assert s.r2 == pytest.approx(1.0)
    with pytest.raises(ConfigError):
        three = np.array([[0.0, 0.0], [0.35, 10.0], [0.7, 15.0]])  # 3 levels each: 6 terms, 3 points
        calibration.fit_surface(three, f(three), ("a", "b"))


def test_calibration_finds_the_known_best_pair():
    best = (0.45, 8.0)
    ds = synthetic_study(n_replicates=8, best=best, noise=40.0, seed=19)
    c = calibration.calibrate(ds, n_boot=60, seed=1)
    assert c.best["friction"] == pytest.approx(best[0], abs=0.04)
    assert c.best["drop_height"] == pytest.approx(best[1], abs=1.5)
    assert c.lo["friction"] - 0.01 <= best[0] <= c.hi["friction"] + 0.01
    assert c.lo["drop_height"] - 0.5 <= best[1] <= c.hi["drop_height"] + 0.5
    assert c.inside_all and c.on_boundary == ()
    assert c.boot.shape == (60, 2)
    # the minimiser is the minimum of the surrogate misfit over a fine grid
    gx, gy = np.meshgrid(np.linspace(0, 0.7, 141), np.linspace(0, 15, 151))
    M = c.misfit_at(np.column_stack([gx.ravel(), gy.ravel()]))
    assert c.misfit <= M.min() + 1e-9


def test_calibration_best_moves_with_the_truth():
    a = calibration.calibrate(synthetic_study(n_replicates=6, best=(0.2, 12.0), noise=20.0, seed=20), n_boot=0)
    assert a.best["friction"] == pytest.approx(0.2, abs=0.05)
    assert a.best["drop_height"] == pytest.approx(12.0, abs=1.5)


def test_calibration_one_parameter_and_boundary_optimum():
    # quick-study shape: two friction values, constant drop height, one frequency
    ds = synthetic_study(frictions=(0.0, 0.4), drop_heights=(0.0,), n_replicates=2, frequencies=(10.0,),
                         best=(0.45, 0.0), noise=5.0, slopes={}, seed=22)
    c = calibration.calibrate(ds, n_boot=5)
    assert c.parameters == ("friction",)
    assert c.best["friction"] == pytest.approx(0.4) and c.on_boundary == ("friction",)


def test_calibration_refuses_a_parameter_without_data_spread():
    # only one friction value has done samples: the surrogate cannot say anything about friction
    ds = synthetic_study(frictions=(0.0, 0.4), drop_heights=(0.0,), n_replicates=2, frequencies=(10.0,),
                         failed=[(0, 0), (0, 1)], seed=27)
    with pytest.raises(ConfigError):
        calibration.calibrate(ds, n_boot=0)
    assert calibration.agreement_table(ds).iloc[0].set == 1  # the ranking still works


def test_calibration_needs_modulus():
    with pytest.raises(ConfigError):
        calibration.agreement_table(synthetic_study(with_modulus=False))
    with pytest.raises(ConfigError):
        calibration.calibrate(synthetic_study(with_modulus=False))


# ----------------------------------------------------------------------------- invariances
@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 400), frac=st.floats(0, 1), c1=st.floats(0.5, 0.99), dc=st.floats(0.001, 0.009))
def test_clopper_pearson_brackets_estimate_and_widens_with_confidence(n, frac, c1, dc):
    k = int(round(frac * n))
    lo1, hi1 = reliability.clopper_pearson(k, n, c1)
    lo2, hi2 = reliability.clopper_pearson(k, n, c1 + dc)
    assert 0.0 <= lo1 <= k / n <= hi1 <= 1.0
    assert lo2 <= lo1 + 1e-12 and hi2 >= hi1 - 1e-12


def test_linear_fit_unit_change_invariance():
    rng = np.random.default_rng(24)
    x = rng.uniform(10, 30, 40)  # AV in %
    y = 2000 - 25 * x + rng.normal(0, 40, 40)  # MPa
    a = regression.linear_fit(x, y)
    b = regression.linear_fit(x / 100.0, y * 1e6)  # AV as a fraction, |E*| in Pa
    assert b.slope == pytest.approx(a.slope * 100.0 * 1e6, rel=1e-9)
    assert b.r2 == pytest.approx(a.r2, rel=1e-9) and b.p_value == pytest.approx(a.p_value, rel=1e-6)
    c = regression.linear_fit(x[::-1], y[::-1])  # sample order does not matter
    assert c.slope == pytest.approx(a.slope, rel=1e-12)


def test_calibration_invariant_to_set_order():
    ds = synthetic_study(n_replicates=4, seed=25)
    perm = np.random.default_rng(0).permutation(ds.sizes["set"])
    shuffled = ds.isel(set=perm).assign_coords(set=np.arange(ds.sizes["set"]))
    a = calibration.calibrate(ds, n_boot=0)
    b = calibration.calibrate(shuffled, n_boot=0)
    assert a.best["friction"] == pytest.approx(b.best["friction"], abs=1e-6)
    assert a.best["drop_height"] == pytest.approx(b.best["drop_height"], abs=1e-4)


@pytest.mark.parametrize("loader, field", [("lab_from_file", "--lab"), ("lab_points_from_file", "--lab-points")])
def test_lab_files_missing_or_not_yaml_are_refused_by_field(tmp_path, loader, field):
    from pfcmc.analysis import lab

    load = getattr(lab, loader)
    with pytest.raises(ConfigError, match=field):
        load(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("frequency: [4, 10\nmean: {")
    with pytest.raises(ConfigError, match="a YAML file"):
        load(bad)
    good = tmp_path / "lab.yaml"
    good.write_text("frequency: [4, 10, 16]\nmean: [1294, 1579, 1596]\nstd: [118, 148, 176]\n")
    assert list(lab.lab_from_file(good).mean) == [1294, 1579, 1596]
