"""Placement: never overlaps (property test), stays in the box, deterministic, clear errors."""
from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from pfcmc import geometry as geo
from pfcmc.errors import ConfigError
from pfcmc.aggregates.placement import place
from pfcmc.aggregates.shapes import ShapeParams, sample_unit_shapes


def _check_placed(verts, box, clearance):
    polys = geo.to_shapely(list(verts))
    allv = np.concatenate(verts)
    assert allv[:, 0].min() >= clearance - 1e-9 and allv[:, 1].min() >= clearance - 1e-9
    assert allv[:, 0].max() <= box[0] - clearance + 1e-9 and allv[:, 1].max() <= box[1] - clearance + 1e-9
    tree = shapely.STRtree(polys)
    a, b = tree.query(polys, predicate="dwithin", distance=clearance * (1 - 1e-6))
    pairs = a < b
    assert not pairs.any(), f"{pairs.sum()} pairs closer than the clearance"
    # independent check: areas add up (no overlap) when every pair is disjoint
    assert shapely.union_all(polys).area == pytest.approx(sum(p.area for p in polys), rel=1e-9)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 60),
    width=st.floats(30.0, 120.0),
    height=st.floats(30.0, 200.0),
    clearance=st.sampled_from([0.0, 0.05, 0.2, 1.0]),
    scale_hi=st.floats(2.0, 10.0),
)
def test_placement_never_overlaps(seed, n, width, height, clearance, scale_hi):
    rng = np.random.default_rng(seed)
    shapes = sample_unit_shapes(rng, n, ShapeParams())
    sizes = rng.uniform(1.0, scale_hi, n)
    shapes = [s * d for s, d in zip(shapes, sizes)]
    box = (width, height)
    try:
        res = place(shapes, box, rng, clearance=clearance, max_attempts=500)
    except ConfigError as e:  # allowed only as the documented "cannot fit" error
        assert e.field in ("target_area", "box")
        return
    assert len(res.vertices) == n
    _check_placed(res.vertices, box, clearance)
    # shapes are only translated
    for s, v, o in zip(shapes, res.vertices, res.offsets):
        np.testing.assert_allclose(v, s + o)


def test_placement_is_deterministic_per_seed():
    shapes = [s * 5 for s in sample_unit_shapes(np.random.default_rng(0), 40, ShapeParams())]
    a = place(shapes, (50, 80), np.random.default_rng(42))
    b = place(shapes, (50, 80), np.random.default_rng(42))
    c = place(shapes, (50, 80), np.random.default_rng(43))
    assert np.array_equal(a.offsets, b.offsets)
    assert not np.array_equal(a.offsets, c.offsets)


def test_fill_above_limit_is_refused_with_numbers():
    sq = np.array([[0, 0], [10, 0], [10, 10], [0, 10.0]])
    with pytest.raises(ConfigError) as e:
        place([sq] * 70, (100, 100), np.random.default_rng(0))  # 70 % fill
    assert e.value.field == "target_area"
    assert "needed fill 70.0%" in str(e.value) and "60%" in str(e.value)


def test_jam_reports_needed_and_reached():
    # 9 squares of 30 mm in a 100 mm box: 81 % needed, allowed by max_fill=1, cannot all fit randomly
    sq = np.array([[0, 0], [30, 0], [30, 30], [0, 30.0]])
    with pytest.raises(ConfigError) as e:
        place([sq] * 9, (100, 100), np.random.default_rng(0), clearance=0.5, max_attempts=200, max_fill=1.0)
    msg = str(e.value)
    assert e.value.field == "target_area" and "needed fill 81.0%" in msg and "jammed at" in msg


def test_particle_larger_than_box():
    big = np.array([[0, 0], [120, 0], [120, 5], [0, 5.0]])
    with pytest.raises(ConfigError) as e:
        place([big], (100, 300), np.random.default_rng(0))
    assert e.value.field == "box"


def test_bad_clearance():
    with pytest.raises(ConfigError) as e:
        place([np.array([[0, 0], [1, 0], [0, 1.0]])], (10, 10), np.random.default_rng(0), clearance=-1)
    assert e.value.field == "clearance"
