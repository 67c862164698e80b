"""Picture of a window's contact network.

Stones in grey (topological floating aggregates in orange, mechanical ones
hatched when that layer exists); each aggregate-aggregate contact is a
segment between the two stones' centroids whose width grows with the contact
(bridge) length; contacts of floating aggregates are drawn thin and light;
platen contacts are short ticks on the window edge. mm on the axes.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import shapely

log = logging.getLogger(__name__)

STONE = "0.78"
FLOATING = "tab:orange"
BACKBONE = "tab:blue"
LOOSE = "0.45"


def draw_contact_network(metrics, ax=None, max_width: float = 4.0, show_stones: bool = True):
    """Draw ``metrics`` (:class:`pfcmc.microstructure.metrics.Metrics`) on ``ax``; returns the Axes.

    ``max_width``: line width (points) of the longest contact; widths scale
    linearly with the contact length [mm].
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    xmin, ymin, xmax, ymax = metrics.window
    if ax is None:
        w, h = xmax - xmin, ymax - ymin
        _, ax = plt.subplots(figsize=(2 + 6 * w / max(h, 1e-9), 7))
    stones = np.asarray(metrics.stones, dtype=object)
    if show_stones and len(stones):
        outlines = [np.asarray(g.exterior.coords) for g in stones]
        colors = np.where(metrics.floating, FLOATING, STONE)
        ax.add_collection(PolyCollection(outlines, facecolors=list(colors), edgecolors="0.3", linewidths=0.3))
        if metrics.floating_mech is not None and metrics.floating_mech.any():
            mech = [o for o, f in zip(outlines, metrics.floating_mech) if f]
            ax.add_collection(PolyCollection(mech, facecolors="none", edgecolors="k", hatch="///",
                                             linewidths=0.0))
    c = metrics.contacts
    if c.m:
        cen = shapely.get_coordinates(shapely.centroid(stones))
        seg = np.stack([cen[c.i], cen[c.j]], axis=1)
        lmax = float(c.length.max()) if c.length.max() > 0 else 1.0
        width = 0.3 + (max_width - 0.3) * c.length / lmax
        bb = metrics.backbone_contacts
        if (~bb).any():
            ax.add_collection(LineCollection(seg[~bb], linewidths=np.minimum(width[~bb], 1.0), colors=LOOSE))
        if bb.any():
            ax.add_collection(LineCollection(seg[bb], linewidths=width[bb], colors=BACKBONE))
    if len(c.edge_stone):
        cen = shapely.get_coordinates(shapely.centroid(stones[c.edge_stone]))
        y = np.where(c.edge_side == 0, ymin, ymax)
        ax.add_collection(LineCollection(np.stack([np.column_stack([cen[:, 0], y]), cen], axis=1),
                                         linewidths=0.8, colors=BACKBONE, linestyles=":"))
    ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], "k-", lw=0.8)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(
        handles=[
            Patch(facecolor=STONE, edgecolor="0.3", label="aggregate"),
            Patch(facecolor=FLOATING, edgecolor="0.3", label="floating (topological)"),
            Line2D([], [], color=BACKBONE, lw=2, label="contact (width ~ length)"),
            Line2D([], [], color=LOOSE, lw=1, label="contact of floating aggregates"),
        ],
        loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=7, frameon=False,
    )
    return ax


def save_network_png(metrics, path, title: str | None = None, dpi: int = 150) -> Path:
    """Write the contact-network picture as a PNG; returns the path."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    xmin, ymin, xmax, ymax = metrics.window
    w, h = xmax - xmin, ymax - ymin
    fig, ax = plt.subplots(figsize=(2 + 6 * w / max(h, 1e-9), 8))
    draw_contact_network(metrics, ax=ax)
    v = metrics.values
    ax.set_title(
        title
        or f"AV {v['AV']:.1f} %, CN {v['CN']:.2f}, FA {v['FA']:.1f} %, ACL {v['ACL']:.2f} mm\n"
        f"theta_N {v['theta_N']:.1f} deg, anisotropy {v['fabric_anisotropy']:.2f}, "
        f"{v['n_aggregates']} aggregates, {v['n_contacts']} contacts",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    log.info("wrote %s", path)
    return path


def plot_tolerance_sensitivity(df, ax=None):
    """CN (left axis) and FA [%] (right axis) against the contact tolerance [mm].

    ``df``: the table of :func:`pfcmc.microstructure.metrics.contact_tolerance_sensitivity`
    (or any with columns contact_tol_mm, CN, FA_pct). Returns (ax, ax_right).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.5))
    x = df["contact_tol_mm"].to_numpy()
    ax.plot(x, df["CN"].to_numpy(), "o-", color=BACKBONE, label="CN")
    ax.set_xlabel("contact tolerance [mm] (contact: gap <= 2 t + tol)")
    ax.set_ylabel("CN [1]", color=BACKBONE)
    ax2 = ax.twinx()
    ax2.plot(x, df["FA_pct"].to_numpy(), "s--", color=FLOATING, label="FA")
    ax2.set_ylabel("FA [%]", color=FLOATING)
    ax.grid(alpha=0.3)
    return ax, ax2
