"""Generator: class shares, size definition, determinism, disks, placement, errors, persistence."""
from __future__ import annotations

import numpy as np
import pytest
import shapely

from pfcmc import geometry as geo
from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.errors import ConfigError
from pfcmc.aggregates.generator import GeneratorParams, generate
from pfcmc.aggregates.gradation import Gradation
from pfcmc.aggregates.shapes import ShapeParams


def brute_min_width(v, k=3600):
    t = np.pi * np.arange(k) / k
    p = v @ np.column_stack([np.cos(t), np.sin(t)]).T
    return (p.max(0) - p.min(0)).min()


def _shares(a: AggregateSet, n_classes: int) -> np.ndarray:
    # independent of the generator's own report: shapely areas
    areas = shapely.area(a.polygons())
    return np.bincount(a.size_class, weights=areas, minlength=n_classes) / areas.sum()


@pytest.mark.parametrize("mode", [dict(n_particles=500), dict(target_area=14000.0)])
def test_class_shares_within_one_point_on_average_500_particles(mode):
    g = Gradation.fdot()
    target = g.class_shares(1.18)
    p = GeneratorParams(place=False, **mode)
    got = np.array([_shares(generate(p, s), len(target)) for s in range(12)])
    err = np.abs(got.mean(axis=0) - target)
    assert err.max() < 0.01, err
    if "n_particles" in mode:
        assert all(generate(p, s).n == 500 for s in range(2))


def test_target_area_mode_hits_the_area():
    a = generate(GeneratorParams(target_area=9000.0, place=False), 3)
    # one coarsest particle is at most ~300 mm^2; per-class closest rounding keeps the total near
    assert a.total_area() == pytest.approx(9000.0, abs=400.0)
    np.testing.assert_allclose(a.meta["class_shares_achieved"], _shares(a, 5), atol=1e-12)


def test_sizes_are_min_feret_within_class():
    a = generate(GeneratorParams(n_particles=60, place=False), 1)
    cl = Gradation.fdot().classes(1.18)
    for v, d, k in zip(a.vertices, a.size, a.size_class):
        assert cl[k].lower <= d <= cl[k].upper
        w = brute_min_width(v, 36000)
        assert d - 1e-9 <= w <= d * (1 + 1e-4)
    assert np.all(np.diff(a.size) <= 0)  # largest first


def test_same_seed_same_set_any_seed_type():
    p = GeneratorParams(n_particles=120)
    a, b = generate(p, 7), generate(p, 7)
    assert a.equals(b)
    assert generate(p, np.random.SeedSequence(7)).equals(a)
    assert generate(p, np.random.default_rng(7)).equals(a)
    assert not generate(p, 8).equals(a)


def test_placed_set_is_inside_box_and_disjoint():
    p = GeneratorParams()
    a = generate(p, 0)
    xmin, ymin, xmax, ymax = a.bounds()
    assert xmin >= p.clearance - 1e-9 and ymin >= p.clearance - 1e-9
    assert xmax <= p.box[0] - p.clearance + 1e-9 and ymax <= p.box[1] - p.clearance + 1e-9
    polys = a.polygons()
    assert shapely.is_valid(polys).all()
    assert shapely.union_all(polys).area == pytest.approx(shapely.area(polys).sum(), rel=1e-9)
    assert a.meta["fill"] == pytest.approx(shapely.area(polys).sum() / (p.box[0] * p.box[1]))


def test_indices_stored_match_shape_functions():
    from pfcmc.aggregates.shapes import angularity_index, form_index

    a = generate(GeneratorParams(n_particles=50, place=False), 2)
    np.testing.assert_allclose(a.AI, angularity_index(list(a.vertices)))
    np.testing.assert_allclose(a.FI, form_index(list(a.vertices)))


def test_disk_kind_diameter_is_size():
    a = generate(GeneratorParams(n_particles=150, shape=ShapeParams(kind="disk"), box=(60.0, 100.0)), 4)
    assert a.meta["kind"] == "disk" and a.kind == "disk"
    for v, d in zip(a.vertices, a.size):
        c = geo.centroid(v)
        np.testing.assert_allclose(np.hypot(*(v - c).T), d / 2, rtol=1e-9)
        assert len(v) == 64


def test_box_too_small_is_a_config_error():
    with pytest.raises(ConfigError) as e:
        generate(GeneratorParams(target_area=9750.0, box=(100.0, 120.0)), 0)
    assert e.value.field == "target_area" and "needed fill" in str(e.value)
    with pytest.raises(ConfigError) as e:
        generate(GeneratorParams(target_area=2000.0, box=(8.0, 600.0)), 0)
    assert e.value.field == "box"


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(target_area=-5.0), "target_area"),
        (dict(n_particles=0), "n_particles"),
        (dict(box=(100.0, -3.0)), "box"),
        (dict(clearance=-0.1), "clearance"),
        (dict(cutoff=2.0), "cutoff"),
    ],
)
def test_bad_generator_params(kw, field):
    with pytest.raises(ConfigError) as e:
        GeneratorParams(**kw)
    assert e.value.field == field


def test_save_load_round_trip_and_transforms(tmp_path):
    a = generate(GeneratorParams(n_particles=60), 5)
    path = a.save(tmp_path / "set.npz")
    b = AggregateSet.load(path)
    assert b.equals(a) and b.meta == a.meta
    t = a.translated(3.0, -2.0)
    np.testing.assert_allclose(t.centroids(), a.centroids() + [3.0, -2.0])
    assert a.vertices[0] is not t.vertices[0]
    s = a.subset([0, 2])
    assert s.n == 2 and s.size[1] == a.size[2]
    np.testing.assert_allclose(a.class_area_shares(5), a.meta["class_shares_achieved"])
