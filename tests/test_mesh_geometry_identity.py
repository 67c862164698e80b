"""The rewritten mesh geometry is bit-identical to the frozen previous implementation.

tests/test_mesh_geometry_v0.py is a verbatim copy of pfcmc/meshgeom.py before the CPU
rewrite. Both run on the same packings and parameters; every output the mesh stage
consumes must be equal bit for bit: points, segments, face loops, phases, particles,
gaps (inf included), on_stone flags, info, the cleaned stones (WKB), the bottom-top
connectivity mask, the signed face-segment references and split_segments' results.
Any difference (even 1 ulp, a permuted face, a rotated loop) fails.

Packings: the degenerate ones the mesh tests use, small synthetic skeletons, the
fidelity window (30 x 45 mm of the deposited pile 0) and, marked slow, the full
100 x 150 mm windows of two deposited piles (tests/data/deposit_pile_*.npz: the
pfcmc.bench.fem.packing_for piles 0 and 1, friction 0.4, drop height 0) and a
400-cell Voronoi skeleton.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import shapely

import test_mesh_geometry_v0 as v0
from pfcmc import meshgeom as v1
from pfcmc.errors import GeometryError, MeshError
from pfcmc.mesh import MeshParams
from pfcmc.packing import DepositionDiagnostics, Packing
from test_mesh import grid, packing, square

DATA = Path(__file__).parent / "data"
DIAG = DepositionDiagnostics(steps=0, simulated_time=0.0, dt=0.0, max_overlap=0.0, residual_speed=0.0, settled=True)


def deposit_pile(seed: int, window=None) -> Packing:
    """Deposited pile ``seed`` saved from results/bench_fidelity/cache (optionally a
    ``window`` = (w, h) sub-window at its lower-left corner, as pfcmc.bench.fem.packing_for)."""
    d = np.load(DATA / f"deposit_pile_{seed}.npz")
    off = d["offsets"]
    polys = tuple(d["xy"][a:b] for a, b in zip(off[:-1], off[1:]))
    win = tuple(float(x) for x in d["window"])
    if window is not None:
        win = (win[0], win[1], win[0] + window[0], win[1] + window[1])
    return Packing(polygons=polys, particle_ids=d["particle_ids"], window=win, film=float(d["film"]),
                   box_width=float(d["box_width"]), diagnostics=DIAG)


# --------------------------------------------------------------------------- comparisons

def _same_array(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, (what, a.dtype, b.dtype, a.shape, b.shape)
    assert a.tobytes() == b.tobytes(), what


def _same_info(a: dict, b: dict):
    assert list(a) == list(b)
    for k in a:
        if isinstance(a[k], np.ndarray):
            _same_array(a[k], b[k], f"info[{k}]")
        else:
            assert type(a[k]) is type(b[k]), k
            assert (a[k] == b[k]) or (a[k] != a[k] and b[k] != b[k]), (k, a[k], b[k])  # NaN == NaN


def assert_graphs_identical(a, b):
    _same_array(a.points, b.points, "points")
    _same_array(a.segments, b.segments, "segments")
    assert len(a.loops) == len(b.loops)
    for f, (ra, rb) in enumerate(zip(a.loops, b.loops)):
        assert len(ra) == len(rb), f
        for r, s in zip(ra, rb):
            _same_array(r, s, f"loop of face {f}")
    for name in ("phase", "particle", "gap", "on_stone", "stone_ids"):
        _same_array(getattr(a, name), getattr(b, name), name)
    assert a.size == b.size and a.origin == b.origin
    assert [type(x) for x in a.size + a.origin] == [type(x) for x in b.size + b.origin]
    _same_info(a.info, b.info)
    assert (a.stones is None) == (b.stones is None)
    if a.stones is not None:
        assert shapely.to_wkb(a.stones).tolist() == shapely.to_wkb(b.stones).tolist()


def _geometry(mod, p, mp):
    return mod.build_geometry(p, mp.film, mp.closing_eff, mp.film_margin, mp.snap, mp.min_face_area,
                              mp.edge_snap_eff, mp.bridge_gap)


def _run(mod, p, mp):
    """Everything the mesh stage takes from the geometry module, as pfcmc.mesh.mesh calls it."""
    try:
        g = _geometry(mod, p, mp)
    except (GeometryError, MeshError) as e:
        return ("raised", type(e).__name__, str(e))
    out = {"graph": g, "areas": g.face_areas(), "refs": mod.face_segments(g)}
    try:
        keep = mod.connected_faces(g, out["refs"], tol=1e-9 * max(g.size))
    except MeshError as e:
        out["keep"] = ("raised", str(e))
        return out
    out["keep"] = keep
    sub = mod.subgraph(g, keep)
    out["sub"] = sub
    # one length, a second one, and one length per segment (as split_for_sizes' second pass)
    rng = np.random.default_rng(len(sub.segments))
    per_seg = rng.uniform(mp.h_bridge, mp.h_mortar, len(sub.segments))
    out["split"] = [mod.split_segments(sub, h) for h in (mp.h_mortar, mp.h_bridge, per_seg, 1e3)]
    return out


def assert_identical(p, mp):
    old, new = _run(v0, p, mp), _run(v1, p, mp)
    if isinstance(old, tuple):
        assert new == old
        return
    assert not isinstance(new, tuple), new
    assert_graphs_identical(old["graph"], new["graph"])
    _same_array(old["areas"], new["areas"], "face areas")
    assert old["refs"] == new["refs"]
    if isinstance(old["keep"], tuple):
        assert new["keep"] == old["keep"]
        return
    _same_array(old["keep"], new["keep"], "connected faces")
    assert_graphs_identical(old["sub"], new["sub"])
    for a, b in zip(old["split"], new["split"]):
        assert_graphs_identical(a, b)


# --------------------------------------------------------------------------- packings

def _rotated_grid():
    from test_mesh_geometry import rotated_grid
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
    "no closing, no edge snap, midpoint gap": MeshParams(closing=0.0, edge_snap=0.0, bridge_gap="midpoint"),
}


@pytest.mark.parametrize("params", list(PARAMS))
@pytest.mark.parametrize("name", list(SMALL))
def test_small_packings_identical(name, params):
    assert_identical(SMALL[name](), PARAMS[params])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_skeletons_identical(seed):
    from pfcmc.bench.mesh import voronoi_packing

    p = voronoi_packing(40, window=(0.0, 0.0, 20.0, 30.0), seed=seed)
    assert_identical(p, PARAMS["default"] if seed != 1 else MeshParams(film_margin=0.5))


def test_fidelity_window_identical():
    assert_identical(deposit_pile(0, window=(30.0, 45.0)), MeshParams())


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("margin", [None, 0.5])
def test_full_window_identical(seed, margin):
    assert_identical(deposit_pile(seed), dataclasses.replace(MeshParams(), film_margin=margin))


@pytest.mark.slow
def test_full_voronoi_window_identical():
    from pfcmc.bench.mesh import voronoi_packing

    assert_identical(voronoi_packing(400, seed=1), MeshParams())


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
