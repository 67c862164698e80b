"""Figures of the study report (seaborn / matplotlib, Agg-safe).

Every function takes the study Dataset (and analysis tables) and returns a
:class:`matplotlib.figure.Figure`; axis labels are built from the variables'
``long_name`` and ``units`` attrs (:func:`pfcmc.analysis.data.label`). Nothing
is shown or saved here; :mod:`pfcmc.report` saves.
"""
from __future__ import annotations

import logging

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.collections import PolyCollection

from ..analysis import data
from ..analysis.distributions import fit_all
from ..analysis.regression import LinearFit

log = logging.getLogger(__name__)


def _grid(n: int, width: float = 4.0, height: float = 3.3):
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False, layout="constrained")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()[:n]


def modulus_vs_metrics(ds, regressions: pd.DataFrame, predictors=("AV", "CN", "ACL", "theta_N")):
    """|E*| against each metric, one colour per frequency, with the OLS lines,
    their confidence band of the mean response and slope / R^2 (the paper's
    Figure 11 analogue)."""
    preds = [p for p in predictors if data.has(ds, p)]
    fig, axes = _grid(len(preds))
    fr = data.frequencies(ds)
    pal = sns.color_palette("viridis", len(fr))
    for ax, p in zip(axes, preds):
        for c, f in zip(pal, fr):
            tab = data.sample_table(ds, frequency=f)
            sns.scatterplot(x=tab[p], y=tab["E_abs"], ax=ax, color=c, s=18, label=f"{f:g} Hz")
            row = regressions[(regressions.response == "E_abs") & (regressions.predictor == p) & (regressions.frequency == f)]
            if len(row):
                r = row.iloc[0]
                xs = np.linspace(np.nanmin(tab[p]), np.nanmax(tab[p]), 40)
                ax.plot(xs, r.intercept + r.slope * xs, color=c, lw=1.2,
                        label=f"slope {r.slope:.3g}, R$^2$ {r.r2:.2f}")
                if "resid_sd" in row:
                    fit = LinearFit(**{k: r[k] for k in LinearFit.__dataclass_fields__})
                    lo, hi = fit.band(xs)
                    ax.fill_between(xs, lo, hi, color=c, alpha=0.15, lw=0)
        ax.set_xlabel(data.label(ds, p))
        ax.set_ylabel(data.label(ds, "E_abs"))
        ax.legend(fontsize=6)
    fig.suptitle("|E*| against microstructure metrics (OLS per frequency)")
    return fig


def cn_vs_av(ds, regressions: pd.DataFrame):
    """CN against AV with its OLS line."""
    fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
    tab = data.sample_table(ds)
    hue = data.varied_parameters(ds)[0] if data.varied_parameters(ds) else None
    sns.scatterplot(data=tab, x="AV", y="CN", hue=hue, ax=ax, s=20, palette="viridis")
    row = regressions[(regressions.response == "CN") & (regressions.predictor == "AV")] if len(regressions) else []
    if len(row):
        r = row.iloc[0]
        xs = np.linspace(tab.AV.min(), tab.AV.max(), 20)
        ax.plot(xs, r.intercept + r.slope * xs, "k-", lw=1, label=f"slope {r.slope:.3g} [{r.slope_units}], R$^2$ {r.r2:.2f}")
        ax.legend(fontsize=6)
    ax.set_xlabel(data.label(ds, "AV"))
    ax.set_ylabel(data.label(ds, "CN"))
    return fig


def modulus_by_set(ds, lab=None):
    """|E*| of every sample per parameter set and frequency, with the laboratory
    mean +- std band."""
    fr = data.frequencies(ds)
    fig, axes = _grid(len(fr), width=5.0)
    params = data.varied_parameters(ds)
    for ax, f in zip(axes, fr):
        tab = data.sample_table(ds, frequency=f)
        x = params[0] if params else "set"
        hue = params[1] if len(params) > 1 else None
        if hue is not None:
            sns.stripplot(data=tab, x=x, y="E_abs", hue=hue, dodge=True, ax=ax, size=4, palette="viridis")
        else:
            sns.stripplot(data=tab, x=x, y="E_abs", ax=ax, size=4, color="C0")
        if lab is not None and min(lab.frequency) <= f <= max(lab.frequency):
            m, s = float(lab.mean_at(f)), float(lab.std_at(f))
            ax.axhspan(m - s, m + s, color="0.8", alpha=0.5, zorder=0, label="lab mean $\\pm$ std")
            ax.axhline(m, color="0.4", lw=1)
        ax.set_title(f"{f:g} Hz")
        ax.set_xlabel(data.label(ds, x))
        ax.set_ylabel(data.label(ds, "E_abs"))
        if ax.get_legend() is not None:
            ax.legend(fontsize=6, title=data.label(ds, hue) if hue else None, title_fontsize=6)
    return fig


def fitted_pdfs(x, xlabel: str, title: str = "", targets=None):
    """Histogram of ``x`` with every fitted family's pdf (AIC in the legend);
    ``targets``: optional list of (label, scipy frozen distribution) drawn dashed."""
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    sns.histplot(x, stat="density", ax=ax, color="0.75", bins="auto")
    xs = np.linspace(x.min() - 0.1 * np.ptp(x), x.max() + 0.1 * np.ptp(x), 300)
    for fit in fit_all(x):
        ax.plot(xs, fit.pdf(xs), lw=1.3, label=f"{fit.family} (AIC {fit.aic:.1f})")
    for lab_, dist in targets or []:
        ax.plot(xs, dist.pdf(xs), "k--", lw=1.3, label=f"target: {lab_}")
    ax.set_xlabel(xlabel)
    u = xlabel.rsplit("[", 1)[-1].rstrip("]") if xlabel.endswith("]") else ""
    ax.set_ylabel("probability density [1]" if u in ("", "1") else f"probability density [1/{u}]")
    ax.set_title(title)
    ax.legend(fontsize=7)
    return fig


def modulus_pdfs_by_set(ds, frequency: float, min_samples: int = 5, lab=None):
    """Per parameter set (with >= ``min_samples`` done samples): histogram of
    |E*| at ``frequency`` [Hz] and the AIC-best fitted pdf."""
    samples = {s: x for s, x in data.modulus_samples(ds, frequency).items() if x.size >= max(3, min_samples)}
    fig, axes = _grid(max(1, len(samples)), width=3.6, height=2.8)
    params = data.varied_parameters(ds)
    sets = list(np.asarray(ds["set"].values))
    for ax, (s, x) in zip(axes, samples.items()):
        sns.histplot(x, stat="density", ax=ax, color="0.75", bins="auto")
        if np.ptp(x) > 0:
            best = fit_all(x)[0]
            xs = np.linspace(x.min() - 0.2 * np.ptp(x), x.max() + 0.2 * np.ptp(x), 200)
            ax.plot(xs, best.pdf(xs), "C3-", lw=1.3, label=best.family)
            ax.legend(fontsize=6)
        if lab is not None:
            ax.axvline(float(lab.mean_at(frequency)), color="0.3", ls=":", lw=1)
        i = sets.index(s)
        ax.set_title(", ".join(f"{p}={ds[p].values[i]:g}" for p in params if ds[p].dtype.kind in "fiu"), fontsize=7)
        ax.set_xlabel(data.label(ds, "E_abs"))
        ax.set_ylabel("probability density [1/MPa]")
    fig.suptitle(f"|E*| per parameter set at {data.nearest_frequency(ds, frequency):g} Hz (dotted: lab mean)")
    return fig


def reliability(rel: pd.DataFrame, ds):
    """P_f per parameter set with Clopper-Pearson intervals, one panel per frequency."""
    fr = sorted(rel.frequency.unique())
    fig, axes = _grid(len(fr), width=5.0)
    for ax, f in zip(axes, fr):
        r = rel[(rel.frequency == f)].reset_index(drop=True)
        xs = np.arange(len(r))
        ax.errorbar(xs, r.pf, yerr=[r.pf - r.pf_lo, r.pf_hi - r.pf], fmt="o", ms=4, capsize=2, label="empirical (Clopper-Pearson)")
        ax.plot(xs, r.pf_fit, "x", color="C3", label="best-fit law")
        ax.set_xticks(xs, r.set.astype(str), fontsize=6, rotation=90)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("parameter set")
        ax.set_ylabel("P_f = P(|E*| < E_req) [1]")
        ax.set_title(f"{f:g} Hz, E_req = {r.e_required.iloc[0]:.0f} MPa")
        ax.legend(fontsize=6)
    return fig


def convergence(conv: pd.DataFrame, e_required: float, title: str = ""):
    """Running mean |E*| and running P_f with their intervals against n."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5), layout="constrained")
    a.plot(conv.n, conv["mean"], "k-")
    a.fill_between(conv.n, conv.mean_lo, conv.mean_hi, color="C0", alpha=0.3, label="t interval")
    a.set_xlabel("samples n [1]")
    a.set_ylabel("running mean |E*| [MPa]")
    a.legend(fontsize=7)
    b.plot(conv.n, conv.pf, "k-")
    b.fill_between(conv.n, conv.pf_lo, conv.pf_hi, color="C1", alpha=0.3, label="Clopper-Pearson")
    b.set_xlabel("samples n [1]")
    b.set_ylabel(f"running P(|E*| < {e_required:.0f} MPa) [1]")
    b.legend(fontsize=7)
    fig.suptitle(title)
    return fig


def calibration(cal, agreement: pd.DataFrame, ds):
    """Surrogate misfit over the two calibrated parameters, the sets (filled when
    inside lab mean +- std at every frequency), the best pair and the bootstrap
    minimisers."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2), layout="constrained")
    p = cal.parameters
    if len(p) == 1:
        xs = np.linspace(cal.surfaces[0].lo[0], cal.surfaces[0].hi[0], 200)
        ax.plot(xs, cal.misfit_at(xs[:, None]), "k-")
        ax.axvline(cal.best[p[0]], color="C3")
        ax.set_xlabel(data.label(ds, p[0]))
        ax.set_ylabel("misfit mean z$^2$ [1]")
        return fig
    lo, hi = cal.surfaces[0].lo, cal.surfaces[0].hi
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 80), np.linspace(lo[1], hi[1], 80))
    G = np.column_stack([gx.ravel(), gy.ravel()] + [np.full(gx.size, cal.best[q]) for q in p[2:]])
    M = cal.misfit_at(G).reshape(gx.shape)
    cs = ax.contourf(gx, gy, np.log10(M + 1e-3), levels=20, cmap="viridis_r")
    fig.colorbar(cs, ax=ax, label="log10 surrogate misfit (mean z$^2$) [1]")
    ax.contour(gx, gy, M, levels=[1.0], colors="w", linewidths=1.2)
    ins = agreement.inside_all.to_numpy(bool)
    ax.scatter(agreement[p[0]][ins], agreement[p[1]][ins], c="w", edgecolors="k", s=40, label="set inside lab band")
    ax.scatter(agreement[p[0]][~ins], agreement[p[1]][~ins], facecolors="none", edgecolors="k", s=40, label="set outside")
    if cal.boot.size:
        ax.scatter(cal.boot[:, 0], cal.boot[:, 1], c="C1", s=6, alpha=0.5, label="bootstrap minimisers")
    ax.plot(cal.best[p[0]], cal.best[p[1]], "r*", ms=14, label="best (surrogate)")
    ax.set_xlabel(data.label(ds, p[0]))
    ax.set_ylabel(data.label(ds, p[1]))
    ax.legend(fontsize=6, loc="best")
    ax.set_title("calibration to laboratory |E*| (white line: misfit = 1)")
    return fig


def _draw_outlines(ax, polys, window, values=None, cmap="magma", norm=None):
    coll = PolyCollection(polys, edgecolor="k", linewidth=0.25,
                          facecolor="0.6" if values is None else None, cmap=cmap if values is not None else None,
                          norm=norm)
    if values is not None:
        coll.set_array(np.asarray(values, float))
    ax.add_collection(coll)
    if window is not None:
        xmin, ymin, xmax, ymax = window
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(ymin, ymax)
    else:
        ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    return coll


def gallery(ds, samples):
    """Microstructures of the given (set, replicate) pairs, cropped to their windows."""
    w = data.sample_window(ds, *samples[0]) if samples else None
    aspect = (w[3] - w[1]) / (w[2] - w[0]) if w else 1.5
    fig, axes = _grid(len(samples), width=3.0, height=min(6.0, 0.8 + 2.6 * aspect))
    params = data.varied_parameters(ds)
    for ax, (s, r) in zip(axes, samples):
        polys, _ = data.sample_outlines(ds, s, r)
        _draw_outlines(ax, polys, data.sample_window(ds, s, r))
        lab = ", ".join(f"{p}={ds[p].values[s]:g}" for p in params if ds[p].dtype.kind in "fiu")
        ax.set_title(f"set {s} rep {r}\n{lab}", fontsize=7)
    return fig


def stress_map(ds, s: int, r: int):
    """Stones of one sample coloured by their mean stress (``particle_stress``)."""
    fig, ax = plt.subplots(figsize=(4, 5), layout="constrained")
    polys, idx = data.sample_outlines(ds, s, r)
    vals = np.asarray(ds["particle_stress"].values, float)[idx]
    coll = _draw_outlines(ax, polys, data.sample_window(ds, s, r), values=np.where(np.isfinite(vals), vals, 0.0))
    fig.colorbar(coll, ax=ax, label=data.label(ds, "particle_stress"))
    ax.set_title(f"particle mean stress, set {s} rep {r}", fontsize=8)
    return fig


def close(fig) -> None:
    plt.close(fig)


__all__ = ["modulus_vs_metrics", "cn_vs_av", "modulus_by_set", "fitted_pdfs", "modulus_pdfs_by_set", "reliability", "convergence",
           "calibration", "gallery", "stress_map", "close"]


def master_curves(ds, lab_points=None, shift=None):
    """|E*| against the reduced frequency, one panel per parameter set: every sample's FE points (coloured by
    temperature), the median of the replicates' fitted sigmoids and their 10-90 % band; with ``lab_points``
    (:class:`pfcmc.analysis.lab.LabPoints`) and the study's ``shift`` law, the laboratory means +- std at
    their reduced frequencies."""
    from ..analysis import mastercurve as mc

    S = ds.sizes["set"]
    fig, axes = _grid(S, width=4.6, height=3.6)
    fr = ds["reduced_frequency"].values
    temps = ds["temperature"].values
    x = np.logspace(np.log10(fr.min()) - 0.5, np.log10(fr.max()) + 0.5, 200)
    c = mc.curves(ds)
    for i, ax in enumerate(axes):
        E = ds["E_abs"].isel(set=i).values  # (replicate, temperature, frequency)
        for t, T in enumerate(temps):
            ax.loglog(np.broadcast_to(fr[t], E[:, t].shape).ravel(), E[:, t].ravel(), "o", ms=3,
                      color=plt.cm.coolwarm(t / max(len(temps) - 1, 1)), label=f"{T:g} C")
        ok = np.isfinite(c["delta"][i])
        if ok.any():
            curves = mc.set_moduli(c, i, x)
            ax.loglog(x, np.median(curves, axis=0), "k-", lw=1.2, label="median fit")
            if curves.shape[0] > 1:
                ax.fill_between(x, np.percentile(curves, 10, axis=0), np.percentile(curves, 90, axis=0),
                                color="0.7", alpha=0.5, label="10-90 %")
        if lab_points is not None and shift is not None:
            ax.errorbar(lab_points.reduced_frequency(shift), lab_points.mean, yerr=lab_points.std, fmt="s",
                        ms=4, color="k", mfc="none", capsize=2, label="laboratory")
        ax.set_xlabel("reduced frequency [Hz]")
        ax.set_ylabel(data.label(ds, "E_abs"))
        ax.set_title(f"set {i}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    return fig
