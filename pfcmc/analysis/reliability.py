"""Reliability: probability that a mixture falls short of a required stiffness.

Failure event: |E*| < E_required [MPa] (a microstructure softer than the
design asks). For n Monte Carlo samples with k failures:

* P_f = k / n with the exact Clopper-Pearson interval
  [B(a/2; k, n-k+1), B(1-a/2; k+1, n-k)] (beta quantiles; the bounds are 0 / 1
  at k = 0 / k = n). It covers the true P_f with probability >= conf for every
  n and P_f (conservative).
* reliability index beta = -Phi^{-1}(P_f) (standard normal quantile), from the
  empirical P_f and from the AIC-best fitted law: P_f = F(E_required).
* coefficient of variation of the estimator, CoV = sqrt((1 - P_f) / (n P_f)),
  and the number of samples a target CoV needs, n = (1 - P_f) / (P_f CoV^2);
  for the mean |E*|, n = (z s / (eps mean))^2 for a relative half-width eps.
"""
from __future__ import annotations

import logging

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import ConfigError
from . import data
from .distributions import fit_all

log = logging.getLogger(__name__)


def clopper_pearson(k, n, conf: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Exact two-sided binomial interval for k successes in n trials (arrays ok)."""
    if not (0.0 < conf < 1.0):
        raise ConfigError("conf", conf, "0 < conf < 1")
    k = np.asarray(k, float)
    n = np.asarray(n, float)
    if np.any(n < 1) or np.any(k < 0) or np.any(k > n):
        raise ConfigError("k, n", (k.tolist(), n.tolist()), "0 <= k <= n, n >= 1")
    a = 1.0 - conf
    with np.errstate(invalid="ignore"):
        lo = np.where(k > 0, stats.beta.ppf(a / 2, k, n - k + 1), 0.0)
        hi = np.where(k < n, stats.beta.ppf(1 - a / 2, k + 1, n - k), 1.0)
    return lo, hi


def reliability_index(pf) -> np.ndarray:
    """beta = -Phi^{-1}(P_f); +inf at P_f = 0, -inf at P_f = 1."""
    return -stats.norm.ppf(np.asarray(pf, float))


def cov_pf(pf, n) -> np.ndarray:
    """CoV of the Monte Carlo estimator of P_f from n samples: sqrt((1-P_f)/(n P_f))."""
    pf = np.asarray(pf, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt((1.0 - pf) / (np.asarray(n, float) * pf))


def samples_needed(pf, target_cov: float = 0.1) -> np.ndarray:
    """n = (1 - P_f) / (P_f CoV^2), rounded up; inf at P_f = 0."""
    if not target_cov > 0:
        raise ConfigError("target_cov", target_cov, "> 0")
    pf = np.asarray(pf, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.ceil((1.0 - pf) / (pf * target_cov ** 2))


def samples_for_mean(samples, rel_halfwidth: float = 0.02, conf: float = 0.95) -> float:
    """Samples for a ``conf`` interval of the mean |E*| with half-width
    ``rel_halfwidth`` x mean: n = (z s / (rel_halfwidth mean))^2, z the normal
    quantile, s and mean estimated from ``samples`` (>= 2 finite values)."""
    if not rel_halfwidth > 0:
        raise ConfigError("rel_halfwidth", rel_halfwidth, "> 0")
    x = np.asarray(samples, float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        raise ConfigError("samples", x.size, ">= 2 finite values")
    z = stats.norm.ppf(0.5 + conf / 2)
    return float(np.ceil((z * x.std(ddof=1) / (rel_halfwidth * abs(x.mean()))) ** 2))


def failure_probability(samples, e_required: float, conf: float = 0.95, target_cov: float = 0.1, fit: bool = True,
                        min_fit_samples: int = 5) -> dict:
    """Summary of P(|E*| < e_required) from ``samples`` [MPa].

    Returns dict with n, k, pf, pf_lo, pf_hi, beta, beta_lo, beta_hi (beta_lo
    from pf_hi), cov, n_needed (for ``target_cov``), and from the AIC-best law
    (when ``fit`` and >= ``min_fit_samples`` samples, default 5: a law fitted
    to fewer replicates says nothing about its tail): best_family, pf_fit,
    beta_fit.
    """
    x = np.asarray(samples, float)
    x = x[np.isfinite(x)]
    n = x.size
    if n == 0:
        raise ConfigError("samples", 0, ">= 1 finite |E*| value")
    k = int(np.sum(x < e_required))
    pf = k / n
    lo, hi = clopper_pearson(k, n, conf)
    out = {"e_required": float(e_required), "n": n, "k": k, "pf": pf, "pf_lo": float(lo), "pf_hi": float(hi),
           "beta": float(reliability_index(pf)), "beta_lo": float(reliability_index(hi)),
           "beta_hi": float(reliability_index(lo)), "cov": float(cov_pf(pf, n)),
           "n_needed": float(samples_needed(pf, target_cov)), "best_family": "", "pf_fit": np.nan, "beta_fit": np.nan}
    if fit and n >= max(3, min_fit_samples) and np.ptp(x) > 0:
        try:
            best = fit_all(x)[0]
            pf_fit = float(best.cdf(e_required))
            out.update(best_family=best.family, pf_fit=pf_fit, beta_fit=float(reliability_index(pf_fit)))
        except ConfigError as exc:
            log.info("no distribution fit for P_f: %s", exc)
    return out


def convergence(samples, e_required: float, conf: float = 0.95) -> pd.DataFrame:
    """Running estimates in sample order: n, running mean [MPa] with a t
    interval (n >= 2), running P_f with its Clopper-Pearson interval and CoV."""
    x = np.asarray(samples, float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        raise ConfigError("samples", 0, ">= 1 finite value")
    n = np.arange(1, x.size + 1)
    csum = np.cumsum(x)
    mean = csum / n
    var = np.full(x.size, np.nan)
    if x.size > 1:
        csum2 = np.cumsum(x * x)
        var[1:] = np.maximum(csum2[1:] - n[1:] * mean[1:] ** 2, 0.0) / (n[1:] - 1)
    with np.errstate(invalid="ignore"):
        t = np.where(n > 1, stats.t.ppf(0.5 + conf / 2, np.maximum(n - 1, 1)), np.nan)
    half = t * np.sqrt(var / n)
    k = np.cumsum(x < e_required)
    pf = k / n
    lo, hi = clopper_pearson(k, n, conf)
    return pd.DataFrame({"n": n, "mean": mean, "mean_lo": mean - half, "mean_hi": mean + half,
                         "pf": pf, "pf_lo": lo, "pf_hi": hi, "cov": cov_pf(pf, n)})


def default_requirement(ds, lab=None) -> dict:
    """Default E_required [MPa] per study frequency: laboratory mean - 1 std.

    Assumption: a microstructure below the lower edge of the laboratory
    one-sigma band is softer than the tested mixture itself; the user should
    pass the design value instead when there is one.
    """
    from .lab import paper_lab

    lab = paper_lab() if lab is None else lab
    fr = data.frequencies(ds)
    return {float(f): float(m - s) for f, m, s in zip(fr, lab.mean_at(fr), lab.std_at(fr))}


def reliability_table(ds, e_required=None, conf: float = 0.95, target_cov: float = 0.1, pooled: bool = True) -> pd.DataFrame:
    """P_f per parameter set and frequency (and pooled over sets, ``set = "all"``).

    ``e_required`` [MPa]: a number for every frequency, a dict
    {frequency: value}, or None (:func:`default_requirement`).
    """
    if not data.has(ds, "E_abs"):
        return pd.DataFrame()
    fr = data.frequencies(ds)
    if e_required is None:
        req = default_requirement(ds)
    elif isinstance(e_required, dict):
        req = {float(k): float(v) for k, v in e_required.items()}
    else:
        req = {float(f): float(e_required) for f in fr}
    params = data.set_table(ds).set_index("set")
    rows = []
    for f in fr:
        e = req.get(float(f))
        if e is None:
            raise ConfigError("e_required", e_required, f"a value for every study frequency (missing {f} Hz)")
        samples = data.modulus_samples(ds, f)
        groups = list(samples.items())
        if pooled:
            groups.append(("all", np.concatenate([v for v in samples.values()])))
        for s, x in groups:
            if x.size == 0:
                continue
            r = failure_probability(x, e, conf, target_cov)
            row = {"frequency": float(f), "set": str(s)}
            if s != "all":
                row.update({p: params.loc[s, p] for p in params.columns})
            row.update(r)
            rows.append(row)
    return pd.DataFrame(rows)
