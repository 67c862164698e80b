"""Contact zones of touching stones: the mortar layer of thickness g between stones closer than g.

Constructed cases (two squares face to face at gaps 0, 1e-4, 1e-3 mm and overlapping by the engine's
slop; a corner on a face; a narrow wedge between two faces; three stones meeting near one point):
the layer function against exact geometry, then the mesh stage at its default quality gate.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from pfcmc.microstructure import coating
from pfcmc.errors import ConfigError, MeshError
from pfcmc.meshing.mesher import PHASE_AGGREGATE, MeshParams, mesh
from pfcmc.deposition.packing import DepositionDiagnostics, Packing

G = 0.034  # mm, layer thickness of the tests
R = G / math.cos(math.pi / 16)  # the layer's offset radius: g at the chords of its rounded corners
SLOP = 1.2e-3  # mm, the bare-stone engine's collision slop on Table 1 sets (a tenth of 1 % of 1.18 mm)
DIAG = DepositionDiagnostics(steps=0, simulated_time=0.0, dt=0.0, max_overlap=0.0, residual_speed=0.0, settled=True)
FAST = dict(h_bridge=0.06, h_mortar=0.3, h_stone=2.0, grading=1.0)  # MeshParams sizes of the fast test meshes


def bare(polys, window):
    return Packing(polygons=tuple(np.asarray(p, float) for p in polys), particle_ids=np.arange(len(polys)),
                   window=window, film=0.0, box_width=window[2] - window[0], diagnostics=DIAG)


def square(x0, y0, s):
    return [[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]]


def rotated(poly, angle_deg, about):
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    p = np.asarray(poly, float) - about
    return np.c_[c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]] + about


def face_to_face(d):
    """Two 2 mm squares, the upper shifted 0.7 mm right, its bottom face d above the lower's top face."""
    return [square(0.0, 0.0, 2.0), square(0.7, 2.0 + d, 2.0)], (-0.5, 0.0, 3.2, 4.0 + d)


def corner_on_face():
    """A pointed stone (flat base, apex up) whose apex touches the flat bottom face of a square."""
    return [[[0, 0], [2, 0], [2, 1], [1, 2], [0, 1]], square(-0.5, 2.0, 3.0)], (-0.5, 0.0, 2.5, 5.0)


def narrow_wedge(angle_deg=0.2):
    """A square under another tilted by 0.2 degree, sunk by the slop at one end: their faces cross and
    open a wedge of that angle (7 um wide at the far end), as faces resting on faces do in a bare pile."""
    top = rotated(square(0.0, 2.0 - SLOP, 2.0), angle_deg, np.array([0.0, 2.0 - SLOP]))
    return [square(0.0, 0.0, 2.0), top], (-0.5, 0.0, 2.5, 3.9)


def three_near_a_point():
    """Two squares side by side (touching along x = 2) and a triangle whose tip is 1e-4 mm above their common corner."""
    tri = [[2.0, 2.0 + 1e-4], [3.2, 3.5], [0.8, 3.5]]
    return [square(0.0, 0.0, 2.0), square(2.0, 0.0, 2.0), tri], (0.0, 0.0, 4.0, 3.5)


CASES = {
    "face gap 0": face_to_face(0.0),
    "face gap 1e-4": face_to_face(1e-4),
    "face gap 1e-3": face_to_face(1e-3),
    "face overlap slop": face_to_face(-SLOP),
    "corner on face": corner_on_face(),
    "narrow wedge": narrow_wedge(),
    "three near a point": three_near_a_point(),
}


def _pairwise_min_distance(polys):
    d = np.inf
    for a in range(len(polys)):
        for b in range(a + 1, len(polys)):
            d = min(d, shapely.distance(polys[a], polys[b]))
    return d


# ---------------------------------------------------------------- the layer function, exact geometry
@pytest.mark.parametrize("d", [0.0, 1e-4, 1e-3, -SLOP])
def test_face_to_face_layer_is_exact(d):
    polys, _ = face_to_face(d)
    st = [shapely.Polygon(p) for p in polys]
    out, rep = coating.contact_layer(st, G)
    assert out[0].equals(st[0])  # the lower-index stone keeps its shape
    assert out[1].within(st[1].buffer(1e-12))
    # the overlap face-to-face is 1.3 mm long: the upper stone loses a strip of height g - d over it, plus
    # the quarter disc of radius g (polygonal, 4 segments per quarter) beyond the lower stone's corner
    # where the upper stone overhangs
    strip = 1.3 * (R - d)
    assert rep.area_removed >= strip
    # (overlapping, the upper stone also reaches |d| down beside the lower one's side: R |d| more)
    assert rep.area_removed <= strip + math.pi * R ** 2 / 4 + R * max(-d, 0.0) + 1e-12
    assert shapely.distance(out[0], out[1]) == pytest.approx(G, rel=1e-9)  # at the chords round the corner
    assert rep.n_pairs == 1 and rep.n_trimmed == 1 and rep.n_removed == 0
    assert R - d - 1e-9 <= rep.max_shift <= R - d + 1e-9


@pytest.mark.parametrize("name", list(CASES))
def test_layer_separates_every_pair_by_g_and_moves_outlines_at_most_g(name):
    polys, _ = CASES[name]
    st = [shapely.Polygon(p) for p in polys]
    out, rep = coating.contact_layer(st, G)
    assert _pairwise_min_distance(list(out)) >= G * (1 - 1e-9)
    for a, b in zip(st, out):
        assert b.within(a.buffer(1e-12))
        # no outline point moves inwards by more than g plus the depth it overlapped its neighbour
        assert shapely.hausdorff_distance(a.boundary, b.boundary, densify=0.05) <= R + SLOP + 1e-9
    assert rep.n_pairs >= 1 and rep.max_shift <= R + SLOP + 1e-9


def test_layer_leaves_stones_already_apart_alone():
    st = [shapely.Polygon(square(0, 0, 2)), shapely.Polygon(square(0, 2.0 + 1.01 * G, 2))]
    out, rep = coating.contact_layer(st, G)
    assert all(a.equals(b) for a, b in zip(st, out))
    assert rep.n_pairs == 0 and rep.area_removed == 0.0


def test_three_stones_each_pair_separated():
    polys, _ = three_near_a_point()
    out, rep = coating.contact_layer([shapely.Polygon(p) for p in polys], G)
    assert rep.n_pairs == 3  # the two squares and each square with the triangle
    assert rep.n_trimmed == 2  # the second square (by the first) and the triangle (by both)
    for a in range(3):
        for b in range(a + 1, 3):
            assert shapely.distance(out[a], out[b]) >= G * (1 - 1e-9)


@pytest.mark.parametrize("bad", [-0.01, 1.5, float("nan"), "thin"])
def test_layer_thickness_validated(bad):
    with pytest.raises(ConfigError, match="contact_gap"):
        coating.contact_layer([shapely.Polygon(square(0, 0, 1))], bad)
    with pytest.raises(ConfigError, match="contact_gap"):
        MeshParams(contact_gap=bad)


def test_mesh_layer_bounds():
    with pytest.raises(ConfigError, match="contact_gap"):
        MeshParams(contact_gap=0.01, cleaning={"snap": 4e-3})  # below 4 snap: the grid would close the layer
    with pytest.raises(ConfigError, match="contact_gap"):
        MeshParams(contact_gap=0.12)  # not below 2 t: no longer a contact inside a film bridge


# ---------------------------------------------------------------- the mesh stage on the same cases
@pytest.mark.parametrize("name", list(CASES))
def test_contact_cases_mesh_at_the_quality_gate(name):
    polys, window = CASES[name]
    params = MeshParams(contact_gap=G, sizes=FAST)
    m = mesh(bare(polys, window), params)  # raises MeshError below the 0.1 degree gate
    assert m.min_angle() >= 5.0  # the layer's own elements are fine: the worst angle is the coarse sizing's
    assert m.info["contact_n_pairs"] >= 1
    # the meshed stones are g apart (less twice the snap grid), and each lies within g of its own outline
    stones = {}
    for k in np.unique(m.particle[m.phase == PHASE_AGGREGATE]):
        tri = m.points[m.triangles[m.particle == k]]
        stones[k] = shapely.union_all(shapely.polygons(tri))
    keys = sorted(stones)
    for a in range(len(keys)):
        for b in range(a + 1, len(keys)):
            assert shapely.distance(stones[keys[a]], stones[keys[b]]) >= G - 2 * params.cleaning.snap
    win = shapely.box(*window)
    for k in keys:
        orig = shapely.Polygon(polys[k]).intersection(win)
        assert stones[k].difference(orig.buffer(params.cleaning.snap)).area < 1e-9  # nothing added beyond the grid
        assert orig.difference(stones[k]).area <= orig.length * (R + SLOP + params.cleaning.snap)


def test_without_the_layer_the_wedge_sets_the_mesh_quality():
    """What the layer is for: faces resting on faces cross at a small angle and leave a mortar wedge that
    sharp, which the mesh cannot fill with better elements (0.2 degree here, down to 0.04 degree in piles)."""
    polys, window = CASES["narrow wedge"]
    m = mesh(bare(polys, window), MeshParams(contact_gap=0.0, sizes=FAST, mesher={"min_angle": 0.0}))
    assert m.min_angle() < 0.5
    with pytest.raises(MeshError, match="smallest angle"):
        mesh(bare(polys, window), MeshParams(contact_gap=0.0, sizes=FAST, mesher={"min_angle": 1.0}))


def test_without_the_layer_the_snap_grid_bonds_touching_faces():
    """Faces closer than the snap grid merge into one shared segment: a stone-stone bond that no parameter
    chose. The layer replaces it by mortar of thickness g."""
    polys, window = CASES["face gap 1e-3"]
    shared = []
    for g in (0.0, G):
        m = mesh(bare(polys, window), MeshParams(contact_gap=g, sizes=FAST))
        edges = np.sort(np.concatenate([m.triangles[:, [0, 1]], m.triangles[:, [1, 2]], m.triangles[:, [2, 0]]]), axis=1)
        owner = np.tile(m.particle, 3)
        key = edges[:, 0] * m.n_nodes + edges[:, 1]
        by_stone = [set(key[owner == k]) for k in (0, 1)]
        shared.append(len(by_stone[0] & by_stone[1]))
    assert shared[0] > 0 and shared[1] == 0


def test_default_layer_is_one_binder_film_of_the_reference_mixture():
    """The default layer is the surface-area method's binder film of the FDOT gradation at OBC 6.5 %, not a
    number of its own (to the micron the constant is written to)."""
    from pfcmc.microstructure.coating import DEFAULT_CONTACT_GAP_MM, BinderFilmParams, film_thickness_from_binder

    film = film_thickness_from_binder(None, BinderFilmParams(binder_content=6.5, basis="binder"))
    assert DEFAULT_CONTACT_GAP_MM == pytest.approx(film, abs=5e-4)
    assert MeshParams().contact_gap == DEFAULT_CONTACT_GAP_MM


@pytest.mark.slow
def test_full_bare_stone_window_meshes_at_the_gate_and_solves():
    """A full 100 x 150 mm window of bare stones (Phi 0.35, DH 0, the default procedure) meshes at the
    standard preset without lowering the quality gate, moves no outline by more than the layer plus the
    deposition's overlap tolerance, and gives a finite |E*| below the stones' modulus."""
    from pfcmc.aggregates.generator import GeneratorParams
    from pfcmc.deposition.engine import DepositParams, make_packing
    from pfcmc.fem.modulus import solve
    from pfcmc.fem.presets import preset

    dep = DepositParams(friction=0.35)
    pk = make_packing(GeneratorParams(), dep, 0)
    mp, fp = preset("standard")
    m = mesh(pk, mp)
    assert m.min_angle() >= mp.mesher.min_angle
    assert m.info["contact_n_pairs"] > 100  # a bare pile: stones touch everywhere
    assert m.info["contact_max_shift"] <= R + dep.tolerance(pk.diagnostics.min_width) + 1e-9
    r = solve(m, [10.0], fp)
    assert np.isfinite(r.E_abs[0]) and 100.0 < r.E_abs[0] < 10_000.0
