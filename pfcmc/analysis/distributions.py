"""Fitted distributions of |E*| (per parameter set) and of AI / FI.

Families (maximum likelihood, :meth:`scipy.stats.rv_continuous.fit`):
normal (loc, scale), log-normal (s, scale), Weibull (c, scale) and gamma
(a, scale). Assumption: |E*|, AI and FI are positive quantities with a natural
origin at zero, so the three positive families are fitted with ``loc = 0``
fixed (two parameters each, like the normal); a free location makes
three-parameter MLE unstable on the few replicates a study has.

Ranking by AIC = 2 k - 2 ln L (smaller is better). Goodness of fit: the
Kolmogorov-Smirnov statistic D and the Anderson-Darling statistic A^2 against
the fitted cdf. Their textbook p-values assume parameters known in advance;
with parameters fitted to the same data they are optimistic (too large). The
honest p-value is the parametric bootstrap (``n_boot > 0``): resample n values
from the fitted law, refit, recompute the statistic, and report the fraction of
bootstrap statistics at least as large as the observed one.
"""
from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import ConfigError
from . import data

log = logging.getLogger(__name__)

#: family name -> (scipy distribution, fixed keyword arguments of fit)
FAMILIES = {
    "normal": (stats.norm, {}),
    "lognormal": (stats.lognorm, {"floc": 0.0}),
    "weibull": (stats.weibull_min, {"floc": 0.0}),
    "gamma": (stats.gamma, {"floc": 0.0}),
}
POSITIVE = {"lognormal", "weibull", "gamma"}


@dataclass(frozen=True)
class Fit:
    """A fitted law: ``family``, scipy ``params`` (shape..., loc, scale)."""

    family: str
    params: tuple
    k: int
    loglik: float
    aic: float
    ks_stat: float
    ks_p: float
    ad_stat: float
    ks_p_boot: float = float("nan")
    ad_p_boot: float = float("nan")
    n: int = 0

    @property
    def dist(self):
        return FAMILIES[self.family][0](*self.params)

    def cdf(self, x):
        return self.dist.cdf(x)

    def pdf(self, x):
        return self.dist.pdf(x)

    def ppf(self, q):
        return self.dist.ppf(q)

    def describe(self) -> str:
        names = _param_names(self.family)
        return ", ".join(f"{n}={v:.4g}" for n, v in zip(names, self.params) if n != "loc" or self.family == "normal")


def _param_names(family: str) -> tuple:
    return {"normal": ("loc", "scale"), "lognormal": ("s", "loc", "scale"),
            "weibull": ("c", "loc", "scale"), "gamma": ("a", "loc", "scale")}[family]


def anderson_darling(x, cdf) -> float:
    """A^2 = -n - (1/n) sum_i (2i - 1) [ln F(x_(i)) + ln(1 - F(x_(n+1-i)))]."""
    x = np.sort(np.asarray(x, float))
    n = x.size
    F = np.clip(cdf(x), 1e-300, 1.0 - 1e-16)
    i = np.arange(1, n + 1)
    return float(-n - np.sum((2 * i - 1) * (np.log(F) + np.log1p(-F[::-1]))) / n)


def _fit_params(family: str, x: np.ndarray) -> tuple:
    dist, fixed = FAMILIES[family]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return tuple(float(p) for p in dist.fit(x, **fixed))


def fit_one(x, family: str, n_boot: int = 0, seed=None) -> Fit:
    """Fit one ``family`` to ``x`` (finite values); see the module docstring.

    ``n_boot`` parametric-bootstrap resamples for the KS / AD p-values
    (needs ``seed``: int or numpy Generator).
    """
    if family not in FAMILIES:
        raise ConfigError("family", family, f"one of {sorted(FAMILIES)}")
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size < 3:
        raise ConfigError("samples", x.size, ">= 3 finite values to fit a two-parameter law")
    if np.ptp(x) == 0:
        raise ConfigError("samples", float(x[0]), "values that vary (all samples are equal)")
    if family in POSITIVE and np.any(x <= 0):
        raise ConfigError("samples", float(x.min()), f"> 0 for the {family} family")
    params = _fit_params(family, x)
    dist = FAMILIES[family][0](*params)
    ll = float(np.sum(dist.logpdf(x)))
    k = 2
    ks = stats.kstest(x, dist.cdf)
    ad = anderson_darling(x, dist.cdf)
    ks_pb = ad_pb = float("nan")
    if n_boot > 0:
        rng = np.random.default_rng(seed)
        d_b, a_b = [], []
        for _ in range(int(n_boot)):
            xb = dist.rvs(size=x.size, random_state=rng)
            try:
                pb = _fit_params(family, xb)
            except Exception:  # pragma: no cover - scipy optimiser failure on a resample
                continue
            db = FAMILIES[family][0](*pb)
            d_b.append(stats.kstest(xb, db.cdf).statistic)
            a_b.append(anderson_darling(xb, db.cdf))
        if d_b:
            ks_pb = float((1 + np.sum(np.array(d_b) >= ks.statistic)) / (1 + len(d_b)))
            ad_pb = float((1 + np.sum(np.array(a_b) >= ad)) / (1 + len(a_b)))
    return Fit(family, params, k, ll, 2 * k - 2 * ll, float(ks.statistic), float(ks.pvalue), ad, ks_pb, ad_pb, int(x.size))


def fit_all(x, families=tuple(FAMILIES), n_boot: int = 0, seed=None) -> list[Fit]:
    """Fit every family that applies to ``x``; sorted by AIC (best first).

    Families that do not apply (positive laws on non-positive data) are skipped.
    """
    rng = np.random.default_rng(seed) if n_boot > 0 else None
    xf = np.asarray(x, float)
    xf = xf[np.isfinite(xf)]
    positive = bool(np.all(xf > 0))
    fits = []
    for fam in families:
        if fam in POSITIVE and not positive:
            log.info("skip %s: non-positive values", fam)
            continue
        fits.append(fit_one(xf, fam, n_boot=n_boot, seed=rng))
    return sorted(fits, key=lambda f: f.aic)


def fits_table(fits: list[Fit], **extra) -> pd.DataFrame:
    """Rows of a fit list with AIC rank and delta AIC."""
    if not fits:
        return pd.DataFrame()
    best = min(f.aic for f in fits)
    rows = []
    for rank, f in enumerate(sorted(fits, key=lambda f: f.aic), 1):
        rows.append({**extra, "family": f.family, "params": f.describe(), "n": f.n, "loglik": f.loglik,
                     "aic": f.aic, "delta_aic": f.aic - best, "rank": rank, "ks_stat": f.ks_stat,
                     "ks_p": f.ks_p, "ks_p_boot": f.ks_p_boot, "ad_stat": f.ad_stat, "ad_p_boot": f.ad_p_boot})
    return pd.DataFrame(rows)


def modulus_fits(ds, frequency: float, min_samples: int = 5, n_boot: int = 0, seed=None, pooled: bool = True) -> pd.DataFrame:
    """Fits of |E*| [MPa] at the nearest ``frequency`` [Hz] per parameter set.

    Sets with fewer than ``min_samples`` done samples are skipped (a
    two-parameter law fitted to 3 replicates says nothing about its tail).
    With ``pooled``, adds a row group ``set = "all"`` fitted to every done
    sample (a mixture over sets: read it as the study-wide spread).
    """
    samples = data.modulus_samples(ds, frequency)
    if not samples:
        return pd.DataFrame()
    f = data.nearest_frequency(ds, frequency)
    rng = np.random.default_rng(seed)
    parts = []
    for s, x in samples.items():
        if x.size < max(3, min_samples):
            continue
        parts.append(fits_table(fit_all(x, n_boot=n_boot, seed=rng), frequency=f, set=str(s)))
    if pooled:
        allx = np.concatenate(list(samples.values()))
        if allx.size >= 3:
            parts.append(fits_table(fit_all(allx, n_boot=n_boot, seed=rng), frequency=f, set="all"))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def shape_fits(ds, n_boot: int = 0, seed=None) -> pd.DataFrame:
    """Fits of the generated particles' AI and FI (``particle_AI``, ``particle_FI``)."""
    rng = np.random.default_rng(seed)
    parts = []
    for name in ("particle_AI", "particle_FI"):
        x = data.particle_values(ds, name)
        if x.size >= 3:
            parts.append(fits_table(fit_all(x, n_boot=n_boot, seed=rng), variable=name))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def best_fit(x, families=tuple(FAMILIES)) -> Fit:
    """The AIC-best fit of ``x``."""
    return fit_all(x, families)[0]
