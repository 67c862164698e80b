"""The paper's calibration / validation tables from a study Dataset.

The paper ("Calibration in the paper") ran 36 microstructures (3
aggregate sets x Phi x DH) at 10 Hz, kept the (Phi, DH) whose |E*| fell inside
the laboratory mean +- std, confirmed them at 4 and 16 Hz, and related |E*|
to AV, CN, ACL and theta_N by linear fits. From a study Dataset (layout of
:mod:`pfcmc.analysis.data`) this module builds:

* :func:`set_summary`: per parameter set, |E*| mean, sample std (ddof 1) and
  count of done microstructures at every frequency, and the mean and std of
  the metrics (AV, CN, ACL, ...) over the same microstructures;
* :func:`pair_table`: the summary plus the laboratory comparison of
  :func:`pfcmc.analysis.calibration.agreement_table` (z, inside the band at
  each frequency, share of single microstructures inside);
* :func:`matches`: per frequency, the sets whose mean lies inside the band
  (``kind = "inside"``) or, when none does, the set closest to the
  laboratory mean (smallest |z|, ``kind = "closest"``);
* :func:`matching_metrics`: AV / CN / ACL of the microstructures of those sets;
* :func:`regressions`: |E*| against each metric per frequency
  (:func:`pfcmc.analysis.regression.regression_table`);
* :func:`write_band_tables` / :func:`write_set_tables`: Markdown and CSV.

Assumption (band test): a set matches at a frequency when its replicate mean
lies in [lab mean - lab std, lab mean + lab std] (the paper's rule, applied to
the set mean; the paper had one microstructure per aggregate set and pair).
Only samples with status "done" count (pfcmc.analysis.data).
"""
from __future__ import annotations

import logging
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import ConfigError
from ..report import markdown_table, study_line
from ..analysis import data
from ..analysis.calibration import agreement_table
from ..analysis.lab import LabTable, paper_lab
from ..analysis.regression import regression_table

log = logging.getLogger(__name__)

#: metrics the paper relates |E*| to (theta_N only in the regressions)
METRICS = ("AV", "CN", "ACL")
PREDICTORS = ("AV", "CN", "ACL", "theta_N")


def _fmt_f(f: float) -> str:
    return f"{float(f):g}Hz"


def _nanstats(x: np.ndarray, axis: int):
    """(mean, sample std ddof 1 (NaN below 2 values), count of finite values)."""
    n = np.isfinite(x).sum(axis=axis)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(x, axis=axis)
        std = np.nanstd(x, axis=axis, ddof=1)
    return mean, np.where(n >= 2, std, np.nan), n


def set_summary(ds: xr.Dataset, metrics=METRICS) -> pd.DataFrame:
    """One row per parameter set: varied parameters, ``n_done``, per frequency
    ``E_mean_<f>Hz`` / ``E_std_<f>Hz`` [MPa] / ``E_n_<f>Hz``, and per metric
    ``<m>_mean`` / ``<m>_std`` (its units) over the set's done samples."""
    tab = data.set_table(ds)
    mask = np.asarray(data.done_mask(ds).values, bool)
    tab["n_done"] = mask.sum(axis=1)
    if data.has(ds, "E_abs"):
        E = np.asarray(ds["E_abs"].transpose("set", "replicate", "frequency").values, float)
        E = np.where(mask[:, :, None], E, np.nan)
        for j, f in enumerate(data.frequencies(ds)):
            m, s, n = _nanstats(E[:, :, j], axis=1)
            tab[f"E_mean_{_fmt_f(f)}"], tab[f"E_std_{_fmt_f(f)}"], tab[f"E_n_{_fmt_f(f)}"] = m, s, n
    for name in metrics:
        if name not in ds.data_vars:
            log.info("metric %s not in the dataset: skipped", name)
            continue
        v = np.where(mask, np.asarray(ds[name].transpose("set", "replicate").values, float), np.nan)
        m, s, _ = _nanstats(v, axis=1)
        tab[f"{name}_mean"], tab[f"{name}_std"] = m, s
    return tab


def pair_table(ds: xr.Dataset, lab: LabTable | None = None, metrics=METRICS) -> pd.DataFrame:
    """:func:`set_summary` plus, at every study frequency inside the laboratory
    range, ``lab_mean_<f>Hz``, ``lab_std_<f>Hz``, ``z_<f>Hz`` = (mean - lab) / lab
    std, ``inside_<f>Hz`` (|z| <= 1) and ``frac_inside_<f>Hz`` (share of the
    set's microstructures individually inside), in set order."""
    lab = paper_lab() if lab is None else lab
    tab = set_summary(ds, metrics)
    ag = agreement_table(ds, lab)
    freqs = [f for f in data.frequencies(ds) if f"z_{f:g}Hz" in ag]
    keep = ["set"] + [c for f in freqs for c in (f"z_{f:g}Hz", f"inside_{f:g}Hz", f"frac_inside_{f:g}Hz")]
    ag = ag[keep]
    for f in freqs:
        tab[f"lab_mean_{_fmt_f(f)}"] = float(lab.mean_at(f))
        tab[f"lab_std_{_fmt_f(f)}"] = float(lab.std_at(f))
    out = tab.merge(ag, on="set", how="left", validate="one_to_one")
    for f in freqs:
        out[f"inside_{f:g}Hz"] = out[f"inside_{f:g}Hz"].astype(bool)
    return out


def band_frequencies(pairs: pd.DataFrame) -> list[float]:
    """Frequencies [Hz] that :func:`pair_table` compared with the laboratory."""
    return sorted(float(c[2:-2]) for c in pairs.columns if c.startswith("z_") and c.endswith("Hz"))


def matches(pairs: pd.DataFrame, parameters=None) -> pd.DataFrame:
    """Per band frequency, the sets inside the laboratory band or, if none is,
    the one closest to the laboratory mean. Columns: frequency [Hz], kind
    ("inside" / "closest"), set, the parameters, E_mean, E_std, n, z."""
    params = list(parameters) if parameters is not None else [
        c for c in pairs.columns if c not in ("set", "n_done") and not any(
            c.startswith(p) for p in ("E_", "lab_", "z_", "inside_", "frac_inside_"))
        and not c.endswith(("_mean", "_std"))]
    rows = []
    for f in band_frequencies(pairs):
        z = pairs[f"z_{f:g}Hz"].to_numpy(float)
        inside = pairs[f"inside_{f:g}Hz"].to_numpy(bool) & np.isfinite(z)
        if inside.any():
            idx, kind = np.flatnonzero(inside), "inside"
            idx = idx[np.argsort(np.abs(z[idx]), kind="stable")]
        elif np.isfinite(z).any():
            idx, kind = np.array([int(np.nanargmin(np.abs(z)))]), "closest"
        else:
            continue
        for i in idx:
            r = pairs.iloc[int(i)]
            rows.append({"frequency": f, "kind": kind, "set": int(r["set"]), **{p: r[p] for p in params},
                         "E_mean": float(r[f"E_mean_{f:g}Hz"]), "E_std": float(r[f"E_std_{f:g}Hz"]),
                         "n": int(r[f"E_n_{f:g}Hz"]), "lab_mean": float(r[f"lab_mean_{f:g}Hz"]),
                         "lab_std": float(r[f"lab_std_{f:g}Hz"]), "z": float(r[f"z_{f:g}Hz"])})
    return pd.DataFrame(rows)


def matching_metrics(ds: xr.Dataset, match: pd.DataFrame, metrics=METRICS) -> pd.DataFrame:
    """Per frequency of ``match``: the metrics of the microstructures of the
    matched (or closest) sets, pooled: ``n`` microstructures, ``<m>_mean`` and
    ``<m>_std`` (ddof 1) for each metric, with the sets listed."""
    if match.empty:
        return pd.DataFrame()
    tab = data.sample_table(ds)
    rows = []
    for f, grp in match.groupby("frequency", sort=True):
        sets = sorted(int(s) for s in grp["set"])
        sel = tab[tab["set"].isin(sets)]
        row = {"frequency": float(f), "kind": grp["kind"].iloc[0], "sets": " ".join(map(str, sets)), "n": len(sel)}
        for m in metrics:
            if m in sel:
                v = sel[m].to_numpy(float)
                row[f"{m}_mean"] = float(np.nanmean(v)) if np.isfinite(v).any() else np.nan
                row[f"{m}_std"] = float(np.nanstd(v, ddof=1)) if np.isfinite(v).sum() >= 2 else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def regressions(ds: xr.Dataset, predictors=PREDICTORS, conf: float = 0.95) -> pd.DataFrame:
    """|E*| against each predictor at every frequency (OLS over all done
    microstructures; :func:`pfcmc.analysis.regression.regression_table`)."""
    if not data.has(ds, "E_abs"):
        return pd.DataFrame()
    return regression_table(ds, tuple(p for p in predictors if p in ds.data_vars), "E_abs", conf)


def paired_ratios(ds: xr.Dataset, reference: dict, frequency: float = 10.0) -> pd.DataFrame:
    """|E*| of every set relative to a reference set, replicate by replicate.

    Replicate r draws the same aggregate set in every parameter set (common
    random numbers), so E[set, r] / E[ref, r] removes the between-set scatter
    that comes from the stones themselves. ``reference``: {parameter: value}
    naming one set. Columns: set, ``ratio_gmean`` (geometric mean over the
    replicates done in both), ``ratio_min``, ``ratio_max``, ``ratio_n``."""
    tab = data.set_table(ds)
    sel = np.ones(len(tab), bool)
    for k, v in reference.items():
        if k not in tab:
            raise ConfigError("reference", k, f"a varied parameter ({', '.join(data.varied_parameters(ds))})")
        col = tab[k].to_numpy()
        sel &= (np.isclose(col.astype(float), float(v)) if not isinstance(v, str) else col.astype(str) == v)
    if sel.sum() != 1:
        raise ConfigError("reference", reference, "values that name exactly one parameter set")
    ref = int(np.flatnonzero(sel)[0])
    f = data.nearest_frequency(ds, frequency)
    mask = np.asarray(data.done_mask(ds).values, bool)
    E = np.where(mask, np.asarray(ds["E_abs"].sel(frequency=f).transpose("set", "replicate").values, float), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = E / E[ref][None, :]
    r = np.where(np.isfinite(r) & (r > 0), r, np.nan)
    n = np.isfinite(r).sum(axis=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = pd.DataFrame({"set": tab["set"], "ratio_gmean": np.exp(np.nanmean(np.log(r), axis=1)),
                            "ratio_min": np.nanmin(r, axis=1), "ratio_max": np.nanmax(r, axis=1), "ratio_n": n})
    return out


# --------------------------------------------------------------------------- output
def _pm(mean, std, fmt="{:.0f}") -> str:
    if not np.isfinite(mean):
        return "-"
    return fmt.format(mean) + ("" if not np.isfinite(std) else " ± " + fmt.format(std))


def _param_cols(ds: xr.Dataset) -> list[str]:
    return data.varied_parameters(ds)


def _compact_pairs(ds: xr.Dataset, pairs: pd.DataFrame, metrics=METRICS) -> pd.DataFrame:
    cols = {p: pairs[p] for p in _param_cols(ds)}
    out = pd.DataFrame(cols)
    for f in data.frequencies(ds):
        k = _fmt_f(f)
        if f"E_mean_{k}" not in pairs:
            continue
        out[f"|E*| {k} [MPa]"] = [_pm(m, s) for m, s in zip(pairs[f"E_mean_{k}"], pairs[f"E_std_{k}"])]
        out[f"n {k}"] = pairs[f"E_n_{k}"].astype(int)
        if f"inside_{f:g}Hz" in pairs:
            out[f"in band {k}"] = np.where(pairs[f"E_n_{k}"] == 0, "-",
                                           np.where(pairs[f"inside_{f:g}Hz"], "yes", "no"))
    for m in metrics:
        if f"{m}_mean" in pairs:
            out[f"{m}"] = [_pm(a, b, "{:.3g}") for a, b in zip(pairs[f"{m}_mean"], pairs[f"{m}_std"])]
    if "ratio_gmean" in pairs:
        out["paired ratio to reference (gmean [min, max])"] = [
            "-" if not np.isfinite(g) else f"{g:.3g} [{a:.3g}, {b:.3g}]"
            for g, a, b in zip(pairs["ratio_gmean"], pairs["ratio_min"], pairs["ratio_max"])]
    if "mesh_mortar_mean" in pairs:
        out["meshed mortar [% of window]"] = [_pm(a, b, "{:.3g}") for a, b in
                                              zip(pairs["mesh_mortar_mean"], pairs["mesh_mortar_std"])]
    return out


def _regression_md(reg: pd.DataFrame) -> str:
    if reg.empty:
        return "(no fit: too few microstructures or no variation)"
    t = reg[["frequency", "predictor", "slope", "slope_lo", "slope_hi", "intercept", "r2", "p_value", "n",
             "slope_units"]].copy()
    return markdown_table(t, ".3g")


def write_band_tables(ds: xr.Dataset, stem, title: str = "", lab: LabTable | None = None,
                      conf: float = 0.95, notes: str = "") -> tuple[Path, Path]:
    """``<stem>.md`` (pairs, matches, their metrics, regressions) and
    ``<stem>.csv`` (the full :func:`pair_table`). Returns both paths."""
    lab = paper_lab() if lab is None else lab
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    pairs = pair_table(ds, lab)
    match = matches(pairs, _param_cols(ds))
    mm = matching_metrics(ds, match)
    reg = regressions(ds, conf=conf)
    csv = stem.with_suffix(".csv")
    pairs.to_csv(csv, index=False, float_format="%.6g")
    lines = [f"# {title or stem.name}", "", study_line(ds) + ".", "",
             "Laboratory (the paper, 4 specimens): "
             + ", ".join(f"{f:g} Hz {m:.0f} ± {s:.0f} MPa" for f, m, s in zip(lab.frequency, lab.mean, lab.std))
             + ". A parameter set is *in band* when its replicate mean |E*| lies within lab mean ± std.", ""]
    if notes:
        lines += [notes, ""]
    lines += ["## |E*| per parameter set (mean ± sample std over done replicates) and metrics", "",
              markdown_table(_compact_pairs(ds, pairs)), "",
              "AV [%], CN [1], ACL [mm]: mean ± std over the same microstructures.", "",
              "## Sets in the laboratory band (or the closest, when none is)", "", markdown_table(match, ".4g"), "",
              "## AV, CN, ACL of the matching (or closest) microstructures", "", markdown_table(mm, ".4g"), "",
              f"## Linear regressions of |E*| on the metrics (all done microstructures, {conf:.0%} intervals)", "",
              _regression_md(reg), "", f"Full table: `{csv.name}`.", ""]
    md = stem.with_suffix(".md")
    md.write_text("\n".join(lines))
    return md, csv


#: stages whose wall time per sample the set tables report
COST_STAGES = ("deposit", "mesh", "solve")


def stage_costs(ds: xr.Dataset) -> pd.DataFrame:
    """Per parameter set, the mean wall time per done sample of each stage of :data:`COST_STAGES` and
    their sum [s] (each stage's original computation: a cached stage reports the time it took when
    computed), the number of piles that met the settling rule, and the mean number of elements."""
    tab = data.set_table(ds)[["set"]].copy()
    mask = np.asarray(data.done_mask(ds).values, bool)
    total = np.zeros(len(tab))
    for s in COST_STAGES:
        name = f"time_{s}"
        if name not in ds.data_vars:
            continue
        v = np.where(mask, np.asarray(ds[name].transpose("set", "replicate").values, float), np.nan)
        m, _, _ = _nanstats(v, axis=1)
        tab[f"{s}_s"] = m
        total = total + np.nan_to_num(m)
    tab["sample_s"] = total
    if "deposit_settled" in ds.data_vars:
        v = np.where(mask, np.asarray(ds["deposit_settled"].transpose("set", "replicate").values, float), np.nan)
        tab["settled"] = [f"{int(np.nansum(r))}/{int(np.isfinite(r).sum())}" for r in v]
    return tab


def write_set_tables(ds: xr.Dataset, stem, title: str = "", metrics=METRICS + ("theta_N",), notes: str = "",
                     mesh: pd.DataFrame | None = None, ratios: pd.DataFrame | None = None) -> tuple[Path, Path]:
    """``<stem>.md`` and ``<stem>.csv``: :func:`set_summary` for any study
    (e.g. the closing radius x contact radius grid), no laboratory test;
    ``mesh``: :func:`mesh_areas`, ``ratios``: :func:`paired_ratios` columns to add."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    tab = set_summary(ds, metrics)
    if mesh is not None:
        tab = tab.merge(mesh, on="set", how="left", validate="one_to_one")
    if ratios is not None:
        tab = tab.merge(ratios, on="set", how="left", validate="one_to_one")
    csv = stem.with_suffix(".csv")
    tab.to_csv(csv, index=False, float_format="%.6g")
    failed = pd.DataFrame()
    if "status" in ds.variables:
        st = np.asarray(ds["status"].transpose("set", "replicate").values).astype(str)
        rs = np.asarray(ds["reason"].transpose("set", "replicate").values).astype(str) if "reason" in ds.variables \
            else np.full(st.shape, "")
        s_idx, r_idx = np.nonzero(st == "failed")
        failed = pd.DataFrame({"set": s_idx, "replicate": r_idx,
                               **{p: np.asarray(ds[p].values)[s_idx] for p in _param_cols(ds)},
                               "reason": [rs[i, j][:120] for i, j in zip(s_idx, r_idx)]})
    lines = [f"# {title or stem.name}", "", study_line(ds) + ".", ""]
    if notes:
        lines += [notes, ""]
    cost = stage_costs(ds)
    cost = pd.concat([data.set_table(ds), cost.drop(columns="set")], axis=1)
    lines += ["## |E*| (mean ± sample std, n done) and metrics per parameter set", "",
              markdown_table(_compact_pairs(ds, tab, metrics)), "",
              "## Cost per sample (wall seconds, mean over the done samples; piles that met the settling rule)", "",
              markdown_table(cost, ".3g"), "", "## Failed samples", "", markdown_table(failed), "",
              f"Full table: `{csv.name}`.", ""]
    md = stem.with_suffix(".md")
    md.write_text("\n".join(lines))
    return md, csv


def mesh_areas(out_dir) -> pd.DataFrame:
    """Per parameter set, the meshed mortar area as % of the window (mean, std
    over replicates whose mesh is in ``<out_dir>/cache/mesh``): what a closing
    radius adds to the load-carrying mortar (the metrics stage measures the
    film union without it, so AV does not see it). The mesh keeps only what
    links bottom to top."""
    from ..meshing.mesher import PHASE_MORTAR
    from ..study.cache import StageCache
    from ..study.runner import plan
    from ..study.schema import load_study

    out = Path(out_dir)
    p = plan(load_study(out / "study.yaml"))
    cache = StageCache(out / "cache")
    vals = np.full((len(p.sets), p.study.replicates), np.nan)
    for smp in p.samples:
        hit = cache.load("mesh", smp.keys["mesh"])
        if hit is None:
            continue
        arr, meta = hit
        pts, tri = arr["points"], arr["triangles"]
        q = pts[tri]
        area = 0.5 * np.abs((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                            - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1]))
        x0, y0, x1, y1 = meta["window"]
        vals[smp.set_index, smp.replicate] = 100.0 * area[arr["phase"] == PHASE_MORTAR].sum() / ((x1 - x0) * (y1 - y0))
    m, sd, n = _nanstats(vals, axis=1)
    return pd.DataFrame({"set": [s.index for s in p.sets], "mesh_mortar_mean": m, "mesh_mortar_std": sd,
                         "mesh_n": n})


def open_result(path) -> xr.Dataset:
    """The Dataset of a results folder (its single ``*.nc``) or of a ``.nc`` path."""
    from ..report import find_dataset, load_result

    return load_result(find_dataset(path))


def require_modulus(ds: xr.Dataset) -> None:
    if not data.has(ds, "E_abs"):
        raise ConfigError("E_abs", None, "a study with FEM results (|E*|)")


def partial_dataset(out_dir, study=None) -> xr.Dataset:
    """The Dataset of a study folder assembled from the sample records there
    now (samples not yet run are 'pending'), without writing anything: tables
    of a study still running, or of one stopped before its end. ``study``: a
    study file to plan with instead of ``<out_dir>/study.yaml`` (e.g. the
    full replicate count when the folder's last run asked for fewer; sample
    ids do not depend on the replicate count)."""
    from ..study.runner import plan
    from ..study.schema import load_study
    from ..study.store import assemble, read_records

    out = Path(out_dir)
    y = out / "study.yaml" if study is None else Path(study)
    if not y.exists():
        raise ConfigError("result", str(out), "a study folder holding study.yaml (from `pfcmc run --out`)")
    p = plan(load_study(y))
    records = read_records(out, p.ids, seed=p.study.seed)
    ds = assemble(p.study, p.sets, records, p.coord_names)
    # the records do not store the commit that computed them: the assembling
    # tree's commit would be misleading
    ds.attrs.pop("git_commit", None)
    ds.attrs["partial"] = 1
    return ds
