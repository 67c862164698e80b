"""Geometry for the mesh stage: cleaned stone/mortar faces as a planar straight-line graph.

Units: mm. Everything here is shapely and numpy; gmsh only sees the result
(:class:`PlanarGraph`): unique points, unique straight segments and faces
given as closed loops of point ids, each face labelled stone (with its particle
id) or mortar. Because every face boundary is made of the *same* segments, the
mesh built on it is conforming across stone/mortar and stone/stone interfaces.

Pipeline (:func:`build_geometry`):

1. stones = ``Packing.window_polygons()`` in window-local coordinates (origin
   at the window's lower-left corner), snapped to a grid of ``snap`` mm
   (merges vertices closer than that: drops tiny edges);
2. overlaps between stones (rigid-body penetration) are given to the
   lower-index stone;
3. coated region = union of films (``pfcmc.coating.coated_union``), closed
   morphologically with radius ``closing`` (fills the cusps and slivers of
   air where two films barely touch), clipped to the window;
4. optional ``film_margin``: mortar kept only within that distance of the
   bridges (regions where the films of two different stones overlap) and of
   the loaded edges (bottom and top of the window);
5. mortar = coated - stones; boundaries noded and polygonized; faces smaller
   than ``min_face_area`` dropped (they are numerical debris); air faces are not
   kept (air is not meshed, so no vertex ends up inside a hole);
6. faces that do not link the bottom edge to the top edge through shared
   segments (a shared vertex is a hinge) are dropped (:func:`connected_faces`).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from . import coating
from .errors import GeometryError, MeshError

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
    gap : (m,) float, for each segment on a stone boundary the distance of its
        midpoint to the nearest *other* stone (inf where none within 4 t), mm
    on_stone : (m,) bool, segment lies on a stone boundary
    info : dict of diagnostics (areas in mm^2, counts)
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

    @property
    def n_faces(self) -> int:
        return len(self.loops)

    def face_polygons(self) -> list:
        """Faces as shapely polygons (window-local coordinates)."""
        out = []
        for rings in self.loops:
            shell = self.points[rings[0]]
            holes = [self.points[r] for r in rings[1:]]
            out.append(shapely.Polygon(shell, holes))
        return out

    def face_areas(self) -> np.ndarray:
        return shapely.area(np.array(self.face_polygons(), dtype=object))


def _explode(geoms, ids=None):
    """Split (Multi)Polygons / collections into Polygons; carry ids along."""
    geoms = np.asarray(geoms, dtype=object)
    parts, index = shapely.get_parts(geoms, return_index=True)
    keep = shapely.get_type_id(parts) == 3  # Polygon
    parts, index = parts[keep], index[keep]
    if ids is None:
        return parts
    return parts, np.asarray(ids)[index]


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


def bridges(stones, ids, t: float):
    """Regions where the films of two different stones overlap (mortar bridges).

    Returns a (Multi)Polygon (film overlap lenses, stones excluded).
    """
    f = np.asarray(coating.films(list(stones), t), dtype=object)
    tree = shapely.STRtree(f)
    a, b = tree.query(f, predicate="intersects")
    sel = (a < b) & (np.asarray(ids)[a] != np.asarray(ids)[b])
    if not np.any(sel):
        return shapely.Polygon()
    a, b = a[sel], b[sel]
    st = np.asarray(stones, dtype=object)
    lens = shapely.intersection(f[a], f[b])
    # a lens lies within t of its two stones: only they can overlap it
    lens = shapely.difference(shapely.difference(lens, st[a]), st[b])
    return shapely.union_all(lens)


def coated_region(stones, ids, t: float, width: float, height: float, closing: float,
                  film_margin: float | None, snap: float):
    """Stones plus mortar, in window-local coordinates (see module doc, steps 3-4).

    Assumption (closing): binder wets the cusp where two films meet; a
    morphological closing of radius ``closing`` fills cusps narrower than that
    (a meniscus) and removes the slivers of air that would force tiny elements.
    The closing is applied only within ``2 closing`` of a bridge (film
    overlap), so it never joins two films that do not overlap.
    Assumption (film_margin): free coating farther than ``film_margin`` from any
    bridge or loaded edge carries almost no load (issue 5); removing it is an
    approximation whose effect on |E*| the mesh study measures.
    """
    win = shapely.box(0.0, 0.0, width, height)
    stones_u = shapely.union_all(stones)
    coated = coating.coated_union(list(stones), t, None)
    br = bridges(stones, ids, t) if (closing > 0 or film_margin is not None) else None
    if closing > 0 and not br.is_empty:
        # only fill next to existing bridges: the closing must not join films
        # that do not overlap (that would invent contacts); working on the
        # neighbourhood of the bridges only also keeps it cheap
        near = br.buffer(2.0 * closing, quad_segs=coating.QUAD_SEGS)
        local = coated.intersection(near.buffer(2.0 * closing, quad_segs=coating.QUAD_SEGS))
        closed = local.buffer(closing, quad_segs=coating.QUAD_SEGS).buffer(-closing, quad_segs=coating.QUAD_SEGS)
        added = closed.difference(coated).intersection(near)
        coated = coated.union(added)
    coated = coated.intersection(win)
    if film_margin is not None:
        keep = shapely.union_all([
            br.buffer(film_margin, quad_segs=coating.QUAD_SEGS) if not br.is_empty else shapely.Polygon(),
            shapely.box(0.0, 0.0, width, min(film_margin, height)),
            shapely.box(0.0, max(height - film_margin, 0.0), width, height),
        ])
        coated = coated.intersection(keep)
    coated = shapely.set_precision(_polygonal(coated), snap)
    return _polygonal(shapely.union(_polygonal(coated), stones_u, grid_size=snap))


def _gaps(stones, ids, seg_mid, on_stone_owner, t):
    """Distance of each stone-boundary segment midpoint to the nearest other stone (mm)."""
    gap = np.full(len(seg_mid), np.inf)
    idx = np.flatnonzero(on_stone_owner >= 0)
    if len(idx) == 0:
        return gap
    pts = shapely.points(seg_mid[idx])
    tree = shapely.STRtree(stones)
    p, s = tree.query(pts, predicate="dwithin", distance=4.0 * t)
    own = on_stone_owner[idx[p]]
    other = np.asarray(ids)[s] != own
    p, s = p[other], s[other]
    d = shapely.distance(pts[p], stones[s])
    np.minimum.at(gap, idx[p], d)
    return gap


def planar_graph(stones, ids, coated, width: float, height: float, t: float,
                 min_face_area: float, snap: float, origin=(0.0, 0.0)) -> PlanarGraph:
    """Node all boundaries, polygonize, label faces (module doc, step 5)."""
    lines = list(shapely.boundary(np.asarray(stones, dtype=object)))
    lines.append(shapely.boundary(coated))
    # snap-rounding overlay: every vertex and intersection on the snap grid,
    # the linework noded; distinct vertices are then at least ``snap`` apart
    noded = shapely.union_all([ls for g in lines for ls in shapely.get_parts(g)], grid_size=snap)
    coords, li = shapely.get_coordinates(shapely.get_parts(noded), return_index=True)
    pts, inv = np.unique(coords, axis=0, return_inverse=True)
    inv = inv.ravel()
    pts0 = pts.copy()
    # the window size need not be a multiple of the grid: put the grid row /
    # column nearest to each window edge exactly on it (moves < snap / 2)
    for col, val in ((0, width), (1, height), (0, 0.0), (1, 0.0)):
        pts[np.abs(pts[:, col] - val) <= 0.5 * snap * (1 + 1e-9), col] = val
    same = li[1:] == li[:-1]
    seg = np.stack([inv[:-1][same], inv[1:][same]], axis=1)
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = np.unique(np.sort(seg, axis=1), axis=0)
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

    key = {tuple(p): i for i, p in enumerate(pts0.tolist())}
    loops = []
    for f in faces:
        rings = [shapely.get_exterior_ring(f)] + list(shapely.get_interior_ring(f, np.arange(shapely.get_num_interior_rings(f))))
        loop = []
        for r in rings:
            c = shapely.get_coordinates(r)[:-1]
            loop.append(np.array([key[tuple(q)] for q in c.tolist()], dtype=np.int64))
        loops.append(loop)

    # which segments lie on a stone boundary, and whose
    mid = 0.5 * (pts[seg[:, 0]] + pts[seg[:, 1]])
    owner = np.full(len(seg), -1, dtype=np.int64)
    sb = shapely.boundary(np.asarray(stones, dtype=object))
    btree = shapely.STRtree(sb)
    tol = snap
    m_i, b_i = btree.query(shapely.points(mid), predicate="dwithin", distance=tol)
    owner[m_i] = np.asarray(ids)[b_i]
    gap = _gaps(np.asarray(stones, dtype=object), ids, mid, owner, t)
    info = {
        "n_points": len(pts),
        "n_segments": len(seg),
        "n_faces": len(faces),
        "n_small_faces_dropped": n_small,
        "n_air_faces": n_air,
        "min_segment_mm": float(np.min(np.linalg.norm(pts[seg[:, 1]] - pts[seg[:, 0]], axis=1))) if len(seg) else float("nan"),
    }
    return PlanarGraph(points=pts, segments=seg, loops=loops, phase=phase, particle=particle,
                       size=(float(width), float(height)), origin=tuple(float(o) for o in origin),
                       gap=gap, on_stone=owner >= 0, info=info)


def _segment_lookup(graph: PlanarGraph) -> dict:
    return {(int(a), int(b)): i for i, (a, b) in enumerate(graph.segments.tolist())}


def face_segments(graph: PlanarGraph, lookup: dict | None = None) -> list:
    """For each face and ring: signed segment references (index + 1, negative = reversed)."""
    lookup = lookup or _segment_lookup(graph)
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
                       gap=graph.gap, on_stone=graph.on_stone, info=dict(graph.info))


def build_geometry(packing, film: float, closing: float, film_margin: float | None,
                   snap: float, min_face_area: float, segment_length: float | None = None) -> PlanarGraph:
    """Cleaned planar graph of the stones and mortar of ``packing``'s window.

    Parameters (all mm): ``film`` t, ``closing`` radius, ``film_margin`` (None:
    keep all the coating), ``snap`` grid, ``min_face_area`` (mm^2),
    ``segment_length``: stone outlines are split into segments no longer than
    this, so that each segment's bridge gap is local (None: no split).
    """
    xmin, ymin, xmax, ymax = packing.window
    w, h = xmax - xmin, ymax - ymin
    ids, polys = packing.window_polygons()
    if len(polys) == 0:
        raise GeometryError("no stone inside the window")
    polys = shapely.transform(np.asarray(polys, dtype=object), lambda c: c - np.array([xmin, ymin]))
    min_area = max(min_face_area, 0.0)
    if segment_length is not None:
        polys = shapely.segmentize(polys, segment_length)
    ids, stones = clean_stones(ids, polys, snap, min_area)
    coated = coated_region(stones, ids, film, w, h, closing, film_margin, snap)
    g = planar_graph(stones, ids, coated, w, h, film, min_face_area, snap, origin=(xmin, ymin))
    g.info.update({
        "stone_area_mm2": float(shapely.area(shapely.union_all(stones))),
        "coated_area_mm2": float(coated.area),
    })
    return g
