"""Mesh-stage geometry: independent of element sizes, bridges robust, film_margin keeps load paths.

The microstructure is "real-like": a grid of square stones each rotated by a
small random angle, so that neighbours meet edge-to-vertex at gaps spread
around and below 2 t (some pairs bridged, some not), plus one pair a hair
below 2 t (a stone deposited with contact radius t rests there).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from pfcmc.fem.modulus import FemParams, solve
from pfcmc.meshing.mesher import PHASE_AGGREGATE, PHASE_MORTAR, MeshParams, mesh
from pfcmc.meshing.graph import bridge_pairs, build_geometry, face_segments, split_segments
from pfcmc.fem.presets import PRESETS
from _meshes import T
from _meshes import rotated_grid


def geometry(p, film_margin=None, **kw):
    mp = MeshParams(film_margin=film_margin, **kw)
    return build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.cleaning.snap, mp.cleaning.min_face_area, mp.edge_snap_eff,
                          mp.sizes.bridge_gap)


def _phase_particle_areas(m):
    a = m.element_areas()
    out = {"mortar": float(a[m.phase == PHASE_MORTAR].sum())}
    for pid in np.unique(m.particle[m.phase == PHASE_AGGREGATE]):
        out[int(pid)] = float(a[m.particle == pid].sum())
    return out


def test_meshed_geometry_identical_across_preset_sizes():
    """The three presets' element sizes mesh one and the same geometry (areas per stone and of mortar)."""
    p = rotated_grid()
    g = geometry(p)
    fa = g.face_areas()
    ref = {"mortar": float(fa[g.phase == PHASE_MORTAR].sum())}
    for pid in np.unique(g.particle[g.phase == PHASE_AGGREGATE]):
        ref[int(pid)] = float(fa[g.particle == pid].sum())
    seen = []
    for name, (mp, _) in PRESETS.items():
        m = mesh(p, mp.replaced(mesher={"min_angle": 0.0}))
        got = _phase_particle_areas(m)
        assert set(got) == set(ref), name
        for k in ref:
            assert got[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-12), (name, k)
        assert len(m.dropped_particles) == 0
        seen.append(m.n_elements)
    assert seen[0] < seen[1] < seen[2]  # the sizes did change the mesh


def test_split_segments_keeps_faces_and_bounds_lengths():
    g = geometry(rotated_grid())
    for h in (0.5, 0.18, 0.125):
        s = split_segments(g, h)
        L = np.linalg.norm(s.points[s.segments[:, 1]] - s.points[s.segments[:, 0]], axis=1)
        assert L.max() <= h * (1 + 1e-9)
        # same faces, same areas, same labels
        assert np.allclose(s.face_areas(), g.face_areas(), rtol=1e-12, atol=1e-14)
        assert np.array_equal(s.phase, g.phase) and np.array_equal(s.particle, g.particle)
        # every face ring still refers to existing segments
        refs = face_segments(s)
        assert sum(len(r) for rr in refs for r in rr) >= sum(len(r) for rr in face_segments(g) for r in rr)
        # total segment length is conserved (pieces are collinear)
        L0 = np.linalg.norm(g.points[g.segments[:, 1]] - g.points[g.segments[:, 0]], axis=1)
        assert L.sum() == pytest.approx(L0.sum(), rel=1e-12)


def test_bridge_pairs_use_exact_distance():
    """A pair 2 t - 2e-4 apart edge-to-vertex is a bridge; one 2 t + 0.01 apart is not."""
    a = shapely.Polygon([[0, 0], [2, 0], [2, 2], [0, 2]])
    b = shapely.Polygon([[2 + 2 * T - 2e-4, 1.0], [3.5, 0.2], [3.5, 1.8]])  # vertex towards a's edge
    c = shapely.Polygon([[-2 * T - 0.01, 0.5], [-1.5, 0.0], [-1.5, 1.0]])
    st = np.array([a, b, c], dtype=object)
    pairs = bridge_pairs(st, np.arange(3), T)
    assert pairs.tolist() == [[0, 1]]
    # independent check: the polygonal films of that pair (4 segments per
    # quarter circle) do not even overlap: an overlap test would miss it
    fa, fb = shapely.buffer(a, T, quad_segs=4), shapely.buffer(b, T, quad_segs=4)
    assert not fa.intersects(fb)


def _mortar_links(g, a, b):
    """Do stones a and b share one edge-connected region made of themselves and mortar faces?"""
    P = g.face_polygons()
    sel = [P[i] for i in range(g.n_faces) if g.phase[i] == PHASE_MORTAR or g.particle[i] in (a, b)]
    u = shapely.union_all(sel)
    comp = [q for q in shapely.get_parts(u)]
    sa = shapely.union_all([P[i] for i in np.flatnonzero(g.particle == a)])
    sb = shapely.union_all([P[i] for i in np.flatnonzero(g.particle == b)])
    return any(q.contains(sa.representative_point()) and q.contains(sb.representative_point()) for q in comp)


@pytest.mark.parametrize("margin", [0.02, 0.5])
def test_film_margin_keeps_every_bridge_whole(margin):
    p = rotated_grid()
    g0, g1 = geometry(p), geometry(p, film_margin=margin)
    a0, a1 = g0.face_areas(), g1.face_areas()
    # free coating removed, stones untouched
    assert a1[g1.phase == PHASE_MORTAR].sum() < 0.9 * a0[g0.phase == PHASE_MORTAR].sum()
    # snap rounding of the new film/stone nodes moves stone edges by < snap / 2
    assert a1[g1.phase == PHASE_AGGREGATE].sum() == pytest.approx(a0[g0.phase == PHASE_AGGREGATE].sum(), rel=1e-3)
    pairs = bridge_pairs(g1.stones, g1.stone_ids, T, g1.info["snap_mm"])
    assert len(pairs) >= 4
    assert len(np.unique(g1.particle[g1.phase == PHASE_AGGREGATE])) == len(np.unique(g0.particle[g0.phase == PHASE_AGGREGATE]))
    for i, j in pairs:
        a, b = int(g1.stone_ids[i]), int(g1.stone_ids[j])
        if _mortar_links(g0, a, b):
            assert _mortar_links(g1, a, b), (a, b)


def test_film_margin_leaves_modulus_nearly_unchanged():
    """Free coating carries almost nothing: |E*| with film_margin within 3 % of the full coating."""
    p = rotated_grid(hair=False)
    mp = MeshParams(sizes={"h_bridge": 0.06, "h_mortar": 0.3, "h_stone": 2.0}, mesher={"min_angle": 0.0})
    m0 = mesh(p, mp)
    m1 = mesh(p, dataclasses.replace(mp, film_margin=0.3))
    assert m1.phase_areas()[PHASE_MORTAR] < 0.8 * m0.phase_areas()[PHASE_MORTAR]
    assert len(m1.dropped_particles) == len(m0.dropped_particles) == 0
    e0 = solve(m0, [10.0], FemParams(order=2)).E_abs[0]
    e1 = solve(m1, [10.0], FemParams(order=2)).E_abs[0]
    assert e1 <= e0 * 1.005  # less material: not stiffer (up to the two meshes' discretisation error)
    assert e1 == pytest.approx(e0, rel=0.03)


@pytest.mark.slow
def test_p2_modulus_converges_under_refinement():
    """Halving all sizes three times: successive P2 |E*| differences shrink (one fixed geometry)."""
    p = rotated_grid(hair=False)
    E = []
    for k in range(3):
        f = 2.0**-k
        mp = MeshParams(sizes={"h_bridge": 0.08 * f, "h_mortar": 0.5 * f, "h_stone": 4.0 * f}, mesher={"min_angle": 0.0})
        E.append(solve(mesh(p, mp), [10.0], FemParams(order=2)).E_abs[0])
    d1, d2 = abs(E[0] - E[1]), abs(E[1] - E[2])
    assert d2 < d1
    assert np.sign(E[0] - E[1]) == np.sign(E[1] - E[2])
