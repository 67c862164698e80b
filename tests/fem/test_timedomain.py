"""Time-domain Prony solver against the frequency-domain solve and closed forms."""
import numpy as np
import pytest

from pfcmc.errors import ConfigError
from pfcmc.fem.modulus import FemParams, solve
from pfcmc.fem.materials import Prony, paper_mortar
from pfcmc.fem.timedomain import TimeDomainParams, solve_time_domain
from _fe_meshes import checkerboard, grid, uniaxial_stress_modulus

TD = TimeDomainParams(steps_per_cycle=100, cycles=4, fit_cycles=1)


@pytest.mark.parametrize("order", [1, 3])
@pytest.mark.parametrize("f", [0.01, 10.0])
def test_time_domain_matches_frequency_domain(f, order):
    """Also for P3: its condensed bubble holds in the time domain too (mortar forces are a scalar filter of Km u)."""
    mesh = checkerboard(1, nx=12, ny=18)
    ref = solve(mesh, [f], FemParams(order=order))
    x = solve_time_domain(mesh, f, FemParams(order=order), td=TD)
    assert x.E_abs == pytest.approx(ref.E_abs[0], rel=1e-2)
    assert x.phase_angle == pytest.approx(ref.phase_angle[0], abs=0.2)
    assert x.fit_rms < 1e-3


def test_homogeneous_mortar_bar_follows_prony_closed_form():
    """Plane-stress mortar bar on rollers: E* = 2 (1 + nu) G*(w), from the series alone."""
    m = Prony(rho=(0.02, 0.3), G=(50.0, 20.0), G_inf=2.0, nu=0.4)
    mesh = grid(2, 3, phase_fn=lambda c: np.ones(len(c)))
    f = 3.0
    x = solve_time_domain(mesh, f, FemParams(plane="stress", support="rollers"),
                          TimeDomainParams(steps_per_cycle=200, cycles=10, fit_cycles=2), mortar=m)
    expect = uniaxial_stress_modulus(m.G_star(f), m.nu, "stress")
    assert x.E_abs == pytest.approx(abs(expect), rel=2e-3)
    assert x.phase_angle == pytest.approx(np.degrees(np.angle(expect)), abs=0.1)


def test_error_falls_with_time_step():
    mesh = checkerboard(2, nx=6, ny=9)
    ref = solve(mesh, [10.0]).E_abs[0]
    errs = [abs(solve_time_domain(mesh, 10.0, td=TimeDomainParams(steps_per_cycle=n, cycles=4, fit_cycles=1)).E_abs
                - ref) for n in (16, 64)]
    assert errs[1] < errs[0] / 4


def test_time_domain_validation():
    with pytest.raises(ConfigError):
        TimeDomainParams(steps_per_cycle=2)
    with pytest.raises(ConfigError):
        TimeDomainParams(cycles=2, fit_cycles=3)
    with pytest.raises(ConfigError):
        solve_time_domain(grid(2, 2), 0.0, mortar=paper_mortar())
