"""|E*| master curves: the sigmoid of mechanistic-empirical pavement design fitted to a sample's FE points.

    log10 |E*| = delta + alpha / (1 + exp(beta + gamma log10 f_r))

with f_r the reduced frequency [Hz] at the reference temperature (:mod:`pfcmc.fem.shift`) and |E*| in MPa:
delta is the log10 of the lower asymptote (MPa), delta + alpha of the upper one, beta and gamma (< 0)
place and steepen the transition. Fitted by least squares on log10 |E*| (scipy's ``curve_fit``), with
standard errors from its covariance; the residuals are the check that the FE points fall on one curve.

:func:`modulus_at` evaluates the fitted curves at a design temperature and frequency, :func:`design_table`
tabulates them over replicates (mean and percentiles) in the layout a Level 1 |E*| input takes, and
:func:`failure_probability` gives P(|E*|(T, f) < E_req) over the replicates with its Clopper-Pearson
interval.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import optimize, stats

from ..errors import ConfigError

#: the parameters of the sigmoid, in order
PARAMS = ("delta", "alpha", "beta", "gamma")


def sigmoid(log10_fr, delta, alpha, beta, gamma):
    """log10 |E*| [log10 MPa] at log10 reduced frequency (Hz)."""
    return delta + alpha / (1.0 + np.exp(beta + gamma * np.asarray(log10_fr, float)))


def fit(reduced_frequency, E_abs) -> dict:
    """Fit the sigmoid to FE points (reduced frequencies Hz, |E*| MPa; NaNs dropped).

    Returns ``{delta, alpha, beta, gamma, <p>_se, rmse (log10 MPa), n, residuals (log10 MPa)}``; NaNs with
    fewer than five points (four parameters and one degree of freedom) or when the fit does not converge.
    """
    x = np.log10(np.asarray(reduced_frequency, float).ravel())
    y = np.asarray(E_abs, float).ravel()
    ok = np.isfinite(x) & np.isfinite(y) & (y > 0)
    x, y = x[ok], np.log10(y[ok])
    out = {p: np.nan for p in PARAMS} | {f"{p}_se": np.nan for p in PARAMS} | {"rmse": np.nan, "n": int(len(x))}
    out["residuals"] = np.full(len(x), np.nan)
    if len(x) < 5 or np.ptp(y) <= 0:
        return out
    lo, hi = y.min(), y.max()
    span = max(hi - lo, 1e-3)
    p0 = (lo - 0.1 * span, 1.2 * span, float(np.mean(x)) * 0.5, -0.5)
    bounds = ([lo - 10.0, 1e-6, -50.0, -10.0], [hi, 20.0, 50.0, -1e-6])
    try:
        p, cov = optimize.curve_fit(sigmoid, x, y, p0=p0, bounds=bounds, maxfev=20000)
    except (RuntimeError, ValueError):
        return out
    r = y - sigmoid(x, *p)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, np.inf)) if np.all(np.isfinite(cov)) else np.full(4, np.nan)
    out.update({k: float(v) for k, v in zip(PARAMS, p)})
    out.update({f"{k}_se": float(v) for k, v in zip(PARAMS, se)})
    out["rmse"] = float(np.sqrt(np.mean(r * r)))
    out["residuals"] = r
    return out


def modulus_at(params: dict, reduced_frequency) -> np.ndarray:
    """|E*| [MPa] of fitted curves (dict of parameter arrays) at reduced frequencies [Hz]."""
    lf = np.log10(np.asarray(reduced_frequency, float))
    return 10.0 ** sigmoid(lf, *(np.asarray(params[p], float) for p in PARAMS))


def curves(ds) -> dict:
    """The fitted parameters stored in a study Dataset: {name: (set, replicate) array}."""
    missing = [f"master_{p}" for p in PARAMS if f"master_{p}" not in ds.data_vars]
    if missing:
        raise ConfigError("dataset", ", ".join(missing), "a study with fem.temperatures (master curves)")
    return {p: np.asarray(ds[f"master_{p}"].transpose("set", "replicate").values, float) for p in PARAMS}


def design_table(ds, temperatures, frequencies, shift, set_index: int = 0,
                 percentiles=(10, 50, 90)) -> pd.DataFrame:
    """|E*| [MPa] at every (temperature, frequency) from the fitted curves of one parameter set's done
    replicates: mean, sample std and percentiles over the replicates; temperatures degree C, frequencies Hz."""
    from ..fem.shift import reduced_frequencies

    c = {p: v[set_index] for p, v in curves(ds).items()}
    ok = np.isfinite(c["delta"])
    fr = reduced_frequencies(shift, temperatures, frequencies)
    rows = []
    for i, T in enumerate(np.asarray(temperatures, float)):
        for j, f in enumerate(np.asarray(frequencies, float)):
            E = modulus_at({p: v[ok] for p, v in c.items()}, fr[i, j])
            row = {"temperature_C": float(T), "frequency_Hz": float(f), "reduced_frequency_Hz": float(fr[i, j]),
                   "n": int(ok.sum()), "E_mean_MPa": float(np.mean(E)) if len(E) else np.nan,
                   "E_std_MPa": float(np.std(E, ddof=1)) if len(E) > 1 else np.nan}
            for q in percentiles:
                row[f"E_p{q:g}_MPa"] = float(np.percentile(E, q)) if len(E) else np.nan
            rows.append(row)
    return pd.DataFrame(rows)


def failure_probability(ds, temperature: float, frequency: float, e_required: float, shift, set_index: int = 0,
                        conf: float = 0.95) -> dict:
    """P(|E*|(T, f) < E_req) over one set's replicates (their fitted curves), with the Clopper-Pearson
    interval at ``conf``: ``{k, n, pf, pf_lo, pf_hi}``."""
    from ..fem.shift import reduced_frequencies

    c = {p: v[set_index] for p, v in curves(ds).items()}
    ok = np.isfinite(c["delta"])
    fr = reduced_frequencies(shift, [temperature], [frequency])[0, 0]
    E = modulus_at({p: v[ok] for p, v in c.items()}, fr)
    n, k = int(len(E)), int(np.sum(E < e_required))
    a = 1.0 - conf
    lo = stats.beta.ppf(a / 2, k, n - k + 1) if k > 0 else 0.0
    hi = stats.beta.ppf(1 - a / 2, k + 1, n - k) if k < n else 1.0
    return {"k": k, "n": n, "pf": k / n if n else np.nan, "pf_lo": float(lo), "pf_hi": float(hi)}
