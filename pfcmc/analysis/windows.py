"""How big must a 2D window be: between-window scatter of |E*| against the window size.

From a study whose parameter sets differ by ``deposition.window`` (and box),
with the replicates of a set being independent windows of that size:

* :func:`window_table`: per window size and frequency, the mean |E*|, the
  sample std and the between-window CoV with its 90 % interval (chi-square
  interval of a normal sample's std, divided by the mean), the CoV of the
  mean of all ``n`` windows (CoV / sqrt n), how many windows put the mean
  within +- 5 % at 95 % confidence (``(z CoV / 0.05)^2`` with z = 1.96), and
  the window width at which one window would reach a CoV of 10 % if the
  scatter fell as width^-1/2 (independent side-by-side sub-windows; the
  exponent is an assumption the table itself tests across the widths);
  plus the metrics' means and CoVs;
* :func:`running_means`: per size, the mean of the first n windows and the
  half-width of its 95 % t interval, n = 2 .. all: the mean's convergence.

Units: widths mm, |E*| MPa, CoV %.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import xarray as xr
from scipy import stats

from ..errors import ConfigError
from . import data

#: metrics reported beside |E*|
METRICS = ("AV", "CN", "ACL", "theta_N")


def window_parameter(ds: xr.Dataset) -> str:
    """The coordinate of the varied window: ``deposition_window``, or ``window`` when the study's coordinate
    names are short (no other varied parameter is called window)."""
    for name in ("deposition_window", "window"):
        if name in data.varied_parameters(ds):
            return name
    raise ConfigError("parameters", ", ".join(data.varied_parameters(ds)) or "(none)",
                      "a study that varies deposition.window")


def _sizes(ds: xr.Dataset, parameter: str | None = None) -> np.ndarray:
    """(n_sets, 2) window width and height [mm] of each set."""
    parameter = parameter or window_parameter(ds)
    if parameter not in ds.coords:
        raise ConfigError("parameter", parameter, f"a varied parameter ({', '.join(data.varied_parameters(ds))})")
    vals = []
    for v in np.asarray(ds[parameter].values):
        w = json.loads(v) if isinstance(v, str) else v
        vals.append([float(w[0]), float(w[1])])
    return np.asarray(vals, float)


def _cov_interval(s: float, mean: float, n: int, level: float = 0.90) -> tuple[float, float]:
    """Interval of the CoV [%] from the chi-square interval of a normal sample's std."""
    if n < 2 or not np.isfinite(s) or not mean:
        return np.nan, np.nan
    a = 1.0 - level
    lo = s * np.sqrt((n - 1) / stats.chi2.ppf(1 - a / 2, n - 1))
    hi = s * np.sqrt((n - 1) / stats.chi2.ppf(a / 2, n - 1))
    return 100.0 * lo / mean, 100.0 * hi / mean


def _values(ds: xr.Dataset, name: str, frequency: float | None = None) -> np.ndarray:
    """(n_sets, n_replicates) of a variable over done samples (NaN elsewhere)."""
    mask = np.asarray(data.done_mask(ds).values, bool)
    v = ds[name]
    if frequency is not None:
        v = v.sel(frequency=frequency)
    return np.where(mask, np.asarray(v.transpose("set", "replicate").values, float), np.nan)


def _others(ds: xr.Dataset, parameter: str | None = None) -> dict:
    """The other varied parameters (the box excepted) of each set: {name: values}, e.g. fem_top."""
    parameter = parameter or window_parameter(ds)
    return {p: np.asarray(ds[p].values) for p in data.varied_parameters(ds)
            if p not in (parameter, "deposition_box", "box")}


def window_table(ds: xr.Dataset, parameter: str | None = None, target_cov: float = 10.0,
                 precision: float = 5.0) -> pd.DataFrame:
    """One row per (parameter set, frequency); columns described in the module doc, plus ``set`` and
    the set's other varied parameters."""
    size = _sizes(ds, parameter)
    others = _others(ds, parameter)
    rows = []
    z = stats.norm.ppf(0.975)
    for f in data.frequencies(ds):
        E = _values(ds, "E_abs", float(f))
        for i in range(len(size)):
            e = E[i][np.isfinite(E[i])]
            n = len(e)
            m = float(e.mean()) if n else np.nan
            s = float(e.std(ddof=1)) if n >= 2 else np.nan
            cov = 100.0 * s / m if n >= 2 else np.nan
            lo, hi = _cov_interval(s, m, n)
            row = {"set": i, **{k: v[i] for k, v in others.items()},
                   "width_mm": size[i, 0], "height_mm": size[i, 1], "frequency_Hz": float(f), "n": n,
                   "E_mean_MPa": m, "E_std_MPa": s, "CoV_pct": cov, "CoV_lo90_pct": lo, "CoV_hi90_pct": hi,
                   "CoV_of_mean_pct": cov / np.sqrt(n) if n else np.nan,
                   f"n_for_mean_within_{precision:g}pct": float(np.ceil((z * cov / precision) ** 2)) if n >= 2
                   else np.nan,
                   f"width_for_CoV_{target_cov:g}pct_mm": size[i, 0] * (cov / target_cov) ** 2 if n >= 2 else np.nan}
            for name in METRICS:
                if name in ds.data_vars:
                    v = _values(ds, name)[i]
                    v = v[np.isfinite(v)]
                    row[f"{name}_mean"] = float(v.mean()) if len(v) else np.nan
                    row[f"{name}_CoV_pct"] = 100.0 * float(v.std(ddof=1) / v.mean()) if len(v) >= 2 else np.nan
            rows.append(row)
    return pd.DataFrame(rows).sort_values(["frequency_Hz", "set"], kind="stable").reset_index(drop=True)


def scaling_exponent(table: pd.DataFrame, frequency: float, where: dict | None = None) -> tuple[float, float]:
    """Least-squares slope of log CoV against log width at one frequency and its standard error
    (-0.5 if the scatter falls as for independent sub-windows); ``where``: {column: value} selecting
    the rows of one family (e.g. one top loading)."""
    t = table[(table["frequency_Hz"] == frequency) & np.isfinite(table["CoV_pct"])]
    for k, v in (where or {}).items():
        t = t[t[k] == v]
    if len(t) < 3:
        return np.nan, np.nan
    r = stats.linregress(np.log(t["width_mm"]), np.log(t["CoV_pct"]))
    return float(r.slope), float(r.stderr)


def running_means(ds: xr.Dataset, frequency: float, parameter: str | None = None) -> pd.DataFrame:
    """Per size, the mean of the first n windows (replicate order) and its 95 % t half-width [% of it]."""
    size = _sizes(ds, parameter)
    others = _others(ds, parameter)
    E = _values(ds, "E_abs", data.nearest_frequency(ds, frequency))
    rows = []
    for i in range(len(size)):
        e = E[i][np.isfinite(E[i])]
        for n in range(2, len(e) + 1):
            x = e[:n]
            m, s = float(x.mean()), float(x.std(ddof=1))
            hw = stats.t.ppf(0.975, n - 1) * s / np.sqrt(n)
            rows.append({"set": i, **{k: v[i] for k, v in others.items()}, "width_mm": size[i, 0], "n": n,
                         "mean_MPa": m, "halfwidth95_pct": 100.0 * hw / m})
    return pd.DataFrame(rows)


def write_window_tables(ds: xr.Dataset, stem, title: str = "", notes: str = "", frequency: float = 10.0,
                        parameter: str | None = None):
    """``<stem>.md`` and ``<stem>.csv`` (the full :func:`window_table`); returns both paths."""
    from pathlib import Path

    from ..experiments.paper import markdown_table, study_line

    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    tab = window_table(ds, parameter)
    csv = stem.with_suffix(".csv")
    tab.to_csv(csv, index=False, float_format="%.6g")
    f = data.nearest_frequency(ds, frequency)
    show = tab[tab["frequency_Hz"] == f].copy()
    keep = [c for c in show.columns if c not in ("frequency_Hz", "height_mm")]
    fams = [c for c in _others(ds, parameter)]
    keys = [dict(zip(fams, k if isinstance(k, tuple) else (k,))) for k in
            (tab.groupby(fams).groups if fams else [()])] if fams else [{}]
    slopes = []
    for fr in data.frequencies(ds):
        for where in keys:
            b, se = scaling_exponent(tab, float(fr), where)
            slopes.append({**where, "frequency_Hz": float(fr), "CoV ~ width^b: b": b, "std error": se})
    run = running_means(ds, f, parameter)
    run["case"] = [", ".join([f"{w:g} mm"] + [f"{r[c]}" for c in fams]) for w, (_, r) in
                   zip(run["width_mm"], run.iterrows())]
    conv = run[run["n"].isin([3, 6, 12, 24])].pivot(index="n", columns="case", values="halfwidth95_pct")
    lines = [f"# {title or stem.name}", "", study_line(ds) + ".", ""]
    if notes:
        lines += [notes, ""]
    lines += [f"## Between-window scatter at {f:g} Hz (windows {show['height_mm'].iloc[0]:g} mm tall)", "",
              markdown_table(show[keep], ".3g"), "",
              "CoV: sample std / mean of the windows of one width, with its 90 % interval (normal sample). "
              "CoV_of_mean: of the mean of all n windows. n_for_mean_within_5pct: windows for a mean within "
              "+-5 % at 95 %. width_for_CoV_10pct: the width at which one window would scatter by 10 %, "
              "if the CoV fell as width^-1/2. Metrics: mean and CoV over the same windows.", "",
              "## How the CoV falls with the width (least squares on log CoV vs log width)", "",
              markdown_table(pd.DataFrame(slopes), ".3g"), "",
              f"## Convergence of the mean at {f:g} Hz: 95 % half-width of the mean of the first n windows, "
              "% of that mean", "", markdown_table(conv.reset_index(), ".3g"), "",
              f"Full table (every frequency): `{csv.name}`.", ""]
    md = stem.with_suffix(".md")
    md.write_text("\n".join(lines))
    return md, csv
