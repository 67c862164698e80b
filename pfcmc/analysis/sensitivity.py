"""Sensitivity of an output (|E*|, AV, CN ...) to the study's parameters,
computed from the existing samples (no new runs).

Two given-data estimators:

* first-order variance index by grouping (correlation ratio): for a parameter
  X taking a few discrete values (the study grid),
  S = Var(E[Y | X]) / Var(Y) = SS_between / SS_total; the plain estimate is
  biased upwards by the noise in the group means, so we also report the
  ANOVA epsilon^2 = (SS_between - (g - 1) MS_within) / SS_total (clipped at 0).
  Assumption: a full-factorial grid with replicates, so each parameter's groups
  average over the other parameters' levels equally.
* SALib's delta moment-independent measure and its Sobol' first-order index
  (:func:`SALib.analyze.delta.analyze`), which needs many samples: on small
  studies it returns NaN, and we pass its notes on instead of failing.
"""
from __future__ import annotations

import contextlib
import io
import logging
import warnings

import numpy as np
import pandas as pd

from . import data

log = logging.getLogger(__name__)


def first_order_index(x, y) -> dict:
    """Grouped first-order index of ``y`` on discrete ``x``: S, epsilon^2, groups."""
    x = np.asarray(x)
    y = np.asarray(y, float)
    ok = np.isfinite(y)
    x, y = x[ok], y[ok]
    n = y.size
    levels = np.unique(x)
    g = levels.size
    if n < 2 or g < 2:
        return {"S": np.nan, "epsilon2": np.nan, "groups": int(g), "n": int(n)}
    sst = float(((y - y.mean()) ** 2).sum())
    ssb = float(sum((x == v).sum() * (y[x == v].mean() - y.mean()) ** 2 for v in levels))
    if sst == 0:
        return {"S": np.nan, "epsilon2": np.nan, "groups": int(g), "n": int(n)}
    msw = (sst - ssb) / (n - g) if n > g else np.nan
    eps = max(0.0, (ssb - (g - 1) * msw) / sst) if np.isfinite(msw) else np.nan
    return {"S": ssb / sst, "epsilon2": eps, "groups": int(g), "n": int(n)}


def delta_indices(X, y, names, seed=None, num_resamples: int = 100, conf_level: float = 0.95) -> pd.DataFrame:
    """SALib delta method on given data; NaN rows with a note when it cannot run."""
    try:
        from SALib.analyze import delta
    except ImportError:  # optional dependency
        delta = None

    X = np.asarray(X, float)
    y = np.asarray(y, float)
    ok = np.isfinite(X).all(1) & np.isfinite(y)
    X, y = X[ok], y[ok]
    nan = {"delta": np.nan, "delta_conf": np.nan, "S1_delta": np.nan, "S1_delta_conf": np.nan}
    out = {n: dict(nan, note="") for n in names}
    if delta is None:
        for n in names:
            out[n]["note"] = "delta method skipped: SALib is not installed"
        return pd.DataFrame([{"parameter": n, **v} for n, v in out.items()])
    if X.shape[0] < 10:
        for n in names:
            out[n]["note"] = f"delta method skipped: {X.shape[0]} samples (< 10)"
        return pd.DataFrame([{"parameter": n, **v} for n, v in out.items()])
    bounds = [[float(X[:, j].min()), float(X[:, j].max())] for j in range(X.shape[1])]
    problem = {"num_vars": len(names), "names": list(names), "bounds": bounds}
    buf = io.StringIO()
    seed_int = int(np.random.default_rng(seed).integers(2**31 - 1))
    try:
        # SALib sets warnings.simplefilter("once") and a global formatwarning inside
        # analyze(): record its warnings (into the notes) and restore the formatter
        fmt = warnings.formatwarning
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf), \
                warnings.catch_warnings(record=True):
            r = delta.analyze(problem, X, y, num_resamples=num_resamples, conf_level=conf_level,
                              print_to_console=False, seed=seed_int)
    except Exception as exc:  # SALib raises plain exceptions on small / degenerate data
        warnings.formatwarning = fmt
        log.info("SALib delta failed: %s", exc)
        for n in names:
            out[n]["note"] = f"delta method failed: {exc}"
        return pd.DataFrame([{"parameter": n, **v} for n, v in out.items()])
    warnings.formatwarning = fmt
    dkey = "delta" if "delta" in r else "delta_raw"
    notes = [str(x) for x in r.get("notes", []) if x] if hasattr(r, "get") else []
    for j, n in enumerate(names):
        out[n] = {"delta": float(r[dkey][j]), "delta_conf": float(r[dkey + "_conf"][j]),
                  "S1_delta": float(r["S1"][j]), "S1_delta_conf": float(r["S1_conf"][j]),
                  "note": "; ".join(x for x in notes if f"[{n}]" in x or "[" not in x)[:200]}
    return pd.DataFrame([{"parameter": n, **v} for n, v in out.items()])


def sensitivity_table(ds, outputs=("E_abs", "AV", "CN"), frequency: float | None = 10.0, seed=0,
                      delta: bool = True, num_resamples: int = 10) -> pd.DataFrame:
    """First-order indices (grouped, and with ``delta`` SALib's delta method
    with ``num_resamples`` bootstrap resamples) of each output on each varied
    parameter.

    ``E_abs`` is taken at the study frequency nearest ``frequency`` [Hz].
    Outputs missing from the Dataset are skipped.
    """
    params = data.varied_parameters(ds)
    if not params:
        return pd.DataFrame()
    f = data.nearest_frequency(ds, frequency) if (frequency is not None and data.frequencies(ds).size) else None
    tab = data.sample_table(ds, frequency=f if data.has(ds, "E_abs") else None)
    # the delta method needs numbers; a categorical parameter (a shape kind, a loading) has the grouped index
    numeric = [p for p in params if pd.api.types.is_numeric_dtype(tab[p]) and not pd.api.types.is_bool_dtype(tab[p])]
    categorical = [p for p in params if p not in numeric]
    rows = []
    for out in outputs:
        if out not in tab or not np.isfinite(tab[out].to_numpy(float)).any():
            continue
        y = tab[out].to_numpy(float)
        d = None
        if delta:
            parts = []
            if numeric:
                parts.append(delta_indices(tab[numeric].to_numpy(float), y, numeric, seed=seed,
                                           num_resamples=num_resamples))
            if categorical:
                parts.append(pd.DataFrame([{"parameter": p, "delta": np.nan, "delta_conf": np.nan, "S1_delta": np.nan,
                                            "S1_delta_conf": np.nan,
                                            "note": "categorical: no delta method (it needs numbers); see S"}
                                           for p in categorical]))
            d = pd.concat(parts, ignore_index=True)
        for p in params:
            fo = first_order_index(tab[p].to_numpy(), y)
            row = {"output": out, "frequency": f if out == "E_abs" else np.nan, "parameter": p, **fo}
            if d is not None:
                row.update(d.set_index("parameter").loc[p].to_dict())
            rows.append(row)
    return pd.DataFrame(rows)
