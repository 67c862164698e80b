"""Hand-made aggregate sets for the deposition tests (no generator needed).

Random star-shaped polygons (convex hulls of them, or concave stars), optional
elongation, random rotation, laid out on shelves in a box of given width with a
clearance, so no two stones (or films) overlap at the start. Units: mm. These
sets do not follow the paper's calibrated morphology; they exist to exercise
the rigid-body stage independently of the generator stage.
"""
from __future__ import annotations

import numpy as np

from pfcmc import geometry as geo
from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.aggregates.gradation import Gradation
from pfcmc.errors import ConfigError, check

def _fdot_coarse():
    """The FDOT gradation's classes above 1.18 mm: sieve edges [mm] (ascending) and retained %."""
    g = Gradation.fdot()
    s, p = np.asarray(g.sieves, float)[::-1], np.asarray(g.passing, float)[::-1]
    keep = s >= 1.18 - 1e-9
    return s[keep], np.diff(p[keep])


#: Table 1 (FDOT) coarse fraction above 1.18 mm: sieve edges [mm] and retained %
FDOT_EDGES, FDOT_RETAINED = _fdot_coarse()


def fdot_sizes(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` sieve sizes [mm] following Table 1 above 1.18 mm by area.

    Class probability proportional to retained area / (mean size)^2 (count of
    stones per unit area); size uniform inside its class. Sorted descending.
    """
    mid = np.sqrt(FDOT_EDGES[:-1] * FDOT_EDGES[1:])
    p = FDOT_RETAINED / mid ** 2
    p = p / p.sum()
    k = rng.choice(len(p), size=n, p=p)
    return np.sort(rng.uniform(FDOT_EDGES[k], FDOT_EDGES[k + 1]))[::-1]


def star(d: float, rng: np.random.Generator, concave: bool = False, elong: float = 1.0,
         n_vertices: tuple[int, int] = (7, 15)) -> np.ndarray:
    """A random stone of nominal size ``d`` [mm]: CCW vertices around the origin.

    Vertex radii uniform in [0.38, 0.6] d (paper's range, uniform instead of
    beta), angles sorted uniform; convex hull unless ``concave``; x scaled by
    ``elong``; random rotation.
    """
    nv = int(rng.integers(n_vertices[0], n_vertices[1] + 1))
    ang = np.sort(rng.uniform(0, 2 * np.pi, nv))
    r = rng.uniform(0.38, 0.6, nv) * d
    if concave:
        r[::3] *= 0.45  # every third vertex pulled in: reflex corners
    v = np.c_[r * np.cos(ang) * elong, r * np.sin(ang)]
    if not concave:
        import shapely

        v = np.asarray(shapely.convex_hull(shapely.MultiPoint(v)).exterior.coords)[:-1]
    th = rng.uniform(-np.pi / 4, np.pi / 4)
    c, s = np.cos(th), np.sin(th)
    v = v @ np.array([[c, -s], [s, c]]).T
    v = geo.ccw(v)
    return v - geo.centroid(v)


def shelf_set(shapes: list[np.ndarray], box_width: float, clearance: float = 0.5,
              sizes: np.ndarray | None = None, disk: bool = False) -> AggregateSet:
    """Lay ``shapes`` out left to right on shelves from y = 0 up (no overlap)."""
    check(box_width > 0, "box_width", box_width, "mm, > 0")
    check(clearance > 0, "clearance", clearance, "mm, > 0")
    out, x, y, row = [], clearance, clearance, 0.0
    for v in shapes:
        lo, hi = v.min(axis=0), v.max(axis=0)
        w, h = hi - lo
        if w + 2 * clearance > box_width:
            raise ConfigError("shape width", float(w), f"< box_width - 2 clearance = {box_width - 2 * clearance}")
        if x + w + clearance > box_width:
            x, y, row = clearance, y + row + clearance, 0.0
        out.append(v - lo + np.array([x, y]))
        x += w + clearance
        row = max(row, h)
    n = len(out)
    if sizes is None:
        from pfcmc.deposition.engine import min_width

        sizes = np.array([min_width(v) for v in out])
    return AggregateSet(
        vertices=tuple(out),
        size=np.asarray(sizes, float),
        size_class=np.zeros(n, np.int64),
        box=(box_width, y + row + clearance),
        AI=np.zeros(n),
        FI=np.zeros(n),
        meta={"kind": "disk"} if disk else {},
    )


def random_set(n: int, seed, box_width: float = 100.0, sizes=None, concave: bool = False,
               elong: float = 1.0, clearance: float = 0.5, disk: bool = False) -> AggregateSet:
    """``n`` random stones (FDOT sizes unless ``sizes``), shuffled, on shelves.

    ``disk``: 64-gon disks of diameter ``size`` with ``meta["kind"] = "disk"``.
    """
    rng = np.random.default_rng(seed)
    s = fdot_sizes(n, rng) if sizes is None else np.asarray(sizes, float)
    if disk:
        a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        shapes = [0.5 * d * np.c_[np.cos(a), np.sin(a)] for d in s]
    else:
        shapes = [star(d, rng, concave=concave, elong=elong) for d in s]
    order = rng.permutation(len(shapes))
    shapes = [shapes[i] for i in order]
    s = s[order]
    return shelf_set(shapes, box_width, clearance, sizes=s if disk else None, disk=disk)
