"""Window-size analysis against samples with a known scatter (pfcmc.analysis.windows)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from pfcmc.analysis import windows

WIDTHS = (50.0, 100.0, 150.0, 200.0)
FREQS = (4.0, 10.0, 16.0)


def dataset(n: int, seed: int, cov100: float = 0.30, mean: float = 1500.0, exponent: float = -0.5):
    """Windows whose |E*| is normal with CoV = cov100 (w / 100)^exponent, the same at every frequency."""
    rng = np.random.default_rng(seed)
    E = np.empty((len(WIDTHS), n, len(FREQS)))
    for i, w in enumerate(WIDTHS):
        cov = cov100 * (w / 100.0) ** exponent
        E[i] = mean * (1 + cov * rng.standard_normal((n, 1)))
    win = [json.dumps([w, 150.0]) for w in WIDTHS]
    return xr.Dataset(
        {"E_abs": (("set", "replicate", "frequency"), E, {"units": "MPa"}),
         "status": (("set", "replicate"), np.full((len(WIDTHS), n), "done", dtype=object)),
         "AV": (("set", "replicate"), 18 + rng.standard_normal((len(WIDTHS), n)), {"units": "%"})},
        coords={"set": np.arange(len(WIDTHS)), "replicate": np.arange(n), "frequency": list(FREQS),
                "deposition_window": ("set", np.array(win, dtype=object))})


def test_table_recomputes_mean_std_and_cov():
    ds = dataset(12, 0)
    t = windows.window_table(ds)
    assert len(t) == len(WIDTHS) * len(FREQS)
    row = t[(t.width_mm == 100.0) & (t.frequency_Hz == 10.0)].iloc[0]
    e = ds["E_abs"].sel(frequency=10.0).isel(set=1).values
    assert row.n == 12
    assert row.E_mean_MPa == pytest.approx(e.mean(), rel=1e-12)
    assert row.CoV_pct == pytest.approx(100 * e.std(ddof=1) / e.mean(), rel=1e-12)
    assert row.CoV_lo90_pct < row.CoV_pct < row.CoV_hi90_pct
    assert row.CoV_of_mean_pct == pytest.approx(row.CoV_pct / np.sqrt(12), rel=1e-12)
    # windows for +-5 % at 95 %: (1.96 CoV / 5)^2, rounded up
    assert row.n_for_mean_within_5pct == np.ceil((1.959964 * row.CoV_pct / 5) ** 2)
    assert row["width_for_CoV_10pct_mm"] == pytest.approx(100 * (row.CoV_pct / 10) ** 2, rel=1e-12)


def test_cov_interval_covers_the_true_cov_nine_times_in_ten():
    hits, trials = 0, 300
    for s in range(trials):
        t = windows.window_table(dataset(12, 100 + s, cov100=0.10))
        r = t[(t.width_mm == 100.0) & (t.frequency_Hz == 10.0)].iloc[0]
        hits += r.CoV_lo90_pct <= 10.0 <= r.CoV_hi90_pct
    # 90 % interval of the std of a normal sample, divided by the sample mean (CoV 10 %: the mean's own
    # scatter is 3 %): the binomial 99.9 % band around 270 of 300 is 255-284
    assert 255 <= hits <= 284


def test_scaling_exponent_recovers_the_law():
    t = windows.window_table(dataset(2000, 7, exponent=-0.5, cov100=0.10))
    b, se = windows.scaling_exponent(t, 10.0)
    assert abs(b + 0.5) < 3 * se + 0.02
    t = windows.window_table(dataset(2000, 8, exponent=0.0, cov100=0.10))
    b, se = windows.scaling_exponent(t, 10.0)
    assert abs(b) < 3 * se + 0.02


def test_running_mean_halfwidth_shrinks_like_root_n():
    ds = dataset(400, 3, cov100=0.2)
    r = windows.running_means(ds, 10.0)
    g = r[r.width_mm == 100.0].set_index("n")["halfwidth95_pct"]
    # t(0.975, n-1) s / sqrt(n) / mean with s -> 20 %: at n = 400, 1.97 * 20 / 20 = 1.97 %
    assert g.loc[400] == pytest.approx(1.966 * 20.0 / 20.0, rel=0.1)
    assert g.loc[100] / g.loc[400] == pytest.approx(2.0, rel=0.15)


def test_unknown_parameter_is_named():
    from pfcmc.errors import ConfigError

    with pytest.raises(ConfigError, match="deposition_box"):
        windows.window_table(dataset(3, 0), parameter="deposition_box")
    with pytest.raises(ConfigError, match="varies deposition.window"):
        windows.window_table(dataset(3, 0).rename({"deposition_window": "box_only"}))
