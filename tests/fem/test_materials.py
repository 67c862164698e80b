"""Materials: Prony complex modulus against independent computations."""
import numpy as np
import pytest
from scipy import integrate

from pfcmc.errors import ConfigError
from pfcmc.fem.materials import Elastic, Prony, bulk_over_shear, lame_over_shear, paper_aggregate, paper_mortar


def test_paper_constants_in_mpa():
    m = paper_mortar()
    assert len(m.rho) == 13
    # the paper: G_0 = 2.10e9 Pa (rounded), G_inf = 800 Pa
    assert m.G0 == pytest.approx(2.10e3, rel=3e-3)
    assert m.G_inf == pytest.approx(800e-6)
    assert m.nu == 0.40
    a = paper_aggregate()
    assert (a.E, a.nu) == (10_000.0, 0.25)
    assert a.G == pytest.approx(4000.0)


def test_limits_of_complex_modulus():
    m = paper_mortar()
    # f -> 0: long-term modulus; f -> inf: glassy modulus
    assert m.G_star(0.0).real == pytest.approx(m.G_inf)
    assert abs(m.G_star(1e14) - m.G0) / m.G0 < 1e-6


def test_complex_modulus_equals_fourier_transform_of_relaxation():
    """G*(w) = G_inf + i w int_0^inf (G(t) - G_inf) exp(-i w t) dt, integrated numerically."""
    m = Prony(rho=(0.05, 0.7), G=(300.0, 120.0), G_inf=5.0, nu=0.4)
    for f in (0.3, 2.0, 10.0):
        w = 2 * np.pi * f
        g = lambda t: m.relaxation(t) - m.G_inf  # noqa: E731
        re = integrate.quad(lambda t: g(t) * np.cos(w * t), 0, 40, limit=2000)[0]
        im = -integrate.quad(lambda t: g(t) * np.sin(w * t), 0, 40, limit=2000)[0]
        expect = m.G_inf + 1j * w * (re + 1j * im)
        assert m.G_star(f) == pytest.approx(expect, rel=1e-6)


def test_storage_rises_and_loss_positive():
    m = paper_mortar()
    f = np.logspace(-3, 3, 40)
    G = m.G_star(f)
    assert np.all(np.diff(G.real) > 0)
    assert np.all(G.imag > 0)


def test_constant_poisson_ratios():
    nu = 0.4
    # K = 2G(1+nu)/(3(1-2nu)); E = 2G(1+nu): E/(3K) = 1 - 2 nu
    assert 2 * (1 + nu) / (3 * bulk_over_shear(nu)) == pytest.approx(1 - 2 * nu)
    m = paper_mortar()
    assert m.E_star(10.0) / (3 * m.K_star(10.0)) == pytest.approx(1 - 2 * nu)
    # plane stress: lambda* = 2 lam mu / (lam + 2 mu)
    lam = lame_over_shear(nu, "strain")
    assert lame_over_shear(nu, "stress") == pytest.approx(2 * lam / (lam + 2))


@pytest.mark.parametrize(
    "kwargs",
    [dict(rho=(1.0,), G=(-1.0,), G_inf=1.0), dict(rho=(0.0,), G=(1.0,), G_inf=1.0),
     dict(rho=(1.0, 2.0), G=(1.0,), G_inf=1.0), dict(rho=(1.0,), G=(1.0,), G_inf=1.0, nu=0.5)],
)
def test_prony_validation(kwargs):
    with pytest.raises(ConfigError):
        Prony(**kwargs)


def test_elastic_validation_and_bad_frequency():
    with pytest.raises(ConfigError):
        Elastic(E=-1.0, nu=0.2)
    with pytest.raises(ConfigError):
        paper_mortar().G_star(-1.0)
