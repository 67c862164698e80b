"""Time-domain reference for the dynamic-modulus test (what Abaqus does in the paper).

A quasi-static viscoelastic solve under a sinusoidal top load, with the
mortar's Prony series integrated by recursive convolution (internal
variables), then the steady-state amplitude ratio stress/strain. It checks
:func:`pfcmc.fem.modulus.solve` (frequency domain) independently of the complex
algebra, and records what the time-domain route costs.

Scheme
------
Mortar stress (constant-Poisson assumption, :mod:`pfcmc.fem.materials`):
``sigma(t) = D1 [G_inf eps(t) + sum_i G_i h_i(t)]`` with ``D1`` the unit-shear
elasticity and ``h_i(t) = int_0^t exp(-(t - s)/rho_i) d eps(s)``. At the
discrete level the same holds for nodal vectors (``K_mortar`` is linear), and
for a strain history linear within each step of length ``dt``

    h_i^{n+1} = a_i h_i^n + g_i (u^{n+1} - u^n),
    a_i = exp(-dt / rho_i),  g_i = (1 - a_i) rho_i / dt,

exact for piecewise-linear histories (unconditionally stable, second-order
accurate in dt for smooth loads). Each step solves

    (K_agg + G_eff K_mortar) u^{n+1} = f^{n+1} - K_mortar sum_i G_i (a_i h_i^n - g_i u^n),
    G_eff = G_inf + sum_i G_i g_i,

with one real factorisation for the whole run (constant dt).

Load ``f(t) = f sin(w t)`` from rest; after ``cycles`` periods the strain of
the last ``fit_cycles`` periods is fitted by least squares with
``A sin(wt) + B cos(wt) + C + D t`` (the constant and the drift absorb the slow
creep transient of the long relaxation times). With ``eps^ = B - iA`` and
``sigma^ = -i sigma_bar`` (the nominal mean top stress of :mod:`pfcmc.fem.modulus`),
``E* = sigma^ / eps^``.

Units: mm, N, MPa, s, Hz.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, SolverError
from .modulus import FemParams, _factor, assemble
from .materials import Elastic, Prony, paper_aggregate, paper_mortar
from ..meshing.mesher import Mesh

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TimeDomainParams:
    """Time stepping of the reference solve.

    steps_per_cycle : time steps per load period (error ~ (2 pi / n)^2 / 12).
    cycles : load periods simulated from rest.
    fit_cycles : last periods used for the steady-state fit.
    """

    steps_per_cycle: int = 200
    cycles: int = 8
    fit_cycles: int = 2

    def __post_init__(self):
        for name, lo in (("steps_per_cycle", 8), ("cycles", 1), ("fit_cycles", 1)):
            v = getattr(self, name)
            if not (isinstance(v, (int, np.integer)) and v >= lo):
                raise ConfigError(f"timedomain.{name}", v, f"an integer >= {lo}")
        if self.fit_cycles > self.cycles:
            raise ConfigError("timedomain.fit_cycles", self.fit_cycles, f"<= cycles ({self.cycles})")


@dataclass(frozen=True, eq=False)
class TimeDomainResult:
    """Steady-state modulus of the time-domain run.

    frequency [Hz]; E_star complex [MPa]; time (nt,) [s]; strain (nt,) mean
    axial strain [1]; stress (nt,) nominal mean top stress [MPa];
    wall_s [s]; fit_rms relative rms residual of the steady-state fit [1].
    """

    frequency: float
    E_star: complex
    time: np.ndarray
    strain: np.ndarray
    stress: np.ndarray
    wall_s: float
    fit_rms: float

    @property
    def E_abs(self) -> float:
        return float(abs(self.E_star))

    @property
    def phase_angle(self) -> float:
        return float(np.degrees(np.angle(self.E_star)))


def solve_time_domain(mesh: Mesh, frequency: float, params: FemParams = FemParams(),
                      td: TimeDomainParams = TimeDomainParams(), mortar: Prony | Elastic | None = None,
                      aggregate: Elastic | None = None) -> TimeDomainResult:
    """Quasi-static time-domain solve under ``f sin(2 pi frequency t)``; see module docstring."""
    mortar = paper_mortar() if mortar is None else mortar
    aggregate = paper_aggregate() if aggregate is None else aggregate
    frequency = float(frequency)
    if not (np.isfinite(frequency) and frequency > 0):
        raise ConfigError("frequency", frequency, "a frequency > 0 Hz")
    t0 = time.perf_counter()
    sysm = assemble(mesh, params, mortar, aggregate)
    if isinstance(mortar, Prony):
        rho = np.asarray(mortar.rho)
        Gi = np.asarray(mortar.G)
        G_inf = mortar.G_inf
    else:  # elastic mortar: no memory
        rho, Gi, G_inf = np.zeros(0), np.zeros(0), mortar.G
    w = 2 * np.pi * frequency
    n = td.steps_per_cycle * td.cycles
    dt = 1.0 / (frequency * td.steps_per_cycle)
    a = np.exp(-dt / rho)
    g = -np.expm1(-dt / rho) * rho / dt  # (1 - a) rho / dt, accurate for rho >> dt
    G_eff = G_inf + float(np.sum(Gi * g))
    K = (sysm.Ka + G_eff * sysm.Km).tocsc()
    lu = _factor(K.tocsr(), params.solver.backend, params.solver.threads)  # real SPD: PARDISO Cholesky where MKL is installed
    ndof = K.shape[0]
    h = np.zeros((len(rho), ndof))
    u = np.zeros(ndof)
    t = np.arange(n + 1) * dt
    eps = np.zeros(n + 1)
    for k in range(n):
        hist = (Gi * a) @ h - float(np.sum(Gi * g)) * u  # sum_i G_i (a_i h_i - g_i u)
        rhs = sysm.f * np.sin(w * t[k + 1]) - sysm.Km @ hist
        u_new = lu.solve(rhs)
        h = a[:, None] * h + g[:, None] * (u_new - u)[None, :]
        u = u_new
        eps[k + 1] = sysm.m @ u / sysm.H
    if not np.all(np.isfinite(eps)):
        raise SolverError("non-finite strain history in the time-domain solve")
    sel = t >= t[-1] - td.fit_cycles / frequency - 1e-12 * t[-1]
    ts = t[sel]
    A = np.column_stack([np.sin(w * ts), np.cos(w * ts), np.ones_like(ts), ts - ts[0]])
    coef, *_ = np.linalg.lstsq(A, eps[sel], rcond=None)
    resid = eps[sel] - A @ coef
    amp = np.hypot(coef[0], coef[1])
    fit_rms = float(np.sqrt(np.mean(resid**2)) / amp) if amp > 0 else np.inf
    eps_hat = coef[1] - 1j * coef[0]
    sigma_hat = -1j * sysm.sigma
    if abs(eps_hat) == 0:
        raise SolverError("zero strain amplitude in the time-domain solve")
    E = sigma_hat / eps_hat
    wall = time.perf_counter() - t0
    log.debug("time-domain %d steps, %d dofs: %.2f s", n, ndof, wall)
    return TimeDomainResult(
        frequency=frequency, E_star=complex(E), time=t, strain=eps,
        stress=sysm.sigma * np.sin(w * t), wall_s=wall, fit_rms=fit_rms,
    )
