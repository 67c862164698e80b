"""Shift factors of the mortar (time-temperature superposition) against their closed forms."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pfcmc.errors import ConfigError
from pfcmc.fem.shift import (EXAMPLE_SHIFT, WLF, Arrhenius, Polynomial, R_J_PER_MOL_K, reduced_frequencies,
                             shift_from)


@pytest.mark.parametrize("law", [WLF(19.0, 92.0), Arrhenius(200.0), Polynomial(-0.12, 6e-4)])
def test_reference_temperature_is_unshifted_and_warmer_is_slower(law):
    assert float(law.log10_aT(25.0)) == pytest.approx(0.0, abs=1e-15)
    T = np.array([-10.0, 4.4, 21.1, 25.0, 37.8, 54.4])
    assert np.all(np.diff(law.log10_aT(T)) < 0)


def test_closed_forms():
    # WLF at 54.4 C, C1 19, C2 92: -19 x 29.4 / 121.4
    assert float(WLF(19.0, 92.0).log10_aT(54.4)) == pytest.approx(-19 * 29.4 / 121.4, rel=1e-12)
    # Arrhenius, 200 kJ/mol, 35 C against 25 C
    expect = 200e3 / (R_J_PER_MOL_K * math.log(10)) * (1 / 308.15 - 1 / 298.15)
    assert float(Arrhenius(200.0).log10_aT(35.0)) == pytest.approx(expect, rel=1e-12)
    assert float(Polynomial(-0.1, 0.001).log10_aT(35.0)) == pytest.approx(-1.0 + 0.1, rel=1e-12)


def test_reduced_frequencies_grid():
    fr = reduced_frequencies(EXAMPLE_SHIFT, [4.4, 25.0, 54.4], [0.1, 10.0])
    assert fr.shape == (3, 2)
    np.testing.assert_allclose(fr[1], [0.1, 10.0])
    np.testing.assert_allclose(fr[:, 1] / fr[:, 0], 100.0)  # a_T multiplies every frequency alike
    assert fr[0, 0] > fr[1, 0] > fr[2, 0]


def test_bad_laws_and_temperatures_are_refused_by_name():
    with pytest.raises(ConfigError, match="fem.shift.C1"):
        WLF(-1.0, 92.0)
    with pytest.raises(ConfigError, match="pole"):
        WLF(19.0, 92.0).log10_aT(-70.0)
    with pytest.raises(ConfigError, match="falls as the temperature rises"):
        reduced_frequencies(Polynomial(0.1), [10.0, 40.0], [1.0])  # a_T rising with T
    with pytest.raises(ConfigError, match="fem.shift.model"):
        shift_from({"model": "vft"})
    assert shift_from({"model": "wlf", "C1": 19, "C2": 92}) == WLF(19.0, 92.0, 25.0)
