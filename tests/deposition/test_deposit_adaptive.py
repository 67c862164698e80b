"""Adaptive time step of the deposition stage (``DepositParams.adaptive_dt``).

- The step rule: analytic values of :func:`adaptive_step` (speed bound
  (1 + e) v + g T, displacement courant x w_min, clipped to [fixed step, cap])
  and the cap g dt^2 = slop.
- A 1 mm square dropped 200 mm onto the floor ends where the fixed-step run puts it (to
  within the collision slop) in fewer steps, and the simulated time adds up.
- Piles deposited with either step have the same packing fraction within
  seed-to-seed noise (3 seeds) and core overlaps inside the tolerance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.deposition.engine import DepositParams, adaptive_step, adaptive_step_cap, deposit

from _pile_compare import assert_same_packing
from pfcmc.errors import ConfigError
from pfcmc.units import GRAVITY_MM_S2


def test_adaptive_step_rule():
    p = DepositParams(restitution=0.3, engine={"courant": 0.5}, settling={"sample_every": 0.005})
    w = 1.0
    # at rest: only gravity over one sample period bounds the speed
    v0 = GRAVITY_MM_S2 * 0.005
    assert adaptive_step(0.0, w, 1e-6, 1.0, p) == pytest.approx(0.5 * w / v0)
    # moving: (1 + e) v + g T
    assert adaptive_step(1000.0, w, 1e-6, 1.0, p) == pytest.approx(0.5 / (1.3 * 1000.0 + v0))
    # clipped to the fixed step from below and the cap from above
    assert adaptive_step(1e6, w, 2e-4, 1.0, p) == 2e-4
    assert adaptive_step(0.0, w, 1e-6, 3e-4, p) == 3e-4
    assert adaptive_step_cap(0.003) == pytest.approx(math.sqrt(0.003 / GRAVITY_MM_S2))
    assert GRAVITY_MM_S2 * adaptive_step_cap(0.003) ** 2 == pytest.approx(0.003)
    with pytest.raises(ConfigError):
        DepositParams(engine={"adaptive_dt": "yes"})
    with pytest.raises(ConfigError):  # frictionless piles sink at the larger steps (results/bench_deposit.md)
        DepositParams(friction=0.0, engine={"adaptive_dt": True})


def _square(dh):
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) + [0.25, 0.0]
    a = AggregateSet(vertices=(sq,), size=np.array([1.0]), size_class=np.zeros(1, np.int64), box=(1.5, 10.0),
                     AI=np.zeros(1), FI=np.zeros(1), meta={})
    return a, DepositParams(drop_height=dh, film=0.06, box={"width": 1.5, "window": (1.5, 0.5), "floor_margin": 0.0},
                            settling={"max_time": 1.0})


def test_dropped_square_rests_where_the_fixed_step_puts_it():
    a, p = _square(200.0)  # impact at ~2 m/s: fixed step 2.5e-4 s, below the cap
    fixed = deposit(a, p)
    adap = deposit(a, p.replaced(engine={"adaptive_dt": True}))
    slop = 0.1 * p.film / 2
    for pk in (fixed, adap):
        assert pk.diagnostics.settled
    y_f = np.asarray(fixed.polygons[0])[:, 1].min()
    y_a = np.asarray(adap.polygons[0])[:, 1].min()
    assert y_a == pytest.approx(y_f, abs=slop)
    assert 0.5 * p.film < y_a < p.film + slop  # the core rests on its film, not through the floor
    assert adap.diagnostics.steps < fixed.diagnostics.steps
    # simulated time is the sum of the steps: at least steps x fixed step, at most steps x cap
    d = adap.diagnostics
    assert d.steps * d.dt <= d.simulated_time + 1e-12
    assert d.simulated_time <= d.steps * max(adaptive_step_cap(slop), d.dt) + 1e-12


def test_adaptive_keeps_packing_fraction_and_overlaps():
    assert_same_packing("engine", "adaptive_dt", (False, True))
