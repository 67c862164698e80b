"""The scaling benchmark's fit and memory guard (pfcmc/bench/scaling.py).

The fit is checked on exact power laws (the slope is known), with noise
(the slope of a known line through scattered points), and on degenerate
input; the memory extrapolation on exact power laws; the config on bad
input. A slow test runs two tiny windows through generate + deposit + measure
and checks the table's bookkeeping against the packing it measured.
"""
from __future__ import annotations

import numpy as np
import pytest

from pfcmc.bench.scaling import GOAL_EXPONENT, fit_exponent, predicted_peak, run
from pfcmc.errors import ConfigError


@pytest.mark.parametrize("k", [0.5, 1.0, 1.3, 2.0])
def test_fit_recovers_exact_power_law(k):
    n = np.array([250, 500, 1000, 2000])
    assert fit_exponent(n, 3.7 * n ** k) == pytest.approx(k, abs=1e-12)


def test_fit_is_least_squares_on_log_log():
    rng = np.random.default_rng(0)
    n = np.array([250.0, 500, 1000, 2000])
    eps = rng.normal(0, 0.1, 4)
    x = np.log(n)
    y = 1.2 * x + eps
    xm = x - x.mean()
    expected = float((xm * (y - y.mean())).sum() / (xm ** 2).sum())  # closed-form OLS slope
    assert fit_exponent(n, np.exp(y)) == pytest.approx(expected, rel=1e-10)


def test_fit_ignores_missing_and_needs_two_points():
    n = [250, 500, 1000, 2000]
    c = [1.0, 2.0 ** 1.5, float("nan"), float("nan")]
    assert fit_exponent(n, c) == pytest.approx(1.5)
    assert np.isnan(fit_exponent(n, [1.0, np.nan, np.nan, np.nan]))
    assert np.isnan(fit_exponent([500, 500], [1.0, 2.0]))


def test_memory_extrapolation_follows_power_law():
    n = [100, 200]
    assert predicted_peak(n, [10.0, 40.0], 400) == pytest.approx(160.0)  # n^2
    assert predicted_peak(n, [10.0, 20.0], 800) == pytest.approx(80.0)  # n^1
    assert predicted_peak(n, [10.0, 12.0], 400) == pytest.approx(24.0)  # sublinear: taken as linear (safe side)
    assert predicted_peak([], [], 400) == 0.0


def test_config_errors():
    with pytest.raises(ConfigError):
        run({"windows": []})
    with pytest.raises(ConfigError):
        run({"windows": [[20, 30]], "stages": ["generate", "bake"]})
    assert GOAL_EXPONENT == 1.3


@pytest.mark.slow
def test_tiny_scaling_run():
    df = run({"windows": [[20, 30], [30, 45]], "stages": ["generate", "deposit", "measure"], "seeds": [0]})
    body = df[df["case"] != "fit"]
    assert len(body) == 2 and (df["case"] == "fit").sum() == 1
    assert (body["n_particles"].diff().dropna() > 0).all()  # the bigger window holds more stones
    assert (body["n_in_window"] <= body["n_particles"]).all()
    assert (body["deposit_cpu_s"] > 0).all() and body["settled"].all()
    fit = df[df["case"] == "fit"].iloc[0]
    assert fit["deposit_cpu_s"] == pytest.approx(fit_exponent(body["n_particles"], body["deposit_cpu_s"]), abs=1e-3)
    assert "mesh_cpu_s" not in df
