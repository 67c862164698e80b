"""The mesh-geometry benchmark (pfcmc.bench.meshgeom): rows, CPU columns, the identity check."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pfcmc.bench import meshgeom as bench
from pfcmc.bench.mesh import voronoi_packing
from pfcmc.errors import ConfigError
from pfcmc.mesh import MeshParams

V0 = str(Path(__file__).parent / "test_mesh_geometry_v0.py")
SMALL = {"sources": ["voronoi"], "stones": 25, "voronoi_window": [0.0, 0.0, 15.0, 22.0], "seeds": [0, 1]}


def test_run_against_the_frozen_module_reports_identical():
    df = bench.run({**SMALL, "reference": V0, "cases": [{"label": "default"}, {"label": "fm", "film_margin": 0.3}]})
    assert len(df) == 4 and df["identical"].all()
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
