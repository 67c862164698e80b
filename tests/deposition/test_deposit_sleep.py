"""Chipmunk's sleeping of resting stones (``DepositParams.engine.sleep_time``).

- Bad values are refused naming the field.
- A 1 mm square dropped 200 mm onto the floor rests where the run without sleeping puts it (to within
  the collision slop): a stone is not frozen in flight at the top of its bounce, where its speed passes
  through zero but does not stay below the idle threshold.
- Small concave piles deposited with and without sleeping have the same packing fraction within
  seed-to-seed noise (3 seeds), every pile settled and every core overlap inside the tolerance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.deposition.engine import DepositParams, _space, deposit
from pfcmc.errors import ConfigError

from _pile_compare import assert_same_packing


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), 11.0])
def test_bad_sleep_time_is_refused_by_name(bad):
    with pytest.raises(ConfigError, match="engine.sleep_time"):
        DepositParams(engine={"sleep_time": bad})


def test_the_space_sleeps_only_when_asked():
    assert math.isinf(_space(DepositParams(), 10, 1e-3).sleep_time_threshold)
    assert _space(DepositParams(engine={"sleep_time": 0.05}), 10, 1e-3).sleep_time_threshold == 0.05


def test_dropped_square_rests_where_the_awake_run_puts_it():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) + [0.25, 0.0]
    a = AggregateSet(vertices=(sq,), size=np.array([1.0]), size_class=np.zeros(1, np.int64), box=(1.5, 10.0),
                     AI=np.zeros(1), FI=np.zeros(1), meta={})
    p = DepositParams(drop_height=200.0, film=0.06, box={"width": 1.5, "window": (1.5, 0.5), "floor_margin": 0.0},
                      settling={"max_time": 1.0})
    awake = deposit(a, p)
    asleep = deposit(a, p.replaced(engine={"sleep_time": 0.01}))
    slop = 0.1 * p.film / 2
    for pk in (awake, asleep):
        assert pk.diagnostics.settled
    y_a = np.asarray(awake.polygons[0])[:, 1].min()
    y_s = np.asarray(asleep.polygons[0])[:, 1].min()
    assert abs(y_a - y_s) <= slop + 1e-9, (y_a, y_s)


def test_piles_with_sleeping_have_the_same_packing():
    assert_same_packing("engine", "sleep_time", (None, 0.05))
