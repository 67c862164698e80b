"""Figures of the paper tables (``pfcmc paper ... --plot``): matplotlib, returns Figures, saves nothing."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..analysis import data


def sets_figure(ds, summary: pd.DataFrame, labels: list[str], frequency: float = 10.0,
                metrics=("AV", "CN", "ACL", "theta_N")):
    """|E*| at ``frequency`` (mean, sample std and every done window) and the metrics per parameter set,
    one row of panels, the sets on the x axis labelled by ``labels``."""
    f = data.nearest_frequency(ds, frequency)
    mets = [m for m in metrics if f"{m}_mean" in summary]
    fig, axes = plt.subplots(1, 1 + len(mets), figsize=(3.2 * (1 + len(mets)), 4.8), layout="constrained",
                             squeeze=False)
    axes = axes.ravel()
    x = np.arange(len(summary))
    mask = np.asarray(data.done_mask(ds).values, bool)
    E = np.where(mask, np.asarray(ds["E_abs"].sel(frequency=f).transpose("set", "replicate").values, float), np.nan)
    ax = axes[0]
    for i in range(len(summary)):
        ax.plot(np.full(E.shape[1], x[i]), E[i], "o", color="0.6", ms=3, zorder=1)
    ax.errorbar(x, summary[f"E_mean_{f:g}Hz"], yerr=summary[f"E_std_{f:g}Hz"], fmt="s", color="C0", capsize=3,
                zorder=2)
    ax.set_ylabel(f"|E*| at {f:g} Hz [MPa]")
    for ax, m in zip(axes[1:], mets):
        ax.errorbar(x, summary[f"{m}_mean"], yerr=summary[f"{m}_std"], fmt="s", color="C1", capsize=3)
        u = data.units(ds, m)
        ax.set_ylabel(f"{m} [{u}]" if u not in ("", "1") else m)
    for ax in axes:
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=60, ha="right", fontsize=7)
        ax.grid(alpha=0.3)
    return fig


def windows_figure(table: pd.DataFrame, running: pd.DataFrame, frequency: float, lab_cov=(9.1, 11.0)):
    """Three panels: between-window CoV of |E*| against the width (90 % intervals, a width^-1/2 line
    through the middle width, the laboratory's specimen-to-specimen CoV band); mean |E*| +- std
    against the width; the 95 % half-width of the mean against the number of windows."""
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(13, 4), layout="constrained")
    t0 = table[table["frequency_Hz"] == frequency]
    fam = next((c for c in ("fem_top", "top") if c in t0), None)
    groups = t0.groupby(fam) if fam else [("", t0)]
    for j, (name, t) in enumerate(groups):
        t = t.sort_values("width_mm")
        w = t["width_mm"].to_numpy(float)
        cov = t["CoV_pct"].to_numpy(float)
        lab = f"top: {name}" if fam else "windows of one width"
        a.errorbar(w * (1 + 0.02 * j), cov, yerr=[cov - t["CoV_lo90_pct"], t["CoV_hi90_pct"] - cov], fmt="o",
                   capsize=3, color=f"C{j}", label=lab)
        b.errorbar(w * (1 + 0.02 * j), t["E_mean_MPa"], yerr=t["E_std_MPa"], fmt="s", capsize=3, color=f"C{j}",
                   label=lab)
        if j == 0 and len(w):
            k = len(w) // 2
            ww = np.linspace(w.min() * 0.9, w.max() * 1.1, 50)
            a.plot(ww, cov[k] * np.sqrt(w[k] / ww), "--", color="0.4", label="∝ width$^{-1/2}$")
    a.axhspan(*lab_cov, color="C2", alpha=0.2, label="laboratory, specimen to specimen")
    a.set_xlabel("window width [mm]")
    a.set_ylabel(f"CoV of |E*| at {frequency:g} Hz [%]")
    a.legend(fontsize=8)
    b.set_xlabel("window width [mm]")
    b.set_ylabel(f"|E*| at {frequency:g} Hz [MPa] (mean ± std)")
    b.legend(fontsize=8)
    keys = ["width_mm"] + ([fam] if fam else [])
    for key, g in running.groupby(keys):
        key = key if isinstance(key, tuple) else (key,)
        c.plot(g["n"], g["halfwidth95_pct"], "o-", ms=3, label=", ".join([f"{key[0]:g} mm", *map(str, key[1:])]))
    c.set_xlabel("windows n")
    c.set_ylabel("95 % half-width of the mean [% of mean]")
    c.legend(fontsize=8, title="width")
    for ax in (a, b, c):
        ax.grid(alpha=0.3)
    return fig
