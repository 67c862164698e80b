"""Geometry for the mesh stage: cleaned stone/mortar faces as a planar straight-line graph.

Units: mm. Everything here is shapely and numpy; gmsh only sees the result
(:class:`PlanarGraph`): unique points, unique straight segments and faces
given as closed loops of point ids, each face labelled stone (with its particle
id) or mortar. Because every face boundary is made of the *same* segments, the
mesh built on it is conforming across stone/mortar and stone/stone interfaces.

Pipeline (:func:`build_geometry`):

1. stones = ``Packing.window_polygons()`` in window-local coordinates (origin
   at the window's lower-left corner); vertices closer than ``edge_snap`` to
   a window edge moved onto it (:func:`snap_to_window`: a face that grazes
   the window edge would leave a sliver wedge there); snapped to a grid of
   ``snap`` mm (merges vertices closer than that: drops tiny edges);
2. overlaps between stones (rigid-body penetration) are given to the
   lower-index stone; stones closer than the contact gap g are separated by
   a mortar layer of thickness g (:func:`contact_layers`: the higher-index
   stone of the pair is trimmed);
3. coated region = union of films (``pfcmc.microstructure.coating.coated_union``), closed
   morphologically with radius ``closing`` (fills the cusps and slivers of
   air where two films barely touch; computed bridge zone by bridge zone,
   :func:`_closing_added`), clipped to the window, its vertices
   within ``edge_snap`` of a window edge moved onto it;
4. optional ``film_margin``: mortar kept only within that distance of the
   bridge zones (points within 2 t + snap of both stones of a pair closer
   than that, :func:`bridges`) and of the loaded edges (bottom and top of the
   window); every bridge zone is kept whole;
5. mortar = coated - stones; boundaries noded and polygonized; faces smaller
   than ``min_face_area`` dropped (they are numerical debris); air faces are not
   kept (air is not meshed, so no vertex ends up inside a hole);
6. faces that do not link the bottom edge to the top edge through shared
   segments (a shared vertex is a hinge) are dropped (:func:`connected_faces`).
"""
from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..microstructure import coating
from ..errors import GeometryError, MeshError

log = logging.getLogger(__name__)

PHASE_AGGREGATE = 0
PHASE_MORTAR = 1


@dataclass(frozen=True, eq=False)
class PlanarGraph:
    """Faces of the microstructure on shared straight segments (window-local mm).

    Attributes
    ----------
    points : (n, 2) float array, mm, window-local (origin at window lower-left)
    segments : (m, 2) int array of point ids (each undirected segment once)
    loops : list (one per face) of lists of int arrays: point ids of the
        exterior ring then of each hole, not closed
    phase : (n_faces,) int8, PHASE_AGGREGATE or PHASE_MORTAR
    particle : (n_faces,) int, stone id (index in Packing.polygons), -1 for mortar
    size : (width, height) of the window, mm
    origin : (xmin, ymin) of the window in packing coordinates, mm
    gap : (m,) float, for each segment on a stone boundary its smallest
        distance to the nearest *other* stone (inf where none within 4 t), mm
        (:data:`GAP_FROM`)
    on_stone : (m,) bool, segment lies on a stone boundary
    info : dict of diagnostics (areas in mm^2, counts)
    stones : (k,) object array of the cleaned stone polygons (window-local),
        or None; ``stone_ids`` their ids. Used to measure gaps of refined segments.
    """

    points: np.ndarray
    segments: np.ndarray
    loops: list
    phase: np.ndarray
    particle: np.ndarray
    size: tuple[float, float]
    origin: tuple[float, float]
    gap: np.ndarray
    on_stone: np.ndarray
    info: dict = field(default_factory=dict)
    stones: np.ndarray | None = None
    stone_ids: np.ndarray | None = None

    @property
    def n_faces(self) -> int:
        return len(self.loops)

    def face_polygons(self) -> list:
        """Faces as shapely polygons (window-local coordinates)."""
        return list(self._face_polygon_array())

    def _face_polygon_array(self) -> np.ndarray:
        """Faces as an object array of polygons, built in two vectorised calls.

        Same polygons, bit for bit, as ``shapely.Polygon(shell, holes)`` per face:
        each ring gets its point coordinates and is closed by repeating its first point.
        """
        if not self.loops:
            return np.empty(0, dtype=object)
        rings = [r for rr in self.loops for r in rr]
        ring_len = np.fromiter((len(r) for r in rings), np.int64, len(rings))
        face_of_ring = np.repeat(np.arange(len(self.loops)), [len(rr) for rr in self.loops])
        xy = self.points[np.concatenate(rings)]
        lr = shapely.linearrings(xy, indices=np.repeat(np.arange(len(rings)), ring_len))
        return shapely.polygons(lr, indices=face_of_ring)

    def face_areas(self) -> np.ndarray:
        return shapely.area(self._face_polygon_array())


def _explode(geoms, ids=None):
    """Split (Multi)Polygons / collections into Polygons; carry ids along."""
    geoms = np.asarray(geoms, dtype=object)
    parts, index = shapely.get_parts(geoms, return_index=True)
    # collections nested in collections (make_valid returns a collection of
    # a MultiPolygon and lines): flatten until only simple parts are left
    while np.any(np.isin(shapely.get_type_id(parts), (4, 5, 6, 7))):
        parts, sub = shapely.get_parts(parts, return_index=True)
        index = index[sub]
    keep = shapely.get_type_id(parts) == 3  # Polygon
    parts, index = parts[keep], index[keep]
    if ids is None:
        return parts
    return parts, np.asarray(ids)[index]


def snap_to_window(geoms, width: float, height: float, tol: float):
    """Move every vertex closer than ``tol`` to a window edge (x = 0, x = width, y = 0, y = height) onto it.

    Why: a stone face or film outline that meets the window edge at a grazing
    angle alpha leaves a wedge of angle alpha between itself and the edge
    (stones resting against the box wall, films of stones resting t from it:
    contact_radius study, 0.04 degree over 3 mm), which no mesh can fill with
    good elements. After the move a boundary closer than ``tol`` to the edge
    lies on it; what is left meets the edge at alpha >= asin(tol / L) for a
    face of length L. The material moved is a strip thinner than ``tol`` along
    the edge (given to whichever side the face bounds); load paths are kept:
    a stone or film touching the edge still touches it. Returns valid
    polygonal geometries (the moved rings are repaired with make_valid).
    """
    if not (tol > 0):
        return geoms

    def move(c):
        c = c.copy()
        for col, val in ((0, 0.0), (0, width), (1, 0.0), (1, height)):
            c[np.abs(c[:, col] - val) < tol, col] = val
        return c

    out = shapely.transform(geoms, move)
    bad = ~shapely.is_valid(np.atleast_1d(np.asarray(out, dtype=object)))
    if np.ndim(out) == 0:
        return _polygonal(shapely.make_valid(out)) if bad[0] else out
    out = np.asarray(out, dtype=object)
    out[bad] = [_polygonal(shapely.make_valid(g)) for g in out[bad]]
    return out


def _polygonal(g):
    """Polygonal part of a geometry as a (Multi)Polygon (drop lines/points)."""
    parts = _explode([g])
    parts = parts[shapely.area(parts) > 0]
    return shapely.multipolygons(list(parts)) if len(parts) else shapely.Polygon()


def clean_stones(ids, polys, snap: float, min_area: float):
    """Snap stones to the grid, remove mutual overlaps (lower index wins), drop debris.

    Assumption: stone-stone overlaps are rigid-body penetration artefacts of
    the deposition (a fraction of the film thickness); giving the overlap to one
    of the two stones changes stone areas by that artefact only.
    Returns ``(ids, polygons)`` of valid, pairwise interior-disjoint polygons.
    """
    if len(polys) == 0:
        raise GeometryError("no stone inside the window")
    g = shapely.set_precision(np.asarray(polys, dtype=object), snap)
    g, ids = _explode(g, ids)
    ok = shapely.area(g) > min_area
    g, ids = g[ok], ids[ok]
    tree = shapely.STRtree(g)
    a, b = tree.query(g, predicate="overlaps")
    # 'overlaps' misses containment; add 'contains' pairs
    c, d = tree.query(g, predicate="contains")
    a, b = np.concatenate([a, c]), np.concatenate([b, d])
    sel = a < b  # pair (a, b): b loses the overlap to a
    a, b = a[sel], b[sel]
    g = g.copy()
    for j in np.unique(b):
        winners = g[a[b == j]]
        g[j] = shapely.difference(g[j], shapely.union_all(winners, grid_size=snap), grid_size=snap)
    g, ids = _explode(g, ids)
    ok = shapely.area(g) > min_area
    g, ids = g[ok], ids[ok]
    if len(g) == 0:
        raise GeometryError("no stone left in the window after cleaning")
    return ids, g


#: polygon segments per quarter circle of the bridge-zone buffers
_ZONE_QUAD_SEGS = 16


def bridge_pairs(stones, ids, t: float, tol: float = 0.0) -> np.ndarray:
    """Pairs ``(i, j)`` (indices into ``stones``, i < j, different stone ids) closer than 2 t + tol.

    Exact polygon distances (no buffer polygon): a pair whose gap is a hair
    below 2 t (stones deposited with contact radius t rest there) is found
    whatever the vertex layout, unlike an overlap test of polygonal films.
    """
    st = np.asarray(stones, dtype=object)
    tree = shapely.STRtree(st)
    a, b = tree.query(st, predicate="dwithin", distance=2.0 * t + tol)
    sel = (a < b) & (np.asarray(ids)[a] != np.asarray(ids)[b])
    return np.stack([a[sel], b[sel]], axis=1)


def bridges(stones, ids, t: float, tol: float = 0.0):
    """Bridge zones: for every pair of stones closer than 2 t + tol, the points within 2 t + tol of both.

    Returns a (Multi)Polygon (stones excluded). Each zone contains the whole
    mortar bridge of its pair: the closest-approach segment (length < 2 t)
    and, on each stone, the arc of boundary closer than 2 t to the other
    stone, so a zone always touches both its stones along a positive length.
    Assumption: the load-carrying mortar between two stones is the mortar
    within 2 t (two film thicknesses) of both; the buffers are inflated by
    1 / cos(pi / (4 q)) so that their chords never fall inside the exact
    2 t offset. ``tol`` (mm): the geometry passes its snap grid, because
    snap rounding closes air gaps narrower than the grid anyway; making those
    pairs bridges explicitly keeps the result independent of vertex layout.
    """
    pairs = bridge_pairs(stones, ids, t, tol)
    if len(pairs) == 0:
        return shapely.Polygon()
    st = np.asarray(stones, dtype=object)
    r = (2.0 * t + tol) / np.cos(np.pi / (4 * _ZONE_QUAD_SEGS))
    used = np.unique(pairs)
    buf = np.empty(len(st), dtype=object)
    buf[used] = coating.offset(st[used], r, quad_segs=_ZONE_QUAD_SEGS)
    a, b = pairs[:, 0], pairs[:, 1]
    zone = shapely.intersection(buf[a], buf[b])
    return shapely.difference(shapely.union_all(zone), shapely.union_all(st[used]))


def _closing_added(stones, ids, t: float, closing: float, snap: float):
    """What the closing of radius ``closing`` adds to the coated region inside the bridge zones, zone by zone.

    For every bridge pair i (:func:`bridge_pairs`) with zone Z_i (the lens of
    :func:`bridges`, stones not removed: the result lies outside the coated
    region C, which holds every stone): ``(closing(S_i) ∩ Z_i) - S_i``, where
    S_i is C inside B_i, the bounding box of Z_i grown by 2 ``closing`` + 4
    ``snap``. The pieces are united with ``disjoint_subset_union_all``.

    Why it is the global result (exact arithmetic): whether a point x belongs
    to the closing of a set A (dilation by r, then erosion by r) depends only
    on A within 2 r of x: x is in the erosion iff the disc D(x, r) lies in the
    dilation, and whether a point y of D(x, r) is in the dilation depends on A
    within D(y, r) ⊂ D(x, 2 r). For x in Z_i that disc lies inside B_i, where
    S_i = C, so closing(S_i) and closing(C) agree on Z_i; and S_i = C on Z_i.
    The union over i is therefore ``(closing(C) - C) ∩ union_i Z_i``, what the
    previous global formulation (one closing of C near all the bridges, then
    ``- C ∩ bridges``) added. The 4 ``snap`` beyond 2 r keep the box edges
    away from the polygonal buffers' chords. S_i is computed as the films of
    the stones within t of B_i (the same region as C there), clipped to B_i:
    small geometries, independent of the window size, instead of overlays of
    the window-wide coating (~12k vertices, ~300 holes on a full window).

    In floating point GEOS orders the overlays differently, so the graph is the
    same only up to snap rounding. Measured against the global code (frozen
    copy tests/reference/mesh_geometry_v0.py; tests/meshing/test_mesh_geometry_identity.py,
    results/bench_meshgeom.md): the added region equals the global closing of
    the whole coated region to ~1e-13 mm^2 inside the old bridge region and
    reaches less than 1 um beyond it (the old ``union_all`` of the zones is
    quantised by GEOS's robustness fallback); on the full 100 x 150 mm
    deposited windows 3-4 of ~22k points differ, the linework moves by at most
    1 snap, the mortar area by ~7e-7 relative; the fidelity window (30 x 45 mm)
    is unchanged point for point and face for face; |E*| on a full window
    (draft preset, P2) changed by -2.1e-5 relative, 0 on the fidelity window.
    build_geometry of a full deposited window: 3.9-4.0 -> 1.8-1.9 s CPU
    (results/bench_meshgeom.md, 2 shared cores at load ~2). Returns a
    (Multi)Polygon or None.
    """
    pairs = bridge_pairs(stones, ids, t, snap)
    if len(pairs) == 0:
        return None
    st = np.asarray(stones, dtype=object)
    r = (2.0 * t + snap) / np.cos(np.pi / (4 * _ZONE_QUAD_SEGS))
    used = np.unique(pairs)
    buf = np.empty(len(st), dtype=object)
    buf[used] = coating.offset(st[used], r, quad_segs=_ZONE_QUAD_SEGS)
    zone = shapely.intersection(buf[pairs[:, 0]], buf[pairs[:, 1]])
    b = shapely.bounds(zone)
    m = 2.0 * closing + 4.0 * snap
    boxes = shapely.box(b[:, 0] - m, b[:, 1] - m, b[:, 2] + m, b[:, 3] + m)
    q = coating.QUAD_SEGS
    i, s = shapely.STRtree(st).query(boxes, predicate="dwithin", distance=t)
    has = np.unique(i)  # every box holds its own pair's stones: all of them
    films = coating.offset(shapely.geometrycollections(st[s], indices=i)[has], t, quad_segs=q, join_style="round")
    local = shapely.intersection(films, boxes[has])
    closed = coating.offset(coating.offset(local, closing, quad_segs=q), -closing, quad_segs=q)
    add = shapely.difference(shapely.intersection(closed, zone[has]), local)
    add = _explode(add[~shapely.is_empty(add)])
    add = add[shapely.area(add) > 0]
    return shapely.disjoint_subset_union_all(add) if len(add) else None


def coated_region(stones, ids, t: float, width: float, height: float, closing: float,
                  film_margin: float | None, snap: float, edge_snap: float = 0.0, stones_union=None):
    """Stones plus mortar, in window-local coordinates (see module doc, steps 3-4).

    Depends on the stones and the physical parameters only (t, closing,
    film_margin, snap), never on element sizes, so that mesh refinement
    refines one fixed geometry.

    Assumption (closing): binder wets the cusp where two films meet; a
    morphological closing of radius ``closing`` fills cusps narrower than that
    (a meniscus) and removes the slivers of air that would force tiny elements
    (and the hairline necks left where polygonal films of a pair closer than
    2 t miss each other by their chord error). The material it adds is kept
    only inside the bridge zones (:func:`bridges`: within 2 t of both stones
    of a pair closer than 2 t + snap), so it never joins two films whose stones
    are farther apart (that would invent contacts).
    Assumption (film_margin): free coating farther than ``film_margin`` from any
    bridge zone or loaded edge carries almost no load; removing it
    is an approximation whose effect on |E*| the fidelity study measures.
    Every bridge zone is kept whole, so no bridge is cut from its stones.
    ``stones_union``: ``shapely.union_all(stones)`` when the caller has it already.
    """
    win = shapely.box(0.0, 0.0, width, height)
    stones_u = shapely.union_all(stones) if stones_union is None else stones_union
    coated = coating.coated_union(list(stones), t, None)
    if closing > 0:
        added = _closing_added(stones, ids, t, closing, snap)
        if added is not None:
            coated = coated.union(added)
    coated = coated.intersection(win)
    if film_margin is not None:
        br = bridges(stones, ids, t, snap)
        keep = shapely.union_all([
            br.buffer(film_margin, quad_segs=coating.QUAD_SEGS) if not br.is_empty else shapely.Polygon(),
            shapely.box(0.0, 0.0, width, min(film_margin, height)),
            shapely.box(0.0, max(height - film_margin, 0.0), width, height),
            # the stones themselves: their bare edges then keep the stones'
            # own (already snapped) vertices, so the union below does not
            # re-node them into sliver faces beside the stone outline
            stones_u,
        ])
        coated = coated.intersection(keep)
    coated = snap_to_window(_polygonal(coated), width, height, edge_snap)
    coated = shapely.set_precision(_polygonal(coated), snap)
    return _polygonal(shapely.union(_polygonal(coated), stones_u, grid_size=snap))


#: what the bridge gap of a segment measures: "segment" (smallest distance of
#: the whole segment to the other stone) or "midpoint" (of its midpoint)
GAP_FROM = ("segment", "midpoint")


def _gaps(stones, ids, seg_mid, on_stone_owner, t, seg_ends=None):
    """Distance of each stone-boundary segment to the nearest other stone (mm).

    With ``seg_ends`` ((m, 2, 2) end points): the smallest distance of the
    whole segment, so that a segment reaching into a bridge only at one end
    is still a bridge segment; without: its midpoint's.
    """
    gap = np.full(len(seg_mid), np.inf)
    idx = np.flatnonzero(on_stone_owner >= 0)
    if len(idx) == 0:
        return gap
    if seg_ends is not None:
        pts = shapely.linestrings(seg_ends[idx])
    else:
        pts = shapely.points(seg_mid[idx])
    tree = shapely.STRtree(stones)
    p, s = tree.query(pts, predicate="dwithin", distance=4.0 * t)
    own = on_stone_owner[idx[p]]
    other = np.asarray(ids)[s] != own
    p, s = p[other], s[other]
    d = shapely.distance(pts[p], stones[s])
    np.minimum.at(gap, idx[p], d)
    return gap


def _unique_rows(a: np.ndarray):
    """``np.unique(a, axis=0, return_inverse=True)`` of an (n, 2) float array, inverse raveled.

    Same rows, same (lexicographic: x, then y) order, same inverse; a stable
    ``np.lexsort`` of the two columns instead of numpy's sort of a structured view
    (several times faster). Equal values are equal rows either way; where the two
    could differ (a -0.0 next to a 0.0, NaN) numpy's own ``np.unique`` is used.
    """
    a = np.asarray(a, dtype=np.float64)
    if len(a) == 0 or np.isnan(a).any() or (np.signbit(a) & (a == 0)).any():
        u, inv = np.unique(a, axis=0, return_inverse=True)
        return u, inv.ravel()
    order = np.lexsort((a[:, 1], a[:, 0]))
    b = a[order]
    new = np.empty(len(b), bool)
    new[0] = True
    new[1:] = (b[1:, 0] != b[:-1, 0]) | (b[1:, 1] != b[:-1, 1])
    inv = np.empty(len(a), np.intp)
    inv[order] = np.cumsum(new) - 1
    return b[new], inv


def _unique_pairs(seg: np.ndarray, n_points: int) -> np.ndarray:
    """``np.unique(seg, axis=0)`` of an (m, 2) array of point ids in [0, n_points): the same
    rows in the same lexicographic order, via one 1-D ``np.unique`` of ``a * n + b``."""
    seg = np.asarray(seg, dtype=np.int64).reshape(-1, 2)
    n = np.int64(max(int(n_points), 1))
    k = np.unique(seg[:, 0] * n + seg[:, 1])
    return np.stack([k // n, k % n], axis=1)


def _face_loops(faces, pts0: np.ndarray) -> list:
    """Point ids (rows of ``pts0``, unique rows sorted as ``np.unique(axis=0)`` gives them) of each
    face's exterior ring then holes, not closed; every ring vertex must be a row of ``pts0``.

    One vectorised lookup: unique rows (:func:`_unique_rows`) of the ring vertices stacked under ``pts0``
    leaves ``pts0`` unchanged (same rows, same order; equal coordinates are equal
    rows, as for a dict of coordinate tuples, -0.0 == 0.0), and its inverse indexes it.
    """
    if len(faces) == 0:
        return []
    rings, face_of_ring = shapely.get_rings(faces, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    n_ring = np.bincount(ring_of, minlength=len(rings))
    last = np.cumsum(n_ring) - 1
    open_ = np.ones(len(xy), bool)
    open_[last] = False  # drop each ring's closing point
    xy, ring_of = xy[open_], ring_of[open_]
    u, inv = _unique_rows(np.vstack([pts0, xy]))
    if len(u) != len(pts0):
        raise KeyError("a face vertex is not a point of the noded linework")
    ids = inv[len(pts0):].astype(np.int64)
    bounds = np.cumsum(n_ring - 1)
    loops = [[] for _ in range(len(faces))]
    for r, f in enumerate(face_of_ring.tolist()):
        loops[f].append(ids[bounds[r] - (n_ring[r] - 1):bounds[r]].copy())
    return loops


def planar_graph(stones, ids, coated, width: float, height: float, t: float,
                 min_face_area: float, snap: float, origin=(0.0, 0.0), gap_from: str = "segment") -> PlanarGraph:
    """Node all boundaries, polygonize, label faces (module doc, step 5)."""
    lines = list(shapely.boundary(np.asarray(stones, dtype=object)))
    lines.append(shapely.boundary(coated))
    # snap-rounding overlay: every vertex and intersection on the snap grid,
    # the linework noded; distinct vertices are then at least ``snap`` apart
    noded = shapely.union_all([ls for g in lines for ls in shapely.get_parts(g)], grid_size=snap)
    coords, li = shapely.get_coordinates(shapely.get_parts(noded), return_index=True)
    pts, inv = _unique_rows(coords)
    pts0 = pts.copy()
    # the window size need not be a multiple of the grid: put the grid row /
    # column nearest to each window edge exactly on it (moves < snap / 2)
    for col, val in ((0, width), (1, height), (0, 0.0), (1, 0.0)):
        pts[np.abs(pts[:, col] - val) <= 0.5 * snap * (1 + 1e-9), col] = val
    same = li[1:] == li[:-1]
    seg = np.stack([inv[:-1][same], inv[1:][same]], axis=1)
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = _unique_pairs(np.sort(seg, axis=1), len(pts))
    faces = _explode(shapely.get_parts(shapely.polygonize(list(shapely.get_parts(noded)))))
    areas = shapely.area(faces)
    n_small = int(np.sum(areas <= min_face_area))
    faces = faces[areas > min_face_area]
    rep = shapely.point_on_surface(faces)
    tree = shapely.STRtree(stones)
    f_i, s_i = tree.query(rep, predicate="within")
    particle = np.full(len(faces), -1, dtype=np.int64)
    particle[f_i] = np.asarray(ids)[s_i]
    in_coated = shapely.within(rep, coated)
    phase = np.where(particle >= 0, PHASE_AGGREGATE, PHASE_MORTAR).astype(np.int8)
    keep = (particle >= 0) | in_coated
    n_air = int(np.sum(~keep))
    faces, phase, particle = faces[keep], phase[keep], particle[keep]

    loops = _face_loops(faces, pts0)

    # which segments lie on a stone boundary, and whose
    mid = 0.5 * (pts[seg[:, 0]] + pts[seg[:, 1]])
    owner = np.full(len(seg), -1, dtype=np.int64)
    sb = shapely.boundary(np.asarray(stones, dtype=object))
    btree = shapely.STRtree(sb)
    tol = snap
    m_i, b_i = btree.query(shapely.points(mid), predicate="dwithin", distance=tol)
    owner[m_i] = np.asarray(ids)[b_i]
    gap = _gaps(np.asarray(stones, dtype=object), ids, mid, owner, t, pts[seg] if gap_from == "segment" else None)
    info = {
        "film_mm": float(t),
        "snap_mm": float(snap),
        "gap_from": gap_from,
        "n_points": len(pts),
        "n_segments": len(seg),
        "n_faces": len(faces),
        "n_small_faces_dropped": n_small,
        "n_air_faces": n_air,
        "min_segment_mm": float(np.min(np.linalg.norm(pts[seg[:, 1]] - pts[seg[:, 0]], axis=1))) if len(seg) else float("nan"),
    }
    return PlanarGraph(points=pts, segments=seg, loops=loops, phase=phase, particle=particle,
                       size=(float(width), float(height)), origin=tuple(float(o) for o in origin),
                       gap=gap, on_stone=owner >= 0, info=info,
                       stones=np.asarray(stones, dtype=object), stone_ids=np.asarray(ids))


def _segment_lookup(graph: PlanarGraph) -> dict:
    return {(int(a), int(b)): i for i, (a, b) in enumerate(graph.segments.tolist())}


def _ring_edges(loops):
    """All face rings concatenated: ``(u, v, ring_len)``, the edges ``u[k] -> v[k]`` of every ring
    (each ring closed: its last point links back to its first), ring by ring, face by face."""
    rings = [r for rr in loops for r in rr]
    if not rings:
        z = np.zeros(0, np.int64)
        return z, z, z
    ring_len = np.fromiter((len(r) for r in rings), np.int64, len(rings))
    u = np.concatenate(rings).astype(np.int64, copy=False)
    nxt = np.arange(1, len(u) + 1)
    ends = np.cumsum(ring_len)
    nxt[ends - 1] = ends - ring_len  # np.roll(r, -1) within each ring
    return u, u[nxt], ring_len


def _segment_index(segments: np.ndarray, n_points: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Index in ``segments`` of each undirected edge (u, v), as ``_segment_lookup`` finds it.

    ``_segment_lookup`` keys each row as stored, (a, b), and is asked (min, max);
    a key stored twice maps to its last row. Vectorised: rows keyed a * n + b, sorted
    (stable), searched from the right. Raises KeyError for an edge that is no segment.
    """
    n = np.int64(max(int(n_points), 1))
    seg = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    keys = seg[:, 0] * n + seg[:, 1]
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    q = np.minimum(u, v) * n + np.maximum(u, v)
    pos = np.searchsorted(sk, q, side="right") - 1
    ok = pos >= 0
    ok[ok] = sk[pos[ok]] == q[ok]
    if not np.all(ok):
        k = int(np.flatnonzero(~ok)[0])
        raise KeyError((int(min(u[k], v[k])), int(max(u[k], v[k]))))
    return order[pos]


def face_segments(graph: PlanarGraph, lookup: dict | None = None) -> list:
    """For each face and ring: signed segment references (index + 1, negative = reversed)."""
    if lookup:
        return _face_segments_dict(graph, lookup)
    u, v, ring_len = _ring_edges(graph.loops)
    if len(u) == 0:
        return [[] for _ in graph.loops]
    s = _segment_index(graph.segments, len(graph.points), u, v) + 1
    ref = np.where(u < v, s, -s).tolist()
    out, k, r = [], 0, 0
    for rings in graph.loops:
        fr = []
        for _ in rings:
            m = int(ring_len[r])
            fr.append(ref[k:k + m])
            k += m
            r += 1
        out.append(fr)
    return out


def _face_segments_dict(graph: PlanarGraph, lookup: dict) -> list:
    """:func:`face_segments` with a caller's ``(a, b) -> index`` lookup (edge by edge)."""
    out = []
    for rings in graph.loops:
        fr = []
        for r in rings:
            a, b = r, np.roll(r, -1)
            refs = []
            for u, v in zip(a.tolist(), b.tolist()):
                if u < v:
                    refs.append(lookup[(u, v)] + 1)
                else:
                    refs.append(-(lookup[(v, u)] + 1))
            fr.append(refs)
        out.append(fr)
    return out


def connected_faces(graph: PlanarGraph, refs: list, tol: float) -> np.ndarray:
    """Mask of faces linked to both the bottom (y=0) and top (y=height) edges.

    Links are shared segments (positive length); a shared vertex is a hinge and
    does not count. Raises MeshError when nothing links bottom to top.
    """
    nf = graph.n_faces
    fi, si = [], []
    for f, rings in enumerate(refs):
        for r in rings:
            s = np.abs(np.asarray(r)) - 1
            fi.append(np.full(len(s), f))
            si.append(s)
    fi = np.concatenate(fi) if fi else np.zeros(0, np.int64)
    si = np.concatenate(si) if si else np.zeros(0, np.int64)
    inc = coo_matrix((np.ones(len(fi)), (fi, si)), shape=(nf, len(graph.segments))).tocsr()
    adj = inc @ inc.T
    _, comp = connected_components(adj, directed=False)
    y = graph.points[:, 1]
    sy = y[graph.segments]
    bottom_seg = np.all(np.abs(sy) <= tol, axis=1)
    top_seg = np.all(np.abs(sy - graph.size[1]) <= tol, axis=1)
    f_bot = np.unique(fi[bottom_seg[si]])
    f_top = np.unique(fi[top_seg[si]])
    good = np.intersect1d(comp[f_bot], comp[f_top])
    if len(good) == 0:
        raise MeshError("no stone/mortar path links the bottom edge to the top edge of the window")
    return np.isin(comp, good)


def subgraph(graph: PlanarGraph, keep: np.ndarray) -> PlanarGraph:
    """Graph restricted to the faces in ``keep`` (points/segments left as they are)."""
    idx = np.flatnonzero(keep)
    return PlanarGraph(points=graph.points, segments=graph.segments,
                       loops=[graph.loops[i] for i in idx], phase=graph.phase[idx],
                       particle=graph.particle[idx], size=graph.size, origin=graph.origin,
                       gap=graph.gap, on_stone=graph.on_stone, info=dict(graph.info),
                       stones=graph.stones, stone_ids=graph.stone_ids)


def split_segments(graph: PlanarGraph, max_length) -> PlanarGraph:
    """Same faces with every segment longer than ``max_length`` (mm) cut in equal collinear pieces.

    ``max_length``: one length, or one per segment of ``graph``.
    ``info["split_parent"]`` of the result: the index in ``graph.segments`` of
    each new segment's parent.

    The new points lie on the straight segments (no snapping), so the faces,
    their areas and their adjacency are unchanged: this only gives the mesher
    short segments whose bridge gap (re-measured at each piece's midpoint
    against ``graph.stones``) is local. It is the mesh stage's business and
    may use element sizes; :func:`build_geometry` never does.
    """
    max_length = np.broadcast_to(np.asarray(max_length, float), (len(graph.segments),))
    if not np.all(max_length > 0):
        raise MeshError(f"split_segments: max_length must be > 0 mm, got {np.min(max_length)}")
    pts, seg = graph.points, graph.segments
    length = np.linalg.norm(pts[seg[:, 1]] - pts[seg[:, 0]], axis=1)
    n = np.maximum(1, np.ceil(length / max_length * (1 - 1e-12))).astype(np.int64)
    if np.all(n == 1):
        info = dict(graph.info)
        info["split_parent"] = np.arange(len(seg))
        return dataclasses.replace(graph, info=info)
    # new interior points, segment by segment
    k_tot = int(np.sum(n - 1))
    s_of = np.repeat(np.arange(len(seg)), n - 1)
    first = np.concatenate([[0], np.cumsum(n - 1)[:-1]])
    k = np.arange(k_tot) - first[s_of] + 1
    frac = (k / n[s_of])[:, None]
    # a + (b - a) f: a coordinate shared by both ends (window edges) stays exact
    new_pts = pts[seg[s_of, 0]] + (pts[seg[s_of, 1]] - pts[seg[s_of, 0]]) * frac
    n0 = len(pts)
    # face rings: every edge u -> v of segment s gives u, then (chain of s cut in
    # n[s] pieces) the n[s] - 1 new points in the direction u -> v
    u, v, ring_len = _ring_edges(graph.loops)
    s = _segment_index(seg, n0, u, v)
    ne = n[s]
    fwd = u == seg[s, 0]
    e_of = np.repeat(np.arange(len(u)), ne)
    j = np.arange(int(ne.sum())) - np.repeat(np.cumsum(ne) - ne, ne)
    s_of_e = s[e_of]
    inner = n0 + first[s_of_e] + np.where(fwd[e_of], j - 1, ne[e_of] - 1 - j)
    ring_ids = np.where(j == 0, u[e_of], inner)
    out_len = np.add.reduceat(ne, np.cumsum(ring_len) - ring_len) if len(ring_len) else ring_len
    bounds = np.cumsum(out_len)
    loops, r = [], 0
    for rings in graph.loops:
        out = []
        for _ in rings:
            out.append(ring_ids[bounds[r] - out_len[r]:bounds[r]].copy())
            r += 1
        loops.append(out)
    all_pts = np.vstack([pts, new_pts])
    # pieces of segment s: c_k -> c_k+1 with c_0 = segments[s, 0], c_n = segments[s, 1] and
    # c_k = the k-th new point; an uncut segment keeps its row, a piece is stored (min, max)
    parent = np.repeat(np.arange(len(seg)), n)
    kk = np.arange(len(parent)) - np.repeat(np.cumsum(n) - n, n)
    a_node = np.where(kk == 0, seg[parent, 0], n0 + first[parent] + kk - 1)
    b_node = np.where(kk == n[parent] - 1, seg[parent, 1], n0 + first[parent] + kk)
    cut = (n > 1)[parent]
    new_seg = np.stack([np.where(cut, np.minimum(a_node, b_node), a_node),
                        np.where(cut, np.maximum(a_node, b_node), b_node)], axis=1).astype(np.int64)
    on_stone = graph.on_stone[parent]
    if graph.stones is not None:
        owner = np.full(len(new_seg), -1, dtype=np.int64)
        mid = 0.5 * (all_pts[new_seg[:, 0]] + all_pts[new_seg[:, 1]])
        # owner: the stone whose boundary holds the parent segment
        sb = shapely.boundary(graph.stones)
        btree = shapely.STRtree(sb)
        m_i, b_i = btree.query(shapely.points(mid[on_stone]), predicate="dwithin", distance=1e-9 + 1e-6)
        idx = np.flatnonzero(on_stone)
        owner[idx[m_i]] = graph.stone_ids[b_i]
        _owner_off_outline(owner, on_stone, mid, btree, graph.stone_ids, graph.info["snap_mm"])
        # pieces on a stone boundary whose owner was not found keep the parent's gap
        gap = graph.gap[parent].copy()
        found = owner >= 0
        ends = all_pts[new_seg] if graph.info.get("gap_from", "segment") == "segment" else None
        g_new = _gaps(graph.stones, graph.stone_ids, mid, owner, graph.info["film_mm"], ends)
        gap[found] = g_new[found]
    else:
        gap = graph.gap[parent]
    info = dict(graph.info)
    info["n_segments_split"] = len(new_seg)
    info["split_parent"] = parent
    return PlanarGraph(points=all_pts, segments=new_seg, loops=loops, phase=graph.phase,
                       particle=graph.particle, size=graph.size, origin=graph.origin, gap=gap,
                       on_stone=on_stone, info=info, stones=graph.stones, stone_ids=graph.stone_ids)


def _owner_off_outline(owner, on_stone, mid, btree, stone_ids, snap: float) -> None:
    """Give the stone-boundary pieces that no stone outline holds (``owner`` -1) the nearest outline within ``snap``.

    Why they exist: :func:`planar_graph` nodes the linework on the snap grid, and
    a vertex of another line that meets a stone edge between its vertices (a
    film_margin cut reaching a stone: the bare face then starts there) becomes a
    grid point up to snap / sqrt 2 off that edge; snap rounding bends the stone
    edge through it (so do the grid rows moved onto the window edges, and
    vertices moved there by the edge snap). The graph's stone boundary then
    runs up to about that far from ``graph.stones`` (measured: 356 of 752
    stone-boundary segments, 321 mm, on the fidelity window with film_margin 1;
    none without margin on the fidelity windows of piles 0-2 and the full
    windows of piles 0, 1, whose film outlines never meet a stone; some on the
    small synthetic packings of tests/meshing/test_mesh_geometry_identity.py: a grid
    off the snap grid, Voronoi cells at the window edge). :func:`planar_graph`
    marks a segment ``on_stone`` within ``snap`` of an outline; the same
    tolerance finds the owner here. Without it such a piece kept its parent segment's gap, the
    smallest along the whole parent (``gap_from="segment"``), so every piece of
    a bent stone edge that reaches a bridge at one end was classed bridge:
    103 mm of pieces at bridge size whose own gap is >= 2 t (fidelity window,
    film_margin 1), which the size field grades into the stones. Pieces found
    on an outline within 1e-6 mm keep that owner, so a graph without such
    bends is split exactly as before. Modifies ``owner`` in place.
    """
    lost = np.flatnonzero(on_stone & (owner < 0))
    if len(lost) == 0:
        return
    q, b = btree.query_nearest(shapely.points(mid[lost]), max_distance=snap, all_matches=False)
    owner[lost[q]] = np.asarray(stone_ids)[b]


def contact_layers(ids, stones, gap: float, snap: float, min_area: float):
    """Cleaned stones separated by a mortar layer of at least ``gap`` mm (:func:`pfcmc.microstructure.coating.contact_layer`).

    The trimmed outlines are put back on the snap grid (each vertex moves less
    than snap / sqrt 2, so the layer keeps at least ``gap - 2 snap``; the mesh
    stage requires ``gap >= 4 snap``) and debris below ``min_area`` is dropped.
    Returns ``(ids, stones, report)``, report a dict of
    :class:`pfcmc.microstructure.coating.ContactLayerReport` fields (``contact_*``).
    """
    trimmed, rep = coating.contact_layer(stones, gap)
    if rep.n_trimmed == 0:
        return ids, stones, rep.as_dict()
    g = shapely.set_precision(trimmed, snap)
    g, ids = _explode(g, ids)
    ok = shapely.area(g) > min_area
    return ids[ok], g[ok], rep.as_dict()


def build_geometry(packing, film: float, closing: float, film_margin: float | None,
                   snap: float, min_face_area: float, edge_snap: float = 0.0,
                   gap_from: str = "segment", contact_gap: float = 0.0) -> PlanarGraph:
    """Cleaned planar graph of the stones and mortar of ``packing``'s window.

    Parameters (all mm): ``film`` t, ``closing`` radius, ``film_margin`` (None:
    keep all the coating), ``snap`` grid, ``min_face_area`` (mm^2),
    ``edge_snap`` (:func:`snap_to_window`; 0 leaves boundaries as they are);
    ``gap_from`` (:data:`GAP_FROM`: how a segment's bridge gap is measured);
    ``contact_gap`` (the mortar layer between touching stones,
    :func:`contact_layers`; 0 leaves touching stones touching). No
    element size enters: the mesh stage refines this one geometry
    (:func:`split_segments` then the size field), so refinement only refines.
    """
    xmin, ymin, xmax, ymax = packing.window
    w, h = xmax - xmin, ymax - ymin
    ids, polys = packing.window_polygons()
    if len(polys) == 0:
        raise GeometryError("no stone inside the window")
    polys = shapely.transform(np.asarray(polys, dtype=object), lambda c: c - np.array([xmin, ymin]))
    min_area = max(min_face_area, 0.0)
    polys = snap_to_window(polys, w, h, edge_snap)
    ids, stones = clean_stones(ids, polys, snap, min_area)
    ids, stones, layer_report = contact_layers(ids, stones, contact_gap, snap, min_area)
    # not disjoint_subset_union_all: cleaned stones may still overlap by sub-grid slivers (the overlap
    # removal is snap-rounded; 3 pairs, 8e-4 mm^2, on a 400-cell Voronoi window), which breaks its
    # precondition; with film_margin the stones' union shapes the bare stone edges (measured: stone
    # faces 0.35 mm^2 off the frozen code's on that window)
    stones_u = shapely.union_all(stones)
    coated = coated_region(stones, ids, film, w, h, closing, film_margin, snap, edge_snap, stones_union=stones_u)
    if gap_from not in GAP_FROM:
        raise MeshError(f"gap_from must be one of {GAP_FROM}, got {gap_from!r}")
    g = planar_graph(stones, ids, coated, w, h, film, min_face_area, snap, origin=(xmin, ymin), gap_from=gap_from)
    g.info.update(layer_report)
    g.info.update({
        "contact_gap_mm": float(contact_gap),
        "stone_area_mm2": float(shapely.area(stones_u)),
        "coated_area_mm2": float(coated.area),
    })
    return g
