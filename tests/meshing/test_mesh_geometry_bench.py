"""The mesh-geometry benchmark (pfcmc.bench.meshgeom): rows, CPU columns, the identity and tolerance checks."""
from __future__ import annotations

from pathlib import Path

import dataclasses

import numpy as np
import pytest
import shapely

from pfcmc.bench import meshgeom as bench
from pfcmc.bench.mesh import voronoi_packing
from pfcmc.errors import ConfigError
from pfcmc.meshing.mesher import MeshParams

V0 = str(Path(__file__).parents[1] / "reference" / "mesh_geometry_v0.py")
SMALL = {"sources": ["voronoi"], "stones": 25, "voronoi_window": [0.0, 0.0, 15.0, 22.0], "seeds": [0, 1]}


def test_run_against_the_frozen_module_reports_within_tolerance():
    df = bench.run({**SMALL, "reference": V0, "cases": [{"label": "default"}, {"label": "fm", "film_margin": 0.3}]})
    assert len(df) == 4 and df["within_tolerance"].all()
    assert (df["hausdorff_mm"] >= 0).all() and (df["mortar_symdiff_rel"] >= 0).all() and (df["gap_mismatch"] == 0).all()
    # bit-identical rows are within tolerance with every measure zero
    same = df[df["identical"]]
    assert (same[["hausdorff_mm", "mortar_symdiff_rel", "stone_symdiff_mm2", "max_vertex_disp_mm"]] == 0).all().all()
    for k in bench.STAGES:
        assert (df[f"cpu_{k}_s"] >= 0).all() and (df[f"ref_cpu_{k}_s"] >= 0).all()
    assert (df["cpu_s"] - df[[f"cpu_{k}_s" for k in bench.STAGES]].sum(axis=1)).abs().max() < 1e-9
    assert (df["split_segments"] >= df["segments"]).all()


def test_identity_check_sees_a_different_geometry():
    mp = MeshParams()
    p0 = voronoi_packing(25, window=(0.0, 0.0, 15.0, 22.0), seed=0)
    p1 = voronoi_packing(25, window=(0.0, 0.0, 15.0, 22.0), seed=1)
    mod = bench._load_module(V0)
    a, _ = bench.pipeline(mod, p0, mp)
    b, _ = bench.pipeline(mod, p0, mp)
    c, _ = bench.pipeline(mod, p1, mp)
    assert bench.identical(a, b)
    assert not bench.identical(a, c)
    # one point moved by one ulp is a difference
    g = b["graph"]
    g.points[0, 0] = np.nextafter(g.points[0, 0], np.inf)
    assert not bench.identical(a, b)


def test_bad_config():
    with pytest.raises(ConfigError):
        bench.run({**SMALL, "sources": ["nowhere"]})
    with pytest.raises(ConfigError):
        bench.run({**SMALL, "reference": "no/such/module.py"})


def _graph():
    mod = bench._load_module(V0)
    out, _ = bench.pipeline(mod, voronoi_packing(25, window=(0.0, 0.0, 15.0, 22.0), seed=0), MeshParams())
    return out["graph"]


def test_graph_diff_of_a_graph_with_itself_is_zero():
    g = _graph()
    d = bench.graph_diff(g, g)
    assert d["hausdorff_mm"] == 0 and d["mortar_symdiff_mm2"] == 0 and d["stone_symdiff_mm2"] == 0
    assert d["unshared_length_mm"] == 0 and d["gap_mismatch"] == 0 and d["same_order"] and d["points_equal"]
    assert d["mortar_area_mm2"] > 0 and bench.tolerance_failures(d, 0.004) == []


def test_tolerance_sees_a_moved_vertex():
    """A stone vertex moved by 0.1 mm (25 snap): the linework is ~0.1 mm off there (checked against GEOS's
    densified Hausdorff distance of the two outlines within 1 mm of the vertex, where all that moved is)."""
    g = _graph()
    k = int(g.segments[np.flatnonzero(g.on_stone)[0], 0])
    pts = g.points.copy()
    pts[k] += [0.0707, 0.0707]
    h = dataclasses.replace(g, points=pts)
    d = bench.graph_diff(g, h)
    old, new = (shapely.multilinestrings(list(p[g.segments])) for p in (g.points, pts))
    disc = shapely.Point(g.points[k]).buffer(1.0)
    expect = shapely.hausdorff_distance(old.intersection(disc), new.intersection(disc), densify=1e-3)
    assert expect > 0.05
    assert d["hausdorff_mm"] == pytest.approx(expect, abs=0.25 * 0.004)  # sampled every snap / 4
    assert d["points_only_ref"] == d["points_only_new"] == 1
    assert any("linework" in f for f in bench.tolerance_failures(d, 0.004))


def test_tolerance_sees_a_dropped_face_on_shared_linework():
    """A mortar face dropped (as if it were air): every segment is still there, the mortar loses the
    face's area, and the strip bound fails."""
    g = _graph()
    areas = g.face_areas()
    f = int(np.flatnonzero(g.phase == 1)[np.argmax(areas[g.phase == 1])])
    keep = np.ones(g.n_faces, bool)
    keep[f] = False
    d = bench.graph_diff(g, bench._load_module(V0).subgraph(g, keep))
    assert d["unshared_length_mm"] == 0 and d["hausdorff_mm"] == 0
    assert d["mortar_symdiff_mm2"] == pytest.approx(areas[f], rel=1e-9)
    assert any("strips" in x for x in bench.tolerance_failures(d, 0.004))


def test_tolerance_sees_a_changed_gap():
    g = _graph()
    gap = g.gap.copy()
    gap[np.flatnonzero(np.isfinite(gap))[0]] *= 1.5
    d = bench.graph_diff(g, dataclasses.replace(g, gap=gap))
    assert d["gap_mismatch"] == 1 and bench.tolerance_failures(d, 0.004)


def test_mesh_benchmark_rows_carry_the_sizes_the_case_meshed_with():
    """The mesh benchmark's size columns are read from the resolved parameter groups (a case's sizes, the
    defaults for the rest), and its element count is the mesh's."""
    from pfcmc.bench import mesh as bench_mesh
    from pfcmc.meshing.mesher import MeshParams

    case = {"label": "c", "h_bridge": 0.24, "h_mortar": 0.7, "h_min": 0.24, "short_angle": 0.5, "min_angle": 0.0}
    df = bench_mesh.run({"sources": ["voronoi"], "stones": 12, "samples": 1, "cases": [case]})
    row = df.iloc[0]
    d = MeshParams()
    assert (row.h_bridge, row.h_mortar, row.short_angle) == (0.24, 0.7, 0.5)
    assert (row.h_stone, row.algorithm, row.film_margin is None or np.isnan(row.film_margin)) == (
        d.sizes.h_stone, d.mesher.algorithm, True)
    assert row.elements > 0 and row.min_angle_deg > 0
