"""make_packing: generator + deposition, sized from the window, retry when short; full-size hard cases (slow)."""
from __future__ import annotations

import numpy as np
import pytest

from pfcmc.deposition.engine import (DepositParams, core_overlaps, deposit, first_set_area, make_packing,
                                    sized_set)
from pfcmc.aggregates.generator import GeneratorParams, generate
from pfcmc.aggregates.shapes import ShapeParams


def _small(**kw):
    """A 30 mm box, 12 mm window 3 mm up, 6 mm allowance, 1 s cap; ``kw``: DepositParams.replaced changes."""
    return DepositParams(box={"width": 30.0, "window": (30.0, 12.0), "floor_margin": 3.0},
                         sizing={"height_allowance": 6.0}, settling={"max_time": 1.0}).replaced(**kw)


def _gen(**kw):
    # small stones only (cut-off 1.18, top classes capped by the 30 mm box through the gradation's small end)
    return GeneratorParams(box=(30.0, 80.0), **kw)


def test_make_packing_window_under_surface_and_deterministic():
    dep = _small()
    a = make_packing(_gen(), dep, 3)
    b = make_packing(_gen(), dep, 3)
    d = a.diagnostics
    assert d.surface >= a.window[3]
    assert a.window == (0.0, 3.0, 30.0, 15.0)
    assert all(np.array_equal(p, q) for p, q in zip(a.polygons, b.polygons))
    assert d.n_attempts == b.diagnostics.n_attempts >= 1


def test_make_packing_retries_with_more_stones_when_short():
    # an optimistic packing estimate (0.98) sizes the first set too small on purpose
    dep = _small(sizing={"packing_estimate": 0.98, "height_allowance": 0.0})
    p = make_packing(_gen(), dep, 5)
    assert p.diagnostics.n_attempts >= 2
    assert p.diagnostics.surface >= p.window[3]


def test_a_second_engine_follows_the_same_retry_rule():
    """The benchmarks hand make_packing another engine's deposit function: every attempt goes to it, and
    with the stage's own function passed in the packing is the default's bit for bit."""
    dep = _small(sizing={"packing_estimate": 0.98, "height_allowance": 0.0})
    calls = []

    def counted(aggs, d):
        calls.append(len(aggs))
        return deposit(aggs, d)

    p = make_packing(_gen(), dep, 5, deposit_fn=counted)
    q = make_packing(_gen(), dep, 5)
    assert len(calls) == p.diagnostics.n_attempts >= 2
    assert calls == sorted(calls) and calls[0] < calls[-1]  # each retry has more stones
    assert all(np.array_equal(a, b) for a, b in zip(p.polygons, q.polygons)) and len(p.polygons) == len(q.polygons)


def test_a_given_first_set_follows_the_same_retry_rule():
    """The study passes its generate stage's set as the first one; with the set make_packing would have
    drawn, both retry alike (a pile that comes out short), to the same packing bit for bit."""
    dep = _small(sizing={"packing_estimate": 0.98, "height_allowance": 0.0})
    first = generate(sized_set(_gen(), first_set_area(dep)), 5)
    a = make_packing(_gen(), dep, 5)
    b = make_packing(_gen(), dep, 5, first=first)
    assert a.diagnostics.n_attempts == b.diagnostics.n_attempts >= 2
    assert all(np.array_equal(p, q) for p, q in zip(a.polygons, b.polygons))


def test_box_width_mismatch_is_config_error():
    from pfcmc.errors import ConfigError

    with pytest.raises(ConfigError):
        make_packing(GeneratorParams(box=(50.0, 300.0)), DepositParams(), 0)


# ------------------------------------------------------------------ full-size hard cases
def _full_checks(aggs, dep, pk):
    d = pk.diagnostics
    tol = dep.tolerance(d.min_width)
    allv = np.concatenate(pk.polygons)
    assert allv[:, 0].min() >= -tol and allv[:, 0].max() <= dep.box.width + tol and allv[:, 1].min() >= -tol
    assert d.max_wall_penetration <= tol
    _, depth = core_overlaps(pk.polygons)
    assert (depth.max() if len(depth) else 0.0) <= tol
    assert np.isfinite(d.kinetic_energy)
    assert d.settled or d.simulated_time >= dep.settling.max_time - d.dt
    if d.settled:
        assert d.residual_speed < d.settle_speed


@pytest.mark.slow
@pytest.mark.parametrize("kw", [
    pytest.param(dict(friction=0.0), marks=pytest.mark.xfail(
        strict=True, reason="known limitation (docs/model.md, Overlaps): frictionless bare piles keep core "
        "overlaps above the tolerance, 28 um here, which the engine reports as penetrations")),
    dict(friction=0.7), dict(drop_height=50.0), dict(drop_height=0.0, friction=0.35)], ids=str)
def test_full_size_hard_cases(kw):
    dep = DepositParams(box={"window": (100.0, 40.0)}, **kw)
    aggs = generate(GeneratorParams(n_particles=300), 1)
    _full_checks(aggs, dep, deposit(aggs, dep))


@pytest.mark.slow
def test_slivers_full_size():
    gen = GeneratorParams(n_particles=250, shape=ShapeParams(elong=2.6))
    dep = DepositParams(box={"window": (100.0, 30.0)})
    aggs = generate(gen, 2)
    _full_checks(aggs, dep, deposit(aggs, dep))


@pytest.mark.slow
def test_thousand_particles():
    aggs = generate(GeneratorParams(n_particles=1000, box=(100.0, 600.0)), 0)
    dep = DepositParams(box={"window": (100.0, 150.0)}, engine={"shape_model": "hull"}, settling={"max_time": 2.5})
    _full_checks(aggs, dep, deposit(aggs, dep))


@pytest.mark.slow
def test_disks_section2_box_frictionless():
    aggs = generate(GeneratorParams(n_particles=200, box=(60.0, 200.0), shape=ShapeParams(kind="disk")), 0)
    dep = DepositParams(friction=0.0, box={"width": 60.0, "window": (60.0, 40.0)})
    _full_checks(aggs, dep, deposit(aggs, dep))


def test_make_packing_scales_a_fixed_particle_count():
    dep = _small(box={"window": (30.0, 10.0)})
    p = make_packing(_gen(n_particles=15), dep, 2)
    assert p.diagnostics.n_attempts >= 2  # 15 stones cannot fill 13 mm of a 30 mm box
    assert p.n > 15
    assert p.diagnostics.surface >= p.window[3]
