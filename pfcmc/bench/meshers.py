"""Other 2D meshers on the mesh stage's own geometry and 1D mesh, for comparison with gmsh (benchmark only).

Each ``*_graph_mesher`` returns a callable with the signature of
:func:`pfcmc.meshing.mesher.mesh_graph`, ``(graph, params) -> (points, triangles, face index per
triangle, timings)``, which :func:`pfcmc.meshing.mesher.mesh` takes as ``graph_mesher``: the other
mesher is then given the stage's cut planar graph and its 1D sizing
(:func:`pfcmc.meshing.mesher.curve_sizes`, a uniform division of every segment, no Steiner point
added on it), and every rule after it (the connectivity filter, the quality gate) is the stage's.
Units: mm.

- ``triangle``: J. R. Shewchuk's Triangle through MeshPy (``pip install meshpy``). Triangle's licence
  is not free software (no commercial use or distribution without the author's permission), so it
  can be neither a dependency nor a bench extra of pfcmc, a GPL-2.0-or-later code; it is measured
  here as a reference for what a constrained Delaunay mesher costs on these graphs. Sizes: the
  law of gmsh's background field (:func:`field_sizes`), applied as a maximum area per triangle
  (``sqrt(3) / 4 h^2``, the equilateral triangle of side h, at the centroid) and refined until
  every triangle meets it (``passes`` at most).
- ``cgal``: CGAL's 2D conforming Delaunay mesher (Mesh_2) through the official CGAL bindings
  (``pip install cgal``, GPL-3.0-or-later, which a GPL-2.0-or-later code may use). Those bindings
  give Mesh_2's criteria only, a bound on the shape (``aspect``: circumradius over shortest edge,
  CGAL's default 0.125, the bound of a 20.6 deg smallest angle) and one size bound for the whole
  domain (``h_stone``): no size field can be passed, and the shape bound refines every thin
  mortar layer (a 34 um contact layer with 0.24 mm boundary pieces) until its triangles meet it.
"""
from __future__ import annotations

import logging
import time

import numpy as np

from ..errors import ConfigError
from ..meshing.graph import face_segments
from ..meshing.mesher import curve_sizes

log = logging.getLogger(__name__)

#: name -> options each graph mesher takes (``gmsh`` is the stage's :func:`mesh_graph`)
_MESHER_OPTIONS = {"gmsh": (), "triangle": ("min_angle", "passes"), "cgal": ("aspect",)}


def graph_mesher(name: str = "gmsh", options: dict | None = None):
    """The graph mesher named ``name`` with ``options`` (None for gmsh: :func:`mesh` then uses the stage's)."""
    options = dict(options or {})
    if name not in _MESHER_OPTIONS:
        raise ConfigError("mesher", name, f"one of {sorted(_MESHER_OPTIONS)}")
    bad = sorted(set(options) - set(_MESHER_OPTIONS[name]))
    if bad:
        raise ConfigError("mesher_options", bad, f"options of {name}: {list(_MESHER_OPTIONS[name]) or 'none'}")
    if name == "gmsh":
        return None
    return triangle_graph_mesher(**options) if name == "triangle" else cgal_graph_mesher(**options)


def boundary_mesh(graph, cs):
    """The uniform 1D mesh of the used segments: ``(points, point ids of the graph's used points, edges)``.

    Points are the graph's used points, then the interior nodes of every segment (node j of n_el at
    j / n_el along it); edges join consecutive nodes (n_el per segment)."""
    used_pts = np.unique(cs.seg)
    new = np.full(len(graph.points), -1, np.int64)
    new[used_pts] = np.arange(len(used_pts))
    a, b = new[cs.seg[:, 0]], new[cs.seg[:, 1]]
    k = cs.n_el
    n_in = k - 1
    off = len(used_pts) + np.cumsum(n_in) - n_in
    c2 = np.repeat(np.arange(len(k)), n_in)
    j2 = np.arange(len(c2)) - np.repeat(np.cumsum(n_in) - n_in, n_in) + 1
    pa, pb = graph.points[cs.seg[c2, 0]], graph.points[cs.seg[c2, 1]]
    inner = pa + (j2 / k[c2])[:, None] * (pb - pa)
    c = np.repeat(np.arange(len(k)), k)
    j = np.arange(len(c)) - np.repeat(np.cumsum(k) - k, k)
    start = np.where(j == 0, a[c], off[c] + j - 1)
    end = np.where(j == k[c] - 1, b[c], off[c] + j)
    return np.vstack([graph.points[used_pts], inner]), used_pts, np.column_stack([start, end])


def field_sizes(xy, nodes, groups, h_stone: float) -> np.ndarray:
    """Target size at ``xy`` (mm): min(h_stone, min over groups of h0 + slope * distance to its nodes).

    The law of the mesh stage's gmsh background field (:func:`pfcmc.meshing.mesher._size_fields`,
    Threshold fields on Distance fields to the curves' 1D nodes, combined by Min); ``groups`` are
    ``(node mask, h0, slope)``."""
    from scipy.spatial import cKDTree

    h = np.full(len(xy), float(h_stone))
    for sel, h0, slope in groups:
        if np.any(sel):
            d, _ = cKDTree(nodes[sel]).query(xy, k=1, distance_upper_bound=(h_stone - h0) / slope)
            h = np.minimum(h, np.where(np.isfinite(d), h0 + slope * d, np.inf))
    return h


def _size_groups(cs, edges, n_nodes, params):
    """``(node mask, h0, slope)`` of each Threshold field of :func:`pfcmc.meshing.mesher._size_fields`."""
    c = np.repeat(np.arange(len(cs.n_el)), cs.n_el)  # segment of each 1D edge

    def nodes_of(seg_mask):
        m = np.zeros(n_nodes, bool)
        m[edges[seg_mask[c]].ravel()] = True
        return m

    sz = params.sizes
    sel = cs.on_stone if np.any(cs.on_stone) else np.ones(len(cs.seg), bool)
    groups = [(sel & ~cs.edge, sz.h_free_eff), (sel & cs.edge, sz.h_mortar)] if sz.h_free_eff > sz.h_mortar \
        else [(sel, sz.h_mortar)]
    out = [(nodes_of(s), h0, sz.grading) for s, h0 in groups if np.any(s)]
    out += [(nodes_of(cs.cls == k), float(cs.levels[k]), sz.bridge_grading_eff) for k in np.unique(cs.cls[cs.cls >= 0])]
    return out


def _faces_and_air(graph, refs):
    """A point inside every face (in face order) and inside every air part of the window."""
    import shapely

    polys = []
    for rings in refs:
        loops = []
        for r in rings:
            r = np.asarray(r)
            s = graph.segments[np.abs(r) - 1]
            loops.append(graph.points[np.where(r > 0, s[:, 0], s[:, 1])])
        polys.append(shapely.Polygon(loops[0], loops[1:]))
    polys = np.array(polys, dtype=object)
    inside = shapely.get_coordinates(shapely.point_on_surface(polys))
    w, h = graph.size
    air = shapely.get_parts(shapely.difference(shapely.box(0.0, 0.0, w, h), shapely.union_all(polys)))
    air = air[shapely.area(air) > 0]
    return inside, shapely.get_coordinates(shapely.point_on_surface(air)), polys


def _inputs(graph, params):
    """What every comparison mesher starts from: the stage's sizing, 1D mesh, a point in each face and
    in each air part, and the face polygons: ``(cs, points, edges, inside, air, polys)``."""
    refs = face_segments(graph)
    cs = curve_sizes(graph, params, refs)
    pts, _, edges = boundary_mesh(graph, cs)
    inside, air, polys = _faces_and_air(graph, refs)
    return cs, pts, edges, inside, air, polys


def triangle_graph_mesher(min_angle: float | None = None, passes: int = 6):
    """Triangle (MeshPy) on the stage's graph and 1D mesh, sized by the stage's field law (see module doc).

    ``min_angle`` (deg): Triangle's quality bound (None: none, as gmsh's Delaunay mesher, which has no
    angle bound either); ``passes``: area-refinement passes at most."""
    def run(graph, params):
        from meshpy import triangle
        from meshpy import _internals as internals

        t0, c0 = time.perf_counter(), time.process_time()
        cs, pts, edges, inside, air, _ = _inputs(graph, params)
        groups = _size_groups(cs, edges, len(pts), params)
        info = triangle.MeshInfo()
        info.set_points(pts)
        info.set_facets(edges)
        info.set_holes(air)
        info.regions.resize(len(inside))
        for i, p in enumerate(inside):
            info.regions[i] = [float(p[0]), float(p[1]), float(i + 1), 0.0]
        c1, t1 = time.process_time(), time.perf_counter()
        q = "" if min_angle is None else f"q{float(min_angle):f}"
        h_stone = params.sizes.h_stone
        # p: PSLG, A: region attributes, Y: no Steiner point on a segment (the 1D mesh is the stage's),
        # a: the area bound, z: zero-based
        out = triangle.MeshInfo()
        internals.triangulate(f"pzAYQ{q}a{np.sqrt(3) / 4 * h_stone ** 2:f}", info, out, triangle.MeshInfo(), None)
        n_pass = 0
        for n_pass in range(1, passes + 1):
            xy = np.array(out.points)
            tri = np.array(out.elements)
            p = xy[tri]
            area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                                - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
            amax = np.sqrt(3) / 4 * field_sizes(p.mean(axis=1), pts, groups, h_stone) ** 2
            if np.all(area <= amax):
                break
            out.element_volumes.setup()
            for i, a in enumerate(amax.tolist()):
                out.element_volumes[i] = a
            nxt = triangle.MeshInfo()
            # r: refine the previous mesh, a: its per-triangle area bounds
            internals.triangulate(f"rpzAaYQ{q}", out, nxt, triangle.MeshInfo(), None)
            out = nxt
        c2, t2 = time.process_time(), time.perf_counter()
        xy = np.array(out.points)
        tri = np.array(out.elements, dtype=np.int64)
        face = np.array(out.element_attributes).round().astype(np.int64).ravel() - 1
        if np.any(face < 0):
            tri, face = tri[face >= 0], face[face >= 0]
        c3, t3 = time.process_time(), time.perf_counter()
        timings = {"time_gmsh_setup_s": t1 - t0, "time_gmsh_mesh_s": t2 - t1, "time_gmsh_1d_s": 0.0,
                   "time_gmsh_read_s": t3 - t2, "cpu_gmsh_setup_s": c1 - c0, "cpu_gmsh_1d_s": 0.0,
                   "cpu_gmsh_2d_s": c2 - c1, "cpu_gmsh_read_s": c3 - c2, "refine_passes": n_pass}
        return xy, tri, face, timings

    return run


def cgal_graph_mesher(aspect: float = 0.125):
    """CGAL Mesh_2 (official bindings) on the stage's graph and 1D mesh: shape bound ``aspect`` and the
    one size bound h_stone (see module doc)."""
    def run(graph, params):
        import shapely
        from CGAL import CGAL_Mesh_2 as M2
        from CGAL.CGAL_Kernel import Point_2

        t0, c0 = time.perf_counter(), time.process_time()
        _, pts, edges, _, air, polys = _inputs(graph, params)
        cdt = M2.Mesh_2_Constrained_Delaunay_triangulation_2()
        vh = [cdt.insert(Point_2(x, y)) for x, y in pts.tolist()]
        for a, b in edges.tolist():
            cdt.insert_constraint(vh[a], vh[b])
        c1, t1 = time.process_time(), time.perf_counter()
        # seeds mark the components not to mesh (the air)
        M2.refine_Delaunay_mesh_2(cdt, [Point_2(x, y) for x, y in air.tolist()],
                                  M2.Delaunay_mesh_size_criteria_2(float(aspect), float(params.sizes.h_stone)), False)
        c2, t2 = time.process_time(), time.perf_counter()
        index, xy, tri = {}, [], []
        for f in cdt.finite_faces():
            if not f.is_in_domain():
                continue
            ids = []
            for i in range(3):
                p = f.vertex(i).point()
                key = (p.x(), p.y())
                if key not in index:
                    index[key] = len(xy)
                    xy.append(key)
                ids.append(index[key])
            tri.append(ids)
        xy, tri = np.array(xy), np.array(tri, dtype=np.int64)
        tree = shapely.STRtree(polys)
        q, f = tree.query(shapely.points(xy[tri].mean(axis=1)), predicate="within")
        face = np.full(len(tri), -1, np.int64)
        face[q] = f
        keep = face >= 0
        c3, t3 = time.process_time(), time.perf_counter()
        timings = {"time_gmsh_setup_s": t1 - t0, "time_gmsh_mesh_s": t2 - t1, "time_gmsh_1d_s": 0.0,
                   "time_gmsh_read_s": t3 - t2, "cpu_gmsh_setup_s": c1 - c0, "cpu_gmsh_1d_s": 0.0,
                   "cpu_gmsh_2d_s": c2 - c1, "cpu_gmsh_read_s": c3 - c2}
        return xy, tri[keep], face[keep], timings

    return run
