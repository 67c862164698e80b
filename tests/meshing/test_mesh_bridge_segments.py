"""Mesh sizes: bridge segments found from the whole segment, coarse free faces, neck refinement, edge table.

Each property is checked against an independent computation (shapely
distances, numpy's 2-D unique) on constructed stones, not against numbers
taken from the mesher.
"""
from __future__ import annotations


import numpy as np
import pytest
import shapely

from pfcmc.errors import ConfigError
from pfcmc.meshing.mesher import (MeshParams, bridge_classes, element_edges, face_segments, mesh, neck_points,
                        split_for_sizes)
from pfcmc.meshing.graph import build_geometry, connected_faces, subgraph
from _meshes import FAST, T, packing


def _vertex_to_face():
    """A slab, a triangle whose apex points at the slab's top face 0.05 mm away
    (a vertex-to-face bridge), a slab on the triangle: one load path."""
    low = [[-0.5, -0.5], [6.5, -0.5], [6.5, 2.0], [-0.5, 2.0]]
    tri = [[3.0, 2.05], [5.0, 4.0], [1.0, 4.0]]
    top = [[-0.5, 4.05], [6.5, 4.05], [6.5, 6.5], [-0.5, 6.5]]
    return packing([low, tri, top], (0.0, 0.0, 6.0, 6.0))


def _split_graph(p, mp):
    g = build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.cleaning.snap, mp.cleaning.min_face_area, mp.edge_snap_eff,
                       mp.sizes.bridge_gap)
    keep = connected_faces(g, face_segments(g), tol=1e-9 * max(g.size))
    return split_for_sizes(subgraph(g, keep), mp)


def test_element_edges_match_numpy_unique():
    rng = np.random.default_rng(3)
    tri = rng.integers(0, 200, size=(500, 3))
    edges, te, count = element_edges(tri)
    e = np.sort(np.stack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
    ref, inv, cnt = np.unique(e, axis=0, return_inverse=True, return_counts=True)
    assert np.array_equal(edges, ref) and np.array_equal(te.ravel(), inv.ravel()) and np.array_equal(count, cnt)


def test_every_boundary_point_in_a_bridge_lies_on_a_bridge_segment():
    """'segment' rule: a stone-boundary piece any point of which is closer than
    2 t to another stone is a bridge piece (checked by shapely distances of
    points sampled along every stone piece)."""
    p = _vertex_to_face()
    mp = MeshParams(sizes=FAST)
    g = _split_graph(p, mp)
    cls, _ = bridge_classes(g.on_stone, g.gap, mp)
    stones = [shapely.Polygon(q) for q in p.polygons]
    seg = g.segments[g.on_stone]
    c = cls[g.on_stone]
    n_in = 0
    for (a, b), k in zip(seg, c):
        pa, pb = g.points[a], g.points[b]
        for f in np.linspace(0, 1, 7):
            q = shapely.Point(pa + f * (pb - pa))
            d = sorted(s.distance(q) for s in stones)  # own stone at ~0, the next one is the gap
            if d[1] < 2 * T - 2 * mp.cleaning.snap:
                n_in += 1
                assert k >= 0, (pa, pb, d[1])
    assert n_in > 0  # the test saw bridge points at all


def test_h_free_coarsens_only_away_from_bridges():
    p = _vertex_to_face()
    mp = MeshParams(sizes=FAST)
    mf = mp.replaced(sizes={"h_free": 1.5})
    g0, g1 = _split_graph(p, mp), _split_graph(p, mf)
    # same faces, same areas
    assert np.allclose(np.sort(g0.face_areas()), np.sort(g1.face_areas()), rtol=1e-12)
    L = np.linalg.norm(g1.points[g1.segments[:, 1]] - g1.points[g1.segments[:, 0]], axis=1)
    cls, _ = bridge_classes(g1.on_stone, g1.gap, mf)
    assert np.any(L > mp.sizes.h_mortar * 1.01)           # far pieces got longer
    assert L[cls >= 0].max() <= mp.sizes.h_mortar * (1 + 1e-9)  # bridge pieces did not
    assert L.max() <= mf.sizes.h_free * (1 + 1e-9)
    m0, m1 = mesh(p, mp), mesh(p, mf)
    assert m1.n_elements < m0.n_elements
    assert sum(m1.phase_areas().values()) == pytest.approx(sum(m0.phase_areas().values()), rel=1e-9)


def test_neck_points_are_free_vertices_near_bridges_and_get_refined():
    p = _vertex_to_face()
    mp = MeshParams(sizes={**FAST, "neck": 0.25})
    g = _split_graph(p, mp)
    refs = face_segments(g)
    used = np.unique(np.concatenate([np.abs(np.asarray(r)) - 1 for rr in refs for r in rr]))
    cls, _ = bridge_classes(g.on_stone[used], g.gap[used], mp)
    nk = neck_points(g, refs, used, cls, mp)
    assert len(nk) > 0
    stones = [shapely.Polygon(q) for q in p.polygons]
    xy = g.points[nk]
    # every neck point is near one of the two contacts (the apex, the
    # triangle's top face under the upper slab) and inside no stone
    contacts = shapely.union(shapely.Point(3.0, 2.05), shapely.LineString([(1.0, 4.0), (5.0, 4.0)]))
    assert max(contacts.distance(shapely.Point(*q)) for q in xy) < 2 * T + mp.sizes.h_mortar
    assert all(not s.contains(shapely.Point(*q)) for s in stones for q in xy)
    m0 = mesh(p, MeshParams(sizes=FAST))
    m1 = mesh(p, mp)

    def median_size_near_necks(m):
        cen = m.points[m.triangles].mean(axis=1)
        d = np.min(np.hypot(cen[:, None, 0] - xy[None, :, 0], cen[:, None, 1] - xy[None, :, 1]), axis=1)
        return np.median(np.sqrt(2 * m.element_areas()[d < 0.03]))

    # neck size 0.25 h_bridge = 0.015 mm; without it the neck's own short
    # segments already give ~0.02 mm there, so the gain is modest but real
    assert median_size_near_necks(m1) < 0.9 * median_size_near_necks(m0)
    assert m1.n_elements > m0.n_elements


def test_new_params_validation():
    with pytest.raises(ConfigError):
        MeshParams(sizes={"h_mortar": 0.3, "h_free": 0.2})     # below h_mortar
    with pytest.raises(ConfigError):
        MeshParams(sizes={"h_stone": 5.0, "h_free": 6.0})      # above h_stone
    with pytest.raises(ConfigError):
        MeshParams(sizes={"bridge_gap": "closest"})
    with pytest.raises(ConfigError):
        MeshParams(sizes={"neck": 0.0})
    assert MeshParams().sizes.h_free_eff == MeshParams().sizes.h_mortar
