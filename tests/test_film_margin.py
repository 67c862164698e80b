"""film_margin: stone-boundary pieces are classed by their own bridge gap, and the margin removes elements.

With a margin, the film cut where the margin ends meets a stone edge between
its vertices; snap rounding bends the stone edge through that grid point
(up to snap / sqrt 2 off the stone's outline). The pieces of such an edge
must still be measured against the other stones (pfcmc.meshgeom._owner_off_outline),
not inherit the smallest gap of their whole parent segment.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from pfcmc import meshgeom
from pfcmc.mesh import PHASE_MORTAR, bridge_classes, mesh, split_for_sizes
from pfcmc.meshgeom import build_geometry, connected_faces, face_segments, subgraph
from pfcmc.presets import preset
from test_mesh_geometry_identity import deposit_pile

STANDARD = dataclasses.replace(preset("standard")[0], min_angle=0.0)


@pytest.fixture(scope="module")
def pile():
    """The fidelity window (30 x 45 mm, lower-left of deposited pile 0)."""
    return deposit_pile(0, window=(30.0, 45.0))


def split_graph(p, film_margin):
    mp = dataclasses.replace(STANDARD, film_margin=film_margin)
    g = build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.snap, mp.min_face_area, mp.edge_snap_eff,
                       mp.bridge_gap)
    keep = connected_faces(g, face_segments(g), tol=1e-9 * max(g.size))
    return split_for_sizes(subgraph(g, keep), mp), mp


def independent_gaps(g):
    """Per stone-boundary piece: distance of the whole piece to the nearest stone other than the one
    whose outline is nearest to its midpoint (brute force over all stones, no tree, no tolerance),
    and how far the piece (ends and midpoint) lies off that outline."""
    st, ids = g.stones, g.stone_ids
    idx = np.flatnonzero(g.on_stone)
    ends = g.points[g.segments[idx]]
    lines = shapely.linestrings(ends)
    mid = shapely.points(0.5 * (ends[:, 0] + ends[:, 1]))
    d_out = shapely.distance(mid[:, None], shapely.boundary(st)[None, :])
    near = np.argmin(d_out, axis=1)
    owner = ids[near]
    ob = shapely.boundary(st)[near]
    off = np.max([shapely.distance(q, ob) for q in (mid, shapely.points(ends[:, 0]), shapely.points(ends[:, 1]))], axis=0)
    d = shapely.distance(lines[:, None], st[None, :])
    d[ids[None, :] == owner[:, None]] = np.inf
    return idx, d.min(axis=1), off


@pytest.mark.parametrize("margin", [None, 0.5, 1.0])
def test_pieces_classed_bridge_by_their_own_gap(pile, margin):
    """A piece is a bridge piece iff the piece itself comes closer than 2 t to another stone."""
    g, mp = split_graph(pile, margin)
    idx, gap, off = independent_gaps(g)
    cls, _ = bridge_classes(g.on_stone, g.gap, mp)
    t = mp.film
    # a piece off its stone's outline (a bent edge) measures its gap up to that far from the outline's
    clear = np.abs(gap - 2 * t) > off + 1e-9
    assert np.sum(clear) > 0.8 * len(idx)
    lib = cls[idx] >= 0
    ind = gap < 2 * t
    L = np.linalg.norm(np.diff(g.points[g.segments[idx]], axis=1)[:, 0], axis=1)
    wrong = clear & (lib != ind)
    assert not np.any(wrong), f"{wrong.sum()} pieces, {L[wrong].sum():.2f} mm, classed against their own gap"


def test_no_margin_split_unchanged_by_the_owner_fallback(pile, monkeypatch):
    """Without margin every piece lies on its stone's outline: the fallback changes nothing (same gaps,
    bit for bit); with a margin it does (the bent stone edges exist)."""
    out = {}
    for fallback in (True, False):
        if not fallback:
            monkeypatch.setattr(meshgeom, "_owner_off_outline", lambda *a, **k: None)
        out[fallback] = {m: split_graph(pile, m)[0] for m in (None, 1.0)}
    a, b = out[True][None], out[False][None]
    assert a.gap.tobytes() == b.gap.tobytes() and a.segments.tobytes() == b.segments.tobytes()
    a, b = out[True][1.0], out[False][1.0]
    assert not np.array_equal(a.gap, b.gap)


def test_film_margin_removes_elements(pile):
    """Dropping free coating must drop elements: fewer in total and in the mortar, the stones' count
    within a few per cent (their boundary sizes do not depend on the film)."""
    m0 = mesh(pile, STANDARD)
    for margin in (0.5, 2.0):
        m = mesh(pile, dataclasses.replace(STANDARD, film_margin=margin))
        assert m.n_elements < m0.n_elements, margin
        assert np.sum(m.phase == PHASE_MORTAR) < np.sum(m0.phase == PHASE_MORTAR), margin
        assert np.sum(m.phase != PHASE_MORTAR) < 1.05 * np.sum(m0.phase != PHASE_MORTAR), margin
        assert m.phase_areas()[PHASE_MORTAR] < m0.phase_areas()[PHASE_MORTAR]
