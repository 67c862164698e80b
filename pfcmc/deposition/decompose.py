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

from .. import geometry as geo
from ..errors import GeometryError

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


def _convex_loop(pts: list[tuple[float, float]], idx: list[int], rel_eps: float = _REL_EPS) -> bool:
    """:func:`is_convex` for a CCW index loop ``idx`` into ``pts``, in plain Python.

    Same test, same tolerance (relative to the squared largest extent of the
    loop's own vertices) as :func:`is_convex`; the merge loop calls it many
    times on loops of 4-15 vertices, where numpy's per-call overhead dominates.
    The loop is CCW by construction (a merge of two CCW loops sharing an edge).
    """
    xs = [pts[i][0] for i in idx]
    ys = [pts[i][1] for i in idx]
    scale = max(max(xs) - min(xs), max(ys) - min(ys)) ** 2
    lim = -rel_eps * scale
    n = len(idx)
    for k in range(n):
        x0, y0 = xs[k - 1], ys[k - 1]
        x1, y1 = xs[k], ys[k]
        x2, y2 = xs[(k + 1) % n], ys[(k + 1) % n]
        if (x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1) < lim:
            return False
    return True


def _triangles(v: np.ndarray) -> list[list[int]]:
    """Constrained Delaunay triangles of ``v`` as CCW vertex-index triples."""
    poly = shapely.Polygon(v)
    if not poly.is_valid:
        raise GeometryError(f"polygon is not simple: {shapely.is_valid_reason(poly)}")
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(v)}
    pts = [(float(x), float(y)) for x, y in v]
    out = []
    for t in tris:
        c = np.asarray(t.exterior.coords)[:3]
        try:
            idx = [index[(float(x), float(y))] for x, y in c]
        except KeyError:  # pragma: no cover - GEOS never adds Steiner points here
            raise GeometryError("triangulation introduced a new vertex") from None
        (ax, ay), (bx, by), (cx, cy) = (pts[i] for i in idx)
        a2 = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)  # twice the signed area
        if a2 < 0:
            idx = idx[::-1]
        if a2 != 0:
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

    The merge scans pieces in order and takes the first removable diagonal
    (a first-fit Hertel-Mehlhorn pass, repeated until no diagonal can go).
    Diagonals are looked up in a dict of directed edges, and convexity of a
    candidate is tested in plain Python (:func:`_convex_loop`): measured 4.6x
    faster than the earlier numpy version (1,299 stones: 5.0 s -> 1.1 s CPU)
    with the same pieces (see tests/deposition/test_deposit_speed.py).
    """
    v = geo.ccw(geo.as_vertices(v))
    if is_convex(v):
        return [v.copy()]
    pts = [(float(x), float(y)) for x, y in v]
    pieces = _triangles(v)
    merged = True
    while merged:
        merged = False
        # directed edge (i, j) -> index of the piece that has it
        owner = {}
        for q, b in enumerate(pieces):
            for k in range(len(b)):
                owner[(b[k], b[(k + 1) % len(b)])] = q
        for p in range(len(pieces)):
            a = pieces[p]
            for k in range(len(a)):
                i, j = a[k], a[(k + 1) % len(a)]
                q = owner.get((j, i))
                if q is None or q == p:
                    continue
                cand = _merge(a, pieces[q], i, j)
                if _convex_loop(pts, cand):
                    pieces[p] = cand
                    del pieces[q]
                    merged = True
                    break
            if merged:
                break
    return [v[idx].copy() for idx in pieces]


def _cross(ax, ay, bx, by, cx, cy) -> float:
    """Twice the signed area of triangle a, b, c (> 0: counter-clockwise)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _is_diagonal(pts, loop: list[int], a: int, b: int) -> bool:
    """True when the chord between loop positions ``a`` and ``b`` is an interior diagonal.

    ``loop`` is a CCW index loop into ``pts`` of a simple polygon. The chord
    must start inside the interior cone at both ends and cross no edge
    (touching an edge at an end vertex is allowed; passing through another
    vertex is not).
    """
    n = len(loop)
    if (a - b) % n in (1, n - 1) or a == b:
        return False
    P = [pts[i] for i in loop]

    def in_cone(k, q):
        p0, p1, p2 = P[k - 1], P[k], P[(k + 1) % n]
        if _cross(*p0, *p1, *p2) >= 0:  # convex corner: q strictly left of both edges
            return _cross(*p1, *q, *p0) < 0 and _cross(*q, *p1, *p2) < 0
        return not (_cross(*p1, *q, *p2) >= 0 and _cross(*q, *p1, *p0) >= 0)

    pa, pb = P[a], P[b]
    if not (in_cone(a, pb) and in_cone(b, pa)):
        return False
    for k in range(n):
        k2 = (k + 1) % n
        if k in (a, b) and k2 in (a, b):
            continue
        c, d = P[k], P[k2]
        if k in (a, b) or k2 in (a, b):
            # edge shares an end with the chord: reject only if the other end lies on the chord
            o = d if k in (a, b) else c
            if (_cross(*pa, *pb, *o) == 0 and min(pa[0], pb[0]) <= o[0] <= max(pa[0], pb[0])
                    and min(pa[1], pb[1]) <= o[1] <= max(pa[1], pb[1])):
                return False
            continue
        d1, d2 = _cross(*pa, *pb, *c), _cross(*pa, *pb, *d)
        d3, d4 = _cross(*c, *d, *pa), _cross(*c, *d, *pb)
        if ((d1 > 0) != (d2 > 0) or d1 == 0 or d2 == 0) and ((d3 > 0) != (d4 > 0) or d3 == 0 or d4 == 0):
            if d1 == 0 and d2 == 0:  # collinear: overlap?
                if max(min(pa[0], pb[0]), min(c[0], d[0])) <= min(max(pa[0], pb[0]), max(c[0], d[0])) and \
                        max(min(pa[1], pb[1]), min(c[1], d[1])) <= min(max(pa[1], pb[1]), max(c[1], d[1])):
                    return False
                continue
            return False
    return True


def _min_split(pts, loop: tuple[int, ...], memo: dict, budget: list[int]):
    """Fewest convex pieces of the CCW loop by diagonals only (exact search, memoised).

    Every diagonal decomposition resolves each reflex vertex with at least
    one diagonal at it, so branching over the diagonals of the first reflex
    vertex and splitting there explores every decomposition. ``budget``
    caps the number of sub-problems; when it runs out, None is returned.
    """
    if loop in memo:
        return memo[loop]
    if _convex_loop(pts, list(loop)):
        memo[loop] = [loop]
        return memo[loop]
    budget[0] -= 1
    if budget[0] < 0:
        return None
    n = len(loop)
    xs = [pts[i] for i in loop]
    scale = max(max(p[0] for p in xs) - min(p[0] for p in xs), max(p[1] for p in xs) - min(p[1] for p in xs)) ** 2
    r = next(k for k in range(n) if _cross(*xs[k - 1], *xs[k], *xs[(k + 1) % n]) < -_REL_EPS * scale)
    best = None
    for b in range(n):
        if not _is_diagonal(pts, list(loop), r, b):
            continue
        if r < b:
            left, right = loop[r:b + 1], loop[b:] + loop[:r + 1]
        else:
            left, right = loop[r:] + loop[:b + 1], loop[b:r + 1]
        lp = _min_split(pts, left, memo, budget)
        if lp is None:
            return None
        if best is not None and len(lp) + 1 >= len(best):
            continue
        rp = _min_split(pts, right, memo, budget)
        if rp is None:
            return None
        if best is None or len(lp) + len(rp) < len(best):
            best = lp + rp
    memo[loop] = best
    return best


def min_convex_pieces(v, budget: int = 2000) -> list[np.ndarray]:
    """Fewest convex pieces whose union is the simple polygon ``v`` (diagonals only).

    Exact search over the diagonal decompositions (see :func:`_min_split`);
    the generator's stones (7-15 vertices, 0-4 reflex vertices) need a few
    dozen sub-problems. When the search exceeds ``budget`` sub-problems the
    Hertel-Mehlhorn result of :func:`convex_pieces` (at most four times the
    optimum) is returned. Pieces are CCW vertex arrays; no vertex is added.
    Fewer pieces mean fewer shapes for the engine's collision detection with
    exactly the same outline.
    """
    v = geo.ccw(geo.as_vertices(v))
    if is_convex(v):
        return [v.copy()]
    poly = shapely.Polygon(v)
    if not poly.is_valid:
        raise GeometryError(f"polygon is not simple: {shapely.is_valid_reason(poly)}")
    pts = [(float(x), float(y)) for x, y in v]
    best = _min_split(pts, tuple(range(len(v))), {}, [int(budget)])
    hm = convex_pieces(v)
    if best is None or len(best) >= len(hm):
        return hm
    return [v[list(idx)].copy() for idx in best]
