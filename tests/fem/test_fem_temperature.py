"""The FE test over temperature: the mortar at reduced frequencies from the coldest to the hottest test
temperature (AASHTO grid, the example WLF shift), where the stones are up to 1e7 times stiffer than the
mortar. Analytic cases, bounds, the sweep against the direct solve, and the phase angle at the extremes."""
from __future__ import annotations

import numpy as np
import pytest

from pfcmc.fem.modulus import FemParams, solve
from pfcmc.fem.shift import EXAMPLE_SHIFT, reduced_frequencies
from _fe_meshes import (MORTAR, STONE, block, checkerboard, grid, phases_moduli, uniaxial_strain_modulus,
                        uniaxial_stress_modulus)

FR = reduced_frequencies(EXAMPLE_SHIFT, [-10.0, 4.4, 21.1, 37.8, 54.4], [0.1, 25.0])
#: the mortar's rubbery limit (G_inf = 800 Pa), 54.4 C at 0.1 Hz, and -10 C at 25 Hz
EXTREMES = np.array([1e-12, FR.min(), FR.max()])


def test_the_extremes_reach_a_contrast_of_millions():
    Ea, Em = phases_moduli(EXTREMES, "stress", uniaxial_stress_modulus)
    contrast = np.abs(Ea / Em)
    assert contrast[0] > 4e6  # 10,000 MPa against 2 (1.4) x 800 Pa
    assert contrast[1] > 5e5 and contrast[2] < 2  # hot: rubbery mortar; cold: glassy, near the stones


@pytest.mark.parametrize("order", [2, 3])
def test_a_mortar_block_is_the_mortar_at_the_reduced_frequency(order):
    """One phase, bottom on rollers, rigid platen, free sides: uniaxial stress, |E*| = 2 (1 + nu) G*(f_r)."""
    mesh = grid(3, 5, phase_fn=lambda c: np.ones(len(c), bool))
    r = solve(mesh, EXTREMES, FemParams(order=order, plane="stress", support="rollers", top="platen", solver={"method": "direct"}), mortar=MORTAR, aggregate=STONE)
    np.testing.assert_allclose(r.E_star, uniaxial_stress_modulus(MORTAR.G_star(EXTREMES), MORTAR.nu, "stress"),
                               rtol=1e-9)


@pytest.mark.parametrize("solver", ["sweep", "direct"])
def test_series_layers_stay_exact_at_the_extremes(solver):
    """Stone slabs with two mortar layers, uniaxial strain: the Reuss mean, exactly, at 1e7 contrast."""
    ys = np.array([0, 1.5, 2.0, 2.03, 4.0, 6.0, 6.5, 9.0, 10.0])
    lay = lambda c: ((c[:, 1] > 2.0) & (c[:, 1] < 2.03)) | ((c[:, 1] > 6.0) & (c[:, 1] < 6.5))  # noqa: E731
    mesh = block(np.linspace(0, 5, 4), ys, phase_fn=lay)
    fm = (0.03 + 0.5) / 10.0
    r = solve(mesh, EXTREMES, FemParams(order=3, plane="stress", support="rollers", sides="rollers", solver={"method": solver}),
              mortar=MORTAR, aggregate=STONE)
    Ma, Mm = phases_moduli(EXTREMES, "stress", uniaxial_strain_modulus)
    np.testing.assert_allclose(r.E_star, 1 / ((1 - fm) / Ma + fm / Mm), rtol=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_random_windows_are_finite_bounded_and_the_sweep_agrees_with_the_direct_solve(seed):
    mesh = checkerboard(seed)
    a = np.abs(mesh.element_areas())
    fm = a[mesh.phase == 1].sum() / a.sum()
    f = np.sort(np.r_[1e-12, FR.ravel()])
    sw = solve(mesh, f, FemParams(order=3), mortar=MORTAR, aggregate=STONE)
    di = solve(mesh, f, FemParams(order=3, solver={"method": "direct"}), mortar=MORTAR, aggregate=STONE)
    assert np.all(np.isfinite(sw.E_star))
    # the sweep accepts each frequency on a certified compliance bound of 1e-6: |E*| to that
    np.testing.assert_allclose(sw.E_abs, di.E_abs, rtol=2e-6)
    Ea, Em = phases_moduli(f, "stress", uniaxial_stress_modulus)
    Ma, Mm = phases_moduli(f, "stress", uniaxial_strain_modulus)
    assert np.all(di.E_abs >= np.abs(1 / ((1 - fm) / Ea + fm / Em)) * (1 - 1e-9))
    assert np.all(di.E_abs <= np.abs((1 - fm) * Ma + fm * Mm) * (1 + 1e-9))
    # stiffer at every higher reduced frequency, until the glassy mortar stops changing (to round-off)
    assert np.all(np.diff(di.E_abs) > -1e-9 * di.E_abs[-1])


def test_phase_angle_lies_between_the_stones_and_the_mortar_and_vanishes_when_glassy():
    """An elastic phase joined to a viscoelastic one lags less than the viscoelastic one alone; at the cold
    extreme the mortar is glassy (its phase under a degree) and so is the window."""
    mesh = checkerboard(1)
    f = np.sort(FR.ravel())
    r = solve(mesh, f, FemParams(order=3, solver={"method": "direct"}), mortar=MORTAR, aggregate=STONE)
    phi_m = np.degrees(np.angle(MORTAR.G_star(f)))
    assert np.all(r.phase_angle >= 0) and np.all(r.phase_angle <= phi_m + 1e-9)
    assert phi_m[-1] < 1.0 and r.phase_angle[-1] < 1.0
