"""Gradation: validation, coarse classes and shares, size law within a class."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from pfcmc.errors import ConfigError
from pfcmc.aggregates.gradation import Gradation, achieved_shares


def test_fdot_coarse_shares_from_table_by_hand():
    g = Gradation.fdot()
    cl = g.classes(1.18)
    # retained between consecutive sieves, the paper's table: 100-92.7, 92.7-69.4, ...
    retained = np.array([7.3, 23.3, 47.4, 13.3, 3.0])
    assert [c.upper for c in cl] == [19.0, 12.5, 9.5, 4.75, 2.36]
    assert [c.lower for c in cl] == [12.5, 9.5, 4.75, 2.36, 1.18]
    np.testing.assert_allclose([c.retained for c in cl], retained, atol=1e-9)
    np.testing.assert_allclose(g.class_shares(1.18), retained / 94.3, rtol=1e-12)
    assert g.class_shares(1.18).sum() == pytest.approx(1.0)


def test_cutoff_475_keeps_three_classes():
    s = Gradation.fdot().class_shares(4.75)
    np.testing.assert_allclose(s, np.array([7.3, 23.3, 47.4]) / 78.0)


def test_fdot_conforms_and_violation_reported():
    g = Gradation.fdot()
    assert g.conforms()
    bad = Gradation(g.sieves, (100, 92.7, 80.0, 22, 8.7, 5.7, 4.7, 3.7, 2.1, 2.1), g.spec)
    rows = bad.conformance()
    assert rows[2]["ok"] is False and rows[1]["ok"] is True and rows[5]["ok"] is None
    assert not bad.conforms()


@pytest.mark.parametrize(
    "sieves, passing, field",
    [
        ((12.5, 19.0, 9.5), (90, 100, 50), "gradation.sieves"),  # not descending
        ((19.0, 12.5, 9.5), (100, 50, 60), "gradation.passing"),  # passing grows as size drops
        ((19.0, 12.5, 9.5), (120, 50, 10), "gradation.passing"),  # > 100 %
        ((19.0, -12.5, 9.5), (100, 50, 10), "gradation.sieves"),  # negative size
        ((19.0, 12.5), (100, 50, 10), "gradation.passing"),  # length mismatch
    ],
)
def test_bad_tables_name_the_field(sieves, passing, field):
    with pytest.raises(ConfigError) as e:
        Gradation(sieves, passing)
    assert e.value.field == field
    assert field in str(e.value)


def test_cutoff_must_be_a_sieve():
    with pytest.raises(ConfigError) as e:
        Gradation.fdot().classes(3.0)
    assert e.value.field == "cutoff"


def test_log_uniform_within_class_and_mean_square():
    g = Gradation.fdot()
    rng = np.random.default_rng(3)
    d = g.sample_in_class(2, rng.random(20000))
    assert d.min() >= 4.75 and d.max() <= 9.5
    # log of a log-uniform size is uniform between the logs of the sieves
    u = (np.log(d) - np.log(4.75)) / np.log(9.5 / 4.75)
    assert stats.kstest(u, "uniform").pvalue > 0.01
    # E[d^2] analytic vs sample
    c = g.classes()[2]
    assert np.mean(d ** 2) == pytest.approx(c.mean_size_sq(), rel=0.02)


def test_number_fractions_give_area_shares_in_expectation():
    g = Gradation.fdot()
    p = g.number_fractions()
    cl = g.classes()
    # area share of class k with shape factor a (any constant): p_k E[d^2]_k / sum
    a = p * np.array([c.mean_size_sq() for c in cl])
    np.testing.assert_allclose(a / a.sum(), g.class_shares(), rtol=1e-12)
    assert p[-1] > p[0]  # many more fines than coarse particles


def test_achieved_shares():
    s = achieved_shares(np.array([0, 0, 2]), np.array([1.0, 1.0, 2.0]), 3)
    np.testing.assert_allclose(s, [0.5, 0.0, 0.5])
