"""The Box2D 3 scene (bench-only third engine) builds the pymunk stage's scene.

- Two squares with a film t stacked on the floor rest 2 t apart and t above the floor (Box2D 3's
  rounded polygons, like Chipmunk's), to within Box2D's linear slop and single precision, at the
  stiffest contact it allows, and at the pymunk stage's spacing.
- A square dropped from rest onto the floor with no restitution ends resting on it, its mass the
  true outline's (the same rest height whatever its density, no spurious rotation).
- The contact frequency is Box2D's cap, a quarter of the sub-step rate.
- Bad solver options are refused with the field named.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyb2d3")

from pfcmc.aggregates.aggregate_set import AggregateSet  # noqa: E402
from pfcmc.bench.box2d3_scene import LINEAR_SLOP, contact_hertz, deposit_box2d3  # noqa: E402
from pfcmc.deposition.engine import DepositParams, deposit  # noqa: E402
from pfcmc.errors import ConfigError  # noqa: E402


def _stack(gap_above: float = 4.5):
    sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    v = (sq + [0.25, 0.0], sq + [0.25, gap_above])
    return AggregateSet(vertices=v, size=np.array([4.0, 4.0]), size_class=np.zeros(2, np.int64),
                        box=(4.5, 10.0), AI=np.zeros(2), FI=np.zeros(2), meta={})


def _dep(t: float, **kw) -> DepositParams:
    return DepositParams(film=t, box={"width": 4.5, "window": (4.5, 1.0), "floor_margin": 0.0},
                         settling={"max_time": 0.5}, engine={"dt": 2.5e-4}, **kw)


@pytest.mark.parametrize("substeps,damping", [(4, 10.0), (8, 1.0)])
def test_stacked_squares_rest_two_films_apart(substeps, damping):
    t = 0.06
    dep = _dep(t)
    pk = deposit_box2d3(_stack(), dep, substeps=substeps, damping_ratio=damping)
    assert pk.diagnostics.settled
    lo, hi = sorted((np.asarray(p) for p in pk.polygons), key=lambda p: p[:, 1].min())
    gap = hi[:, 1].min() - lo[:, 1].max()
    # Box2D keeps touching shapes overlapping by up to its linear slop; float32 at 10 mm: ~1e-6 mm
    assert 2 * t - 2 * LINEAR_SLOP < gap < 2 * t + 1e-4
    assert t - 2 * LINEAR_SLOP < lo[:, 1].min() < t + 1e-4
    # level, not tilted: the squares' bottoms stay horizontal
    assert np.ptp(np.sort(lo[:, 1])[:2]) < 1e-4 and np.ptp(np.sort(hi[:, 1])[:2]) < 1e-4
    # the pymunk stage on the same scene rests within the two engines' slops of it
    a, b = sorted((np.asarray(p) for p in deposit(_stack(), dep).polygons), key=lambda p: p[:, 1].min())
    assert gap == pytest.approx(b[:, 1].min() - a[:, 1].max(), abs=2 * LINEAR_SLOP + dep.slop)


@pytest.mark.parametrize("density", [2650.0, 26500.0])
def test_rest_height_does_not_depend_on_density(density):
    """The rest height is set by the contact, not the load, at the stiffest contact: a tenfold
    heavier stone sinks by less than the slop (static sink of a soft contact, g / omega^2, is
    1e-5 mm here)."""
    t = 0.06
    one = AggregateSet(vertices=(np.array([[0.25, 0], [4.25, 0], [4.25, 4], [0.25, 4]], float),),
                       size=np.array([4.0]), size_class=np.zeros(1, np.int64), box=(4.5, 10.0),
                       AI=np.zeros(1), FI=np.zeros(1), meta={})
    pk = deposit_box2d3(one, _dep(t, density=density, restitution=0.0))
    assert pk.diagnostics.settled
    assert t - 2 * LINEAR_SLOP < np.asarray(pk.polygons[0])[:, 1].min() < t + 1e-4


def test_contact_frequency_is_the_box2d_cap():
    assert contact_hertz(2.5e-4, 4) == pytest.approx(4000.0)
    assert contact_hertz(2.5e-4, 8) == pytest.approx(2 * contact_hertz(2.5e-4, 4))


@pytest.mark.parametrize("kw,field", [({"substeps": 0}, "box2d3.substeps"), ({"damping_ratio": 0.0}, "box2d3.damping_ratio")])
def test_bad_solver_options_name_the_field(kw, field):
    with pytest.raises(ConfigError) as err:
        deposit_box2d3(_stack(), _dep(0.06), **kw)
    assert field in str(err.value)


def test_the_bench_refuses_an_option_the_engine_lacks():
    from pfcmc.bench.deposit import run

    with pytest.raises(ConfigError) as err:
        run({"cases": [{"name": "x", "n_particles": 5, "engine": "box2d3", "engine_options": {"iterations": 3}}]})
    assert "engine_options" in str(err.value) and "substeps" in str(err.value)
