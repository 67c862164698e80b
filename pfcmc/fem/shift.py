"""Time-temperature superposition of the mortar: shift factors a_T and reduced frequencies.

The mortar is thermorheologically simple: its complex modulus at temperature T and frequency f is the
reference-temperature modulus at the reduced frequency ``f_r = f a_T(T)``,

    G*(f, T) = G*_ref(f a_T(T)),

with ``a_T(T_ref) = 1`` and ``a_T`` falling as T rises (a warmer mortar relaxes faster: a given frequency
looks slower). The stones are elastic and do not depend on T, so a microstructure's |E*|(f, T) is its
|E*| at the reference temperature and the frequency f_r: every (T, f) of a study is one solve at f_r.
The Prony series of the reference mixture is given at 25 C, its reference temperature.

Units: temperatures in degree Celsius (kelvin inside the Arrhenius law), frequencies Hz, activation
energy kJ/mol. The shift factor is the study's to state (the paper gives none):

* :class:`WLF`: ``log10 a_T = -C1 (T - T_ref) / (C2 + T - T_ref)`` (Williams, Landel and Ferry 1955);
* :class:`Arrhenius`: ``log10 a_T = Ea / (R ln 10) (1 / T - 1 / T_ref)``, T in kelvin;
* :class:`Polynomial`: ``log10 a_T = a1 (T - T_ref) + a2 (T - T_ref)^2`` (the second-order polynomial
  of mechanistic-empirical design practice).

:data:`EXAMPLE_SHIFT` is an example set for asphalt binders taken from the literature (WLF with
C1 = 19, C2 = 92 C: Christensen and Anderson 1992, SHRP binder master curves), referred to 25 C; it is
an example for trying the feature, not a property of the paper's mortar.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

#: gas constant [J / (mol K)]
R_J_PER_MOL_K = 8.314462618
#: 0 degree Celsius in kelvin
KELVIN_0C = 273.15


def _finite(field: str, v, allowed: str = "a finite number") -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ConfigError(field, v, allowed) from None
    if not math.isfinite(x):
        raise ConfigError(field, v, allowed)
    return x


@dataclass(frozen=True)
class WLF:
    """Williams-Landel-Ferry shift: ``log10 a_T = -C1 (T - T_ref) / (C2 + T - T_ref)``.

    C1 [1] > 0, C2 [degree C] > 0, T_ref [degree C]. Defined for T > T_ref - C2 (the law's pole).
    """

    C1: float
    C2: float
    T_ref: float = 25.0

    def __post_init__(self):
        for name in ("C1", "C2"):
            object.__setattr__(self, name, _finite(f"fem.shift.{name}", getattr(self, name)))
            if getattr(self, name) <= 0:
                raise ConfigError(f"fem.shift.{name}", getattr(self, name), "a number > 0")
        object.__setattr__(self, "T_ref", _finite("fem.shift.T_ref", self.T_ref, "a temperature in degree C"))

    def log10_aT(self, T) -> np.ndarray:
        d = np.asarray(T, float) - self.T_ref
        if np.any(self.C2 + d <= 0):
            raise ConfigError("fem.temperatures", T, f"temperatures above T_ref - C2 = {self.T_ref - self.C2:g} C "
                              "(the WLF law's pole)")
        return -self.C1 * d / (self.C2 + d)


@dataclass(frozen=True)
class Arrhenius:
    """Arrhenius shift: ``log10 a_T = Ea / (R ln 10) (1 / T - 1 / T_ref)``, temperatures in kelvin.

    Ea [kJ/mol] > 0 (the activation energy), T_ref [degree C].
    """

    Ea: float
    T_ref: float = 25.0

    def __post_init__(self):
        object.__setattr__(self, "Ea", _finite("fem.shift.Ea", self.Ea, "an activation energy in kJ/mol"))
        if self.Ea <= 0:
            raise ConfigError("fem.shift.Ea", self.Ea, "an activation energy > 0 kJ/mol")
        object.__setattr__(self, "T_ref", _finite("fem.shift.T_ref", self.T_ref, "a temperature in degree C"))

    def log10_aT(self, T) -> np.ndarray:
        Tk = np.asarray(T, float) + KELVIN_0C
        if np.any(Tk <= 0):
            raise ConfigError("fem.temperatures", T, "temperatures above absolute zero")
        return 1e3 * self.Ea / (R_J_PER_MOL_K * math.log(10.0)) * (1.0 / Tk - 1.0 / (self.T_ref + KELVIN_0C))


@dataclass(frozen=True)
class Polynomial:
    """Second-order polynomial shift: ``log10 a_T = a1 (T - T_ref) + a2 (T - T_ref)^2``.

    a1 [1/degree C], a2 [1/degree C^2], T_ref [degree C]; a_T must fall as T rises over the temperatures
    asked for (checked by :func:`reduced_frequencies`).
    """

    a1: float
    a2: float = 0.0
    T_ref: float = 25.0

    def __post_init__(self):
        for name in ("a1", "a2", "T_ref"):
            object.__setattr__(self, name, _finite(f"fem.shift.{name}", getattr(self, name)))

    def log10_aT(self, T) -> np.ndarray:
        d = np.asarray(T, float) - self.T_ref
        return self.a1 * d + self.a2 * d * d


#: the shift-factor laws by the name a study gives (fem.shift.model)
MODELS = {"wlf": WLF, "arrhenius": Arrhenius, "polynomial": Polynomial}

#: an example shift for asphalt binders (module doc): WLF, C1 = 19, C2 = 92 C, referred to 25 C
EXAMPLE_SHIFT = WLF(C1=19.0, C2=92.0, T_ref=25.0)


def shift_from(spec: dict):
    """A shift law from a study's ``fem.shift`` mapping ``{model: wlf | arrhenius | polynomial, ...}``."""
    spec = dict(spec)
    name = spec.pop("model", None)
    if name not in MODELS:
        raise ConfigError("fem.shift.model", name, f"one of {sorted(MODELS)}")
    try:
        return MODELS[name](**spec)
    except TypeError as exc:
        raise ConfigError(f"fem.shift ({name})", spec, f"the parameters of {MODELS[name].__name__}: "
                          f"{MODELS[name].__dataclass_fields__.keys()} ({exc})") from None


def reduced_frequencies(shift, temperatures, frequencies) -> np.ndarray:
    """(n_T, n_f) reduced frequencies ``f a_T(T)`` [Hz] at the shift's reference temperature.

    Refuses a law whose a_T does not fall as T rises over ``temperatures`` (a warmer mortar must look
    slower), or non-positive frequencies.
    """
    T = np.asarray(temperatures, float).ravel()
    f = np.asarray(frequencies, float).ravel()
    if np.any(~(f > 0)):
        raise ConfigError("fem.frequencies", frequencies, "frequencies > 0 Hz")
    la = np.asarray(shift.log10_aT(T), float)
    order = np.argsort(T)
    if len(T) > 1 and np.any(np.diff(la[order]) >= 0):
        raise ConfigError("fem.shift", shift, "a shift factor that falls as the temperature rises over "
                          f"{sorted(T.tolist())} C")
    return 10.0 ** la[:, None] * f[None, :]
