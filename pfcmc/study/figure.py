"""Summary figure of a study Dataset: CN vs AV and |E*| vs AV, one colour per parameter set."""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)


def _set_labels(ds) -> list[str]:
    names = [c for c in ds.coords if c != "set" and ds[c].dims == ("set",)]
    out = []
    for i in range(ds.sizes["set"]):
        parts = []
        for c in names:
            v = ds[c].values[i]
            parts.append(f"{c}={v:g}" if isinstance(v, (float, np.floating, int, np.integer)) else f"{c}={v}")
        out.append(", ".join(parts) if parts else f"set {i}")
    return out


def summary_figure(ds, path) -> Path:
    """Write a PNG: CN vs AV (left) and |E*| vs AV per frequency (right); done samples only. A master-curve
    study is drawn at the mortar's reference temperature (:func:`pfcmc.analysis.data.reference_temperature`)."""
    import matplotlib.pyplot as plt

    from ..analysis.data import label, reference_temperature

    path = Path(path)
    if "temperature" in ds.dims:
        ds = reference_temperature(ds)
    done = ds["status"].values == "done"
    has_e = bool(np.isfinite(ds["E_abs"].values[done]).any()) if done.any() else False
    ncols = 2 if has_e else 1
    fig, axes = plt.subplots(1, ncols, figsize=(5.5 * ncols, 4.2), squeeze=False)
    labels = _set_labels(ds)
    cmap = plt.get_cmap("viridis", max(ds.sizes["set"], 2))
    av = ds["AV"].values
    for i, lab in enumerate(labels):
        m = done[i]
        axes[0, 0].plot(av[i][m], ds["CN"].values[i][m], "o", color=cmap(i), label=lab, ms=5)
    axes[0, 0].set_xlabel(label(ds, "AV"))
    axes[0, 0].set_ylabel(label(ds, "CN"))
    if has_e:
        markers = "o^sDv<>"
        for i in range(ds.sizes["set"]):
            m = done[i]
            for k, f in enumerate(ds["frequency"].values):
                axes[0, 1].plot(av[i][m], ds["E_abs"].values[i, :, k][m], markers[k % len(markers)],
                                color=cmap(i), ms=5)
        for k, f in enumerate(ds["frequency"].values):  # marker legend, colour-neutral
            axes[0, 1].plot([], [], markers[k % len(markers)], color="0.3", label=f"{f:g} Hz")
        axes[0, 1].set_xlabel(label(ds, "AV"))
        axes[0, 1].set_ylabel(label(ds, "E_abs"))
        axes[0, 1].legend(fontsize=7, title="frequency")
    if len(labels) <= 12:
        axes[0, 0].legend(fontsize=7)
    n = int(done.sum())
    at = f", |E*| at {ds.attrs['reference_temperature']:g} C" if "reference_temperature" in ds.attrs else ""
    fig.suptitle(f"{ds.attrs.get('study_name', '')}: {n} done of {done.size} samples{at}", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
