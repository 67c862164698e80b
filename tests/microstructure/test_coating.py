"""Mortar coating geometry and film thickness from binder content."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from pfcmc.microstructure.coating import (
    BinderFilmParams,
    coated_union,
    film_thickness_from_binder,
    films,
    mortar,
    surface_area,
)
from pfcmc.errors import ConfigError, GeometryError
from pfcmc.aggregates.gradation import Gradation

# Asphalt Institute surface-area factors as published in ft^2/lb (max size, #4 ... #200)
FT2_PER_LB = [2, 2, 4, 8, 14, 30, 60, 160]
FT2_PER_LB_IN_M2_PER_KG = 0.09290304 / 0.45359237


def test_film_of_a_square_is_its_minkowski_sum_with_a_disk():
    s, t = 4.0, 0.06
    f = films([shapely.box(0, 0, s, s)], t)[0]
    assert f.area == pytest.approx(s * s + 4 * s * t + math.pi * t * t, rel=2e-4)


def test_coated_union_equals_union_of_single_films_and_mortar_excludes_stones():
    rng = np.random.default_rng(1)
    stones = [shapely.box(x, y, x + 2, y + 2) for x, y in rng.uniform(0, 20, (30, 2))]
    t = 0.3
    u = coated_union(stones, t)
    ref = shapely.union_all(films(stones, t))
    assert u.symmetric_difference(ref).area < 1e-6 * ref.area
    win = shapely.box(5, 5, 15, 15)
    mo = mortar(stones, t, win)
    assert mo.intersection(shapely.union_all(stones)).area < 1e-9
    assert mo.area == pytest.approx(
        ref.intersection(win).area - shapely.union_all(stones).intersection(win).area, rel=1e-6
    )
    with pytest.raises(GeometryError):
        coated_union([], t)
    with pytest.raises(ConfigError):
        films(stones, 0.0)


def test_surface_area_of_fdot_gradation_by_hand():
    g = Gradation.fdot()
    passing = dict(zip(g.sieves, g.passing))
    p = [100.0] + [passing[s] for s in (4.75, 2.36, 1.18, 0.60, 0.30, 0.15, 0.075)]
    by_hand = sum(f * FT2_PER_LB_IN_M2_PER_KG * pp / 100 for f, pp in zip(FT2_PER_LB, p))
    # the metric factor table is rounded: agree within 0.5 %
    assert surface_area(g) == pytest.approx(by_hand, rel=5e-3)


def test_fdot_obc_worked_example_and_scaling():
    g = Gradation.fdot()
    sa = surface_area(g)
    # per kg of mix: 0.935 kg aggregate, 0.065 kg binder of density 1030 kg/m^3
    by_hand_mm = 0.065 / 1030.0 / (sa * 0.935) * 1e3
    t = film_thickness_from_binder(g)
    assert t == pytest.approx(by_hand_mm, rel=1e-12)
    assert 0.030 < t < 0.040  # 34 um: the paper's 60 um is not reproduced (documented)
    # more binder, thicker film; absorbed binder thins it
    assert film_thickness_from_binder(g, BinderFilmParams(binder_content=8.0)) > t
    assert film_thickness_from_binder(g, BinderFilmParams(absorbed_binder=1.0)) < t
    # a finer gradation has more surface: thinner film
    finer = Gradation(g.sieves, tuple(min(100.0, p * 1.5) for p in g.passing))
    assert film_thickness_from_binder(finer) < t


def test_mortar_basis_spreads_binder_and_fines_over_the_coarse_surface():
    g = Gradation.fdot()
    sa_c = surface_area(g, cutoff=1.18)
    # coarse fractions: 19-4.75 (78 %) x 0.41, 4.75-2.36 (13.3 %) x 0.82, 2.36-1.18 (3 %) x 1.64
    assert sa_c == pytest.approx(0.78 * 0.41 + 0.133 * 0.82 + 0.03 * 1.64, rel=1e-9)
    t = film_thickness_from_binder(g, BinderFilmParams(basis="mortar"))
    v = 0.065 / 1030.0 + 0.935 * 0.057 / 2650.0
    assert t == pytest.approx(v / (sa_c * 0.935) * 1e3, rel=1e-12)


def test_binder_film_params_validation():
    for kw in ({"binder_content": 0.0}, {"binder_content": 120.0}, {"binder_sg": 0.0},
               {"absorbed_binder": -1.0}, {"basis": "volume"}, {"aggregate_sg": 0.5}):
        with pytest.raises(ConfigError):
            BinderFilmParams(**kw)
    with pytest.raises(ConfigError):
        film_thickness_from_binder(Gradation.fdot(), BinderFilmParams(binder_content=1.0, absorbed_binder=5.0))
    with pytest.raises(ConfigError):
        film_thickness_from_binder(object())
