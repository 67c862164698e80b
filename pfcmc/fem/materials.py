"""Constitutive laws of the two meshed phases (units: MPa, s, Hz).

* Mortar: linear viscoelastic, isotropic, shear relaxation modulus as a Prony
  series ``G(t) = G_inf + sum_i G_i exp(-t / rho_i)`` (the paper, 25 C).
  Its complex shear modulus at angular frequency ``w = 2 pi f`` is

      G*(w) = G_inf + sum_i G_i (i w rho_i) / (1 + i w rho_i).

  Assumption (constant Poisson ratio): the paper gives only the shear
  relaxation function and nu = 0.40, so the bulk relaxation function is taken
  proportional to the shear one, ``K*(w) = G*(w) 2 (1 + nu) / (3 (1 - 2 nu))``.
  Every elastic constant of the mortar is then ``G*(w)`` times a real number,
  which is what lets the FEM stage assemble a single unit-shear-modulus mortar
  stiffness and scale it by ``G*(w)`` (see :mod:`pfcmc.fem.modulus`). Physically it
  means the mortar's volumetric and deviatoric responses relax with the same
  spectrum; for a bitumen-rich mortar far above its glass transition the bulk
  modulus actually relaxes less, so this is the simplest closure consistent
  with the data given, not a measured property.
* Aggregates: linear elastic isotropic, E = 10,000 MPa, nu = 0.25.

Moduli are MPa; the paper's Prony coefficients are in Pa and are converted
with :data:`pfcmc.units.PA`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..units import PA

#: the paper's Prony table: relaxation times rho_i [s]
PAPER_RHO_S = (1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10)
#: the paper's Prony table: G_i [Pa]
PAPER_G_PA = (1.37e9, 4.13e8, 3.13e8, 1.00e5, 8.51e4, 9.85e3, 9.98e2, 1.00e2, 1.00e1, 1.00e-1, 1.00e-2, 1.00e-3, 1.00e-4)
#: the paper: long-term shear modulus G_inf [Pa]
PAPER_G_INF_PA = 800.0
#: the paper: instantaneous shear modulus G_0 [Pa] (as printed; the table sums to 2.096e9)
PAPER_G0_PA = 2.10e9


def _check_nu(nu: float, field: str) -> float:
    nu = float(nu)
    if not (-1.0 < nu < 0.5):
        raise ConfigError(field, nu, "a Poisson ratio -1 < nu < 0.5")
    return nu


def bulk_over_shear(nu: float) -> float:
    """K/G = 2 (1 + nu) / (3 (1 - 2 nu)) for an isotropic solid (3D bulk modulus)."""
    return 2.0 * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))


def lame_over_shear(nu: float, plane: str = "strain") -> float:
    """lambda/G of the in-plane constitutive law.

    Plane strain: lambda/G = 2 nu / (1 - 2 nu) (3D Lame constant).
    Plane stress: lambda*/G = 2 nu / (1 - nu) (the reduced constant
    2 lambda mu / (lambda + 2 mu) divided by mu).
    """
    if plane == "strain":
        return 2.0 * nu / (1.0 - 2.0 * nu)
    if plane == "stress":
        return 2.0 * nu / (1.0 - nu)
    raise ConfigError("plane", plane, "'strain' or 'stress'")


@dataclass(frozen=True)
class Elastic:
    """Linear elastic isotropic solid. ``E`` in MPa, ``nu`` dimensionless."""

    E: float
    nu: float

    def __post_init__(self):
        E = float(self.E)
        if not (np.isfinite(E) and E > 0):
            raise ConfigError("Elastic.E", self.E, "a finite Young's modulus > 0 MPa")
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "nu", _check_nu(self.nu, "Elastic.nu"))

    @property
    def G(self) -> float:
        """Shear modulus, MPa."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def K(self) -> float:
        """Bulk modulus (3D), MPa."""
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    def G_star(self, frequency) -> np.ndarray:
        """Frequency-independent complex shear modulus (zero loss), MPa."""
        f = np.asarray(frequency, dtype=float)
        return np.full(f.shape, self.G, dtype=complex)


@dataclass(frozen=True)
class Prony:
    """Linear viscoelastic isotropic solid: Prony series in shear, constant Poisson ratio.

    Attributes
    ----------
    rho : tuple of float
        Relaxation times rho_i, s (> 0).
    G : tuple of float
        Prony weights G_i, MPa (>= 0).
    G_inf : float
        Long-term (equilibrium) shear modulus, MPa (>= 0; > 0 keeps the
        quasi-static problem non-singular at zero frequency).
    nu : float
        Constant Poisson ratio (see the module's assumption).
    """

    rho: tuple
    G: tuple
    G_inf: float
    nu: float = 0.40

    def __post_init__(self):
        rho = tuple(float(r) for r in self.rho)
        G = tuple(float(g) for g in self.G)
        if len(rho) != len(G) or len(rho) == 0:
            raise ConfigError("Prony.rho/G", (len(rho), len(G)), "two sequences of the same non-zero length")
        if not all(np.isfinite(r) and r > 0 for r in rho):
            raise ConfigError("Prony.rho", rho, "relaxation times > 0 s")
        if not all(np.isfinite(g) and g >= 0 for g in G):
            raise ConfigError("Prony.G", G, "Prony weights >= 0 MPa")
        G_inf = float(self.G_inf)
        if not (np.isfinite(G_inf) and G_inf >= 0):
            raise ConfigError("Prony.G_inf", self.G_inf, "a long-term modulus >= 0 MPa")
        if G_inf + sum(G) <= 0:
            raise ConfigError("Prony.G", G, "a non-zero instantaneous modulus")
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "G_inf", G_inf)
        object.__setattr__(self, "nu", _check_nu(self.nu, "Prony.nu"))

    @property
    def G0(self) -> float:
        """Instantaneous (glassy) shear modulus G_inf + sum G_i, MPa."""
        return self.G_inf + sum(self.G)

    def relaxation(self, t) -> np.ndarray:
        """Shear relaxation modulus G(t), MPa, t in s (t >= 0)."""
        t = np.asarray(t, dtype=float)
        out = np.full(t.shape, self.G_inf)
        for r, g in zip(self.rho, self.G):
            out = out + g * np.exp(-t / r)
        return out

    def G_star(self, frequency) -> np.ndarray:
        """Complex shear modulus G*(2 pi f), MPa; ``frequency`` in Hz (>= 0)."""
        f = np.asarray(frequency, dtype=float)
        if np.any(~np.isfinite(f)) or np.any(f < 0):
            raise ConfigError("frequency", f.tolist(), "finite frequencies >= 0 Hz")
        iw = 1j * 2.0 * np.pi * f[..., None]
        rho = np.asarray(self.rho)
        g = np.asarray(self.G)
        x = iw * rho
        return self.G_inf + np.sum(g * x / (1.0 + x), axis=-1)

    def K_star(self, frequency) -> np.ndarray:
        """Complex bulk modulus under the constant-Poisson assumption, MPa."""
        return self.G_star(frequency) * bulk_over_shear(self.nu)

    def E_star(self, frequency) -> np.ndarray:
        """Complex Young's modulus 2 (1 + nu) G*, MPa."""
        return self.G_star(frequency) * 2.0 * (1.0 + self.nu)


def paper_mortar() -> Prony:
    """The paper's mortar at 25 C (the paper's Prony table, Pa -> MPa, nu = 0.40).

    The paper prints G_0 = 2.10e9 Pa; the table's weights plus G_inf sum to
    2.0962e9 Pa, i.e. the printed G_0 is the rounded sum. We use the table.
    """
    return Prony(
        rho=PAPER_RHO_S,
        G=tuple(g * PA for g in PAPER_G_PA),
        G_inf=PAPER_G_INF_PA * PA,
        nu=0.40,
    )


def paper_aggregate() -> Elastic:
    """The paper's sandstone aggregates: E = 10,000 MPa, nu = 0.25."""
    return Elastic(E=10_000.0, nu=0.25)
