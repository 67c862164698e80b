"""Linear regressions of |E*| on microstructure metrics (paper's Figure 11).

Ordinary least squares with normal-theory intervals: slope and intercept
standard errors from :func:`scipy.stats.linregress`, two-sided intervals with
Student-t quantiles on n - 2 degrees of freedom, p-value of the slope against
zero. Assumption: residuals independent with constant variance; samples of
one set share an aggregate set across sets (common random numbers), which
correlates residuals across sets only through the shared stones - the
intervals are then approximate, as in the paper's fits.
"""
from __future__ import annotations

import logging
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import ConfigError
from . import data

log = logging.getLogger(__name__)

#: the paper's relations: |E*| against AV, CN, ACL, theta_N; CN against AV
DEFAULT_PREDICTORS = ("AV", "CN", "ACL", "theta_N")


@dataclass(frozen=True)
class LinearFit:
    """y = intercept + slope * x (units: y per x unit for the slope)."""

    slope: float
    intercept: float
    slope_lo: float
    slope_hi: float
    intercept_lo: float
    intercept_hi: float
    slope_se: float
    intercept_se: float
    r2: float
    p_value: float
    n: int
    conf: float
    resid_sd: float = float("nan")  # residual standard deviation s, y units
    x_mean: float = float("nan")
    sxx: float = float("nan")  # sum of squared x deviations

    def predict(self, x) -> np.ndarray:
        return self.intercept + self.slope * np.asarray(x, float)

    def band(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``conf`` interval of the mean response at ``x``:
        yhat -+ t s sqrt(1/n + (x - xbar)^2 / Sxx)."""
        x = np.asarray(x, float)
        t = stats.t.ppf(0.5 + self.conf / 2.0, self.n - 2)
        h = t * self.resid_sd * np.sqrt(1.0 / self.n + (x - self.x_mean) ** 2 / self.sxx)
        y = self.predict(x)
        return y - h, y + h


def _check_conf(conf: float) -> float:
    if not (0.0 < conf < 1.0):
        raise ConfigError("conf", conf, "0 < conf < 1")
    return float(conf)


def linear_fit(x, y, conf: float = 0.95) -> LinearFit:
    """OLS fit of ``y`` on ``x`` (finite pairs only) with ``conf`` intervals.

    Needs at least 3 finite pairs and a non-constant ``x``.
    """
    conf = _check_conf(conf)
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    n = x.size
    if n < 3:
        raise ConfigError("samples", n, ">= 3 finite (x, y) pairs for a fit with an interval")
    if np.ptp(x) == 0:
        raise ConfigError("x", float(x[0]), "a predictor that varies across samples")
    r = stats.linregress(x, y)
    t = stats.t.ppf(0.5 + conf / 2.0, n - 2)
    return LinearFit(
        slope=float(r.slope), intercept=float(r.intercept),
        slope_lo=float(r.slope - t * r.stderr), slope_hi=float(r.slope + t * r.stderr),
        intercept_lo=float(r.intercept - t * r.intercept_stderr),
        intercept_hi=float(r.intercept + t * r.intercept_stderr),
        slope_se=float(r.stderr), intercept_se=float(r.intercept_stderr),
        r2=float(r.rvalue ** 2), p_value=float(r.pvalue), n=int(n), conf=conf,
        resid_sd=float(np.sqrt(np.sum((y - r.intercept - r.slope * x) ** 2) / (n - 2))),
        x_mean=float(x.mean()), sxx=float(np.sum((x - x.mean()) ** 2)),
    )


@dataclass(frozen=True)
class MultiFit:
    """y = coef[0] + sum_k coef[k] x_k; ``names[0] == "intercept"``."""

    names: tuple
    coef: np.ndarray
    se: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    p_value: np.ndarray
    r2: float
    r2_adj: float
    n: int
    conf: float

    def table(self) -> pd.DataFrame:
        return pd.DataFrame(
            {"term": self.names, "coef": self.coef, "se": self.se, "lo": self.lo, "hi": self.hi, "p_value": self.p_value}
        )


def multivariate_fit(X, y, names=None, conf: float = 0.95) -> MultiFit:
    """OLS of ``y`` on the columns of ``X`` plus an intercept (numpy lstsq).

    Standard errors from sigma^2 (X'X)^-1 with sigma^2 = RSS / (n - p);
    intervals with t quantiles on n - p degrees of freedom. Rows with any
    non-finite value are dropped.
    """
    conf = _check_conf(conf)
    X = np.atleast_2d(np.asarray(X, float))
    if X.shape[0] != np.asarray(y).shape[0]:
        X = X.T
    y = np.asarray(y, float)
    k = X.shape[1]
    names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(k))
    if len(names) != k:
        raise ConfigError("names", names, f"{k} names, one per column")
    ok = np.isfinite(X).all(1) & np.isfinite(y)
    X, y = X[ok], y[ok]
    n, p = X.shape[0], k + 1
    if n <= p:
        raise ConfigError("samples", n, f"> {p} finite rows for {k} predictors and an intercept")
    A = np.column_stack([np.ones(n), X])
    coef, _, rank, _ = np.linalg.lstsq(A, y, rcond=None)
    if rank < p:
        raise ConfigError("predictors", names, "linearly independent columns (the design is rank deficient)")
    res = y - A @ coef
    dof = n - p
    s2 = float(res @ res) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    se = np.sqrt(np.diag(cov))
    t = stats.t.ppf(0.5 + conf / 2.0, dof)
    with np.errstate(divide="ignore", invalid="ignore"):
        pv = 2.0 * stats.t.sf(np.abs(coef / se), dof)
    tss = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float(res @ res) / tss if tss > 0 else float("nan")
    r2_adj = 1.0 - (1.0 - r2) * (n - 1) / dof
    return MultiFit(("intercept",) + names, coef, se, coef - t * se, coef + t * se, pv, r2, r2_adj, n, conf)


def regression_table(ds, predictors=DEFAULT_PREDICTORS, response: str = "E_abs", conf: float = 0.95) -> pd.DataFrame:
    """Univariate fits per frequency of ``response`` on each predictor.

    Rows: frequency [Hz] (NaN for a frequency-free response such as CN),
    response, predictor, slope, slope_lo, slope_hi, intercept (+ interval), r2,
    p_value, n, and the units of slope (``"<y units>/<x units>"``).
    A predictor missing from the Dataset (or without variation) is skipped
    with a log message.
    """
    rows = []
    freqs = data.frequencies(ds) if response in ("E_abs", "phase_angle") else [None]
    if response in ("E_abs", "phase_angle") and not data.has(ds, response):
        return pd.DataFrame()
    for f in freqs:
        tab = data.sample_table(ds, frequency=f)
        for p in predictors:
            if p not in tab or response not in tab or p == response:
                continue
            try:
                fit = linear_fit(tab[p], tab[response], conf)
            except ConfigError as exc:
                log.info("skip %s ~ %s at f=%s: %s", response, p, f, exc)
                continue
            row = {"frequency": np.nan if f is None else float(f), "response": response, "predictor": p}
            row.update(asdict(fit))
            row["slope_units"] = f"{data.units(ds, response)}/{data.units(ds, p)}"
            rows.append(row)
    return pd.DataFrame(rows)


def paper_regressions(ds, conf: float = 0.95) -> pd.DataFrame:
    """|E*| against AV, CN, ACL, theta_N per frequency, and CN against AV."""
    parts = [regression_table(ds, DEFAULT_PREDICTORS, "E_abs", conf), regression_table(ds, ("AV",), "CN", conf)]
    parts = [p for p in parts if len(p)]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def multivariate_table(ds, predictors=DEFAULT_PREDICTORS, conf: float = 0.95) -> pd.DataFrame:
    """Multivariate fit of |E*| on all available ``predictors``, per frequency."""
    if not data.has(ds, "E_abs"):
        return pd.DataFrame()
    out = []
    for f in data.frequencies(ds):
        tab = data.sample_table(ds, frequency=f)
        use = [p for p in predictors if p in tab and np.nanstd(tab[p].to_numpy(float)) > 0]
        if not use:
            continue
        try:
            mf = multivariate_fit(tab[use].to_numpy(float), tab["E_abs"].to_numpy(float), use, conf)
        except ConfigError as exc:
            log.info("skip multivariate fit at f=%s: %s", f, exc)
            continue
        t = mf.table()
        t.insert(0, "frequency", float(f))
        t["r2"] = mf.r2
        t["r2_adj"] = mf.r2_adj
        t["n"] = mf.n
        out.append(t)
    return pd.concat(out, ignore_index=True) if out else pd.DataFrame()
