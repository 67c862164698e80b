"""The mesh geometry matches the frozen previous implementation up to snap rounding.

tests/reference/mesh_geometry_v0.py is a verbatim copy of pfcmc/meshing/graph.py at 4872a7d, kept as the
reference implementation. The current module does the morphological closing one bridge zone at a
time (pfcmc.meshing.graph._closing_added): in exact arithmetic the same region, in floating point GEOS
orders its overlays differently, so snap rounding may put a few vertices on a neighbouring grid node
and polygonize may start loops elsewhere or order faces differently. Bit identity is therefore no
longer the test; the comparison (pfcmc.bench.meshgeom.graph_diff / tolerance_failures) is:

- the same cleaned stones (bit for bit) and the same face labels;
- the linework (segments either graph lacks, sampled every snap / 4) within 3 sqrt(2) snap of the
  other's (three snap roundings, each within half a pixel diagonal);
- the differing area (mortar and each stone) no more than strips that wide along those segments,
  and the mortar's below 2e-3 of its area;
- equal gap and on_stone on every segment both graphs have;

for the geometry, the faces kept by the bottom-top connectivity, and split_segments at four lengths.
The reasons for each bound are in tolerance_failures' docstring and repeated at BOUNDS below.
The fidelity window (30 x 45 mm of pile 0) is still equal point for point, segment for segment and
face for face in the same order (only loop starts may differ), and is checked that strictly.

Packings: the degenerate ones the mesh tests use, small synthetic skeletons, the fidelity window and,
marked slow, the full 100 x 150 mm windows of two deposited piles (tests/data/deposit_pile_*.npz:
the pfcmc.bench.fem.packing_for piles 0 and 1, friction 0.4, drop height 0) and a 400-cell Voronoi
skeleton. test_local_closing_equals_the_global_closing checks the closing step itself against the
global closing of the whole coated region.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from reference import mesh_geometry_v0 as v0
from pfcmc.microstructure import coating
from pfcmc.meshing import graph as v1
from pfcmc.bench import meshgeom as cmp
from pfcmc.errors import GeometryError, MeshError
from pfcmc.meshing.mesher import MeshParams
from pfcmc.deposition.packing import DepositionDiagnostics
from _meshes import grid, packing, square
from _meshes import deposit_pile

DIAG = DepositionDiagnostics(steps=0, simulated_time=0.0, dt=0.0, max_overlap=0.0, residual_speed=0.0, settled=True)

# BOUNDS (pfcmc.bench.meshgeom.tolerance_failures applies them; its docstring has the numbers):
# - linework within HAUSDORFF_SNAPS = 3 sqrt(2) grid steps: the noise is GEOS's overlay order (~1e-15 mm)
#   and matters only where it straddles a snap-rounding decision; the geometry is rounded three times and
#   each rounding keeps points within half a pixel diagonal, so two graphs of equal input are at most
#   2 x 3 x sqrt(2) / 2 snap apart (measured: at most 2.24 snap, film_margin 0.2; 1.0 snap without).
#   A missing or extra meniscus (closing radius t / 2 = 0.03 mm) in a cusp of opening theta moves the
#   boundary by 0.03 (1 / sin(theta / 2) - 1) mm, above 0.017 mm for theta < 79 degrees, and near-touching
#   films meet at cusps of a few degrees (test_bounds_see_a_missing_meniscus).
# - differing area <= that distance x length of the unshared segments: differences must be strips that
#   thin; a face dropped, kept or relabelled on shared linework has zero unshared length.
# - stone faces differ by <= 2 snap^2 per point not in both graphs: the stones are identical, so a stone face
#   can only change where the final snap rounding bends its edge to a hot pixel that moved (a pixel diagonal
#   squared each). This caught the stones' union taken with disjoint_subset_union_all, whose precondition
#   sub-grid overlaps left by cleaning break (0.35 mm^2 of stone faces off, 400-cell Voronoi, film_margin 0.5).
# - mortar difference <= MORTAR_REL = 2e-3 of the mortar area: |E*| follows the mortar area at most about
#   one to one, so the noise takes at most a tenth of the 2 % budget (measured: <= 1.03e-3, 20 x 30 mm
#   skeleton with film_margin 0.5; <= 2.1e-4 without; 7e-7 on deposited full windows).
# - stones, labels, gaps on shared segments exact: stone cleaning comes before the step that changed, and
#   gap / on_stone are functions of a segment's coordinates and the stones.
assert cmp.HAUSDORFF_SNAPS == 3.0 * np.sqrt(2.0) and cmp.MORTAR_REL == 2e-3  # the values argued above


# --------------------------------------------------------------------------- comparisons

def _same_array(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, (what, a.dtype, b.dtype, a.shape, b.shape)
    assert a.tobytes() == b.tobytes(), what


def _geometry(mod, p, mp):
    return mod.build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.cleaning.snap, mp.cleaning.min_face_area,
                              mp.edge_snap_eff, mp.sizes.bridge_gap)


def _run(mod, p, mp):
    """Everything the mesh stage takes from the geometry module, as pfcmc.meshing.mesher.mesh calls it."""
    try:
        g = _geometry(mod, p, mp)
    except (GeometryError, MeshError) as e:
        return ("raised", type(e).__name__, str(e))
    out = {"graph": g, "refs": mod.face_segments(g)}
    try:
        keep = mod.connected_faces(g, out["refs"], tol=1e-9 * max(g.size))
    except MeshError as e:
        out["keep"] = ("raised", str(e))
        return out
    out["keep"] = keep
    sub = mod.subgraph(g, keep)
    out["sub"] = sub
    # one length, a second one, and one length per segment (as split_for_sizes' second pass), a smooth
    # function of the segment's midpoint so that segments both graphs share get the same length
    mid = 0.5 * (sub.points[sub.segments[:, 0]] + sub.points[sub.segments[:, 1]])
    per_seg = mp.sizes.h_bridge + (mp.sizes.h_mortar - mp.sizes.h_bridge) * (0.5 + 0.5 * np.sin(0.7 * mid[:, 0] + 1.3 * mid[:, 1]))
    out["split"] = [mod.split_segments(sub, h) for h in (mp.sizes.h_mortar, mp.sizes.h_bridge, per_seg, 1e3)]
    return out


def assert_graphs_close(a, b, exact=False):
    """``b`` is ``a`` up to snap rounding (module doc); with ``exact``: the same points, segments, gaps,
    on_stone flags and faces in the same order, bit for bit (loops may start at another vertex)."""
    d = cmp.graph_diff(a, b)
    assert cmp.tolerance_failures(d, float(a.info["snap_mm"])) == [], d
    assert a.size == b.size and a.origin == b.origin
    if exact:
        for name in ("points", "segments", "gap", "on_stone", "phase", "particle"):
            _same_array(getattr(a, name), getattr(b, name), name)
        assert d["same_order"], "faces differ or are in another order"
    return d


def assert_close(p, mp, exact=False):
    old, new = _run(v0, p, mp), _run(v1, p, mp)
    if isinstance(old, tuple):
        assert new == old
        return
    assert not isinstance(new, tuple), new
    assert_graphs_close(old["graph"], new["graph"], exact)
    if isinstance(old["keep"], tuple):
        assert new["keep"] == old["keep"]
        return
    assert not isinstance(new["keep"], tuple), new["keep"]
    if exact:
        _same_array(old["keep"], new["keep"], "connected faces")
    assert_graphs_close(old["sub"], new["sub"], exact)
    for a, b in zip(old["split"], new["split"]):
        assert_graphs_close(a, b, exact)


# --------------------------------------------------------------------------- packings

def _rotated_grid():
    from _meshes import rotated_grid
    return rotated_grid()


SMALL = {
    "grid": lambda: grid(),
    "grid off the snap grid": lambda: grid(n=2, m=2, s=3.0, gap=0.05, x0=0.0013, y0=-0.0021),
    "floating island": lambda: packing([square(0, 0, 4), square(0, 4.05, 4), square(6, 3, 1.5)],
                                       (0.0, 0.0, 8.0, 8.05)),
    "nothing links": lambda: packing([square(0, 0, 2), square(0, 3, 2)], (0.0, 0.0, 2.0, 5.0)),
    "cusps": lambda: packing([square(0, 0, 3), square(3.1, 0, 3), square(6.25, 0, 3)], (0.0, 0.0, 9.25, 3.0)),
    "overlap": lambda: packing([square(0, 0, 2), square(1.9, 0, 2)], (0.0, 0.0, 3.9, 2.0)),
    "nested overlap": lambda: packing([square(0, 0, 2), square(0.5, 0.5, 1), square(1.9, 0, 2)],
                                      (0.0, 0.0, 3.9, 2.0)),
    "grazing wall": lambda: packing([[[0.5, -0.5], [6.0, -0.5], [6.0 - 0.004, 3.0], [0.5, 3.0]],
                                     [[0.5, 3.05], [5.5, 3.05], [5.5, 6.55], [0.5, 6.55]]], (0.0, 0.0, 6.0, 6.05)),
    "needle": lambda: packing([[[-0.5, -0.5], [6.5, -0.5], [6.5, 1.0], [-0.5, 1.0]],
                               [[-0.5, 1.05], [0.8, 1.05], [0.8, 6.55], [-0.5, 6.55]],
                               [[1.0, 1.03], [5.5, 1.03 - 0.00314], [5.5, 1.03 + 0.00314]]], (0.0, 0.0, 6.0, 6.05)),
    "vertex to face": lambda: packing([[[-0.5, -0.5], [6.5, -0.5], [6.5, 2.0], [-0.5, 2.0]],
                                       [[3.0, 2.05], [5.0, 4.0], [1.0, 4.0]],
                                       [[-0.5, 4.05], [6.5, 4.05], [6.5, 6.5], [-0.5, 6.5]]], (0.0, 0.0, 6.0, 6.0)),
    "no stone": lambda: packing([square(10, 10, 1)], (0.0, 0.0, 2.0, 2.0)),
    "rotated grid": _rotated_grid,
}

PARAMS = {
    "default": MeshParams(),
    "film_margin 0.2": MeshParams(film_margin=0.2),
    "no closing, no edge snap, midpoint gap": MeshParams(closing=0.0, cleaning={"edge_snap": 0.0}, sizes={"bridge_gap": "midpoint"}),
}


@pytest.mark.parametrize("params", list(PARAMS))
@pytest.mark.parametrize("name", list(SMALL))
def test_small_packings_match(name, params):
    assert_close(SMALL[name](), PARAMS[params])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_skeletons_match(seed):
    from pfcmc.bench.mesh import voronoi_packing

    p = voronoi_packing(40, window=(0.0, 0.0, 20.0, 30.0), seed=seed)
    assert_close(p, PARAMS["default"] if seed != 1 else MeshParams(film_margin=0.5))


def test_fidelity_window_equal_point_for_point():
    assert_close(deposit_pile(0, window=(30.0, 45.0)), MeshParams(), exact=True)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("margin", [None, 0.5])
def test_full_window_matches(seed, margin):
    assert_close(deposit_pile(seed), dataclasses.replace(MeshParams(), film_margin=margin))


@pytest.mark.slow
@pytest.mark.parametrize("seed, margin", [(1, None), (0, 0.5)])
def test_full_voronoi_window_matches(seed, margin):
    from pfcmc.bench.mesh import voronoi_packing

    assert_close(voronoi_packing(400, seed=seed), MeshParams(film_margin=margin))


def test_bounds_see_a_missing_meniscus():
    """The comparison fails where the closing is off: without it (every meniscus missing), or with a
    radius 20 % short (every meniscus thinner); 9 Voronoi cells keep the number of bridges small."""
    from pfcmc.bench.mesh import voronoi_packing

    p = voronoi_packing(9, window=(0.0, 0.0, 6.0, 9.0), gap=(0.09, 0.132), seed=3)
    mp = MeshParams()
    ref = _geometry(v1, p, mp)
    assert len(v1.bridge_pairs(ref.stones, ref.stone_ids, mp.film, mp.cleaning.snap)) >= 5
    for closing in (0.0, 0.8 * mp.closing_eff):
        d = cmp.graph_diff(ref, _geometry(v1, p, dataclasses.replace(mp, closing=closing)))
        assert cmp.tolerance_failures(d, mp.cleaning.snap), (closing, d)


# --------------------------------------------------------------------------- the closing step itself

def _tight_skeleton(seed, gap):
    from pfcmc.bench.mesh import voronoi_packing

    return voronoi_packing(40, window=(0.0, 0.0, 20.0, 30.0), gap=gap, tilt_deg=6.0, seed=seed)


def _cleaned(p, snap):
    ids, polys = p.window_polygons()
    x0, y0 = p.window[:2]
    polys = shapely.transform(np.asarray(polys, dtype=object), lambda c: c - np.array([x0, y0]))
    return v1.clean_stones(ids, polys, snap, 1e-6)


CLOSING_CASES = {
    # gaps U(1.5 t, 2.2 t) and U(1.8 t, 2.1 t): most neighbours within 2 t, many a hair below or above,
    # tilted so that the gap varies along a face (partial bridges, near-touching films)
    **{f"skeleton {s}, gaps {g}": (lambda s=s, g=g: _tight_skeleton(s, g)) for s in (0, 2)
       for g in ((0.09, 0.132), (0.108, 0.126))},
    # deposited stones rest at contact radius t: gaps a hair below 2 t everywhere
    "fidelity window": lambda: deposit_pile(0, window=(30.0, 45.0)),
}


@pytest.mark.parametrize("case", list(CLOSING_CASES))
def test_local_closing_equals_the_global_closing(case):
    """_closing_added (zone by zone) against the closing of the whole coated region, restricted to the
    bridge region of the frozen code (v0.bridges: union of the zones, stones removed).

    - inside that region both are the same set up to float noise (bound 1e-9 of the added area: exact
      arithmetic gives equality; a missing meniscus is ~1e-3 of it, the smallest ones ~1e-7);
    - outside it, the local result may only reach less than snap / 4 = 1 um past its boundary: v0's
      union_all of the zones falls back to a snapped overlay (its area is quantised at ~1e-4 relative),
      so its boundary sits up to about a micrometre inside the exact union of lenses the local code uses;
      material added outside the zones (a contact invented between films whose stones are farther apart)
      would reach the full closing radius;
    - the frozen code's own closing (closing of the coated region near the bridges only) agrees too.
    A closing radius 20 % short breaks the first bound (the negative control at the end).
    """
    mp = MeshParams()
    t, c, snap, q = mp.film, mp.closing_eff, mp.cleaning.snap, coating.QUAD_SEGS
    ids, st = _cleaned(CLOSING_CASES[case](), snap)
    coated = coating.coated_union(list(st), t, None)
    br = v0.bridges(st, ids, t, snap)
    assert len(v1.bridge_pairs(st, ids, t, snap)) >= 20

    def glob(r):
        return v1._polygonal(coated.buffer(r, quad_segs=q).buffer(-r, quad_segs=q).difference(coated)
                             .intersection(br))

    full = glob(c)
    local = v1._polygonal(v1._closing_added(st, ids, t, c, snap))
    near = br.buffer(2.0 * c, quad_segs=q)  # the frozen code's closing (v0.coated_region)
    frozen = v1._polygonal(coated.intersection(near).buffer(c, quad_segs=q).buffer(-c, quad_segs=q)
                           .difference(coated).intersection(br))
    added = full.area
    assert added > 0
    assert shapely.symmetric_difference(local.intersection(br), full).area <= 1e-9 * added
    assert local.difference(br.buffer(0.25 * snap, quad_segs=q)).area <= 1e-9 * added
    assert local.difference(br).area <= 1e-4 * added
    assert shapely.symmetric_difference(frozen, full).area <= 1e-9 * added
    # negative control: a smaller radius adds visibly less
    assert shapely.symmetric_difference(glob(0.8 * c), full).area > 1e3 * 1e-9 * added


def test_unique_helpers_match_numpy():
    """The sort helpers behind the points and segments give np.unique's rows, order and inverse."""
    rng = np.random.default_rng(5)
    a = np.round(rng.uniform(-1, 1, (2000, 2)), 2)  # many duplicates, ties in x
    for arr in (a, np.vstack([a, [[0.0, -0.0], [-0.0, 0.0], [0.0, 0.0]]]), a[:0]):
        u, inv = v1._unique_rows(arr)
        u0, inv0 = np.unique(arr, axis=0, return_inverse=True)
        _same_array(u, u0, "rows")
        assert np.array_equal(inv, inv0.ravel())
    s = rng.integers(0, 50, (3000, 2))
    _same_array(v1._unique_pairs(s, 50), np.unique(s, axis=0).astype(np.int64), "pairs")
