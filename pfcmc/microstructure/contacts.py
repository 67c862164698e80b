"""Contact detection between coated stones (geometry; shapely 2, vectorised).

Units: mm, degree. A stone's mortar film is its outward offset by t
(:mod:`pfcmc.microstructure.coating`). Two stones are in contact where their films merge,
i.e. where the stone-stone gap d satisfies ``d <= 2 t + tol`` (tol: contact
tolerance, >= 0). Equivalently each film, inflated by tol / 2, reaches the
other's: the **mortar bridge** of a contact is the intersection of the two
films of thickness ``h = t + tol / 2``.

For each contact:

* ``normal`` angle on [0, 180) degree, counter-clockwise from the +x axis
  (axial data: a normal and its opposite are the same), from the shortest line
  between the two stones. Where the stones touch or overlap (d = 0, no
  shortest line) the normal is the minor principal axis of the bridge's area
  (the bridge of two touching bodies is thin across the contact and long
  along it); for a bridge without area, the centroid-to-centroid direction.
* ``length``: extent of the bridge along the tangent (the normal turned by
  90 degrees): max - min of the bridge's vertices projected on the tangent.
  Two parallel faces of length L at gap d give L + 2 sqrt(h^2 - d^2 / 4) (the
  films' rounded ends overlap past the faces' ends); two disks of radius R at
  gap d give the lens chord 2 sqrt((R + h)^2 - (R + d / 2)^2).
* ``gap`` d and ``point`` (midpoint of the shortest line, or the bridge
  centroid where the stones touch).

Contacts with the window's bottom and top edges (the platens of the test) are
kept apart: a stone touches an edge where its inflated film reaches it
(gap to the edge <= h); the edge contact's length is the stretch of the edge
covered by that film.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .coating import offset

#: gaps at or below this are "touching" (no usable shortest line), mm
TOUCH_EPS_MM = 1e-9

EDGE_BOTTOM = 0
EDGE_TOP = 1


@dataclass(frozen=True, eq=False)
class Contacts:
    """Contacts of a set of stones (arrays of one row per contact).

    Attributes
    ----------
    i, j : (m,) int
        Indices of the two stones, i < j.
    gap : (m,) float, mm
        Stone-stone distance (0 for touching / overlapping stones).
    length : (m,) float, mm
        Bridge extent along the tangent.
    normal : (m,) float, degree on [0, 180)
    point : (m, 2) float, mm
    edge_stone : (k,) int
        Stone of each platen contact.
    edge_side : (k,) int8
        EDGE_BOTTOM (0) or EDGE_TOP (1).
    edge_gap, edge_length : (k,) float, mm
    """

    i: np.ndarray
    j: np.ndarray
    gap: np.ndarray
    length: np.ndarray
    normal: np.ndarray
    point: np.ndarray
    edge_stone: np.ndarray
    edge_side: np.ndarray
    edge_gap: np.ndarray
    edge_length: np.ndarray

    @property
    def m(self) -> int:
        return len(self.i)

    @property
    def pairs(self) -> np.ndarray:
        return np.column_stack([self.i, self.j]).astype(np.int64)

    def touches(self, n: int, side: int) -> np.ndarray:
        """(n,) bool: stones with a contact on the given edge."""
        out = np.zeros(n, dtype=bool)
        out[self.edge_stone[self.edge_side == side]] = True
        return out


def _ring_moments(geoms: np.ndarray, ref: np.ndarray):
    """Area, centroid and central second moments of each (multi)polygon.

    Shoelace over every ring (exterior CCW, holes CW after orientation),
    coordinates relative to ``ref`` (k, 2) to limit cancellation.
    Returns (A, cx, cy, Sxx, Syy, Sxy), each (k,), with c in absolute mm and
    S = integrals of x'^2, y'^2, x'y' about the centroid.
    """
    k = len(geoms)
    g = shapely.orient_polygons(geoms)
    parts, pidx = shapely.get_parts(g, return_index=True)
    poly = shapely.get_type_id(parts) == 3
    parts, pidx = parts[poly], pidx[poly]
    rings, ridx = shapely.get_rings(parts, return_index=True)
    ridx = pidx[ridx]
    xy, cidx = shapely.get_coordinates(rings, return_index=True)
    owner = ridx[cidx]
    xy = xy - ref[owner]
    same = cidx[:-1] == cidx[1:]
    x0, y0 = xy[:-1][same, 0], xy[:-1][same, 1]
    x1, y1 = xy[1:][same, 0], xy[1:][same, 1]
    o = owner[:-1][same]
    cr = x0 * y1 - x1 * y0
    A = np.bincount(o, cr, k) / 2.0
    Sx = np.bincount(o, (x0 + x1) * cr, k) / 6.0
    Sy = np.bincount(o, (y0 + y1) * cr, k) / 6.0
    Iyy = np.bincount(o, cr * (x0 * x0 + x0 * x1 + x1 * x1), k) / 12.0
    Ixx = np.bincount(o, cr * (y0 * y0 + y0 * y1 + y1 * y1), k) / 12.0
    Ixy = np.bincount(o, cr * (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0), k) / 24.0
    with np.errstate(invalid="ignore", divide="ignore"):
        cx, cy = Sx / A, Sy / A
    sxx = Iyy - A * cx * cx
    syy = Ixx - A * cy * cy
    sxy = Ixy - A * cx * cy
    return A, cx + ref[:, 0], cy + ref[:, 1], sxx, syy, sxy


def _pairs_within(stones, bnd, reach: float):
    """Stone pairs ``a < b`` whose gap is at most ``reach`` (mm): bounding boxes grown by it (STRtree), then
    exact distances; sorted by (a, b). Returns ``(a, b, gap)``."""
    tree = shapely.STRtree(stones)
    grown = shapely.box(bnd[:, 0] - reach, bnd[:, 1] - reach, bnd[:, 2] + reach, bnd[:, 3] + reach)
    a, b = tree.query(grown)
    keep = a < b
    a, b = a[keep].astype(np.int64), b[keep].astype(np.int64)
    gap = shapely.distance(stones[a], stones[b])
    keep = gap <= reach
    a, b, gap = a[keep], b[keep], gap[keep]
    order = np.lexsort((b, a))
    return a[order], b[order], gap[order]


def _normals(stones, a, b, gap, bridge):
    """Unit contact normals and contact points (mm) of the pairs: along the shortest line between stones
    apart; for stones that touch, normal to the bridge's major axis through its centroid (centroid to
    centroid when the bridge has no area)."""
    m = len(a)
    normal_vec = np.zeros((m, 2))
    point = np.zeros((m, 2))
    if not m:
        return normal_vec, point
    line = shapely.shortest_line(stones[a], stones[b])
    lc = shapely.get_coordinates(line).reshape(m, 2, 2)
    v = lc[:, 1] - lc[:, 0]
    d = np.hypot(v[:, 0], v[:, 1])
    sep = gap > TOUCH_EPS_MM
    normal_vec[sep] = v[sep] / d[sep, None]
    point[:] = 0.5 * (lc[:, 0] + lc[:, 1])
    touch = np.flatnonzero(~sep)
    if len(touch):
        ref = point[touch]
        A, cx, cy, sxx, syy, sxy = _ring_moments(bridge[touch], ref)
        major = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
        nrm = major + 0.5 * np.pi
        normal_vec[touch] = np.column_stack([np.cos(nrm), np.sin(nrm)])
        ok = A > 0
        point[touch[ok]] = np.column_stack([cx, cy])[ok]
        if not ok.all():
            # degenerate bridge (no area): centroid-to-centroid direction
            bad = touch[~ok]
            ca = shapely.get_coordinates(shapely.centroid(stones[a[bad]]))
            cb = shapely.get_coordinates(shapely.centroid(stones[b[bad]]))
            v = cb - ca
            normal_vec[bad] = v / np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-300)[:, None]
    return normal_vec, point


def _bridge_lengths(bridge, normal_vec) -> np.ndarray:
    """Each bridge's extent along the tangent of its contact (mm); 0 for an empty bridge."""
    m = len(normal_vec)
    length = np.zeros(m)
    if m:
        xy, idx = shapely.get_coordinates(bridge, return_index=True)
        if len(idx):
            tang = np.column_stack([-normal_vec[:, 1], normal_vec[:, 0]])
            s = np.einsum("ij,ij->i", xy, tang[idx])
            hi = np.full(m, -np.inf)
            lo = np.full(m, np.inf)
            np.maximum.at(hi, idx, s)
            np.minimum.at(lo, idx, s)
            has = np.isfinite(hi)
            length[has] = hi[has] - lo[has]
    return length


def _platen_contacts(films, bnd, window, h: float):
    """Stones within ``h`` (mm) of the bottom or top edge: lists per edge of the stone indices, the edge,
    the gap (mm, >= 0) and the length of the film on the edge (mm)."""
    xmin, ymin, xmax, ymax = window
    es, side, egap, elen = [], [], [], []
    for sd, g in ((EDGE_BOTTOM, bnd[:, 1] - ymin), (EDGE_TOP, ymax - bnd[:, 3])):
        hit = np.flatnonzero(g <= h)
        if len(hit) == 0:
            continue
        y = ymin if sd == EDGE_BOTTOM else ymax
        edge = shapely.linestrings([[xmin, y], [xmax, y]])
        seg = shapely.intersection(films[hit], edge)
        eb = shapely.bounds(seg)
        ln = np.where(np.isfinite(eb[:, 0]), eb[:, 2] - eb[:, 0], 0.0)
        es.append(hit)
        side.append(np.full(len(hit), sd, np.int8))
        egap.append(np.maximum(g[hit], 0.0))
        elen.append(ln)
    return es, side, egap, elen


def find_contacts(
    stones: np.ndarray,
    window: tuple[float, float, float, float],
    film: float,
    tol: float = 0.0,
    quad_segs: int = 4,
) -> Contacts:
    """All stone-stone and stone-platen contacts (see module docstring).

    Parameters
    ----------
    stones : array of shapely Polygons (stone cores inside the window), mm
    window : (xmin, ymin, xmax, ymax), mm
    film : mortar film thickness t > 0, mm
    tol : contact tolerance >= 0, mm (films merge when gap <= 2 t + tol)
    quad_segs : segments per quarter circle of the films' round joins
    """
    stones = np.asarray(stones, dtype=object)
    h = film + 0.5 * tol
    reach = 2.0 * film + tol
    bnd = shapely.bounds(stones)
    a, b, gap = _pairs_within(stones, bnd, reach)
    films = offset(stones, h, quad_segs=quad_segs)
    bridge = shapely.intersection(films[a], films[b]) if len(a) else np.empty(0, object)
    normal_vec, point = _normals(stones, a, b, gap, bridge)
    ang = np.degrees(np.arctan2(normal_vec[:, 1], normal_vec[:, 0])) % 180.0
    ang[ang >= 180.0] -= 180.0
    length = _bridge_lengths(bridge, normal_vec)
    es, side, egap, elen = _platen_contacts(films, bnd, window, h)
    cat = lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros(0, dt)  # noqa: E731
    return Contacts(
        i=a,
        j=b,
        gap=np.asarray(gap, float),
        length=length,
        normal=ang,
        point=point,
        edge_stone=cat(es, np.int64),
        edge_side=cat(side, np.int8),
        edge_gap=cat(egap, float),
        edge_length=cat(elen, float),
    )
