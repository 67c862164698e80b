"""|E*| master curves: the sigmoid of mechanistic-empirical pavement design fitted to a sample's FE points.

    log10 |E*| = delta + alpha / (1 + exp(beta + gamma log10 f_r))

with f_r the reduced frequency [Hz] at the reference temperature (:mod:`pfcmc.fem.shift`) and |E*| in MPa:
delta is the log10 of the lower asymptote (MPa), delta + alpha of the upper one, beta and gamma (< 0)
place and steepen the transition. Fitted by least squares on log10 |E*| (scipy's ``curve_fit``), with
standard errors from its covariance; the residuals are the check that the FE points fall on one curve.

:func:`set_moduli` evaluates a set's fitted curves at reduced frequencies, :func:`design_table`
tabulates them over replicates (mean and percentiles) in the layout a Level 1 |E*| input takes, and
:func:`failure_probability` gives P(|E*|(T, f) < E_req) over the replicates with its Clopper-Pearson
interval, and :func:`fitted_failure_probability` the same probability from a multivariate normal fitted to
the replicates' four parameters, with a bootstrap interval over the replicates (it can resolve
probabilities far below 1 / n, where the count of replicates says only "none of n").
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


def curves(ds) -> dict:
    """The fitted parameters stored in a study Dataset: {name: (set, replicate) array}."""
    missing = [f"master_{p}" for p in PARAMS if f"master_{p}" not in ds.data_vars]
    if missing:
        raise ConfigError("dataset", ", ".join(missing), "a study with fem.temperatures (master curves)")
    return {p: np.asarray(ds[f"master_{p}"].transpose("set", "replicate").values, float) for p in PARAMS}


def set_moduli(c: dict, set_index: int, reduced_frequency) -> np.ndarray:
    """|E*| [MPa] of one set's fitted replicate curves (``c`` from :func:`curves`; replicates whose fit
    failed are left out) at reduced frequencies [Hz]: shape (fitted replicates, frequencies)."""
    ok = np.isfinite(c["delta"][set_index])
    lf = np.log10(np.atleast_1d(np.asarray(reduced_frequency, float)))[None, :]
    return 10.0 ** sigmoid(lf, *(c[p][set_index][ok][:, None] for p in PARAMS))


def design_table(ds, temperatures, frequencies, shift, set_index: int = 0,
                 percentiles=(10, 50, 90)) -> pd.DataFrame:
    """|E*| [MPa] at every (temperature, frequency) from the fitted curves of one parameter set's done
    replicates: mean, sample std and percentiles over the replicates; temperatures degree C, frequencies Hz."""
    from ..fem.shift import reduced_frequencies

    fr = reduced_frequencies(shift, temperatures, frequencies)
    E_all = set_moduli(curves(ds), set_index, fr.ravel()).reshape(-1, *fr.shape)  # (replicate, T, f)
    rows = []
    for i, T in enumerate(np.asarray(temperatures, float)):
        for j, f in enumerate(np.asarray(frequencies, float)):
            E = E_all[:, i, j]
            row = {"temperature_C": float(T), "frequency_Hz": float(f), "reduced_frequency_Hz": float(fr[i, j]),
                   "n": int(len(E)), "E_mean_MPa": float(np.mean(E)) if len(E) else np.nan,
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

    fr = reduced_frequencies(shift, [temperature], [frequency])[0, 0]
    E = set_moduli(curves(ds), set_index, fr)[:, 0]
    n, k = int(len(E)), int(np.sum(E < e_required))
    a = 1.0 - conf
    lo = stats.beta.ppf(a / 2, k, n - k + 1) if k > 0 else 0.0
    hi = stats.beta.ppf(1 - a / 2, k + 1, n - k) if k < n else 1.0
    return {"k": k, "n": n, "pf": k / n if n else np.nan, "pf_lo": float(lo), "pf_hi": float(hi)}


def _fitted_parameters(ds, set_index: int) -> np.ndarray:
    """(fitted replicates, 4) parameters of one set in :data:`PARAMS` order, replicates with any NaN left out."""
    c = curves(ds)
    X = np.column_stack([c[p][set_index] for p in PARAMS])
    return X[np.all(np.isfinite(X), axis=1)]


def parameter_distribution(ds, set_index: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean vector and sample covariance (ddof 1) of the four sigmoid parameters (:data:`PARAMS` order;
    delta and alpha in log10 MPa) over one set's fitted replicates: the multivariate normal a reliability
    study samples curves from. Assumption: the parameters of windows of one mixture are jointly normal."""
    return _normal_of(_fitted_parameters(ds, set_index), set_index)


def _normal_of(X: np.ndarray, set_index: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and sample covariance (ddof 1) of the rows of X; ConfigError with fewer rows than a covariance
    of the four parameters needs."""
    if len(X) < len(PARAMS) + 1:
        raise ConfigError("replicates", len(X), f"at least {len(PARAMS) + 1} fitted curves in set {set_index} "
                          "to fit the parameters' distribution")
    return X.mean(axis=0), np.cov(X, rowvar=False, ddof=1)


def _pf_normal(mean, cov, lf: float, log_req: float, z: np.ndarray) -> float:
    """P(log10 |E*| < log_req) at log10 reduced frequency ``lf`` for parameters ~ N(mean, cov), by the
    standard normal draws ``z`` (n, 4) mapped through a square root of the covariance (its eigenvectors
    scaled by the square roots of its eigenvalues, clipped at 0: a singular covariance, e.g. of a bootstrap
    resample repeating one replicate, is a degenerate normal, not an error)."""
    w, V = np.linalg.eigh(np.asarray(cov, float))
    th = mean + z @ (V * np.sqrt(np.clip(w, 0.0, None))).T
    return float(np.mean(sigmoid(lf, th[:, 0], th[:, 1], th[:, 2], th[:, 3]) < log_req))


def fitted_failure_probability(ds, temperature: float, frequency: float, e_required: float, shift,
                               set_index: int = 0, conf: float = 0.95, n_draws: int = 200_000,
                               n_boot: int = 200, seed: int = 0) -> dict:
    """P(|E*|(T, f) < E_req) [1] from the parameters' fitted multivariate normal
    (:func:`parameter_distribution`), by ``n_draws`` curves drawn from it (common random numbers across
    the bootstrap), and its percentile bootstrap interval at ``conf`` over the replicates (``n_boot``
    resamples, each refitted). T in degree C, f in Hz, E_req in MPa. ``{pf_fit, pf_fit_lo, pf_fit_hi, n}``."""
    from ..fem.shift import reduced_frequencies

    X = _fitted_parameters(ds, set_index)
    mean, cov = _normal_of(X, set_index)
    lf = float(np.log10(reduced_frequencies(shift, [temperature], [frequency])[0, 0]))
    log_req = float(np.log10(e_required))
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((int(n_draws), len(PARAMS)))
    pf = _pf_normal(mean, cov, lf, log_req, z)
    boot = []
    for _ in range(int(n_boot)):
        Xb = X[rng.integers(0, len(X), len(X))]
        boot.append(_pf_normal(Xb.mean(axis=0), np.cov(Xb, rowvar=False, ddof=1), lf, log_req, z))
    a = 1.0 - conf
    lo, hi = (np.quantile(boot, [a / 2, 1 - a / 2]) if boot else (np.nan, np.nan))
    return {"pf_fit": pf, "pf_fit_lo": float(lo), "pf_fit_hi": float(hi), "n": int(len(X))}
