"""Calibration: recovers known shape parameters from synthetic targets (KS p > 0.05)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from pfcmc.aggregates.fitting import (
    DEFAULT_TARGETS,
    EmpiricalTargets,
    ShapeTargets,
    fit_shapes,
    objective,
)
from pfcmc.errors import ConfigError
from pfcmc.aggregates.shapes import ShapeParams, angularity_index, draw_uniforms, form_index, unit_shapes


def synthetic_targets(params: ShapeParams, n=1500, seed=123) -> EmpiricalTargets:
    shapes = unit_shapes(draw_uniforms(np.random.default_rng(seed), n, params.v_max), params)
    return EmpiricalTargets(angularity_index(shapes), form_index(shapes))


def test_recovers_two_known_parameters():
    true = ShapeParams(r_a=2.0, r_b=2.0, f_a=1.0, f_b=4.0)
    targets = synthetic_targets(true)
    start = ShapeParams(r_a=2.0, r_b=0.8, f_a=1.0, f_b=10.0)
    res = fit_shapes(targets, base=start, free=("r_b", "f_b"), n=400, n_check=800, max_evaluations=80, seed=5)
    assert res.params.r_b == pytest.approx(true.r_b, rel=0.15)
    assert res.params.f_b == pytest.approx(true.f_b, rel=0.15)
    assert res.ks_ai.pvalue > 0.05 and res.ks_fi.pvalue > 0.05
    # parameters not freed are untouched
    assert res.params.r_a == start.r_a and res.params.v_max == start.v_max
    # and the start point was clearly off: its check-sample KS rejects
    bad = unit_shapes(draw_uniforms(np.random.default_rng(9), 800, 15), start)
    assert stats.ks_2samp(form_index(bad), targets.FI).pvalue < 1e-3


@pytest.mark.slow
def test_recovers_four_known_parameters():
    # with four free beta shapes the CRN sample must be large, or the fit follows its noise
    true = ShapeParams(r_a=3.0, r_b=1.5, f_a=1.5, f_b=6.0)
    targets = synthetic_targets(true, n=4000)
    res = fit_shapes(targets, base=ShapeParams(r_a=1.0, r_b=1.0, f_a=1.0, f_b=1.0),
                    n=3000, n_check=1500, max_evaluations=400, seed=1)
    assert res.ks_ai.pvalue > 0.05 and res.ks_fi.pvalue > 0.05
    for k in ("r_a", "r_b", "f_a", "f_b"):
        assert getattr(res.params, k) == pytest.approx(getattr(true, k), rel=0.25), k


def test_objective_is_zero_scale_free_and_smallest_at_truth():
    true = ShapeParams(r_a=2.0, r_b=2.0, f_a=1.0, f_b=4.0)
    d = draw_uniforms(np.random.default_rng(0), 300, 15)
    shapes = unit_shapes(d, true)
    same = EmpiricalTargets(angularity_index(shapes), form_index(shapes))
    assert objective(true, d, same) < 0.05  # quantile interpolation only
    assert objective(ShapeParams(r_a=2.0, r_b=2.0, f_a=1.0, f_b=1.0), d, same) > 5 * objective(true, d, same)


def test_parametric_fit_round_trip():
    rng = np.random.default_rng(0)
    ai = rng.normal(0.07, 0.01, 5000)
    fi = rng.lognormal(np.log(1.6), 0.2, 5000)
    t = ShapeTargets.fit(ai, fi)
    assert t.ai_mean == pytest.approx(0.07, rel=0.01) and t.ai_std == pytest.approx(0.01, rel=0.05)
    assert t.fi_median == pytest.approx(1.6, rel=0.01) and t.fi_sigma == pytest.approx(0.2, rel=0.05)
    ka, kf = t.ks(ai, fi)
    assert ka.pvalue > 0.01 and kf.pvalue > 0.01
    assert t.fi_dist().median() == pytest.approx(t.fi_median)


def test_default_targets_are_documented_values():
    # paper examples: AI 0.085 central (scaled to our convex floor 2 pi/128 over paper's 0.056), FI 1.56
    assert DEFAULT_TARGETS.fi_median == 1.56
    assert DEFAULT_TARGETS.ai_mean == pytest.approx(0.085 * (2 * np.pi / 128) / 0.056)


def test_bad_calibration_inputs():
    with pytest.raises(ConfigError) as e:
        fit_shapes(free=("nonsense",))
    assert e.value.field == "free"
    with pytest.raises(ConfigError) as e:
        ShapeTargets(0.07, -0.01, 1.5, 0.2)
    assert e.value.field == "targets.ai_std"
    with pytest.raises(ConfigError) as e:
        fit_shapes(base=ShapeParams(kind="disk"))
    assert e.value.field == "base.kind"


def test_transforms_round_trip_and_stay_valid():
    from pfcmc.aggregates.fitting import FREE_PARAMS, _from_x, _to_x

    base = ShapeParams(r_a=1.7, r_b=0.4, f_a=2.5, f_b=3.0, elong=1.2, r_min=0.3, r_max=0.7, angle_jitter=0.6)
    for k in FREE_PARAMS:
        back = _from_x(_to_x(base, (k,)), base, (k,))
        assert getattr(back, k) == pytest.approx(getattr(base, k), rel=1e-9)
    # any search point maps to valid parameters (ShapeParams validates on construction)
    for x in np.random.default_rng(0).normal(0, 5, (50, len(FREE_PARAMS))):
        p = _from_x(x, base, FREE_PARAMS)
        assert 0 < p.r_min <= p.r_max and 0 <= p.angle_jitter <= 1


def test_vertex_range_search_picks_the_true_range():
    true = ShapeParams(v_min=5, v_max=6, r_a=2.0, r_b=2.0, f_a=1.0, f_b=4.0)
    targets = synthetic_targets(true, n=1000)
    res = fit_shapes(targets, base=ShapeParams(r_a=2.0, r_b=2.0, f_a=1.0, f_b=4.0), free=("f_b",),
                    v_ranges=[(5, 6), (7, 15), (12, 20)], n=300, n_check=600, max_evaluations=25, seed=2)
    assert (res.params.v_min, res.params.v_max) == (5, 6)
    assert res.ks_ai.pvalue > 0.05 and res.ks_fi.pvalue > 0.05


def test_the_study_files_shape_targets_are_the_fitting_targets_field_for_field():
    """One ShapeTargets concept: the study file's model has the dataclass's fields and gives it, the fields
    left out taken from the default targets; a bad value names the field."""
    from dataclasses import fields

    from pfcmc.aggregates.fitting import DEFAULT_TARGETS
    from pfcmc.study import schema

    assert set(schema.ShapeTargets.model_fields) == {f.name for f in fields(ShapeTargets)}
    t = schema.ShapeTargets(fi_median=1.8).to_targets()
    assert isinstance(t, ShapeTargets) and t.fi_median == 1.8 and t.ai_mean == DEFAULT_TARGETS.ai_mean
    with pytest.raises(Exception, match="fi_sigma"):
        schema.ShapeTargets(fi_sigma=-1.0)
