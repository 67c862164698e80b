"""film_margin: stone-boundary pieces are classed by their own bridge gap, and the margin removes elements.

With a margin, the film cut where the margin ends meets a stone edge between
its vertices; snap rounding bends the stone edge through that grid point
(up to snap / sqrt 2 off the stone's outline). The pieces of such an edge
must still be measured against the other stones (pfcmc.meshing.graph._owner_off_outline),
not inherit the smallest gap of their whole parent segment.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from pfcmc.meshing import graph as meshgeom
from pfcmc.meshing.mesher import PHASE_MORTAR, bridge_classes, mesh, split_for_sizes
from pfcmc.meshing.graph import build_geometry, connected_faces, face_segments, subgraph
from pfcmc.fem.presets import preset
from _meshes import deposit_pile

# without the short-segment rule: the margin's cut ends are short pieces, and that rule refines the
# stones next to them, so the stones' element count would depend on the film through it
STANDARD = preset("standard")[0].replaced(mesher={"min_angle": 0.0}, sizes={"short_angle": None})


@pytest.fixture(scope="module")
def pile():
    """The fidelity window (30 x 45 mm, lower-left of deposited pile 0)."""
    return deposit_pile(0, window=(30.0, 45.0))


def split_graph(p, film_margin):
    mp = dataclasses.replace(STANDARD, film_margin=film_margin)
    g = build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.cleaning.snap, mp.cleaning.min_face_area, mp.edge_snap_eff,
                       mp.sizes.bridge_gap)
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


def _split_cases():
    from pfcmc.bench.mesh import voronoi_packing
    from _meshes import grid

    return {"grid off the snap grid": (grid(n=2, m=2, s=3.0, gap=0.05, x0=0.0013, y0=-0.0021), None),
            "voronoi 40": (voronoi_packing(40, window=(0.0, 0.0, 20.0, 30.0), seed=0), None),
            "fidelity window, margin 1": (deposit_pile(0, window=(30.0, 45.0)), 1.0)}


@pytest.mark.parametrize("case", list(_split_cases()))
def test_split_differs_from_the_old_rule_only_on_pieces_off_their_outline(case, monkeypatch):
    """Against the previous rule (no owner fallback: such pieces kept their parent's gap), on one
    geometry: the gaps differ only on pieces lying off every stone outline (snap rounding bent their
    edge: a margin cut, or a vertex moved onto the window edge), and there the new gap is the
    piece's own (brute force)."""
    p, margin = _split_cases()[case]
    mp = dataclasses.replace(STANDARD, film_margin=margin)
    g = build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.cleaning.snap, mp.cleaning.min_face_area, mp.edge_snap_eff,
                       mp.sizes.bridge_gap)
    sub = subgraph(g, connected_faces(g, face_segments(g), tol=1e-9 * max(g.size)))
    new = meshgeom.split_segments(sub, mp.sizes.h_mortar)
    monkeypatch.setattr(meshgeom, "_owner_off_outline", lambda *a, **k: None)
    old = meshgeom.split_segments(sub, mp.sizes.h_mortar)
    assert old.segments.tobytes() == new.segments.tobytes() and old.points.tobytes() == new.points.tobytes()
    idx, gap, off = independent_gaps(new)
    diff = np.flatnonzero(old.gap != new.gap)
    assert len(diff) > 0  # the case has such pieces
    pos = np.searchsorted(idx, diff)
    assert np.array_equal(idx[pos], diff)  # only stone-boundary pieces differ ...
    assert np.all(off[pos] > 1e-6)  # ... and only pieces off their outline
    finite = np.isfinite(gap[pos]) & (gap[pos] < 4 * mp.film)  # _gaps looks 4 t far
    assert np.allclose(new.gap[diff][finite], gap[pos][finite], rtol=0, atol=float(off[pos].max()) + 1e-12)
    assert np.all(new.gap[diff][~finite] >= 4 * mp.film - off[pos][~finite] - 1e-12)
