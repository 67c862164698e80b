"""Calibration of the deposition knobs (Phi, DH) to laboratory |E*|.

1. Agreement ranking (the paper's procedure): for every parameter set, the
   mean simulated |E*| over its done replicates at each study frequency inside
   the laboratory range, its standardised distance z_f = (mean_f - lab_f) /
   std_f, and whether it falls inside lab mean +- std at every frequency. Sets
   are ranked by (inside at every frequency, then mean z_f^2).
2. Response surface: per frequency, a quadratic polynomial in the varied
   parameters (linear, square and pairwise cross terms; a square term only
   for a parameter with >= 3 levels), fitted by least squares to every done
   sample. Parameters are scaled to [-1, 1] over the design range.
   Assumption: |E*| varies smoothly with Phi and DH over the tested range
   (the paper's 4 x 3 grid cannot support more than a quadratic).
3. Best pair: the minimiser of the surrogate misfit
   M(p) = mean_f ((E_f(p) - lab_f) / std_f)^2 inside the design box (no
   extrapolation). Uncertainty: bootstrap over replicates - whole replicate
   indices are resampled with replacement and shared by every set, because
   replicate r uses the same aggregate set in every parameter set (common
   random numbers); refit and relocate per resample. With R replicates there
   are only C(2R-1, R) distinct resamples: with the paper's 3 the interval is
   coarse.
"""
from __future__ import annotations

import itertools
import logging
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..errors import ConfigError
from . import data
from .lab import LabTable, paper_lab

log = logging.getLogger(__name__)


def _lab_frequencies(ds, lab: LabTable) -> np.ndarray:
    fr = data.frequencies(ds)
    lo, hi = min(lab.frequency), max(lab.frequency)
    use = fr[(fr >= lo * (1 - 1e-9)) & (fr <= hi * (1 + 1e-9))]
    if use.size == 0:
        raise ConfigError("frequency", fr.tolist(), f"study frequencies inside the laboratory range [{lo}, {hi}] Hz")
    return use


def _modulus_array(ds) -> np.ndarray:
    """(set, replicate, frequency) |E*| with non-done samples as NaN."""
    e = ds["E_abs"].transpose("set", "replicate", "frequency").where(data.done_mask(ds))
    return np.asarray(e.values, float)


def agreement_table(ds, lab: LabTable | None = None, primary: float = 10.0) -> pd.DataFrame:
    """Rank parameter sets by agreement with ``lab`` (see module docstring).

    Columns: set, varied parameters, n, per frequency ``E_<f>Hz`` (mean, MPa),
    ``sd_<f>Hz``, ``z_<f>Hz``, ``inside_<f>Hz`` (set mean inside lab mean +-
    std), ``frac_inside_<f>Hz`` (share of the set's microstructures inside
    the band individually); ``inside_primary`` (at the
    study frequency nearest ``primary`` Hz, the paper's first screen at 10 Hz),
    ``inside_all``, ``max_abs_z``, ``misfit`` (mean z^2), ``rank`` (1 = best).
    """
    lab = paper_lab() if lab is None else lab
    if not data.has(ds, "E_abs"):
        raise ConfigError("E_abs", None, "a study with FEM results (|E*|) to calibrate against")
    fr_all = data.frequencies(ds)
    use = _lab_frequencies(ds, lab)
    E = _modulus_array(ds)
    tab = data.set_table(ds)
    m_lab, s_lab = lab.mean_at(use), lab.std_at(use)
    z_all = []
    pf = data.nearest_frequency(ds, primary)
    with np.errstate(invalid="ignore"):
        for j, f in enumerate(use):
            fi = int(np.flatnonzero(fr_all == f)[0])
            x = E[:, :, fi]
            with warnings.catch_warnings():  # sets without a done sample: NaN, ranked last
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(x, axis=1)
                tab[f"sd_{f:g}Hz"] = np.nanstd(x, axis=1, ddof=1) if x.shape[1] > 1 else np.nan
            tab[f"E_{f:g}Hz"] = mean
            z = (mean - m_lab[j]) / s_lab[j]
            tab[f"z_{f:g}Hz"] = z
            tab[f"inside_{f:g}Hz"] = np.abs(z) <= 1.0
            # share of the set's microstructures that are individually inside the band
            n_ok = np.isfinite(x).sum(axis=1)
            tab[f"frac_inside_{f:g}Hz"] = np.where(
                n_ok > 0, (np.abs(x - m_lab[j]) <= s_lab[j]).sum(axis=1) / np.maximum(n_ok, 1), np.nan)
            z_all.append(z)
    tab["n"] = np.isfinite(E).all(axis=2).sum(axis=1)
    Z = np.column_stack(z_all)
    tab["inside_primary"] = tab[f"inside_{pf:g}Hz"] if f"inside_{pf:g}Hz" in tab else False
    tab["inside_all"] = np.all(np.abs(Z) <= 1.0, axis=1)
    tab["max_abs_z"] = np.max(np.abs(Z), axis=1)
    tab["misfit"] = np.mean(Z ** 2, axis=1)
    tab = tab.sort_values(["inside_all", "misfit"], ascending=[False, True], na_position="last")
    tab["rank"] = np.arange(1, len(tab) + 1)
    return tab.reset_index(drop=True)


@dataclass(frozen=True)
class Surface:
    """Quadratic response surface y(p) over scaled parameters (one frequency)."""

    parameters: tuple
    lo: np.ndarray
    hi: np.ndarray
    terms: tuple  # tuples of parameter indices: () intercept, (i,), (i, i), (i, j)
    coef: np.ndarray
    r2: float

    def design(self, P) -> np.ndarray:
        U = _scale(np.atleast_2d(np.asarray(P, float)), self.lo, self.hi)
        return np.column_stack([np.prod(U[:, list(t)], axis=1) if t else np.ones(len(U)) for t in self.terms])

    def __call__(self, P) -> np.ndarray:
        return self.design(P) @ self.coef


def _scale(P, lo, hi):
    span = np.where(hi > lo, hi - lo, 1.0)
    return 2.0 * (P - lo) / span - 1.0


def _terms(P: np.ndarray) -> tuple:
    k = P.shape[1]
    levels = [np.unique(P[:, i]).size for i in range(k)]
    terms = [()]
    terms += [(i,) for i in range(k) if levels[i] >= 2]
    terms += [(i, i) for i in range(k) if levels[i] >= 3]
    terms += [(i, j) for i, j in itertools.combinations(range(k), 2) if levels[i] >= 2 and levels[j] >= 2]
    return tuple(terms)


def fit_surface(P, y, parameters, lo=None, hi=None) -> Surface:
    """Least-squares quadratic surface of y over parameter rows ``P`` (finite y only)."""
    P = np.atleast_2d(np.asarray(P, float))
    y = np.asarray(y, float)
    ok = np.isfinite(y) & np.isfinite(P).all(1)
    P, y = P[ok], y[ok]
    lo = P.min(0) if lo is None else np.asarray(lo, float)
    hi = P.max(0) if hi is None else np.asarray(hi, float)
    terms = _terms(P)
    n_points = np.unique(P, axis=0).shape[0]
    if n_points < len(terms):
        raise ConfigError("parameter sets", n_points, f">= {len(terms)} distinct sets for a {len(terms)}-term surface")
    s = Surface(tuple(parameters), lo, hi, terms, np.zeros(len(terms)), np.nan)
    A = s.design(P)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    res = y - A @ coef
    tss = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float(res @ res) / tss if tss > 0 else np.nan
    return Surface(s.parameters, lo, hi, terms, coef, r2)


@dataclass(frozen=True)
class Calibration:
    """Best parameter pair from the surrogate, with bootstrap uncertainty.

    ``best`` / ``lo`` / ``hi`` / ``sd``: dicts parameter -> value (units of the
    parameter); ``boot``: (n_boot, k) bootstrap minimisers; ``surfaces``: one
    :class:`Surface` per frequency in ``frequency`` [Hz].
    """

    parameters: tuple
    best: dict
    lo: dict
    hi: dict
    sd: dict
    misfit: float
    predicted: dict  # frequency -> |E*| at best [MPa]
    inside_all: bool
    frequency: np.ndarray
    surfaces: tuple
    lab_mean: np.ndarray
    lab_std: np.ndarray
    boot: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    conf: float = 0.9
    on_boundary: tuple = ()  # parameters whose best value lies on the design range's edge


    def misfit_at(self, P) -> np.ndarray:
        return _misfit(self.surfaces, P, self.lab_mean, self.lab_std)

    def table(self) -> pd.DataFrame:
        return pd.DataFrame({"parameter": list(self.parameters),
                             "best": [self.best[p] for p in self.parameters],
                             "lo": [self.lo[p] for p in self.parameters],
                             "hi": [self.hi[p] for p in self.parameters],
                             "sd": [self.sd[p] for p in self.parameters]})


def _misfit(surfaces, P, m, s) -> np.ndarray:
    P = np.atleast_2d(P)
    Z = np.column_stack([(surf(P) - m[j]) / s[j] for j, surf in enumerate(surfaces)])
    return np.mean(Z ** 2, axis=1)


def _minimise(surfaces, lo, hi, m, s, n_grid: int = 21, levels: int = 4) -> np.ndarray:
    """Grid minimisation with zoom: ``levels`` passes of an ``n_grid``^k grid,
    each centred on the previous best and shrunk to 4 grid spacings, clipped to
    the design box (vectorised; the surrogate is cheap and may have several
    local minima, so a global grid beats a gradient start)."""
    k = lo.size
    a, b = lo.astype(float).copy(), hi.astype(float).copy()
    best = None
    for _ in range(levels):
        axes = [np.linspace(a[i], b[i], n_grid) if b[i] > a[i] else np.array([a[i]]) for i in range(k)]
        G = np.array(list(itertools.product(*axes)))
        M = _misfit(surfaces, G, m, s)
        best = G[int(np.argmin(M))]
        half = 2.0 * (b - a) / max(n_grid - 1, 1)
        a, b = np.maximum(lo, best - half), np.minimum(hi, best + half)
    return best


def _surfaces(P, E, use_idx, params, lo, hi):
    S, R, _ = E.shape
    Prep = np.repeat(P, R, axis=0)
    surfs = tuple(fit_surface(Prep, E[:, :, fi].reshape(-1), params, lo, hi) for fi in use_idx)
    for surf in surfs:
        missing = [p for i, p in enumerate(params) if (i,) not in surf.terms]
        if missing:
            raise ConfigError("parameter sets", missing, ">= 2 values with done samples for every calibrated parameter")
    return surfs


def calibrate(ds, lab: LabTable | None = None, parameters=None, n_boot: int = 200, seed=0, conf: float = 0.9) -> Calibration:
    """Locate the best parameter pair on the response surface (module docstring).

    ``parameters``: varied parameters to calibrate (default: every numeric
    set coordinate with more than one value, e.g. ``("friction",
    "drop_height")``). ``n_boot`` replicate-bootstrap
    resamples; ``conf`` level of the percentile interval.
    """
    lab = paper_lab() if lab is None else lab
    if not data.has(ds, "E_abs"):
        raise ConfigError("E_abs", None, "a study with FEM results (|E*|) to calibrate against")
    if not (0 < conf < 1):
        raise ConfigError("conf", conf, "0 < conf < 1")
    params = tuple(parameters) if parameters is not None else tuple(
        p for p in data.varied_parameters(ds)
        if ds[p].dtype.kind in "fiu" and np.unique(np.asarray(ds[p].values)).size > 1)
    if not params:
        raise ConfigError("parameters", params, "at least one parameter varied over sets")
    P = np.column_stack([np.asarray(ds[p].values, float) for p in params])
    lo, hi = P.min(0), P.max(0)
    use = _lab_frequencies(ds, lab)
    fr_all = data.frequencies(ds)
    use_idx = [int(np.flatnonzero(fr_all == f)[0]) for f in use]
    m, s = lab.mean_at(use), lab.std_at(use)
    E = _modulus_array(ds)
    surfs = _surfaces(P, E, use_idx, params, lo, hi)
    best = _minimise(surfs, lo, hi, m, s)
    R = E.shape[1]
    rng = np.random.default_rng(seed)
    boots = []
    for _ in range(int(n_boot)):
        idx = rng.integers(0, R, R)
        try:
            sb = _surfaces(P, E[:, idx, :], use_idx, params, lo, hi)
        except ConfigError:
            continue
        boots.append(_minimise(sb, lo, hi, m, s))
    boot = np.array(boots).reshape(-1, len(params))
    a = (1 - conf) / 2
    if len(boot):
        q_lo, q_hi, sd = np.quantile(boot, a, axis=0), np.quantile(boot, 1 - a, axis=0), boot.std(0, ddof=1) if len(boot) > 1 else np.full(len(params), np.nan)
    else:
        q_lo = q_hi = sd = np.full(len(params), np.nan)
    pred = {float(f): float(surf(best[None, :])[0]) for f, surf in zip(use, surfs)}
    inside = all(abs(pred[float(f)] - m[j]) <= s[j] for j, f in enumerate(use))
    return Calibration(
        parameters=params, best=dict(zip(params, map(float, best))), lo=dict(zip(params, map(float, q_lo))),
        hi=dict(zip(params, map(float, q_hi))), sd=dict(zip(params, map(float, sd))),
        misfit=float(_misfit(surfs, best[None, :], m, s)[0]), predicted=pred, inside_all=bool(inside),
        frequency=use, surfaces=surfs, lab_mean=m, lab_std=s, boot=boot, conf=conf,
        on_boundary=tuple(p for p, b, a, z in zip(params, best, lo, hi) if np.isclose(b, a) or np.isclose(b, z)),
    )
