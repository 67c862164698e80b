"""Convex decomposition of simple polygons (for the rigid-body engine).

pymunk's ``Poly`` silently replaces a concave outline by its convex hull, so a
concave aggregate is split into convex pieces that are attached to one body.
Method: constrained Delaunay triangulation of the polygon (shapely/GEOS), then
the Hertel-Mehlhorn merge: repeatedly drop an internal diagonal whose two
pieces form a convex polygon. The result has at most four times the optimal
number of convex pieces; every piece is a subset of the polygon and the pieces
tile it exactly (same vertices, no new points).

Units: whatever the input is (mm in pfcmc). Vertices (n, 2), CCW or CW, not closed.
"""
from __future__ import annotations

import numpy as np
import shapely

from . import geometry as geo
from .errors import GeometryError

#: relative tolerance (of the squared size of the polygon) on cross products
#: when testing convexity; absorbs round-off of collinear vertices
_REL_EPS = 1e-12


def is_convex(v: np.ndarray, rel_eps: float = _REL_EPS) -> bool:
    """True when the simple polygon ``v`` (any orientation) is convex."""
    v = geo.ccw(geo.as_vertices(v))
    d = np.roll(v, -1, axis=0) - v
    cr = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    scale = float(np.ptp(v, axis=0).max()) ** 2
    return bool(np.all(cr >= -rel_eps * scale))


def _triangles(v: np.ndarray) -> list[list[int]]:
    """Constrained Delaunay triangles of ``v`` as CCW vertex-index triples."""
    poly = shapely.Polygon(v)
    if not poly.is_valid:
        raise GeometryError(f"polygon is not simple: {shapely.is_valid_reason(poly)}")
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(v)}
    out = []
    for t in tris:
        c = np.asarray(t.exterior.coords)[:3]
        try:
            idx = [index[(float(x), float(y))] for x, y in c]
        except KeyError:  # pragma: no cover - GEOS never adds Steiner points here
            raise GeometryError("triangulation introduced a new vertex") from None
        if geo.signed_area(v[idx]) < 0:
            idx = idx[::-1]
        if abs(geo.signed_area(v[idx])) > 0:
            out.append(idx)
    return out


def _merge(a: list[int], b: list[int], i: int, j: int) -> list[int]:
    """Merge CCW index loops ``a`` (has edge i->j) and ``b`` (has edge j->i)."""
    ka = a.index(j)  # a = [..., i, j, ...]: rotate so a starts at j, ends at i
    a_rot = a[ka:] + a[:ka]
    kb = b.index(i)  # b has i -> j: rotate so b starts at i, ends at j
    b_rot = b[kb:] + b[:kb]
    return a_rot[:-1] + b_rot[:-1]


def convex_pieces(v) -> list[np.ndarray]:
    """Split a simple polygon into convex pieces (CCW vertex arrays).

    A convex polygon is returned as a single piece (its CCW vertices).
    Raises GeometryError for self-intersecting input.
    """
    v = geo.ccw(geo.as_vertices(v))
    if is_convex(v):
        return [v.copy()]
    pieces = _triangles(v)
    merged = True
    while merged:
        merged = False
        for p in range(len(pieces)):
            a = pieces[p]
            for k in range(len(a)):
                i, j = a[k], a[(k + 1) % len(a)]
                for q in range(len(pieces)):
                    if q == p:
                        continue
                    b = pieces[q]
                    if i in b and j in b and b[(b.index(j) + 1) % len(b)] == i:
                        cand = _merge(a, b, i, j)
                        if is_convex(v[cand]):
                            pieces[p] = cand
                            del pieces[q]
                            merged = True
                            break
                if merged:
                    break
            if merged:
                break
    return [v[idx].copy() for idx in pieces]
