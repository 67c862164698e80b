"""Shapes: MG recipe validity, min Feret width, AI/FI analytic and invariance cases."""
from __future__ import annotations

import numpy as np
import pytest
import shapely

from pfcmc import geometry as geo
from pfcmc.errors import ConfigError
from pfcmc.aggregates.shapes import (
    AI_POINTS,
    ShapeParams,
    angularity_index,
    draw_uniforms,
    form_index,
    min_feret,
    sample_unit_shapes,
    unit_shapes,
)


def ellipse(a, b, n=4000):
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def regular(nv, r=1.0, phase=0.0):
    t = phase + 2 * np.pi * np.arange(nv) / nv
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def rot(v, deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return v @ np.array([[c, s], [-s, c]])


def brute_min_width(v, k=7200):
    t = np.pi * np.arange(k) / k
    d = np.column_stack([np.cos(t), np.sin(t)])
    p = v @ d.T
    return (p.max(0) - p.min(0)).min()


# ---- FI ------------------------------------------------------------------
def test_fi_of_fine_circle_tends_to_zero():
    assert form_index(ellipse(1, 1, 720)) < 1e-3
    assert form_index(regular(64)) < form_index(regular(16)) < form_index(regular(6))


@pytest.mark.parametrize("k", [1.5, 2.0, 3.0])
def test_fi_of_ellipse_tends_to_4_ln_k(k):
    e = ellipse(k, 1.0)
    coarse = abs(form_index(e, 4.0) - 4 * np.log(k))
    fine = abs(form_index(e, 0.5) - 4 * np.log(k))
    assert fine < 0.01 * 4 * np.log(k)
    assert fine <= coarse + 1e-12


def test_fi_of_square_total_variation_of_log_radius():
    # R(theta) = 0.5 / cos(theta) on |theta| <= 45 deg: ln R varies by ln(sqrt 2) eight times
    sq = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    assert form_index(sq, 0.5) == pytest.approx(4 * np.log(2), rel=0.01)


# ---- AI ------------------------------------------------------------------
@pytest.mark.parametrize("nv", [3, 4, 7, 15])
def test_ai_of_regular_polygon_from_turning_angles(nv):
    # convex: every turning angle (2 pi / nv at each vertex) is positive, total 2 pi
    assert angularity_index(regular(nv)) == pytest.approx(nv * (2 * np.pi / nv) / AI_POINTS, rel=1e-9)


def test_ai_of_star_polygon_from_vertex_turning_angles():
    # a concave 5-point star (edges long compared with the resampling step):
    # the index equals the sum of |turning angle| at the original vertices / N
    t = np.pi / 2 + np.pi * np.arange(10) / 5
    r = np.where(np.arange(10) % 2 == 0, 1.0, 0.45)
    star = np.column_stack([r * np.cos(t), r * np.sin(t)])
    e = np.roll(star, -1, axis=0) - star
    e2 = np.roll(e, -1, axis=0)
    turn = np.arctan2(e[:, 0] * e2[:, 1] - e[:, 1] * e2[:, 0], (e * e2).sum(1))
    assert turn.sum() == pytest.approx(2 * np.pi)
    expect = np.abs(turn).sum() / AI_POINTS
    assert expect > 2 * np.pi / AI_POINTS * 1.5
    assert angularity_index(star) == pytest.approx(expect, rel=1e-9)


def test_ai_and_fi_invariances():
    rng = np.random.default_rng(0)
    shapes = sample_unit_shapes(rng, 20, ShapeParams())
    for v in shapes:
        ai, fi = angularity_index(v), form_index(v)
        for w in (v + [37.0, -12.5], 7.3 * v):
            assert angularity_index(w) == pytest.approx(ai, rel=1e-9)
            assert form_index(w) == pytest.approx(fi, rel=1e-9)
        # rotation: AI exact; FI exact for multiples of the 4 degree sector, close otherwise
        assert angularity_index(rot(v, 33.0)) == pytest.approx(ai, rel=1e-9)
        assert form_index(rot(v, 8.0)) == pytest.approx(fi, rel=1e-9)
        assert form_index(rot(v, 33.0)) == pytest.approx(fi, rel=0.15)


def test_vectorised_equals_single():
    rng = np.random.default_rng(1)
    shapes = sample_unit_shapes(rng, 10, ShapeParams()) + [regular(64)]
    np.testing.assert_allclose(angularity_index(shapes), [angularity_index(v) for v in shapes], rtol=1e-12)
    np.testing.assert_allclose(form_index(shapes), [form_index(v) for v in shapes], rtol=1e-12)
    np.testing.assert_allclose(min_feret(shapes), [min_feret(v) for v in shapes], rtol=1e-12)


# ---- min Feret -----------------------------------------------------------
def test_min_feret_analytic():
    assert min_feret(np.array([[0, 0], [2, 0], [2, 1], [0, 1.0]])) == pytest.approx(1.0)
    tri = regular(3, r=1.0)  # side sqrt(3), height 1.5
    assert min_feret(rot(tri, 17.0)) == pytest.approx(1.5)
    assert min_feret(ellipse(3, 1, 2000)) == pytest.approx(2.0, rel=1e-5)


def test_min_feret_matches_brute_force_on_concave_shapes():
    rng = np.random.default_rng(2)
    for v in sample_unit_shapes(rng, 30, ShapeParams(r_min=0.2, r_max=1.0)):
        assert min_feret(v) == pytest.approx(1.0, rel=1e-9)
        assert brute_min_width(v) == pytest.approx(1.0, rel=1e-4)
        assert brute_min_width(v) >= 1.0 - 1e-12


# ---- MG recipe -----------------------------------------------------------
def test_mg_shapes_are_simple_ccw_and_within_recipe():
    rng = np.random.default_rng(5)
    p = ShapeParams()
    shapes = sample_unit_shapes(rng, 300, p)
    polys = geo.to_shapely(shapes)
    assert shapely.is_valid(polys).all() and shapely.is_simple(shapely.boundary(polys)).all()
    n = np.array([len(v) for v in shapes])
    assert n.min() >= p.v_min and n.max() <= p.v_max
    assert set(np.unique(n)) == set(range(p.v_min, p.v_max + 1))
    assert all(geo.signed_area(v) > 0 for v in shapes)
    np.testing.assert_allclose([geo.centroid(v) for v in shapes], 0.0, atol=1e-9)


def test_no_randomness_in_radius_or_elongation_gives_regular_polygon():
    p = ShapeParams(v_min=9, v_max=9, r_min=0.5, r_max=0.5, elong=0.0, angle_jitter=0.0)
    v = sample_unit_shapes(np.random.default_rng(0), 1, p)[0]
    r = np.hypot(v[:, 0], v[:, 1])
    np.testing.assert_allclose(r, r[0], rtol=1e-9)
    assert angularity_index(v) == pytest.approx(2 * np.pi / AI_POINTS)


def test_elongation_raises_form_index():
    d = draw_uniforms(np.random.default_rng(7), 400, 15)
    fi0 = form_index(unit_shapes(d, ShapeParams(elong=0.0)))
    fi1 = form_index(unit_shapes(d, ShapeParams(elong=2.6, f_a=2.0, f_b=2.0)))
    assert np.median(fi1) > np.median(fi0) + 0.5


def test_common_random_numbers_are_deterministic():
    d = draw_uniforms(np.random.default_rng(11), 5, 15)
    a, b = unit_shapes(d, ShapeParams()), unit_shapes(d, ShapeParams())
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_disk_kind():
    v = sample_unit_shapes(np.random.default_rng(0), 3, ShapeParams(kind="disk"))
    assert len(v[0]) == 64
    np.testing.assert_allclose(np.hypot(v[0][:, 0], v[0][:, 1]), 0.5)
    assert form_index(v[0]) < 0.1


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(v_min=16, v_max=15), "shape.v_max"),
        (dict(v_min=2, v_max=5), "shape.v_min"),
        (dict(r_min=0.7, r_max=0.6), "shape.r_max"),
        (dict(kind="ellipse"), "shape.kind"),
        (dict(r_a=-1.0), "shape.r_a"),
        (dict(elong=-0.1), "shape.elong"),
        (dict(angle_jitter=1.5), "shape.angle_jitter"),
    ],
)
def test_bad_shape_params(kw, field):
    with pytest.raises(ConfigError) as e:
        ShapeParams(**kw)
    assert e.value.field == field
