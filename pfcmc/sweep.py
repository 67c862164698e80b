"""Frequency sweep by a reduced basis: ``(Ka + G Km) u = f`` for many scalars ``G`` at once.

Why
---
With the constant-Poisson mortar (:mod:`pfcmc.materials`) the FEM stiffness at
angular frequency ``w`` is ``K(w) = Ka + G*(w) Km``: one real matrix pencil and
one complex scalar per frequency. The direct route factorises the complex
``K(w)`` at every frequency (``fem.FemParams.solver="direct"``). Here one
*real* SPD matrix ``K0 = Ka + c Km`` (``c > 0`` real) is factorised once
(Cholesky: about a quarter of the flops and half the memory of one complex
symmetric factorisation) and every frequency is solved in the Krylov space

    V_k = span{b, A b, ..., A^(k-1) b},   A = K0^-1 Km,   b = K0^-1 f,

by a Galerkin projection: ``(V^T Ka V + G V^T Km V) y = V^T f``, ``u = V y``
(a k x k complex system per frequency). This is the moment-matching
("Pade via Krylov", well-conditioned asymptotic waveform evaluation) method of
structural acoustics frequency sweeps; the basis is real because ``K0``, ``Km``
and ``f`` are.

Convergence (why a handful of vectors suffice): the exact solution is
``u(G) = (I + (G - c) A)^-1 b`` and the spectrum of ``c A`` lies in [0, 1]
(generalised eigenvalues of ``c Km`` against ``Ka + c Km``). The error of the
best polynomial of degree k in ``A`` is set by how far the pole
``mu* = -1 / (G - c)`` is from [0, 1/c]; for the paper's mortar at 4-16 Hz
(|G*| 0.89-1.59 GPa, phase 27-32 degree) and ``c`` their geometric mean the
error falls about 6x per vector, and the compliance output ``f^T u`` (|E*|)
converges at the square of that rate (Galerkin projection of a symmetric
problem). Far-apart moduli converge slowly, so the frequencies are split into
groups whose ``|G|`` span at most ``group_ratio``, one factorisation each.

Stopping rule (nothing is trusted unchecked): the basis grows until the
outputs changed by less than ``rtol`` (relative) over the last vector *and*
the true relative residual ``|(Ka + G Km) u - f| / |f|`` of every frequency of
the group is at most ``residual_tol`` (the acceptance test of the direct
route too); a group that has not converged within ``max_basis`` vectors is
solved by the caller's direct fallback. Measured on the 30 x 45 mm fidelity
window at ``standard`` (111k DOFs, 4/10/16 Hz, shift 1,225 MPa): |E*| error
against the complex direct solve 1.3e-3, 2.2e-5, 3.4e-7, 6.2e-9, 1.2e-10 at
2..6 vectors, then the direct solve's own rounding (6e-11); the residual
falls 7-8x per vector to 8e-7 at 10 vectors (displacement error 8e-10), with
a rounding floor near 1e-9.

Costs per group: one real factorisation, one triangular solve pair and two
sparse matrix-vector products per basis vector, plus the residual checks;
memory: the factor plus the n x k basis.
"""
from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .linsolve import symmetric_matvec

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepResult:
    """Solutions of a sweep.

    ``u`` (nf, n) complex, in the order of the input ``G``; ``converged`` (nf,)
    bool (False: the caller must solve that one otherwise, ``u`` row is zero);
    ``residual`` (nf,) relative residuals (nan where not converged);
    ``groups``: per group a dict (shift c, basis size, indices, converged,
    factor_s, triangular_solves).
    """

    u: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    groups: list = field(default_factory=list)


def frequency_groups(G: Sequence[complex], group_ratio: float) -> list[np.ndarray]:
    """Split moduli into groups with ``max |G| / min |G| <= group_ratio`` (greedy, by |G|).

    Returns index arrays into ``G``; groups are in increasing ``|G|``.
    """
    if not (np.isfinite(group_ratio) and group_ratio >= 1):
        raise ConfigError("sweep.group_ratio", group_ratio, "a number >= 1")
    a = np.abs(np.asarray(G, dtype=complex))
    order = np.argsort(a, kind="stable")
    groups, cur = [], []
    for i in order:
        if cur and a[i] > group_ratio * a[cur[0]]:
            groups.append(np.array(cur, np.int64))
            cur = []
        cur.append(int(i))
    if cur:
        groups.append(np.array(cur, np.int64))
    return groups


def _product(A, upper: bool):
    """``x -> A @ x`` for a real symmetric sparse matrix stored whole or as its upper triangle."""
    if not upper:
        return lambda x: A @ x
    d = A.diagonal()
    return lambda x: symmetric_matvec(A, x, d)


def _reduced_solutions(A, M, b, G) -> np.ndarray:
    """Solutions ``(ng, k)`` of the projected systems ``(A + G_j M) y_j = b``."""
    b = b.astype(complex)
    return np.array([np.linalg.solve(A + g * M, b) for g in G])


def _combine(Y, V):
    """``Y @ V`` for complex ``Y`` (ng, k) and real rows ``V`` (k, n), in real arithmetic."""
    return (np.ascontiguousarray(Y.real) @ V) + 1j * (np.ascontiguousarray(Y.imag) @ V)


class _Basis:
    """The orthonormal Krylov basis, its sparse products and its projections.

    ``V`` holds the basis vectors as rows and ``W`` the products as
    interleaved rows ``Ka v_0, Km v_0, Ka v_1, ...``: every product with them
    is a wide ``(rows x 2k) @ (2k x n)`` multiplication (OpenBLAS was 20x
    slower on the tall ``(n x k) @ (k x ng)`` form) over contiguous rows, and
    the residuals of all frequencies are one such product (:meth:`residuals`).
    ``Ar = V^T Ka V``, ``Mr = V^T Km V``, ``fr = V^T f``, ``qr = V^T out``.
    """

    def __init__(self, Ka, Km, f, out, upper: bool, cap: int):
        n = Ka.shape[0]
        self.f, self.out, self.cap, self.k = f, out, cap, 0
        self.mul_a, self.mul_m = _product(Ka, upper), _product(Km, upper)
        rows = min(cap, 12)  # ~10 vectors for 3 frequencies (module doc); grown by 4 rows when full
        self.V = np.zeros((rows, n))
        self.W = np.zeros((2 * rows, n))
        self.Ar, self.Mr = np.zeros((cap, cap)), np.zeros((cap, cap))
        self.fr, self.qr = np.zeros(cap), np.zeros(cap)

    def add(self, w) -> bool:
        """Orthogonalise ``w`` against the basis and append it; False if it lies in the basis' span."""
        k, V = self.k, self.V
        nw0 = np.linalg.norm(w)
        for _ in range(2):  # two passes of classical Gram-Schmidt (as good as modified GS, BLAS-2)
            if k:
                w = w - V[:k].T @ (V[:k] @ w)
        nw = np.linalg.norm(w)
        if nw <= 1e-12 * nw0 or nw == 0.0:  # the Krylov space is invariant: the solution lies in it
            return False
        if k == V.shape[0]:
            grow = min(4, self.cap - k)
            self.V = V = np.vstack([V, np.zeros((grow, V.shape[1]))])
            self.W = np.vstack([self.W, np.zeros((2 * grow, V.shape[1]))])
        v = V[k]
        np.divide(w, nw, out=v)
        W = self.W
        W[2 * k], W[2 * k + 1] = self.mul_a(v), self.mul_m(v)
        am = V[: k + 1] @ W[2 * k: 2 * k + 2].T  # (k+1, 2): one pass over the basis
        self.Ar[: k + 1, k] = self.Ar[k, : k + 1] = am[:, 0]
        self.Mr[: k + 1, k] = self.Mr[k, : k + 1] = am[:, 1]
        self.fr[k], self.qr[k] = v @ self.f, v @ self.out
        self.k = k + 1
        return True

    @property
    def last_m(self):
        """``Km v`` of the newest vector (the next right-hand side)."""
        return self.W[2 * self.k - 1]

    def solutions(self, G) -> np.ndarray:
        """Galerkin coefficients ``Y`` (ng, k) of every modulus."""
        k = self.k
        return _reduced_solutions(self.Ar[:k, :k], self.Mr[:k, :k], self.fr[:k], G)

    def residuals(self, Y, G) -> np.ndarray:
        """True relative residuals ``|f - (Ka + G Km) V^T y| / |f|`` from the stored products.

        Row ``2j`` (``2j+1``) of ``C`` combines the rows of ``W`` into the
        real (imaginary) part of ``(Ka + G_j Km) V^T y_j``: coefficients
        ``Re y, Re(G y)`` (``Im y, Im(G y)``) on ``Ka v_i, Km v_i``. Exact up
        to rounding: ``W`` holds the sparse products themselves.
        """
        k = self.k
        GY = G[:, None] * Y
        C = np.empty((2 * len(G), 2 * k))
        C[0::2, 0::2], C[0::2, 1::2] = Y.real, GY.real
        C[1::2, 0::2], C[1::2, 1::2] = Y.imag, GY.imag
        R = C @ self.W[: 2 * k]
        R[0::2] -= self.f
        r2 = np.einsum("ij,ij->i", R, R)
        return np.sqrt(r2[0::2] + r2[1::2]) / max(np.linalg.norm(self.f), 1e-300)

    def combine(self, Y):
        return _combine(Y, self.V[: self.k])


def sweep_group(Ka, Km, f, G: np.ndarray, factorize: Callable, *, outputs: np.ndarray | None = None,
                upper: bool = False,
                rtol: float = 1e-9, residual_tol: float = 1e-6, max_basis: int = 40,
                shift: float | None = None):
    """Reduced-basis solve of one group of moduli (see the module docstring).

    ``factorize(K0)`` returns an object with ``solve(b)`` and ``release()``
    (:func:`pfcmc.linsolve.factorize`). ``outputs`` (n,) is the functional
    whose convergence is watched (default ``f``). Returns
    ``(U (ng, n) complex, converged bool, residuals (ng,), info dict)``;
    ``U`` is zero unless converged.
    """
    G = np.asarray(G, dtype=complex)
    n = Ka.shape[0]
    out = np.asarray(f if outputs is None else outputs, dtype=float)
    c = float(np.exp(np.mean(np.log(np.abs(G))))) if shift is None else float(shift)
    t0 = time.perf_counter()
    F = factorize((Ka + c * Km).tocsr())  # upper triangles add to the upper triangle
    factor_s = time.perf_counter() - t0
    B = _Basis(Ka, Km, f, out, upper, min(max_basis, n))
    solves, checks = 1, 0
    w = F.solve(f)
    q_prev, last, next_check = None, None, 0
    U = np.zeros((len(G), n), complex)
    res = np.full(len(G), np.nan)
    converged = False
    try:
        while B.k < B.cap:
            if not B.add(w):
                log.debug("sweep: invariant Krylov space at %d vectors", B.k)
                break
            k = B.k
            Y = B.solutions(G)
            q = Y @ B.qr[:k]
            if q_prev is not None and np.all(np.abs(q - q_prev) <= rtol * np.abs(q)) and k >= next_check:
                res = B.residuals(Y, G)
                checks += 1
                r = float(res.max())
                if r <= residual_tol:
                    U = B.combine(Y)
                    converged = True
                    break
                # the residual falls geometrically: skip the checks that cannot pass yet
                if last is not None and r < last[1]:
                    rate = (last[1] / r) ** (1.0 / (k - last[0]))
                    next_check = k + max(1, int(np.ceil(np.log(r / residual_tol) / np.log(rate))) - 1)
                last = (k, r)
            q_prev = q
            if k < B.cap:
                w = F.solve(B.last_m)
                solves += 1
        if not converged and B.k:  # invariant space or cap reached: final check on what we have
            Y = B.solutions(G)
            res = B.residuals(Y, G)
            converged = bool(np.all(res <= residual_tol))
            if converged:
                U = B.combine(Y)
    finally:
        F.release()
    info = {"shift": c, "basis": int(B.k), "converged": converged, "factor_s": factor_s, "triangular_solves": solves,
            "residual_checks": checks, "max_residual": float(np.nanmax(res)) if np.any(np.isfinite(res)) else np.nan}
    return U, converged, res, info


def sweep(Ka, Km, f, G: Sequence[complex], factorize: Callable, *, outputs: np.ndarray | None = None,
          upper: bool = False,
          rtol: float = 1e-9, residual_tol: float = 1e-6, max_basis: int = 40,
          group_ratio: float = 4.0) -> SweepResult:
    """Solve ``(Ka + G_k Km) u_k = f`` for every ``G_k`` by reduced bases (module docstring).

    ``Ka``, ``Km``: real symmetric sparse, ``Ka + c Km`` positive definite for
    ``c > 0``; ``G_k`` with ``Re G_k >= 0``, ``G_k != 0``. ``upper``: the
    matrices hold only their upper triangles (``factorize`` then receives the
    upper triangle of ``Ka + c Km``).
    """
    G = np.asarray(G, dtype=complex)
    if G.ndim != 1 or len(G) == 0 or not np.all(np.isfinite(G)) or np.any(np.abs(G) == 0):
        raise ConfigError("G", G, "a non-empty sequence of finite, non-zero moduli")
    if not (isinstance(max_basis, (int, np.integer)) and max_basis >= 1):
        raise ConfigError("sweep.max_basis", max_basis, "an integer >= 1")
    for name, v in (("rtol", rtol), ("residual_tol", residual_tol)):
        if not (0 < v < 1):
            raise ConfigError(f"sweep.{name}", v, "0 < value < 1")
    n = Ka.shape[0]
    U = np.zeros((len(G), n), complex)
    conv = np.zeros(len(G), bool)
    res = np.full(len(G), np.nan)
    groups = []
    for idx in frequency_groups(G, group_ratio):
        u, ok, r, info = sweep_group(Ka, Km, f, G[idx], factorize, outputs=outputs, upper=upper, rtol=rtol,
                                     residual_tol=residual_tol, max_basis=max_basis)
        info["indices"] = idx.tolist()
        groups.append(info)
        if ok:
            U[idx] = u
            conv[idx] = True
            res[idx] = r
        else:
            log.info("sweep: group |G| %.4g..%.4g MPa not converged in %d vectors (residual %.2g)",
                     np.abs(G[idx]).min(), np.abs(G[idx]).max(), info["basis"], info["max_residual"])
    return SweepResult(u=U, converged=conv, residual=res, groups=groups)
