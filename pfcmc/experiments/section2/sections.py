"""Planar cuts of a sphere packing and the contact network of the circles.

Units: mm. A plane at distance |d| < R from a sphere's centre cuts it in a
circle of radius sqrt(R^2 - d^2) centred at the foot of the perpendicular
(exact; no voxel image). A cut normal to X at x = x0 is drawn in the (y, z)
plane; a cut normal to Y at y = y0 in the (x, z) plane; the vertical in-plane
axis is always z (gravity), so theta_N and "top/bottom" keep their meaning.

The same code measures 2D cuts, 3D packings and 2D gravimetric packings:
the network (CN, FA) always comes from :func:`pfcmc.microstructure.metrics.network_metrics`;
for cuts the full 2D metrics come from :func:`pfcmc.microstructure.metrics.measure_polygons`
applied to the circles as fine polygons (:func:`circle_polygons`).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError

log = logging.getLogger(__name__)

#: vertices of the polygon standing for a circle; the inscribed 256-gon
#: misses the circle by at most R (1 - cos(pi/256)) = 7.5e-5 R (7e-4 mm at
#: R = 9.5 mm), two orders below the contact tolerances studied.
CIRCLE_VERTICES = 256


@dataclass(frozen=True, eq=False)
class Section:
    """Circles of one planar cut.

    axis : "x" or "y" (normal of the plane); offset : plane position [mm];
    centres : (m, 2) in-plane (u, z) [mm]; radii : (m,) [mm];
    ids : (m,) index of the cut sphere; width : in-plane box width [mm].
    """

    axis: str
    offset: float
    centres: np.ndarray
    radii: np.ndarray
    ids: np.ndarray
    width: float

    @property
    def n(self) -> int:
        return len(self.radii)

    def gaps(self):
        """All circle pairs ``(pairs (m, 2), gap (m,))`` [mm], gap = |ci - cj| - ri - rj."""
        i, j = np.triu_indices(self.n, 1)
        dist = np.linalg.norm(self.centres[i] - self.centres[j], axis=1)
        return np.column_stack([i, j]), dist - self.radii[i] - self.radii[j]


def cut(centres, radii, axis: str, offset: float, box, min_diameter: float = 0.0) -> Section:
    """Section of spheres (centres (n, 3), radii (n,) [mm]) by the plane axis = offset.

    Circles with diameter below ``min_diameter`` [mm] are left out.
    """
    if axis not in ("x", "y"):
        raise ConfigError("axis", axis, "'x' or 'y'")
    if not min_diameter >= 0:
        raise ConfigError("min_diameter", min_diameter, ">= 0 mm")
    c = np.asarray(centres, float)
    r = np.asarray(radii, float)
    k = 0 if axis == "x" else 1
    other = 1 - k
    d = c[:, k] - float(offset)
    hit = np.abs(d) < r
    rc = np.sqrt(r[hit] ** 2 - d[hit] ** 2)
    keep = 2.0 * rc >= min_diameter
    ids = np.flatnonzero(hit)[keep]
    uv = np.column_stack([c[ids, other], c[ids, 2]])
    return Section(axis, float(offset), uv, rc[keep], ids, float(box[other]))


def circle_polygons(centres, radii, n_vertices: int = CIRCLE_VERTICES) -> list:
    """Shapely polygons (inscribed regular n-gons, CCW) standing for circles [mm]."""
    import shapely

    if not (isinstance(n_vertices, (int, np.integer)) and n_vertices >= 8):
        raise ConfigError("n_vertices", n_vertices, "an integer >= 8")
    t = 2.0 * np.pi * np.arange(n_vertices) / n_vertices
    ring = np.column_stack([np.cos(t), np.sin(t)])
    c = np.asarray(centres, float).reshape(-1, 2)
    r = np.asarray(radii, float).reshape(-1)
    return [shapely.Polygon(ci + ri * ring) for ci, ri in zip(c, r)]


def ball_network(centres, radii, film: float, tol: float, z_lo: float, z_hi: float):
    """Contact network of balls (disks or spheres) in the window z_lo <= z <= z_hi.

    Works in 2D (centres (n, 2), vertical = last column) and 3D with the
    contact rule of :mod:`pfcmc.microstructure.contacts`: a pair is in contact when its core
    gap is <= ``2 film + tol`` [mm] (their films, inflated by tol / 2, meet),
    counted only when the contact point lies inside the window (as if the
    balls were clipped to it); a ball touches a platen (the window's bottom
    or top plane) when its gap to it is <= ``film + tol / 2`` (a ball cut by
    the plane has gap 0). Balls wholly outside the window are left out.

    Returns ``(keep, pairs, touches_bottom, touches_top)``: indices of the
    balls kept and contact pairs in kept numbering.
    """
    if not tol >= 0:
        raise ConfigError("contact_tol", tol, ">= 0 mm")
    if not film >= 0:
        raise ConfigError("film", film, ">= 0 mm")
    if not z_hi > z_lo:
        raise ConfigError("z_hi", z_hi, f"> z_lo = {z_lo} mm")
    c = np.asarray(centres, float)
    r = np.asarray(radii, float)
    z = c[:, -1]
    keep = np.flatnonzero((z - r < z_hi) & (z + r > z_lo))
    c, r = c[keep], r[keep]
    i, j = np.triu_indices(len(r), 1)
    vec = c[j] - c[i]
    dist = np.linalg.norm(vec, axis=1)
    gap = dist - r[i] - r[j]
    safe = np.where(dist > 0, dist, 1.0)
    zc = c[i, -1] + vec[:, -1] * (r[i] + 0.5 * gap) / safe
    sel = (gap <= 2.0 * film + tol) & (zc > z_lo) & (zc < z_hi)
    pairs = np.column_stack([i[sel], j[sel]]).astype(np.int64)
    h = film + 0.5 * tol
    bottom = np.maximum(c[:, -1] - r - z_lo, 0.0) <= h
    top = np.maximum(z_hi - c[:, -1] - r, 0.0) <= h
    return keep, pairs, bottom, top


def ball_metrics(centres, radii, film: float, tol: float, z_lo: float, z_hi: float) -> dict:
    """CN, FA (and CN_all, n, n_contacts) of balls via :func:`pfcmc.microstructure.metrics.network_metrics`.

    See :func:`ball_network` for the contact rule; ``n`` counts the balls in
    the window.
    """
    from ...microstructure.metrics import network_metrics

    keep, pairs, bottom, top = ball_network(centres, radii, film, tol, z_lo, z_hi)
    if len(keep) == 0:
        raise ConfigError("window", (z_lo, z_hi), "a window holding at least one ball")
    net = network_metrics(len(keep), pairs, bottom, top)
    return {
        "CN": float(net["CN"]),
        "CN_all": float(net["CN_all"]),
        "FA": float(net["FA"]),
        "n": int(len(keep)),
        "n_contacts": int(net["n_contacts"]),
        "percolates": bool(net["percolates"]),
    }
