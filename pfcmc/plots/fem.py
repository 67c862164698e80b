"""Stress map of the dynamic-modulus test (the paper's Figure 10 analogue).

``stress_map(mesh, modulus, k)`` draws the peak von Mises stress [MPa] of
frequency index ``k`` per element with matplotlib ``tripcolor`` (log colour
scale: stresses in stone columns and in mortar bridges differ by decades),
air voids left blank, the window outline drawn.
"""
from __future__ import annotations

import numpy as np

from ..errors import ConfigError


def stress_map(mesh, modulus, k: int = 0, ax=None, log_scale: bool = True, cmap: str = "jet"):
    """Element von Mises map; returns the matplotlib Axes.

    Parameters
    ----------
    mesh : pfcmc.meshing.mesher.Mesh (the one solved)
    modulus : pfcmc.fem.modulus.Modulus from ``solve(..., fields=True)``
    k : index of the frequency to draw
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.tri import Triangulation

    if modulus.von_mises is None:
        raise ConfigError("modulus.von_mises", None, "a Modulus solved with fields=True")
    if not (0 <= k < len(modulus.frequency)):
        raise ConfigError("k", k, f"a frequency index 0..{len(modulus.frequency) - 1}")
    vm = np.asarray(modulus.von_mises[k])
    if len(vm) != mesh.n_elements:
        raise ConfigError("mesh", mesh.n_elements, f"the mesh that was solved ({len(vm)} elements)")
    if ax is None:
        xmin, ymin, xmax, ymax = mesh.window
        _, ax = plt.subplots(figsize=(5, 5 * (ymax - ymin) / (xmax - xmin)))
    tri = Triangulation(mesh.points[:, 0], mesh.points[:, 1], mesh.triangles)
    pos = vm[vm > 0]
    norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-4), vmax=pos.max()) if (log_scale and len(pos)) else None
    pc = ax.tripcolor(tri, facecolors=np.maximum(vm, pos.min() if len(pos) else 1.0), cmap=cmap, norm=norm,
                      edgecolors="none")
    xmin, ymin, xmax, ymax = mesh.window
    ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], "k-", lw=0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    f = modulus.frequency[k]
    ax.set_title(f"peak von Mises stress, {f:g} Hz, |E*| = {modulus.E_abs[k]:.0f} MPa")
    ax.figure.colorbar(pc, ax=ax, label="von Mises [MPa]")
    return ax
