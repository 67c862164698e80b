"""Calibration of the MG shape parameters to target AI / FI distributions.

The paper tuned MG until generated sets reproduced the AI (normal) and FI
(log-normal) pdfs measured on X-ray CT slices; those fitted pdfs exist only in
a figure. Here the targets are inputs (:class:`ShapeTargets`, parametric, or
:class:`EmpiricalTargets`, samples) and :func:`fit_shapes` fits the free
:class:`~pfcmc.aggregates.shapes.ShapeParams` fields.

Method
------
* Common random numbers: one fixed set of uniforms (:func:`pfcmc.aggregates.shapes.draw_uniforms`)
  is reused for every trial parameter vector, so the objective is a smooth
  deterministic function of the parameters (shapes move continuously with
  the beta quantile maps) and Nelder-Mead can work on it.
* Objective: the sum over AI and FI of the 1-Wasserstein distance between the
  generated sample and the target (quantile form: mean |sorted sample -
  target quantile at (i + 1/2)/n|), each divided by the target's standard
  deviation so the two indices weigh alike.
* Parameters are searched in transformed coordinates (log for beta shapes and
  elong; logit-like maps for ranges), so every trial is valid.
* Fit quality is reported on a **fresh, independent** sample (new seed) with
  the Kolmogorov-Smirnov test against the targets (one-sample against a
  parametric target, two-sample against an empirical one): statistic and
  p-value for AI and for FI.

Default targets (:data:`DEFAULT_TARGETS`) are stated assumptions, see there.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import optimize, stats

from ..errors import ConfigError, check
from .shapes import AI_POINTS, FI_DTHETA, ShapeParams, angularity_index, draw_uniforms, form_index, unit_shapes

log = logging.getLogger(__name__)

#: parameters fit_shapes() can free, with their search transform
FREE_PARAMS = ("r_a", "r_b", "f_a", "f_b", "elong", "r_min", "r_max", "angle_jitter")


@dataclass(frozen=True)
class ShapeTargets:
    """Parametric targets: AI ~ Normal(ai_mean, ai_std), FI ~ LogNormal(median fi_median, log-sd fi_sigma).

    All dimensionless (AI and FI are indices, see :mod:`pfcmc.aggregates.shapes`).
    """

    ai_mean: float
    ai_std: float
    fi_median: float
    fi_sigma: float

    def __post_init__(self):
        check(np.isfinite(self.ai_mean) and self.ai_mean > 0, "targets.ai_mean", self.ai_mean, "> 0")
        check(np.isfinite(self.ai_std) and self.ai_std > 0, "targets.ai_std", self.ai_std, "> 0")
        check(np.isfinite(self.fi_median) and self.fi_median > 0, "targets.fi_median", self.fi_median, "> 0")
        check(np.isfinite(self.fi_sigma) and self.fi_sigma > 0, "targets.fi_sigma", self.fi_sigma, "> 0")

    def ai_dist(self):
        return stats.norm(self.ai_mean, self.ai_std)

    def fi_dist(self):
        return stats.lognorm(s=self.fi_sigma, scale=self.fi_median)

    def quantiles(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.ai_dist().ppf(q), self.fi_dist().ppf(q)

    def scales(self) -> tuple[float, float]:
        return float(self.ai_dist().std()), float(self.fi_dist().std())

    def ks(self, AI, FI):
        return stats.kstest(AI, self.ai_dist().cdf), stats.kstest(FI, self.fi_dist().cdf)

    @classmethod
    def fit(cls, AI, FI) -> "ShapeTargets":
        """Maximum-likelihood normal fit of AI and log-normal fit of FI (as the paper did)."""
        AI, FI = np.asarray(AI, float), np.asarray(FI, float)
        check(len(AI) >= 2 and np.all(FI > 0), "samples", len(AI), ">= 2 values, FI > 0")
        lf = np.log(FI)
        return cls(float(AI.mean()), float(AI.std()), float(np.exp(lf.mean())), float(lf.std()))


@dataclass(frozen=True, eq=False)
class EmpiricalTargets:
    """Targets given as samples of AI and FI (e.g. measured on CT slices, or synthetic)."""

    AI: np.ndarray
    FI: np.ndarray

    def __post_init__(self):
        a, f = np.sort(np.asarray(self.AI, float)), np.sort(np.asarray(self.FI, float))
        check(a.size >= 10 and np.all(np.isfinite(a)), "targets.AI", a.size, ">= 10 finite values")
        check(f.size >= 10 and np.all(np.isfinite(f)), "targets.FI", f.size, ">= 10 finite values")
        object.__setattr__(self, "AI", a)
        object.__setattr__(self, "FI", f)

    def quantiles(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.quantile(self.AI, q), np.quantile(self.FI, q)

    def scales(self) -> tuple[float, float]:
        return float(self.AI.std()), float(self.FI.std())

    def ks(self, AI, FI):
        return stats.ks_2samp(AI, self.AI), stats.ks_2samp(FI, self.FI)


#: Default targets (stated assumptions; override them per study). The paper's
#: fitted pdfs are only drawn, so the targets are centred on the example
#: particles it shows. FI: log-normal with median 1.56 (the value shown twice,
#: between the extremes 1.13 and 2.21) and log-sd 0.22, which puts 1.13 and 2.21
#: at about -1.5 and +1.6 sd. AI: the paper's index is on another scale than
#: ours (see :func:`pfcmc.aggregates.shapes.angularity_index`: every convex outline has
#: AI = 2 pi / N = 0.049). Assumption: the paper's least angular example
#: (0.056) is its convex floor, so paper values map onto ours by the factor
#: 0.049 / 0.056 = 0.877; its central example 0.085 becomes a mean of 0.0745,
#: and a spread 0.02 becomes an sd of 0.0175.
_PAPER_TO_OURS = (2 * np.pi / AI_POINTS) / 0.056
DEFAULT_TARGETS = ShapeTargets(ai_mean=0.085 * _PAPER_TO_OURS, ai_std=0.02 * _PAPER_TO_OURS, fi_median=1.56, fi_sigma=0.22)


@dataclass(frozen=True)
class KS:
    """Kolmogorov-Smirnov statistic and p-value."""

    statistic: float
    pvalue: float


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """Fitted shape parameters and fit quality (on an independent check sample).

    ``AI``/``FI`` are the indices of the check sample; ``objective`` the final
    CRN objective value (dimensionless, W1 over target sd, AI + FI).
    """

    params: ShapeParams
    free: tuple
    objective: float
    ks_ai: KS
    ks_fi: KS
    n_evaluations: int
    AI: np.ndarray = field(repr=False)
    FI: np.ndarray = field(repr=False)
    converged: bool = True

    def table(self) -> list[dict]:
        rows = [{"parameter": k, "value": getattr(self.params, k)} for k in self.free]
        rows += [{"parameter": "v_min", "value": self.params.v_min}, {"parameter": "v_max", "value": self.params.v_max}]
        rows += [
            {"parameter": "KS_AI", "value": self.ks_ai.statistic}, {"parameter": "p_AI", "value": self.ks_ai.pvalue},
            {"parameter": "KS_FI", "value": self.ks_fi.statistic}, {"parameter": "p_FI", "value": self.ks_fi.pvalue},
        ]
        return rows


# ---- transforms ----------------------------------------------------------
def _to_x(p: ShapeParams, free) -> np.ndarray:
    out = []
    for k in free:
        v = getattr(p, k)
        if k in ("r_a", "r_b", "f_a", "f_b"):
            out.append(np.log(v))
        elif k == "elong":
            out.append(np.log(max(v, 1e-6)))
        elif k == "r_min":
            out.append(np.log(v / (p.r_max - v)) if p.r_max > v else 0.0)
        elif k == "r_max":
            out.append(np.log(v - p.r_min) if v > p.r_min else np.log(1e-3))
        elif k == "angle_jitter":
            vv = min(max(v, 1e-4), 1 - 1e-4)
            out.append(np.log(vv / (1 - vv)))
    return np.array(out, float)


def _from_x(x: np.ndarray, base: ShapeParams, free) -> ShapeParams:
    kw = {}
    x = np.clip(np.asarray(x, float), -12.0, 12.0)
    vals = dict(zip(free, x))
    for k in ("r_a", "r_b", "f_a", "f_b", "elong"):
        if k in vals:
            kw[k] = float(np.exp(vals[k]))
    r_max = base.r_max
    if "r_max" in vals:
        r_min0 = base.r_min
        r_max = float(r_min0 + np.exp(vals["r_max"]))
        kw["r_max"] = r_max
    if "r_min" in vals:
        s = 1.0 / (1.0 + np.exp(-vals["r_min"]))
        kw["r_min"] = float(max(r_max * s, 1e-6))
    if "angle_jitter" in vals:
        kw["angle_jitter"] = float(1.0 / (1.0 + np.exp(-vals["angle_jitter"])))
    return replace(base, **kw)


def _indices(draws, params, n_points, dtheta):
    shapes = unit_shapes(draws, params, normalise=False)
    return angularity_index(shapes, n_points), form_index(shapes, dtheta)


def objective(params: ShapeParams, draws, targets, n_points: int = AI_POINTS, dtheta: float = FI_DTHETA) -> float:
    """CRN objective: W1(AI)/sd_AI + W1(FI)/sd_FI against the targets (dimensionless)."""
    AI, FI = _indices(draws, params, n_points, dtheta)
    n = len(AI)
    q = (np.arange(n) + 0.5) / n
    qa, qf = targets.quantiles(q)
    sa, sf = targets.scales()
    return float(np.mean(np.abs(np.sort(AI) - qa)) / sa + np.mean(np.abs(np.sort(FI) - qf)) / sf)


def fit_shapes(
    targets=DEFAULT_TARGETS,
    base: ShapeParams = ShapeParams(),
    free: tuple = ("r_a", "r_b", "f_a", "f_b"),
    n: int = 1000,
    n_check: int = 1000,
    seed=0,
    max_evaluations: int = 300,
    n_points: int = AI_POINTS,
    dtheta: float = FI_DTHETA,
    v_ranges=None,
) -> CalibrationResult:
    """Fit the ``free`` shape parameters so generated AI and FI match ``targets``.

    Parameters
    ----------
    targets : ShapeTargets | EmpiricalTargets
    base : ShapeParams
        Start point and the values of the parameters that are not free.
    free : tuple of str
        Subset of :data:`FREE_PARAMS`.
    n : int
        Shapes in the fixed CRN sample of the objective.
    n_check : int
        Shapes in the independent sample used for the KS report.
    seed : int | SeedSequence
        CRN sample from child 0 of the seed, check sample from child 1.
    max_evaluations : int
        Nelder-Mead budget (objective evaluations), per vertex range.
    v_ranges : sequence of (v_min, v_max) or None
        Optional integer vertex-count ranges to try (an outer search: the
        continuous parameters are fitted for each range on the same CRN
        uniforms and the range with the smallest objective wins).
    """
    check(isinstance(base, ShapeParams) and base.kind == "polygon", "base.kind", getattr(base, "kind", base),
          "'polygon' (disks have no free shape)")
    check(len(free) >= 1 and all(k in FREE_PARAMS for k in free) and len(set(free)) == len(free),
          "free", free, f"distinct names from {FREE_PARAMS}")
    check(int(n) == n and n >= 50, "n", n, "an integer >= 50")
    check(int(n_check) == n_check and n_check >= 50, "n_check", n_check, "an integer >= 50")
    if not hasattr(targets, "quantiles"):
        raise ConfigError("targets", type(targets).__name__, "ShapeTargets or EmpiricalTargets")
    ranges = [(base.v_min, base.v_max)] if v_ranges is None else [tuple(int(x) for x in r) for r in v_ranges]
    check(len(ranges) >= 1 and all(3 <= a <= b for a, b in ranges), "v_ranges", v_ranges,
          "(v_min, v_max) pairs with 3 <= v_min <= v_max")
    width = max(b for _, b in ranges)
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    s_fit, s_check = ss.spawn(2)
    draws = draw_uniforms(np.random.default_rng(s_fit), int(n), width)
    nev = [0]
    best, best_fun, converged = None, np.inf, False
    for v_min, v_max in ranges:
        b0 = replace(base, v_min=v_min, v_max=v_max)

        def f(x, b0=b0):
            nev[0] += 1
            return objective(_from_x(x, b0, free), draws, targets, n_points, dtheta)

        x0 = _to_x(b0, free)
        simplex = np.vstack([x0] + [x0 + 0.5 * np.eye(len(x0))[i] for i in range(len(x0))])
        res = optimize.minimize(f, x0, method="Nelder-Mead",
                                options={"maxfev": int(max_evaluations), "xatol": 1e-3, "fatol": 1e-4,
                                         "initial_simplex": simplex})
        log.debug("v in [%d, %d]: objective %.4f", v_min, v_max, res.fun)
        if res.fun < best_fun:
            best, best_fun, converged = _from_x(res.x, b0, free), float(res.fun), bool(res.success)
    cd = draw_uniforms(np.random.default_rng(s_check), int(n_check), best.v_max)
    AI, FI = _indices(cd, best, n_points, dtheta)
    ka, kf = targets.ks(AI, FI)
    log.info("calibrated %s in %d evaluations: objective %.4f, KS AI %.3f (p %.3g), FI %.3f (p %.3g)",
             free, nev[0], best_fun, ka.statistic, ka.pvalue, kf.statistic, kf.pvalue)
    return CalibrationResult(
        params=best, free=tuple(free), objective=best_fun,
        ks_ai=KS(float(ka.statistic), float(ka.pvalue)), ks_fi=KS(float(kf.statistic), float(kf.pvalue)),
        n_evaluations=nev[0], AI=AI, FI=FI, converged=converged,
    )
