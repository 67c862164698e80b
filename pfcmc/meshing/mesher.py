"""Mesh stage: `Mesh` dataclass (geometry -> triangles) and ``mesh()``.

Units: mm. Phases: 0 = aggregate (stone), 1 = mortar. Air voids are not meshed.

``mesh(packing, params)`` builds the cleaned planar straight-line graph of
stones and mortar with shapely (:mod:`pfcmc.meshing.graph`), hands gmsh's built-in
kernel one plane surface per face on shared lines (so the mesh is conforming
at every interface, without gmsh's slow OCC boolean fragment), meshes it with
linear triangles under a size field, and keeps only the elements that link the
fixed bottom edge to the loaded top edge through shared element edges. The 1D
mesh (a uniform division of every segment) is computed here with gmsh's own
arithmetic and read by gmsh from one file (:func:`mesh_graph`): the same mesh
as gmsh meshing each transfinite curve, bit for bit, with the 1D step at 1.0
instead of 2.1 s CPU on a full window at the standard preset.

With ``mesh.mesher.mortar = "cdt"`` the mortar faces are not given to gmsh: each is the
constrained Delaunay triangulation of its own 1D nodes (GEOS through shapely,
:func:`mortar_cdt`), with no node inside, and gmsh meshes the stones under the size field
as before (their elements are the same). The mortar of a pile is films and bridges about one
element thick, where gmsh adds few nodes but spends most of its 2D time: the one mortar face of a
full window is bounded by every stone's outline (results/bench_mesh_mortar.md).

The geometry is a function of the packing and the physical parameters
(film, closing, film_margin, snap, min_face_area) only: element sizes enter
after it, by cutting its segments into equal collinear pieces no longer than
``h_mortar`` (:func:`pfcmc.meshing.graph.split_segments`, faces unchanged) and by
the size field, so refining the sizes only refines one fixed geometry
(tests/meshing/test_mesh_geometry.py).

Size field (all mm): ``h_bridge`` on every stone-boundary segment that comes
closer than ``2 t`` to another stone anywhere along it (a mortar bridge;
``bridge_gap="segment"``, so a segment reaching into a bridge at one end is
refined too), refined to ``max(gap / bridge_layers, h_min)`` where the gap is
thinner than ``bridge_layers * h_bridge`` so that a thin bridge still gets
``bridge_layers`` elements across; ``h_free`` (default ``h_mortar``) on the
other stone boundaries and in free films, ``h_mortar`` on the fixed and loaded
window edges; growing linearly with slope ``grading`` away from them (into
stones up to ``h_stone``), and with slope ``bridge_grading`` (default
``grading``) away from the bridge segments, along the boundaries and into the
stones; optionally ``neck * h_bridge`` at the bridge necks. Along a geometry
segment the 1D pieces are at most h_mortar long wherever any part of the
segment is nearer a bridge than the growth reaches (``split_for_sizes``):
boundary elements above h_mortar appear only on segments wholly far from the
bridges (unless ``graded_split``): h_mortar therefore also sets how far the
bridge refinement reaches past each bridge end (results/bench_fidelity_p3.md).
Every P2 sizing measured lies near one error-DOF curve
(results/bench_fidelity.md): the choices move along it. The FEM stage makes
its P2/P3 elements from this straight-sided P1 mesh.

What the sizes buy (results/bench_fidelity.md, 30 x 45 mm window): the
bridges themselves converge early (h_bridge 0.028 -> 0.02 mm: no change of
|E*|); the error sits in the stone boundary layers and stone interiors near
the bridges (h_mortar, grading): the mortar's |E*| (2.5-4.4 GPa at 4-16 Hz)
is only 2.5-4x below the stones' 10 GPa, so stones deform and a coarse free
stone face (``h_free``) stiffens |E*| by several per cent. Before the
segment rule, the ends of each bridge (up to half a segment) were meshed at
the coarser boundary size: that, not the neck corners, was most of the
discretisation error of the previous presets.

Where the error sits (P2, fidelity window, strain energy per region at
10 Hz): about three quarters of the strain energy is in the stones, most of
it within 3 mm of a bridge (a bridge loads its stones like a strip load a
bridge wide); the free film and the stones far from every bridge hold a
few per cent. Hence ``bridge_grading`` (slow growth around the bridges)
buys accuracy where ``h_bridge`` itself does not, and ``grading`` in the
stone interiors and ``h_free`` matter less once the bridges' neighbourhood
is graded slowly (results/bench_fidelity.md, ``extra`` rows).
"""
from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import tempfile
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import ConfigError, MeshError
from .params import CleaningParams, MeshParams, MesherParams, SizeParams  # noqa: F401 (re-exported)
from .graph import (
    PHASE_AGGREGATE,
    PHASE_MORTAR,
    build_geometry,
    connected_faces,
    face_segments,
    split_segments,
    subgraph,
)

log = logging.getLogger(__name__)

__all__ = ["PHASE_AGGREGATE", "PHASE_MORTAR", "Mesh", "MeshParams", "mesh", "mesh_graph",
           "gmsh_session", "element_edges", "min_angles", "connected_elements"]

#: gmsh keeps global state: one session at a time per process
_GMSH_LOCK = threading.Lock()


@dataclass(frozen=True, eq=False)
class Mesh:
    """A conforming linear-triangle mesh of the load-carrying microstructure.

    Attributes
    ----------
    points : (n_nodes, 2) float array, mm
    triangles : (n_elements, 3) int array, counter-clockwise
    phase : (n_elements,) int8 array, PHASE_AGGREGATE or PHASE_MORTAR
    particle : (n_elements,) int array, id of the stone (index in Packing.polygons)
        an aggregate element belongs to, -1 for mortar
    window : (xmin, ymin, xmax, ymax), mm; bottom edge y = ymin is fixed,
        top edge y = ymax is loaded
    dropped_particles : ids of stones removed because they do not link bottom to top
    dropped_area : area removed by the connectivity filter, mm^2
    info : free-form diagnostics (mesh sizes, timings, quality)
    """

    points: np.ndarray
    triangles: np.ndarray
    phase: np.ndarray
    particle: np.ndarray
    window: tuple[float, float, float, float]
    dropped_particles: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    dropped_area: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.triangles)

    def element_areas(self) -> np.ndarray:
        p = self.points[self.triangles]
        return 0.5 * (
            (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
            - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
        )

    def phase_areas(self) -> dict[int, float]:
        a = self.element_areas()
        return {int(k): float(a[self.phase == k].sum()) for k in np.unique(self.phase)}

    def min_angle(self) -> float:
        """Smallest interior angle of any element, degree."""
        return float(np.min(min_angles(self.points, self.triangles))) if self.n_elements else float("nan")

    def bottom_nodes(self, tol: float = 1e-9) -> np.ndarray:
        """Ids of the nodes on the fixed edge y = ymin."""
        return np.flatnonzero(np.abs(self.points[:, 1] - self.window[1]) <= tol)

    def top_nodes(self, tol: float = 1e-9) -> np.ndarray:
        """Ids of the nodes on the loaded edge y = ymax."""
        return np.flatnonzero(np.abs(self.points[:, 1] - self.window[3]) <= tol)

    def translated(self, dx: float, dy: float) -> "Mesh":
        w = self.window
        return Mesh(points=self.points + np.array([dx, dy]), triangles=self.triangles, phase=self.phase,
                    particle=self.particle, window=(w[0] + dx, w[1] + dy, w[2] + dx, w[3] + dy),
                    dropped_particles=self.dropped_particles, dropped_area=self.dropped_area,
                    info=dict(self.info))


# ---------------------------------------------------------------- gmsh session
@contextlib.contextmanager
def gmsh_session(threads: int = 1):
    """Initialise gmsh quietly, yield the module, always finalise.

    gmsh is process-global state; the lock serialises sessions between threads
    of one process (processes each have their own gmsh).
    """
    import gmsh

    with _GMSH_LOCK:
        if gmsh.isInitialized():
            gmsh.finalize()
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.option.setNumber("General.Verbosity", 1)
            gmsh.option.setNumber("General.NumThreads", threads)
            gmsh.model.add("pfcmc")
            yield gmsh
        finally:
            gmsh.finalize()


# ---------------------------------------------------------------- mesh helpers
def element_edges(triangles: np.ndarray):
    """Unique undirected edges and, per triangle, its 3 edge ids.

    Returns ``(edges (m, 2), tri_edges (n, 3), count (m,))`` where ``count`` is
    how many triangles share each edge.
    """
    t = np.asarray(triangles, dtype=np.int64)
    e = np.stack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]], axis=1).reshape(-1, 2)
    e = np.sort(e, axis=1)
    # one int64 key per edge (a * n + b, a < b): a 1-D unique, same
    # lexicographic order as np.unique(e, axis=0) and several times faster
    n = int(t.max()) + 1 if t.size else 1
    keys, inv, count = np.unique(e[:, 0] * n + e[:, 1], return_inverse=True, return_counts=True)
    edges = np.stack([keys // n, keys % n], axis=1)
    return edges, inv.reshape(-1, 3), count


def min_angles(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Smallest interior angle of each triangle, degree."""
    p = points[triangles]
    out = np.full(len(triangles), 180.0)
    for i in range(3):
        a = p[:, (i + 1) % 3] - p[:, i]
        b = p[:, (i + 2) % 3] - p[:, i]
        cosang = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out = np.minimum(out, np.degrees(np.arccos(np.clip(cosang, -1, 1))))
    return out


def connected_elements(points, triangles, ymin: float, ymax: float, tol: float) -> np.ndarray:
    """Mask of triangles in an edge-connected component touching both y=ymin and y=ymax edges.

    Two triangles are connected when they share an element edge; a shared
    vertex only (a hinge) does not connect them.
    """
    edges, te, count = element_edges(triangles)
    n = len(triangles)
    tri = np.repeat(np.arange(n), 3)
    inc = coo_matrix((np.ones(3 * n), (tri, te.ravel())), shape=(n, len(edges))).tocsr()
    _, comp = connected_components(inc @ inc.T, directed=False)
    ey = points[edges, 1]
    bnd = count == 1
    bot = bnd & np.all(np.abs(ey - ymin) <= tol, axis=1)
    top = bnd & np.all(np.abs(ey - ymax) <= tol, axis=1)
    tri_of_edge = np.zeros(len(edges), np.int64)
    tri_of_edge[te.ravel()] = tri
    good = np.intersect1d(comp[tri_of_edge[bot]], comp[tri_of_edge[top]])
    return np.isin(comp, good)


# ---------------------------------------------------------------- meshing
def bridge_classes(on_stone: np.ndarray, gap: np.ndarray, params: MeshParams):
    """Size class of each segment: -1 (not a bridge) or k, with size ``levels[k]`` (mm).

    A stone-boundary segment whose gap to another stone is below 2 t faces a
    bridge; its wanted size is ``clip(gap / bridge_layers, h_min, h_bridge)``,
    rounded down to a level of the geometric ladder h_bridge, h_bridge/2, ...
    """
    t = params.film
    levels = [params.sizes.h_bridge]
    while levels[-1] / 2 >= params.sizes.h_min_eff * 0.999:
        levels.append(levels[-1] / 2)
    levels = np.array(levels)
    cls = np.full(len(gap), -1, np.int64)
    bridge = on_stone & (gap < 2.0 * t)
    size = np.clip(gap[bridge] / params.sizes.bridge_layers, params.sizes.h_min_eff, params.sizes.h_bridge)
    cls[bridge] = _ladder_class(levels, size)
    return cls, levels


def _ladder_class(levels: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Index of the largest ladder level not above each ``size`` (the finest level for smaller ones)."""
    return np.clip(np.searchsorted(-levels, -size * (1 + 1e-12), side="left"), 0, len(levels) - 1)


def size_classes(points, segments, on_stone, gap, base, params: MeshParams):
    """Size class of each segment, as :func:`bridge_classes`, with the short-segment rule
    (``params.sizes.short_angle``): a segment whose length s is so short that
    ``cap = max(h_min, s / tan(short_angle))`` lies below its base size ``base`` (:func:`base_sizes`)
    joins the ladder class at or below ``cap``, unless its bridge class is already that fine. Returns
    ``(cls, levels)``."""
    cls, levels = bridge_classes(on_stone, gap, params)
    if params.sizes.short_angle is None or not len(segments):
        return cls, levels
    length = np.linalg.norm(points[segments[:, 1]] - points[segments[:, 0]], axis=1)
    cap = np.maximum(params.sizes.h_min_eff, length / np.tan(np.radians(params.sizes.short_angle)))
    k = _ladder_class(levels, cap)
    short = (cap < base) & (cls < k)  # cls = -1 (no bridge) is below every class
    cls = cls.copy()
    cls[short] = k[short]
    return cls, levels


def loaded_edge(points, segments, height: float, tol: float = 1e-9) -> np.ndarray:
    """Mask of segments on the fixed (y = 0) or loaded (y = height) window edge (window-local)."""
    y = points[segments, 1]
    return np.all(np.abs(y) <= tol, axis=1) | np.all(np.abs(y - height) <= tol, axis=1)


def base_sizes(points, segments, height: float, params: MeshParams) -> np.ndarray:
    """Size of each segment before bridge grading: h_free, h_mortar on the loaded/fixed edges (mm)."""
    size = np.full(len(segments), params.sizes.h_free_eff)
    size[loaded_edge(points, segments, height, 1e-9 * max(height, 1.0))] = params.sizes.h_mortar
    return size


def segment_sizes(points, segments, cls, levels, params: MeshParams, base=None) -> np.ndarray:
    """Target element size on every geometry segment (mm), same law as the 2D field.

    size = min(base, min_k(levels[k] + grading * distance to the nearest
    class-k bridge segment)), measured at the segment's midpoint and both ends
    (the smallest); ``base`` defaults to h_mortar everywhere.
    """
    from scipy.spatial import cKDTree

    base = np.full(len(segments), params.sizes.h_mortar) if base is None else np.asarray(base, float)
    mid = 0.5 * (points[segments[:, 0]] + points[segments[:, 1]])
    size = base.copy()
    hmax = float(base.max()) if len(base) else params.sizes.h_mortar
    slope = params.sizes.bridge_grading_eff
    for k in np.unique(cls[cls >= 0]):
        tree = cKDTree(mid[cls == k])
        for q in (mid, points[segments[:, 0]], points[segments[:, 1]]):
            d, _ = tree.query(q, k=1, distance_upper_bound=max(hmax - levels[k], 0.0) / slope)
            size = np.minimum(size, np.where(np.isfinite(d), levels[k] + slope * d, np.inf))
    return size


def split_for_sizes(graph, params: MeshParams):
    """Cut the geometry's segments for the mesher (faces unchanged, :func:`pfcmc.meshing.graph.split_segments`).

    Every segment is first cut into pieces no longer than h_mortar, so that
    each piece's bridge gap is local. With ``h_free > h_mortar``, a parent
    segment whose pieces all want a size above h_mortar (far from bridges) is
    cut again from scratch into pieces no longer than that smallest size.
    With ``graded_split``, instead, consecutive non-bridge pieces of one
    parent are merged while the merged piece is no longer than the size
    every merged piece wants (:func:`merge_pieces`): the boundary then grows
    along a segment that reaches into a bridge at one end.
    """
    g = split_segments(graph, params.sizes.h_mortar)
    if params.sizes.h_free_eff <= params.sizes.h_mortar and not params.sizes.graded_split:
        return g
    base = base_sizes(g.points, g.segments, g.size[1], params)
    cls, levels = size_classes(g.points, g.segments, g.on_stone, g.gap, base, params)
    size = segment_sizes(g.points, g.segments, cls, levels, params, base)
    if params.sizes.graded_split:
        return merge_pieces(g, size, cls)
    parent = g.info["split_parent"]
    want = np.full(len(graph.segments), np.inf)
    np.minimum.at(want, parent, size)
    return split_segments(graph, np.maximum(want, params.sizes.h_mortar))


def merge_pieces(g, size, cls):
    """Merge runs of consecutive collinear pieces of one parent segment (faces unchanged).

    ``g``: the result of :func:`pfcmc.meshing.graph.split_segments` (pieces of a
    parent are consecutive rows, in order along it); ``size`` (mm) the size
    each piece wants, ``cls`` its bridge class. A run grows while all its
    pieces are non-bridge (``cls < 0``) and its length stays within the
    smallest size its pieces want (relative slack 1e-9); the points between
    merged pieces leave the face rings (they lie on the parent's straight
    line: faces and areas are unchanged). A merged piece's gap is the
    smallest of its pieces'.
    """
    parent = np.asarray(g.info["split_parent"])
    seg = g.segments
    L = np.linalg.norm(g.points[seg[:, 1]] - g.points[seg[:, 0]], axis=1)
    n = len(seg)
    same = np.zeros(n, bool)  # row i continues the parent of row i - 1
    same[1:] = parent[1:] == parent[:-1]
    start = np.ones(n, bool)
    run_len, run_min = 0.0, np.inf
    for i in range(n):  # a few thousand rows: a plain loop is fine
        if same[i] and cls[i] < 0 and cls[i - 1] < 0:
            lim = min(run_min, size[i])
            if run_len + L[i] <= lim * (1 + 1e-9):
                start[i] = False
                run_len += L[i]
                run_min = lim
                continue
        run_len, run_min = L[i], size[i]
    if np.all(start):
        return g
    run = np.cumsum(start) - 1
    n_run = int(run[-1]) + 1
    # the point shared by rows i - 1 and i (same parent): removed when merged
    inner = np.flatnonzero(~start)
    a, b = seg[inner - 1], seg[inner]
    shared = np.where((a[:, 0] == b[:, 0]) | (a[:, 0] == b[:, 1]), a[:, 0], a[:, 1])
    removed = np.zeros(len(g.points), bool)
    removed[shared] = True
    # end points of each run: every end of its rows that is not removed
    ends = seg.ravel()
    keep_end = ~removed[ends]
    run_of_end = np.repeat(run, 2)[keep_end]
    ends = ends[keep_end]
    order = np.argsort(run_of_end, kind="stable")
    ends = ends[order].reshape(n_run, 2)
    new_seg = np.sort(ends, axis=1).astype(np.int64)
    gap = np.full(n_run, np.inf)
    np.minimum.at(gap, run, g.gap)
    first = np.flatnonzero(start)
    loops = [[r[~removed[r]] for r in rings] for rings in g.loops]
    info = dict(g.info)
    info["split_parent"] = parent[first]
    return dataclasses.replace(g, segments=new_seg, loops=loops, gap=gap, on_stone=g.on_stone[first], info=info)


# ---------------------------------------------------------------- 1D mesh as gmsh computes it
#
# gmsh (4.11-4.15, read in their sources) meshes a transfinite geo Line (src/mesh/meshGEdge.cpp,
# meshGEdgeProcessing and meshGEdge::operator()) by integrating its speed twice with
# RecursiveIntegration (length, then F_Transfinite) on at least 64 bisection intervals each,
# every speed a finite difference of InterpolateCurve (src/geo/GeoInterpolation.cpp): ~260
# curve evaluations, ~25 us per curve on this host, 1.9 s of generate(1)'s 2.1 s on the full
# window's 75k curves (gmsh's own "Meshing 1D" timer; no option shortens it: the minimum depth
# is fixed, and the precision only matters beyond it). The functions below do the same floating
# point operations on all curves at once (tests/meshing/test_mesh_gmsh_input.py checks bit equality
# with gmsh's own 1D mesh, with gmsh 4.15.2 and 4.13.1), and the nodes are handed to gmsh in
# one MSH file.

#: MSH 4.1 element type ids
_MSH_LINE, _MSH_POINT = 1, 15


def _line_points(a, b, u):
    """Point at parameter ``u`` of the geo Line a -> b: a + u (b - a), as InterpolateCurve computes it."""
    return a + u[:, None] * (b - a)


def _line_speed(a, b, u, reciprocal=True):
    """|firstDer(u)| of the geo Line a -> b as gmsh computes it.

    InterpolateCurve's derivative of a Line is a central difference with step 1e-5 (one-sided
    within 1e-5 of an end), so the speed is the segment length up to the rounding of the
    coordinates over 2e-5, ~1e-9 mm at 100 mm from the origin: that noise is why gmsh's
    transfinite nodes are not at exact fractions of the segment (up to 6e-10 of it apart on the
    full window). gmsh >= 4.14 multiplies the difference by the reciprocal of the step
    (``reciprocal``), earlier versions divide by it: the roundings differ.
    """
    eps = 1e-5
    e1 = np.where(u < eps, 0.0, eps)
    e2 = np.where(u > 1 - eps, 0.0, eps)
    diff = _line_points(a, b, u + e2) - _line_points(a, b, u - e1)
    d = diff * (1.0 / (e1 + e2))[:, None] if reciprocal else diff / (e1 + e2)[:, None]
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + 0.0)


def _speed_by_reciprocal(version: str) -> bool:
    """Whether gmsh ``version`` (e.g. "4.15.2") computes a Line's speed with the reciprocal step (>= 4.14)."""
    major, minor = (int(x) for x in version.split(".")[:2])
    return (major, minor) >= (4, 14)


#: gmsh versions whose transfinite arithmetic :func:`_transfinite_nodes` reproduces (read in their
#: sources and checked bit for bit by tests/meshing/test_mesh_gmsh_input.py with 4.13 and 4.15); "auto"
#: lets any other version mesh the curves itself (the same mesh, slower) rather than trust an
#: emulation nobody has checked against it
IMPORT_VERIFIED = ((4, 11), (4, 15))


def import_verified(version: str) -> bool:
    """Whether the curve-mesh import route is verified for gmsh ``version`` (:data:`IMPORT_VERIFIED`)."""
    major, minor = (int(x) for x in version.split(".")[:2])
    return IMPORT_VERIFIED[0] <= (major, minor) <= IMPORT_VERIFIED[1]


#: RecursiveIntegration never stops above depth 7: its first 64 intervals are fixed
_GRID = np.arange(129) / 128.0


def _integrate_speed(speed, speed_at, scale, prec):
    """gmsh's Integration(f) over u in [0, 1] for each of m Lines, f = speed / scale.

    RecursiveIntegration bisects an interval until its trapezoid error is below ``prec`` at a
    depth above 6, or beyond depth 25, and lists the points left to right with the running
    integral. Every curve is therefore bisected into the 64 intervals of depth 7 (exact dyadic
    midpoints: the points ``_GRID``, where ``speed`` (m, 129) gives the speeds); the intervals
    failing the error test there are bisected further, breadth first on all curves, with the
    speeds ``speed_at(curve ids, u)``. Returns
    flat ``(t, p)`` arrays (parameter, running integral), each curve's points contiguous from
    ``start[i]`` (t = 0, p = 0 first), and ``start``.
    """
    m = len(speed)
    F = speed / scale[:, None]
    fa, fp, fb = F[:, :-1:2], F[:, 1::2], F[:, 2::2]
    ta, tp, tb = _GRID[:-1:2], _GRID[1::2], _GRID[2::2]
    v2, v3 = 0.5 * (fa + fp) * (tp - ta), 0.5 * (fp + fb) * (tb - tp)
    leaf = np.abs(0.5 * (fa + fb) * (tb - ta) - v2 - v3) < prec
    grid = leaf.all(axis=1)  # curves whose points are the grid
    n_pts = np.full(m, len(_GRID))
    deep = np.flatnonzero(~grid)
    if len(deep):
        lv = _deep_leaves(speed_at, scale, prec, deep, leaf[deep], F[deep], v2[deep], v3[deep])
        n_pts[deep] = 1 + 2 * np.bincount(lv[:, 0].astype(np.int64), minlength=m)[deep]
    start = np.concatenate([[0], np.cumsum(n_pts)[:-1]])
    t, dp = np.empty(int(n_pts.sum())), np.empty(int(n_pts.sum()))
    rows = start[grid][:, None] + np.arange(len(_GRID))
    t[rows] = _GRID
    dp[rows[:, 0]] = 0.0
    dp[rows[:, 1::2]], dp[rows[:, 2::2]] = v2[grid], v3[grid]
    if len(deep):
        first = start[deep]
        t[first], dp[first] = 0.0, 0.0
        rest = np.concatenate([np.arange(s + 1, s + n) for s, n in zip(first, n_pts[deep])])
        t[rest], dp[rest] = (lv[:, [c, c + 3]].ravel() for c in (2, 4))
    # running integral, summed left to right per curve as gmsh does (curves of equal point count at once)
    p = np.empty_like(dp)
    for n in np.unique(n_pts):
        idx = start[n_pts == n][:, None] + np.arange(n)
        p[idx] = np.cumsum(dp[idx], axis=1)
    return t, p, start


def _deep_leaves(speed_at, scale, prec, deep, leaf, F, v2, v3):
    """Leaf intervals of the curves ``deep`` (some depth-7 interval fails the error test).

    Rows (curve, ta, tp, f(tp), integral over [ta, tp], tb, f(tb), integral over [tp, tb]),
    sorted by curve then ta: gmsh's list order.
    """
    def f(cid, u):
        return speed_at(cid, u) / scale[cid]

    cid = np.repeat(deep, leaf.shape[1])
    ta, tp, tb = np.tile(_GRID[:-1:2], len(deep)), np.tile(_GRID[1::2], len(deep)), np.tile(_GRID[2::2], len(deep))
    fa, fp, fb = F[:, :-1:2].ravel(), F[:, 1::2].ravel(), F[:, 2::2].ravel()
    lf = leaf.ravel()
    leaves = [np.stack([cid, ta, tp, fp, v2.ravel(), tb, fb, v3.ravel()], 1)[lf]]
    n = ~lf
    cid, ta, tb, fa, fb = (np.concatenate([cid[n], cid[n]]), np.concatenate([ta[n], tp[n]]),
                           np.concatenate([tp[n], tb[n]]), np.concatenate([fa[n], fp[n]]),
                           np.concatenate([fp[n], fb[n]]))
    depth = 8
    while len(cid):
        tp = 0.5 * (ta + tb)
        fp = f(cid, tp)
        v1 = 0.5 * (fa + fb) * (tb - ta)
        w2 = 0.5 * (fa + fp) * (tp - ta)
        w3 = 0.5 * (fp + fb) * (tb - tp)
        lf = (np.abs(v1 - w2 - w3) < prec) | (depth > 25)
        leaves.append(np.stack([cid, ta, tp, fp, w2, tb, fb, w3], 1)[lf])
        n = ~lf
        cid = np.concatenate([cid[n], cid[n]])
        ta, tb, fa, fb = (np.concatenate([ta[n], tp[n]]), np.concatenate([tp[n], tb[n]]),
                          np.concatenate([fa[n], fp[n]]), np.concatenate([fp[n], fb[n]]))
        depth += 1
    lv = np.concatenate(leaves)
    return lv[np.lexsort((lv[:, 1], lv[:, 0]))]


def _transfinite_nodes(a, b, n_el, lc_model, prec, reciprocal=True):
    """Interior nodes of the uniform transfinite 1D mesh of each Line a -> b, as gmsh places them (n_el >= 2).

    gmsh integrates the length (precision ``prec * lc_model``: its Mesh.LcIntegrationPrecision
    times the model's bounding-box diagonal) and then F_Transfinite = speed / length (precision
    ``prec``); node j sits where the second integral reaches j / n_el of its total, linearly
    interpolated between the listed points. ``reciprocal``: see :func:`_line_speed`. Returns
    ``(curve index, parameter, xy)``, ordered by curve then along it.
    """
    m = len(a)
    if m == 0:
        return np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 2))
    g = len(_GRID)
    speed = _line_speed(np.repeat(a, g, 0), np.repeat(b, g, 0), np.tile(_GRID, m), reciprocal).reshape(m, g)

    def speed_at(cid, u):
        return _line_speed(a[cid], b[cid], u, reciprocal)

    t, p, start = _integrate_speed(speed, speed_at, np.ones(m), prec * lc_model)
    end = np.append(start[1:], len(p)) - 1
    t, p, start = _integrate_speed(speed, speed_at, p[end], prec)
    end = np.append(start[1:], len(p)) - 1
    cnt = n_el - 1
    c = np.repeat(np.arange(m), cnt)
    j = np.arange(len(c)) - np.repeat(np.cumsum(cnt) - cnt, cnt) + 1
    d = j * (p[end] / n_el.astype(float))[c]
    # first listed point whose integral reaches d (gmsh walks the list; the integral is nondecreasing)
    k = np.empty(len(c), np.int64)
    n_pts = end - start + 1
    for n in np.unique(n_pts):
        sel = np.flatnonzero(n_pts[c] == n)
        rows = start[c[sel]][:, None] + np.arange(n)
        k[sel] = start[c[sel]] + np.sum(p[rows] < d[sel, None], axis=1)
    u = t[k - 1] + (t[k] - t[k - 1]) / (p[k] - p[k - 1]) * (d - p[k - 1])
    return c, u, _line_points(a[c], b[c], u)


def _msh_blocks(head, parts) -> bytes:
    """MSH 4.1 binary entity blocks: per block 3 int32 (``head``), a size_t count, then its ``parts``.

    ``head``: (nb, 4) ints (3 header ints, count); ``parts``: list of (flat array, items per
    block), each block's items contiguous, written after the header in the order given.
    """
    nb = len(head)
    hdr = np.zeros(nb, dtype=[("h", "<i4", 3), ("n", "<u8")])
    hdr["h"], hdr["n"] = head[:, :3], head[:, 3]
    chunks = [hdr.view(np.uint8).reshape(nb, -1)]
    sizes = [np.full(nb, chunks[0].shape[1])]
    for arr, per in parts:
        chunks.append(np.ascontiguousarray(arr).view(np.uint8).ravel())
        sizes.append(np.asarray(per) * arr.dtype.itemsize)
    sizes = np.stack(sizes, 1)
    off = np.concatenate([[0], np.cumsum(sizes.sum(1))[:-1]])
    out = np.empty(int(sizes.sum()), np.uint8)
    pos = off.copy()
    for ch, sz in zip(chunks, sizes.T):
        src_start = np.concatenate([[0], np.cumsum(sz)[:-1]])
        out[np.repeat(pos - src_start, sz) + np.arange(int(sz.sum()))] = ch.ravel()
        pos = pos + sz
    return out.tobytes()


def _write_curve_mesh(path, point_tags, point_xy, curve_tags, ends, n_el, inner_c, inner_u, inner_xy):
    """Write the 0D and 1D mesh (nodes with gmsh's numbering, point and line elements) as MSH 4.1 binary.

    Numbering as gmsh's own generate(1): the geometry points' nodes and point elements
    1..n0 in point-tag order, then each curve's interior nodes and its lines, in curve-tag order.
    ``ends``: (m, 2) indices into ``point_tags`` of each curve's begin and end point.
    """
    n0, m = len(point_tags), len(curve_tags)
    cnt = n_el - 1
    n1, nl = int(cnt.sum()), int(n_el.sum())
    u8, i8 = np.uint64, np.int64
    node0 = np.arange(1, n0 + 1, dtype=u8)
    xyz0 = np.zeros((n0, 3))
    xyz0[:, :2] = point_xy
    xyzu = np.zeros((n1, 4))
    xyzu[:, :2], xyzu[:, 3] = inner_xy, inner_u
    has = cnt > 0
    nh = int(has.sum())
    head_n = np.concatenate([np.stack([np.zeros(n0, i8), point_tags, np.zeros(n0, i8), np.ones(n0, i8)], 1),
                             np.stack([np.ones(nh, i8), curve_tags[has], np.ones(nh, i8), cnt[has]], 1)])
    ones, per_curve = np.ones(n0, i8), cnt[has]
    nodes = _msh_blocks(head_n, [(np.concatenate([node0, np.arange(n0 + 1, n0 + n1 + 1, dtype=u8)]),
                                  np.concatenate([ones, per_curve])),
                                 (np.concatenate([xyz0.ravel(), xyzu.ravel()]),
                                  np.concatenate([3 * ones, 4 * per_curve]))])
    # line k of curve i joins chain[k], chain[k + 1]: begin node, interior nodes, end node
    end_tags, first_inner = _node_tags(n0, ends, n_el)
    pos = np.arange(nl) - np.repeat(np.cumsum(n_el) - n_el, n_el)
    ci = np.repeat(np.arange(m), n_el)
    lo = np.where(pos == 0, end_tags[ci, 0], first_inner[ci] + pos - 1)
    hi = np.where(pos == n_el[ci] - 1, end_tags[ci, 1], first_inner[ci] + pos)
    lines = np.stack([np.arange(n0 + 1, n0 + nl + 1), lo, hi], 1).astype(u8)
    head_e = np.concatenate([np.stack([np.zeros(n0, i8), point_tags, np.full(n0, _MSH_POINT), ones], 1),
                             np.stack([np.ones(m, i8), curve_tags, np.full(m, _MSH_LINE), n_el], 1)])
    elems = _msh_blocks(head_e, [(np.concatenate([np.stack([node0, node0], 1).ravel(), lines.ravel()]),
                                  np.concatenate([2 * ones, 3 * n_el]))])
    with open(path, "wb") as f:
        f.write(b"$MeshFormat\n4.1 1 8\n" + np.array([1], "<i4").tobytes() + b"\n$EndMeshFormat\n")
        f.write(b"$Nodes\n" + np.array([len(head_n), n0 + n1, 1, n0 + n1], "<u8").tobytes() + nodes)
        f.write(b"\n$EndNodes\n$Elements\n" + np.array([len(head_e), n0 + nl, 1, n0 + nl], "<u8").tobytes())
        f.write(elems + b"\n$EndElements\n")


def _size_fields(gmsh, on_stone, cls, levels, line_tags, length, params: MeshParams, edge=None):
    """Background size field for the 2D mesher (see module doc); returns its tag.

    Each Distance field samples its curves every half target size, so that the
    field seen by the 2D mesher at a boundary equals the 1D discretisation there.
    """
    def sampling(sel, h):
        return int(min(200, np.ceil(2.0 * length[sel].max() / h) + 1)) if np.any(sel) else 2

    fld = gmsh.model.mesh.field
    fields = []
    edge = np.zeros(len(line_tags), bool) if edge is None else edge
    slope = params.sizes.grading
    # stone boundaries: h_free (h_mortar on the loaded/fixed edges), growing
    # to h_stone inside stones
    sel = on_stone if np.any(on_stone) else np.ones(len(line_tags), bool)
    groups = [(sel & ~edge, params.sizes.h_free_eff), (sel & edge, params.sizes.h_mortar)] \
        if params.sizes.h_free_eff > params.sizes.h_mortar else [(sel, params.sizes.h_mortar)]
    def graded(sel_k, h0, slope=slope):
        """Size h0 on the selected curves, growing at ``slope`` to h_stone."""
        d = fld.add("Distance")
        fld.setNumbers(d, "CurvesList", line_tags[sel_k].tolist())
        fld.setNumber(d, "Sampling", sampling(sel_k, h0))
        th = fld.add("Threshold")
        fld.setNumber(th, "InField", d)
        fld.setNumber(th, "SizeMin", h0)
        fld.setNumber(th, "SizeMax", params.sizes.h_stone)
        fld.setNumber(th, "DistMin", 0.0)
        fld.setNumber(th, "DistMax", (params.sizes.h_stone - h0) / slope)
        fields.append(th)

    for sel_k, h0 in groups:
        if np.any(sel_k):
            graded(sel_k, h0)
    for k in np.unique(cls[cls >= 0]):
        graded(cls == k, float(levels[k]), params.sizes.bridge_grading_eff)
    m = fld.add("Min")
    fld.setNumbers(m, "FieldsList", fields)
    fld.setAsBackgroundMesh(m)
    return m


def neck_points(graph, refs, seg_ids, cls, params: MeshParams) -> np.ndarray:
    """Point ids of the free-surface vertices within 2 t of a bridge segment (the bridge necks).

    A free-surface segment borders one meshed face only (air on the other
    side) and does not lie on the window edge; its ends within 2 t of the
    midpoint or an end of a bridge segment (``cls >= 0``) are the neck
    corners, where mortar, air and stone meet or the mortar outline turns.
    """
    from scipy.spatial import cKDTree

    if not np.any(cls >= 0):
        return np.zeros(0, np.int64)
    count = np.zeros(len(graph.segments), np.int64)
    for rings in refs:
        for r in rings:
            np.add.at(count, np.abs(np.asarray(r)) - 1, 1)
    seg = graph.segments[seg_ids]
    pts = graph.points
    w, h = graph.size
    tol = 1e-9 * max(w, h)
    xy = pts[seg]
    on_win = (np.all(np.abs(xy[..., 0]) <= tol, axis=1) | np.all(np.abs(xy[..., 0] - w) <= tol, axis=1)
              | np.all(np.abs(xy[..., 1]) <= tol, axis=1) | np.all(np.abs(xy[..., 1] - h) <= tol, axis=1))
    free = (count[seg_ids] == 1) & ~on_win
    cand = np.unique(seg[free])
    if len(cand) == 0:
        return cand
    b = seg[cls >= 0]
    ref = np.vstack([0.5 * (pts[b[:, 0]] + pts[b[:, 1]]), pts[b[:, 0]], pts[b[:, 1]]])
    d, _ = cKDTree(ref).query(pts[cand], k=1, distance_upper_bound=2.0 * params.film)
    return cand[np.isfinite(d)]


def _add_geometry(gmsh, graph, refs, used_seg, used_pts):
    """geo points, lines (tag = id + 1), curve loops and plane surfaces of the faces; returns the surface tags."""
    geo = gmsh.model.geo
    xy, ab = graph.points.tolist(), graph.segments.tolist()  # python scalars: no numpy indexing per call
    for p in used_pts.tolist():
        geo.addPoint(xy[p][0], xy[p][1], 0.0, 0.0, p + 1)
    for s in used_seg.tolist():
        geo.addLine(ab[s][0] + 1, ab[s][1] + 1, s + 1)
    surf = [geo.addPlaneSurface([geo.addCurveLoop(r) for r in rings]) for rings in refs]
    geo.synchronize()
    return surf


def _curve_mesh_gmsh(gmsh, curve_tags, n_el, graded):
    """1D mesh by gmsh: n_el uniform transfinite elements per curve, ``graded`` curves sized by the field."""
    for tag, n, gr in zip(curve_tags.tolist(), n_el.tolist(), graded.tolist()):
        if not gr:
            gmsh.model.mesh.setTransfiniteCurve(tag, n + 1)
    gmsh.model.mesh.generate(1)


def _curve_nodes(gmsh, graph, used_pts, seg, n_el):
    """gmsh's transfinite interior nodes of every curve with n_el >= 2 (:func:`_transfinite_nodes`)."""
    pts = graph.points
    multi = n_el > 1
    box = pts[used_pts]
    lc_model = float(np.linalg.norm(box.max(0) - box.min(0)))  # gmsh's CTX lc: the model's bounding-box diagonal
    prec = gmsh.option.getNumber("Mesh.LcIntegrationPrecision")
    return _transfinite_nodes(pts[seg[multi, 0]], pts[seg[multi, 1]], n_el[multi], lc_model, prec,
                              _speed_by_reciprocal(gmsh.__version__))


def _node_tags(n0, ends, n_el):
    """Node tags of the imported 1D mesh, the numbering of :func:`_write_curve_mesh`: ``(tag of each
    curve's begin and end point, first interior tag of each curve)``. Points are 1..n0 (``ends``: each
    curve's end points as indices into them), then each curve's interior nodes in curve order."""
    cnt = n_el - 1
    return ends + 1, n0 + 1 + np.cumsum(cnt) - cnt


def mortar_cdt(graph, refs, faces, cs, used_pts, nodes):
    """Constrained Delaunay triangulation (GEOS) of each face in ``faces`` on its 1D nodes, none added.

    ``cs``: :func:`curve_sizes`; ``used_pts``: the graph's points on a used segment; ``nodes``:
    :func:`_curve_nodes`. Returns ``{face: (k, 3) node tags}`` for the faces whose
    triangulation passes its checks (every triangle corner one of the face's nodes, every node used,
    no zero-area triangle, the triangles' area equal to the face's to 1e-9); the others are left to
    gmsh. Exact: GEOS keeps the input coordinates, so each corner is found by equality.
    """
    import shapely

    ends, first = _node_tags(len(used_pts), np.searchsorted(used_pts, cs.seg), cs.n_el)
    cnt = cs.n_el - 1
    xy_all = np.vstack([graph.points[used_pts], nodes[2]]) if len(nodes[2]) else graph.points[used_pts]
    out = {}
    for f in faces:
        rings = []
        for r in refs[f]:
            r = np.asarray(r)
            i = np.searchsorted(cs.used_seg, np.abs(r) - 1)
            fwd = r > 0
            k = 1 + cnt[i]
            q = np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)  # position within its segment
            si, sf = np.repeat(i, k), np.repeat(fwd, k)
            tags = np.where(q == 0, np.where(sf, ends[si, 0], ends[si, 1]),
                            np.where(sf, first[si] + q - 1, first[si] + cnt[si] - q))
            rings.append(tags)
        try:
            poly = shapely.Polygon(xy_all[rings[0] - 1], [xy_all[t - 1] for t in rings[1:]])
            tri = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
        except (shapely.errors.GEOSException, ValueError) as exc:  # GEOS refused the face: gmsh meshes it
            log.debug("face %d: no constrained Delaunay triangulation (%s), gmsh meshes it", f, exc)
            continue
        if len(tri) == 0:
            continue
        corners = shapely.get_coordinates(tri).reshape(len(tri), 4, 2)[:, :3]
        tags = np.concatenate(rings)
        key = np.ascontiguousarray(xy_all[tags - 1]).view(np.complex128).ravel()
        order = np.argsort(key)
        ck = np.ascontiguousarray(corners.reshape(-1, 2)).view(np.complex128).ravel()
        j = np.clip(np.searchsorted(key[order], ck), 0, len(key) - 1)
        found = key[order][j] == ck
        ct = tags[order][j].reshape(-1, 3)
        c = corners
        area2 = (c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1]) - (c[:, 2, 0] - c[:, 0, 0]) * (c[:, 1, 1] - c[:, 0, 1])
        ok = (np.all(found) and np.all(area2 != 0) and len(np.setdiff1d(tags, ct)) == 0
              and abs(0.5 * np.abs(area2).sum() - poly.area) <= 1e-9 * max(poly.area, 1e-300))
        if ok:
            out[f] = ct
        else:
            log.debug("face %d: constrained Delaunay triangulation failed its checks, gmsh meshes it", f)
    return out


def _curve_mesh_import(gmsh, graph, used_pts, seg, curve_tags, n_el, nodes=None):
    """1D mesh of n_el uniform transfinite elements per curve, computed here and read by gmsh from one file.

    Gives gmsh's own 1D mesh node for node (:func:`_transfinite_nodes`, same numbering), without
    its per-curve work. The size fields must also be the same: a Distance field samples a curve's
    mesh nodes once the curve has some (src/mesh/Field.cpp, DistanceField::update), and gmsh
    updates the fields when generate(1) starts, before it meshes the curves (Mesh0D,
    src/mesh/Generator.cpp). So generate(1) runs first with every curve hidden
    (Mesh.MeshOnlyVisible: the fields are updated, no curve is meshed), the point nodes it made
    are cleared and the file supplies all 0D and 1D nodes; MeshOnlyVisible stays on so that
    generate(2) sees the hidden curves as meshed and meshes the surfaces only, with the fields as
    updated (they are not updated again while their options do not change). The file has no
    node sizes (gmsh's MEdgeVertex lc): the 2D mesher reads them only to size the midpoint of a
    boundary edge it could not recover (remeshUnrecoveredEdges, src/mesh/meshGFace.cpp), and
    takes the field's size there instead; the meshes of tests/meshing/test_mesh_gmsh_input.py are
    identical to gmsh's own.
    """
    pts = graph.points
    c, u, xy = _curve_nodes(gmsh, graph, used_pts, seg, n_el) if nodes is None else nodes
    ends = np.searchsorted(used_pts, seg)
    gmsh.model.setVisibility([(1, t) for t in curve_tags.tolist()], 0)
    gmsh.option.setNumber("Mesh.MeshOnlyVisible", 1)
    gmsh.model.mesh.generate(1)
    gmsh.model.mesh.clear()
    with tempfile.TemporaryDirectory(prefix="pfcmc_mesh_") as tmp:
        path = os.path.join(tmp, "curves.msh")
        _write_curve_mesh(path, used_pts + 1, pts[used_pts], curve_tags, ends, n_el, c, u, xy)
        gmsh.merge(path)


def _neck_field(gmsh, necks, h_neck, bg, params: MeshParams):
    """Background field min(bg, neck size growing at ``grading`` from the neck points)."""
    fld = gmsh.model.mesh.field
    d = fld.add("Distance")
    fld.setNumbers(d, "PointsList", (necks + 1).tolist())
    th = fld.add("Threshold")
    fld.setNumber(th, "InField", d)
    fld.setNumber(th, "SizeMin", h_neck)
    fld.setNumber(th, "SizeMax", params.sizes.h_stone)
    fld.setNumber(th, "DistMin", 0.0)
    fld.setNumber(th, "DistMax", (params.sizes.h_stone - h_neck) / params.sizes.grading)
    m0 = fld.add("Min")
    fld.setNumbers(m0, "FieldsList", [th, bg])
    fld.setAsBackgroundMesh(m0)


def _read_triangles(gmsh, surf, faces=None, extra=None):
    """Node coordinates, triangles (node indices) and face index per triangle of the 2D mesh.

    ``faces``: the face index of each surface in ``surf`` (default its position); ``extra``:
    ``{face: (k, 3) node tags}`` of faces triangulated outside gmsh (:func:`mortar_cdt`)."""
    ntags, ncoord, _ = gmsh.model.mesh.getNodes(returnParametricCoord=False)
    coords = ncoord.reshape(-1, 3)[:, :2]
    tri_list, face_list = [], []
    faces = range(len(surf)) if faces is None else faces
    for f, s in zip(faces, surf):
        et, _, enodes = gmsh.model.mesh.getElements(2, s)
        for typ, nodes in zip(et, enodes):
            if typ != 2:
                raise MeshError(f"gmsh returned element type {typ}, expected 3-node triangles")
            tri_list.append(nodes.reshape(-1, 3))
            face_list.append(np.full(len(nodes) // 3, f))
    for f, t in (extra or {}).items():
        tri_list.append(np.asarray(t, np.uint64))
        face_list.append(np.full(len(t), f))
    if not tri_list:
        raise MeshError("gmsh produced no triangle")
    lookup = np.zeros(int(ntags.max()) + 1, np.int64)
    lookup[ntags] = np.arange(len(ntags))
    return coords, lookup[np.concatenate(tri_list).astype(np.int64)], np.concatenate(face_list)


def used_segments(refs) -> np.ndarray:
    """Sorted ids of the segments that bound at least one face (``refs``: :func:`face_segments`)."""
    return np.unique(np.concatenate([np.abs(np.asarray(r)) - 1 for rr in refs for r in rr]))


@dataclass(frozen=True, eq=False)
class CurveSizes:
    """The 1D sizing of a graph's used segments (the one rule every 2D mesher is given).

    ``seg``: (n, 2) point ids of the used segments (sorted by id); ``on_stone``, ``edge`` (on the
    fixed or loaded window edge): masks; ``cls``/``levels``: bridge size class per segment and the
    size of each class (mm, :func:`size_classes`); ``length`` (mm); ``n_el``: uniform 1D elements
    per segment, so that each is about its target size (:func:`segment_sizes`).
    """

    used_seg: np.ndarray
    seg: np.ndarray
    on_stone: np.ndarray
    cls: np.ndarray
    levels: np.ndarray
    edge: np.ndarray
    length: np.ndarray
    n_el: np.ndarray


def curve_sizes(graph, params: MeshParams, refs=None) -> CurveSizes:
    """:class:`CurveSizes` of ``graph``'s used segments under ``params`` (sizes in mm)."""
    refs = face_segments(graph) if refs is None else refs
    used_seg = used_segments(refs)
    seg = graph.segments[used_seg]
    on_stone = graph.on_stone[used_seg]
    base = base_sizes(graph.points, seg, graph.size[1], params)
    cls, levels = size_classes(graph.points, seg, on_stone, graph.gap[used_seg], base, params)
    edge = loaded_edge(graph.points, seg, graph.size[1], 1e-9 * max(graph.size))
    size = segment_sizes(graph.points, seg, cls, levels, params, base)
    length = np.linalg.norm(graph.points[seg[:, 1]] - graph.points[seg[:, 0]], axis=1)
    n_el = np.maximum(1, np.ceil(length / size - 0.2)).astype(int)
    return CurveSizes(used_seg=used_seg, seg=seg, on_stone=on_stone, cls=cls, levels=levels, edge=edge,
                      length=length, n_el=n_el)


def mesh_graph(graph, params: MeshParams, curve_mesh: str = "auto"):
    """Mesh a :class:`~pfcmc.meshing.graph.PlanarGraph` with gmsh.

    ``curve_mesh``: how the 1D mesh (our own uniform division of each segment, see the module
    doc) reaches gmsh: "import" computes gmsh's transfinite nodes here and gmsh reads them from
    one file (:func:`_curve_mesh_import`: the same mesh, 1D 1.0 instead of 2.1 s CPU on the
    full window at the standard preset, the transfinite settings' 0.2 s gone);
    "gmsh" lets gmsh mesh the transfinite curves itself; "auto" imports unless ``params.sizes.neck``
    is set (the curves near a neck are then graded by gmsh from the field) or the installed
    gmsh is not one of :data:`IMPORT_VERIFIED`.

    Returns ``(points (window-local), triangles, face index per triangle, timings)``.
    """
    if curve_mesh not in ("auto", "import", "gmsh"):
        raise ConfigError("mesh_graph.curve_mesh", curve_mesh, "'auto', 'import' or 'gmsh'")
    h_neck = params.sizes.neck * params.sizes.h_bridge if params.sizes.neck is not None else None
    if curve_mesh == "import" and h_neck is not None:
        raise ConfigError("mesh_graph.curve_mesh", curve_mesh, "'auto' or 'gmsh' with mesh.sizes.neck set")
    if curve_mesh == "auto":
        import gmsh as _gmsh

        verified = import_verified(_gmsh.__version__)
        if not verified:
            log.info("gmsh %s: curve-mesh import not verified for it, gmsh meshes the curves", _gmsh.__version__)
        curve_mesh = "import" if verified and h_neck is None else "gmsh"
    refs = face_segments(graph)
    t0, c0 = time.perf_counter(), time.process_time()
    # 1D: our own uniform division of each segment (gmsh integrating the field
    # along tens of thousands of short lines is slow); 2D: background field
    cs = curve_sizes(graph, params, refs)
    used_seg = cs.used_seg
    used_pts = np.unique(graph.segments[used_seg])
    c_sz = time.process_time()
    seg, on_stone, cls, levels, edge, length, n_el = (cs.seg, cs.on_stone, cs.cls, cs.levels, cs.edge,
                                                      cs.length, cs.n_el)
    with gmsh_session() as gmsh:
        opt = gmsh.option
        nodes, extra = None, {}
        if params.mesher.mortar == "cdt" and curve_mesh == "import":
            nodes = _curve_nodes(gmsh, graph, used_pts, seg, n_el)
            mortar = np.flatnonzero(np.asarray(graph.phase) == PHASE_MORTAR)
            extra = mortar_cdt(graph, refs, mortar.tolist(), cs, used_pts, nodes)
        c_cdt = time.process_time()
        gmsh_faces = [f for f in range(len(refs)) if f not in extra]
        surf = _add_geometry(gmsh, graph, [refs[f] for f in gmsh_faces], used_seg, used_pts)
        c_ent = time.process_time()
        opt.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        opt.setNumber("Mesh.MeshSizeFromPoints", 0)
        opt.setNumber("Mesh.MeshSizeFromCurvature", 0)
        opt.setNumber("Mesh.MeshSizeMin", min(params.sizes.h_min_eff, h_neck or np.inf))
        opt.setNumber("Mesh.MeshSizeMax", params.sizes.h_stone)
        opt.setNumber("Mesh.Algorithm", params.mesher.algorithm)
        opt.setNumber("Mesh.Smoothing", params.mesher.smoothing)
        opt.setNumber("Mesh.ElementOrder", 1)
        opt.setNumber("Mesh.RecombineAll", 0)
        ls = used_seg + 1
        necks = neck_points(graph, refs, used_seg, cls, params) if h_neck is not None else np.zeros(0, np.int64)
        graded = np.zeros(len(seg), bool)
        if len(necks):
            # pieces near a neck: graded by gmsh from the field (a uniform
            # transfinite split at the neck size would refine whole pieces)
            from scipy.spatial import cKDTree

            reach = (params.sizes.h_bridge - h_neck) / params.sizes.grading + 1e-12
            tree = cKDTree(graph.points[necks])
            for q in (graph.points[seg[:, 0]], graph.points[seg[:, 1]]):
                d, _ = tree.query(q, k=1, distance_upper_bound=reach)
                graded |= np.isfinite(d)
        c_tf = time.process_time()
        bg = _size_fields(gmsh, on_stone, cls, levels, ls, length, params, edge)
        if len(necks):
            _neck_field(gmsh, necks, h_neck, bg, params)
        t1, c1 = time.perf_counter(), time.process_time()
        try:
            if curve_mesh == "import":
                _curve_mesh_import(gmsh, graph, used_pts, seg, ls, n_el, nodes)
            else:
                _curve_mesh_gmsh(gmsh, ls, n_el, graded)
            t1b, c1b = time.perf_counter(), time.process_time()
            gmsh.model.mesh.generate(2)
        except Exception as exc:  # gmsh raises a bare Exception on failure
            raise MeshError(f"gmsh failed to mesh the microstructure: {exc}") from exc
        t2, c2 = time.perf_counter(), time.process_time()
        coords, tri, face = _read_triangles(gmsh, surf, gmsh_faces, extra)
    t3, c3 = time.perf_counter(), time.process_time()
    # wall (time_*_s) and CPU (cpu_*_s: process time, all threads) seconds
    timings = {"time_gmsh_setup_s": t1 - t0, "time_gmsh_mesh_s": t2 - t1, "time_gmsh_1d_s": t1b - t1,
               "time_gmsh_read_s": t3 - t2, "cpu_gmsh_setup_s": c1 - c0, "cpu_gmsh_1d_s": c1b - c1,
               "cpu_gmsh_2d_s": c2 - c1b, "cpu_gmsh_read_s": c3 - c2,
               # parts of the setup: geometry entities, sizes, size fields (1d: computing, writing and
               # reading the curve mesh, or gmsh's transfinite settings and generate(1))
               "cpu_gmsh_entities_s": c_ent - c_cdt, "cpu_gmsh_sizes_s": (c_sz - c0) + (c_tf - c_ent),
               "cpu_gmsh_fields_s": c1 - c_tf,
               # the mortar faces' 1D nodes and constrained Delaunay triangulation (mesh.mesher.mortar = "cdt")
               "cpu_mortar_cdt_s": c_cdt - c_sz, "faces_cdt": len(extra)}
    return coords, tri, face, timings


def mesh(packing, params: MeshParams | None = None, graph_mesher=None) -> Mesh:
    """Mesh the load-carrying stones and mortar of ``packing``'s window.

    Parameters
    ----------
    packing : pfcmc.deposition.packing.Packing
    params : MeshParams
    graph_mesher : callable, optional
        ``graph_mesher(graph, params) -> (points, triangles, face index per triangle, timings)``
        that triangulates the cut planar graph (default :func:`mesh_graph`, gmsh: the stage; the
        benchmarks pass another mesher's, which is then given the same geometry, and every rule
        after it, connectivity filter and quality gate, is the stage's).

    Returns
    -------
    Mesh
        Linear triangles (CCW), phases, stone ids; only what links the bottom
        edge (fixed) to the top edge (loaded) through shared element edges.
        ``dropped_particles``: stones inside the window of which no element is
        kept; ``dropped_area`` (mm^2): stone and mortar area removed.

    Raises
    ------
    GeometryError
        No stone in the window.
    MeshError
        Nothing links bottom to top, gmsh failed, or the quality bound failed.
    """
    params = params or MeshParams()
    t0, c0 = time.perf_counter(), time.process_time()
    # the geometry depends on the physical parameters only; element sizes
    # enter after it (segment split, size field)
    graph = build_geometry(packing, params.film, params.closing_eff, params.film_margin, params.cleaning.snap,
                           params.cleaning.min_face_area, params.edge_snap_eff, params.sizes.bridge_gap, params.contact_gap)
    total_area = float(np.sum(graph.face_areas()))
    present = np.unique(graph.particle[graph.particle >= 0])
    refs = face_segments(graph)
    keep = connected_faces(graph, refs, tol=1e-9 * max(graph.size))
    g = split_for_sizes(subgraph(graph, keep), params)
    t1, c1 = time.perf_counter(), time.process_time()
    pts, tri, face, timings = (graph_mesher or mesh_graph)(g, params)
    t2, c2 = time.perf_counter(), time.process_time()
    # orientation
    p = pts[tri]
    sa = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    if np.any(sa == 0):
        raise MeshError(f"{int(np.sum(sa == 0))} degenerate (zero-area) elements")
    flip = sa < 0
    tri[flip] = tri[flip][:, ::-1]
    w, h = g.size
    tol = 1e-9 * max(w, h)
    ok = connected_elements(pts, tri, 0.0, h, tol)
    if not np.any(ok):
        raise MeshError("no element path links the bottom edge to the top edge (hinges do not count)")
    tri, face = tri[ok], face[ok]
    used, tri = np.unique(tri, return_inverse=True)
    tri = tri.reshape(-1, 3)
    pts = pts[used]
    xmin, ymin, xmax, ymax = packing.window
    pts = pts + np.array([xmin, ymin])
    phase = g.phase[face].astype(np.int8)
    particle = np.where(phase == PHASE_AGGREGATE, g.particle[face], -1).astype(np.int64)
    m = Mesh(points=pts, triangles=tri.astype(np.int64), phase=phase, particle=particle,
             window=tuple(packing.window))
    kept_area = float(np.sum(m.element_areas()))
    kept = np.unique(particle[particle >= 0])
    dropped = np.setdiff1d(present, kept)
    ang = min_angles(pts, m.triangles)
    info = {
        **{k: v for k, v in graph.info.items()},
        **timings,
        "time_geometry_s": t1 - t0,
        "time_mesh_s": time.perf_counter() - t0,
        "cpu_geometry_s": c1 - c0,
        "cpu_mesh_s": time.process_time() - c0,
        "cpu_post_s": time.process_time() - c2,
        "time_gmsh_s": t2 - t1,
        "n_nodes": m.n_nodes,
        "n_elements": m.n_elements,
        "min_angle_deg": float(ang.min()),
        "frac_angle_below_20deg": float(np.mean(ang < 20.0)),
        "geometry_area_mm2": total_area,
        "n_faces_dropped_geometry": int(np.sum(~keep)),
        "film_mm": params.film,
        "h_bridge_mm": params.sizes.h_bridge,
        "h_mortar_mm": params.sizes.h_mortar,
        "h_stone_mm": params.sizes.h_stone,
        "film_margin_mm": params.film_margin,
    }
    m = Mesh(points=m.points, triangles=m.triangles, phase=m.phase, particle=m.particle, window=m.window,
             dropped_particles=dropped.astype(np.int64), dropped_area=max(total_area - kept_area, 0.0),
             info=info)
    if params.mesher.min_angle > 0 and info["min_angle_deg"] < params.mesher.min_angle:
        raise MeshError(f"mesh quality bound failed: smallest angle {info['min_angle_deg']:.2f} deg "
                        f"< mesh.mesher.min_angle = {params.mesher.min_angle} deg")
    log.info("meshed %d elements (%d nodes) in %.2f s; dropped %d stones, %.3g mm^2",
             m.n_elements, m.n_nodes, info["time_mesh_s"], len(dropped), m.dropped_area)
    return m
