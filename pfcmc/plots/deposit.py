"""Picture of a deposited pile and its sawn window (like the paper's Figure 7)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..deposition.packing import Packing


def draw_packing(packing: Packing, ax=None, color_by: str = "size"):
    """Draw every stone of the pile, the box walls and the sawn window (mm axes).

    ``color_by``: "size" (sieve size, mm), "AI", "FI" or "window" (stones that
    reach into the window dark, the rest light).
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Rectangle

    if ax is None:
        _, ax = plt.subplots(figsize=(4.0, 6.0))
    polys = list(packing.polygons)
    x0, y0, x1, y1 = packing.window
    if color_by == "window":
        ids, _ = packing.window_polygons()
        inside = np.zeros(packing.n, bool)
        inside[ids] = True
        fc = np.where(inside[:, None], [[0.35, 0.35, 0.4, 1.0]], [[0.75, 0.75, 0.78, 1.0]])
        pc = PolyCollection(polys, facecolors=fc, edgecolors="k", linewidths=0.2)
    else:
        vals = np.asarray(getattr(packing, {"size": "size", "AI": "AI", "FI": "FI"}[color_by]), float)
        pc = PolyCollection(polys, array=vals if len(vals) == len(polys) else None, cmap="viridis",
                            edgecolors="k", linewidths=0.2)
    ax.add_collection(pc)
    top = max(float(np.concatenate(polys)[:, 1].max()), y1) * 1.03
    W = packing.box_width
    ax.plot([0, 0, W, W], [top, 0, 0, top], color="k", lw=1.5)
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="tab:red", lw=1.2, ls="--"))
    d = packing.diagnostics
    state = "settled" if d.settled else "NOT settled"
    ax.set_title(f"{packing.n} stones, {state} after {d.simulated_time:.2f} s\n"
                 f"residual drift {d.residual_speed:.2g} mm/s, max core overlap {d.max_overlap:.2g} mm",
                 fontsize=8)
    ax.set_xlim(-0.03 * W, 1.03 * W)
    ax.set_ylim(-0.02 * top, top)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    if color_by != "window" and pc.get_array() is not None:
        ax.figure.colorbar(pc, ax=ax, shrink=0.6, label={"size": "size [mm]"}.get(color_by, color_by))
    return ax


def save_packing_png(packing: Packing, path, color_by: str = "size", dpi: int = 150) -> Path:
    """Write :func:`draw_packing` to ``path``; return the path."""
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, ax = plt.subplots(figsize=(4.0, 6.0))
    draw_packing(packing, ax=ax, color_by=color_by)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
