"""The short-segment rule of the element sizes (``mesh.sizes.short_angle``): a boundary piece much
shorter than the size around it refines its neighbourhood, so the element on it is not a needle."""
import numpy as np
import pytest

from pfcmc.errors import ConfigError
from pfcmc.fem.presets import preset
from pfcmc.meshing.mesher import base_sizes, bridge_classes, segment_sizes, size_classes
from pfcmc.meshing.params import SizeParams


def _line(lengths):
    """Consecutive segments along y = 5 in a 10 x 10 window, with the given lengths (mm)."""
    x = np.concatenate([[0.0], np.cumsum(lengths)])
    pts = np.column_stack([x, np.full_like(x, 5.0)])
    seg = np.column_stack([np.arange(len(lengths)), np.arange(1, len(lengths) + 1)])
    return pts, seg


@pytest.fixture
def params():
    return preset("standard")[0].replaced(film=0.06, sizes={"short_angle": 0.5})


def test_a_short_piece_between_long_ones_joins_the_finest_class_and_its_neighbours_grade(params):
    pts, seg = _line([1.0, 0.004, 1.0])
    on_stone, gap = np.ones(3, bool), np.full(3, np.inf)
    cls, levels = size_classes(pts, seg, on_stone, gap, base_sizes(pts, seg, 10.0, params), params)
    assert cls.tolist() == [-1, len(levels) - 1, -1]
    size = segment_sizes(pts, seg, cls, levels, params, np.full(3, params.sizes.h_free_eff))
    # the neighbours touch it: their size is the class size plus the slope times 2 um
    assert size[1] == pytest.approx(levels[-1])
    assert np.all(size[[0, 2]] <= levels[-1] + params.sizes.bridge_grading_eff * 0.0021)
    # the element on the 4 um piece then has a smallest angle near s / h, above the rule's angle / 2
    assert np.degrees(0.004 / size[0]) > 0.5 * 0.5


def test_a_piece_long_enough_for_its_size_is_left_alone(params):
    # s / tan(0.5 deg) = 1.6 mm > h_free 1.5: not short
    pts, seg = _line([1.0, 0.014, 1.0])
    on_stone, gap = np.ones(3, bool), np.full(3, np.inf)
    assert (size_classes(pts, seg, on_stone, gap, base_sizes(pts, seg, 10.0, params), params)[0] == -1).all()


def test_without_the_rule_the_classes_are_the_bridge_classes(params):
    p = params.replaced(sizes={"short_angle": None})
    pts, seg = _line([1.0, 0.004, 0.3, 1.0])
    on_stone, gap = np.ones(4, bool), np.array([np.inf, np.inf, 0.05, np.inf])
    cls, levels = size_classes(pts, seg, on_stone, gap, base_sizes(pts, seg, 10.0, p), p)
    ref, ref_levels = bridge_classes(on_stone, gap, p)
    assert cls.tolist() == ref.tolist() and np.array_equal(levels, ref_levels)
    # with it, a bridge piece keeps its class (it is already at the finest level)
    cls2, _ = size_classes(pts, seg, on_stone, gap, base_sizes(pts, seg, 10.0, params), params)
    assert cls2[2] == ref[2] and cls2[1] == len(levels) - 1


@pytest.mark.parametrize("bad", [0.0, -1.0, 45.0, "x"])
def test_short_angle_is_checked_by_name(bad):
    with pytest.raises(ConfigError, match="mesh.sizes.short_angle"):
        SizeParams(short_angle=bad)


@pytest.mark.parametrize("field,bad", [("neck", "x"), ("neck", 1.5), ("bridge_grading", 0.0), ("bridge_grading", "y")])
def test_the_other_optional_sizes_are_checked_by_name(field, bad):
    with pytest.raises(ConfigError, match=f"mesh.sizes.{field}"):
        SizeParams(**{field: bad})
