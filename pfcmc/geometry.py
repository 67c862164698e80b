"""Small vectorised polygon helpers shared by the stages (measurement family).

Polygons are ``(n, 2)`` float arrays of vertices in mm, not closed (the first
vertex is not repeated). Sets of polygons travel as ragged arrays: a flat
``(N, 2)`` coordinate array plus ``offsets`` of length ``n_polygons + 1``.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from .errors import GeometryError


def as_vertices(v, name: str = "vertices") -> np.ndarray:
    """Return ``v`` as a float (n, 2) array, n >= 3, or raise GeometryError."""
    a = np.asarray(v, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 3:
        raise GeometryError(f"{name} must be an (n, 2) array with n >= 3, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise GeometryError(f"{name} contains non-finite coordinates")
    if np.allclose(a[0], a[-1]) and a.shape[0] > 3:
        a = a[:-1]
    return a


def vertices(v, name: str = "vertices") -> np.ndarray:
    """:func:`as_vertices` for hot paths (every particle of every transform): the same contract (float
    (n, 2), n >= 3, finite, a closing duplicate dropped as ``np.allclose`` finds it), checked cheaply, the
    error raised by :func:`as_vertices` with its message."""
    a = np.asarray(v, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 3 or not np.isfinite(a).all():
        return as_vertices(a, name)  # raises with the message
    if a.shape[0] > 3:
        d = np.abs(a[0] - a[-1])
        if d[0] <= 1e-8 + 1e-5 * abs(a[-1, 0]) and d[1] <= 1e-8 + 1e-5 * abs(a[-1, 1]):
            a = a[:-1]
    return a


def signed_area(v: np.ndarray) -> float:
    """Shoelace signed area (positive for counter-clockwise vertices), mm^2.

    Elementwise products and NumPy's pairwise sum, not ``np.dot``: BLAS's dot
    kernel is chosen by the CPU (OpenBLAS: Haswell, SkylakeX, ...) and rounds
    differently on each, and the area sets a stone's mass in the deposition,
    whose chaotic dynamics turn a last-bit difference into another pile.
    """
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float((x * np.roll(y, -1) - np.roll(x, -1) * y).sum())


def area(v: np.ndarray) -> float:
    """Polygon area, mm^2."""
    return abs(signed_area(v))


def centroid(v: np.ndarray) -> np.ndarray:
    """Area centroid of a simple polygon, mm."""
    x, y = v[:, 0], v[:, 1]
    xs, ys = np.roll(x, -1), np.roll(y, -1)
    cr = x * ys - xs * y
    a = 0.5 * cr.sum()
    if a == 0:
        raise GeometryError("centroid of a zero-area polygon is undefined")
    return np.array([((x + xs) * cr).sum(), ((y + ys) * cr).sum()]) / (6.0 * a)


def second_moment_about_centroid(v: np.ndarray) -> float:
    """Polar second moment of area J = Ixx + Iyy about the centroid, mm^4."""
    c = centroid(v)
    p = v - c
    x, y = p[:, 0], p[:, 1]
    xs, ys = np.roll(x, -1), np.roll(y, -1)
    cr = x * ys - xs * y
    ixx = (cr * (y * y + y * ys + ys * ys)).sum() / 12.0
    iyy = (cr * (x * x + x * xs + xs * xs)).sum() / 12.0
    return abs(ixx + iyy)


def ccw(v: np.ndarray) -> np.ndarray:
    """Return the vertices in counter-clockwise order."""
    return v if signed_area(v) >= 0 else v[::-1].copy()


def to_ragged(polys: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Pack polygons into ``(coords (N, 2), offsets (n + 1,))``."""
    counts = np.array([len(p) for p in polys], dtype=np.int64)
    offsets = np.zeros(len(polys) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    coords = np.concatenate([np.asarray(p, float) for p in polys]) if polys else np.zeros((0, 2))
    return coords, offsets


def from_ragged(coords: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, ...]:
    """Inverse of :func:`to_ragged`."""
    coords = np.asarray(coords, float)
    offsets = np.asarray(offsets, np.int64)
    return tuple(coords[offsets[i]: offsets[i + 1]].copy() for i in range(len(offsets) - 1))


def to_shapely(polys: Sequence[np.ndarray]) -> np.ndarray:
    """Array of shapely Polygons (vectorised construction)."""
    if len(polys) == 0:
        return np.empty(0, dtype=object)
    coords, offsets = to_ragged(polys)
    ring_idx = np.repeat(np.arange(len(polys)), np.diff(offsets))
    # close rings for shapely
    closed = []
    for p in polys:
        p = np.asarray(p, float)
        closed.append(np.vstack([p, p[:1]]))
    cc, oo = to_ragged(closed)
    ring_idx = np.repeat(np.arange(len(polys)), np.diff(oo))
    rings = shapely.linearrings(cc, indices=ring_idx)
    return shapely.polygons(rings)
