"""Pictures of aggregate sets and of the shape-index pdfs (paper's Figure 5).

matplotlib only; functions take an optional Axes and return it, ``save_*``
helpers write a PNG. Units: mm on the axes.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)


def draw_set(aggs, ax=None, color_by: str = "size_class", show_box: bool = True, cmap: str = "viridis_r"):
    """Draw the particles of an :class:`~pfcmc.aggregates.aggregate_set.AggregateSet` (mm axes).

    ``color_by``: "size_class", "AI" or "FI".
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    if ax is None:
        w, h = aggs.box
        _, ax = plt.subplots(figsize=(3 + 3 * w / max(h, 1e-9), 6))
    vals = {"size_class": aggs.size_class, "AI": aggs.AI, "FI": aggs.FI}.get(color_by)
    if vals is None:
        from ..errors import ConfigError

        raise ConfigError("color_by", color_by, "one of 'size_class', 'AI', 'FI'")
    pc = PolyCollection(list(aggs.vertices), array=np.asarray(vals, float), cmap=cmap,
                        edgecolor="k", linewidth=0.3)
    ax.add_collection(pc)
    if show_box:
        w, h = aggs.box
        ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], "k-", lw=0.8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    cb = ax.figure.colorbar(pc, ax=ax, shrink=0.6)
    cb.set_label({"size_class": "size class (0 = coarsest)", "AI": "AI [1]", "FI": "FI [1]"}[color_by])
    return ax


def save_set_png(aggs, path, title: str | None = None, color_by: str = "size_class", dpi: int = 150) -> Path:
    """Write a PNG of the set; returns the path."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    w, h = aggs.box
    fig, ax = plt.subplots(figsize=(3 + 3 * w / max(h, 1e-9), 6.5))
    draw_set(aggs, ax=ax, color_by=color_by)
    s = aggs.summary()
    ax.set_title(title or f"{s['n']} particles, {s['area_mm2']:.0f} mm$^2$\n"
                          f"AI {s['AI_mean']:.3f}, FI {s['FI_mean']:.2f} (means)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    log.info("wrote %s", path)
    return path


def plot_shape_pdfs(AI, FI, targets=None, axes=None, label: str = "generated"):
    """Histograms (densities) of AI and FI over the target pdfs (paper's Figure 5).

    ``targets``: :class:`pfcmc.aggregates.fitting.ShapeTargets` (pdf curves),
    :class:`pfcmc.aggregates.fitting.EmpiricalTargets` (step histograms) or None.
    Returns the two Axes.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, x, name in zip(axes, (AI, FI), ("AI", "FI")):
        x = np.asarray(x, float)
        ax.hist(x, bins=30, density=True, alpha=0.5, color="C0", label=label)
        if targets is not None and not hasattr(targets, "ai_dist"):  # empirical targets
            ref = targets.AI if name == "AI" else targets.FI
            ax.hist(ref, bins=30, density=True, histtype="step", color="k", lw=1.5, label="target sample")
        elif targets is not None:
            dist = targets.ai_dist() if name == "AI" else targets.fi_dist()
            lo, hi = dist.ppf(0.001), dist.ppf(0.999)
            lo, hi = min(lo, x.min()), max(hi, x.max())
            g = np.linspace(lo, hi, 300)
            ax.plot(g, dist.pdf(g), "k-", lw=1.5,
                    label="target " + ("normal" if name == "AI" else "log-normal"))
        ax.set_xlabel(f"{name} [1]")
        ax.set_ylabel("pdf")
        ax.legend(fontsize=8)
    return axes


def save_shape_pdfs(AI, FI, path, targets=None, title: str | None = None, dpi: int = 150) -> Path:
    """Write the AI/FI pdf figure to a PNG; returns the path."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    plot_shape_pdfs(AI, FI, targets, axes)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
