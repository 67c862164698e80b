"""Frequency sweep by a reduced basis: ``(Ka + G Km) u = f`` for many scalars ``G`` at once.

Why
---
With the constant-Poisson mortar (:mod:`pfcmc.fem.materials`) the FEM stiffness at
angular frequency ``w`` is ``K(w) = Ka + G*(w) Km``: one real matrix pencil and
one complex scalar per frequency. The direct route factorises the complex
``K(w)`` at every frequency (``SolverParams.method="direct"``). Here one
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

Stopping rule (nothing is trusted unchecked): by default the basis grows
until the outputs changed by less than ``rtol`` (relative) over the last
vector *and* the true relative residual ``|(Ka + G Km) u - f| / |f|`` of every
frequency of the group is at most ``residual_tol`` (the acceptance test of
the direct route too; computed from the stored sparse products,
two ``(2 x k) @ (k x n)`` products per frequency); with ``energy_tol``
the group is accepted instead when the certified energy-norm error bound
below is at most ``energy_tol`` for every frequency, and with ``output_tol``
when the bound on the compliance (the only output when no field is wanted)
is at most ``output_tol`` (the true residual is still computed and
returned). A group that has not converged within
``max_basis`` vectors is solved by the caller's direct fallback. Measured on
the 30 x 45 mm fidelity window at ``standard`` (111k DOFs, 4/10/16 Hz, shift
1,225 MPa): |E*| error against the complex direct solve 1.3e-3, 2.2e-5,
3.4e-7, 6.2e-9, 1.2e-10 at 2..6 vectors, then the direct solve's own rounding
(6e-11); the residual falls 7-8x per vector to 8e-7 at 10 vectors
(displacement error 8e-10), with a rounding floor near 1e-9.

Error bounds (``energy_tol``)
-----------------------------
``A = K0^-1 Km`` is self-adjoint in the ``K0`` inner product and ``K(G) =
K0 (I + (G - c) A)``, so with the residual ``r`` of the Galerkin solution
``u_k`` and ``z = K0^-1 r`` (``|x|_K0^2 = x^H K0 x``):

    |u - u_k|_K0 <= kappa |z|_K0,   |f^T (u - u_k)| = |r^T K^-1 r| <= kappa |z|_K0^2,
    kappa(G) = max over lam in [0, 1] of 1 / |1 + lam (G/c - 1)| = 1 / dist(0, segment [1, G/c])

(the spectrum of ``c A`` lies in [0, 1]; the second identity is Galerkin
orthogonality ``V^T r = 0`` and ``K`` symmetric); kappa is 1.38 at 4 Hz and
1.0 at 10 and 16 Hz for the paper's mortar and ``c`` their geometric mean.
``|z|_K0^2 = z^H r`` costs no solve: the Gram-Schmidt coefficients of the
solves already done give the Arnoldi relation ``A V = [V; v]^T H`` (``v``
the next basis vector, one triangular solve beyond the basis), so ``z =
[V; v]^T s`` with ``s = beta e1 - [y; 0] - (G - c) H y``, and ``z^H r``
needs ``V^T r`` (the small Galerkin residual) and ``v^T r`` (one pass over
the stored products). Bounds relative to ``|u|_K0`` and ``|f^T u|`` follow
with the computed values less the bound in the denominator. Meaning: the
``K0`` norm is the strain energy with mortar shear modulus ``c``, so a
relative energy error ``eta`` is a relative error ``eta`` of the strain and
stress fields in the energy-weighted L2 norm over the window (a global
norm: single elements can be worse); the compliance ``f^T u`` is the output
of :mod:`pfcmc.fem.modulus` (its top-displacement functional is parallel to ``f``
for both top conditions), so the relative error of |E*| is at most the
compliance bound, about ``eta^2``. Exactness: exact arithmetic on the
computed triangular solves; the recurrence for ``z`` differs from a direct
solve of ``r`` by about 2e-9 ``|b|`` (rounding of the solves, full window),
so tolerances far above that are certified. Measured on the full 100 x 150
mm window at ``standard`` (1.27 M DOFs, 4/10/16 Hz, shift 1,225 MPa, one
core, PARDISO): bound over the true energy error (against the complex direct
solves) 1.01-1.19 at 5-10 vectors; ``energy_tol`` 1e-6 stops at 8 vectors (9
solves; bounds 2.9e-7 energy, 8e-14 compliance; true residual 3.4e-5;
|E*| equal to the direct route's to 4e-10, its own rounding) where the
residual criterion 1e-6 needs 10; 1e-5 stops at 7, 3e-5 at 6 (energy bound
1.3e-5, compliance 1.5e-10). CPU of the basis loop after the factorisation
(same window, 1-min load 2.0-2.4): 2.5-2.8 s on the residual (10 solves,
4 checks), 2.2-2.3 s at ``energy_tol`` 1e-6, 2.0-2.1 s at 1e-5, 1.6-1.8 s
at 3e-5.

Costs per group: one real factorisation, one triangular solve pair and two
sparse matrix-vector products per basis vector, plus the checks; memory: the
factor, the n x k basis and its 2k products, each stored on the rows where its
matrix has entries (the stone or the mortar DOFs: 1.14 n per basis vector for
both on the full window, not 2 n).
"""
from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ...errors import ConfigError
from .solvers import NodeBlocks, symmetric_matvec, upper_sum
from .memory import release_free_heap

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepResult:
    """Solutions of a sweep.

    ``u`` (nf, n) complex, in the order of the input ``G`` (None when the
    sweep was asked for the outputs only); ``outputs`` (nf,) complex, the
    functional ``outputs . u`` of each solution (:func:`sweep`; nan where not
    converged); ``converged`` (nf,)
    bool (False: the caller must solve that one otherwise, ``u`` row is zero);
    ``residual`` (nf,) relative residuals (nan where not converged);
    ``groups``: per group a dict (shift c, basis size, indices, converged,
    factor_s, triangular_solves, residual_checks (evaluations of the
    stopping criterion), max_residual, and with
    ``energy_tol`` or ``output_tol`` the last computed energy_bound and
    compliance_bound per frequency, nan otherwise).
    """

    u: np.ndarray | None
    converged: np.ndarray
    residual: np.ndarray
    groups: list = field(default_factory=list)
    outputs: np.ndarray | None = None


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
    """``x -> A @ x`` for a real symmetric sparse matrix stored whole, as its upper triangle or as
    :class:`pfcmc.fem.linalg.solvers.NodeBlocks`."""
    if isinstance(A, NodeBlocks):
        return A.matvec
    if not upper:
        return lambda x: A @ x
    d = A.diagonal()
    return lambda x: symmetric_matvec(A, x, d)


def _reduced_solutions(A, M, b, G) -> np.ndarray:
    """Solutions ``(ng, k)`` of the projected systems ``(A + G_j M) y_j = b``."""
    b = b.astype(complex)
    return np.array([np.linalg.solve(A + g * M, b) for g in G])


def _kappa(p: complex) -> float:
    """``max |1 / (1 + lam (p - 1))|`` over ``lam`` in [0, 1]: one over the distance from 0 to the segment [1, p]."""
    d = p - 1.0
    t = 0.0 if d == 0 else min(1.0, max(0.0, -d.real / abs(d) ** 2))
    dist = abs(1.0 + t * d)
    return np.inf if dist == 0 else 1.0 / dist


def _next_check(last, k: int, r: float, tol: float):
    """``(next k to check, (k, r))``: a criterion falling geometrically skips the checks that cannot pass yet.

    The rate is measured between the last two checks; one vector of margin
    (a check costs less than a basis vector), so a criterion that speeds up
    is not overshot.
    """
    nxt = k + 1
    if last is not None and r < last[1]:
        rate = (last[1] / r) ** (1.0 / (k - last[0]))
        nxt = k + max(1, int(np.ceil(np.log(r / tol) / np.log(rate))) - 1)
    return nxt, (k, r)


def _combine(Y, V):
    """``Y @ V`` for complex ``Y`` (ng, k) and real rows ``V`` (k, n), in real arithmetic.

    Written part by part into the result: one real (ng, n) temporary, not four
    (62 MiB against 250 MiB for three frequencies on the full window)."""
    U = np.empty((Y.shape[0], V.shape[1]), complex)
    U.real = np.ascontiguousarray(Y.real) @ V
    U.imag = np.ascontiguousarray(Y.imag) @ V
    return U


def _support(A, upper: bool):
    """Rows of the symmetric ``A`` (whole, or its upper triangle with ``upper``) that hold an entry.

    ``A @ v`` is structurally zero elsewhere. Returns an index array, or
    ``slice(None)`` when every row holds one.
    """
    if isinstance(A, NodeBlocks):
        rows = A.support()
    else:
        A = A.tocsr() if not hasattr(A, "indptr") else A
        rows = np.diff(A.indptr) > 0
        if upper:
            rows[A.indices] = True
    if rows.all():
        return slice(None)
    return np.flatnonzero(rows).astype(np.int32 if len(rows) < 2**31 else np.int64)


class _Basis:
    """The orthonormal Krylov basis, its sparse products and its projections.

    ``V`` holds the basis vectors as rows; ``Wa`` and ``Wm`` their products
    ``Ka v_i`` and ``Km v_i`` on the rows where each matrix has entries
    (:func:`_support`: the stone and the mortar DOFs, 57 % of the DOFs each
    on the full window, so the products take 1.14 instead of 2 vectors of
    memory per basis vector). Every product with them is a wide ``(rows x
    k) @ (k x n)`` multiplication over contiguous rows (OpenBLAS was 20x
    slower on the tall ``(n x k) @ (k x ng)`` form), and the residuals of all
    frequencies are such products (:meth:`residuals`).
    ``Ar = V^T Ka V``, ``Mr = V^T Km V``, ``fr = V^T f``, ``qr = V^T out``.
    """

    def __init__(self, Ka, Km, f, out, upper: bool, cap: int):
        n = Ka.shape[0]
        self.f, self.out, self.cap, self.k = f, out, cap, 0
        self.mul_a, self.mul_m = _product(Ka, upper), _product(Km, upper)
        self.sa, self.sm = _support(Ka, upper), _support(Km, upper)
        rows = min(cap, 12)  # ~10 vectors for 3 frequencies (module doc); grown by 4 rows when full
        self.V = np.zeros((rows, n))
        self.Wa = np.zeros((rows, n if isinstance(self.sa, slice) else len(self.sa)))
        self.Wm = np.zeros((rows, n if isinstance(self.sm, slice) else len(self.sm)))
        self.last_m = None  # Km v of the newest vector (the next right-hand side), whole
        self.Ar, self.Mr = np.zeros((cap, cap)), np.zeros((cap, cap))
        self.fr, self.qr = np.zeros(cap), np.zeros(cap)
        self.H, self.beta = np.zeros((cap + 1, cap)), 0.0  # Arnoldi coefficients of K0^-1 Km

    def orthonormalise(self, w):
        """``w`` orthogonalised against the basis and normalised (in place), or None if it lies in the basis' span.

        Records the Arnoldi column: for ``w = K0^-1 Km v_(k-1)``,
        ``w = V h + |w_perp| v_new`` gives column ``k-1`` of ``H`` (``A V = V H``
        on the basis plus the new vector); for the first vector ``beta = |w|``.
        """
        k, V = self.k, self.V
        nw0 = np.linalg.norm(w)
        h = np.zeros(k)
        w = np.asarray(w, dtype=float)  # a fresh solve's output: updated in place
        for _ in range(2):  # two passes of classical Gram-Schmidt (as good as modified GS, BLAS-2)
            if k:
                hk = V[:k] @ w
                w -= V[:k].T @ hk
                h += hk
        nw = np.linalg.norm(w)
        if nw <= 1e-12 * nw0 or nw == 0.0:  # the Krylov space is invariant: the solution lies in it
            return None
        if k:
            self.H[:k, k - 1], self.H[k, k - 1] = h, nw
        else:
            self.beta = nw
        w /= nw
        return w

    def extend(self, v):
        """Append the orthonormalised ``v``: its sparse products and projections."""
        k, V = self.k, self.V
        if k == V.shape[0]:
            grow = min(4, self.cap - k)
            self.V = V = np.vstack([V, np.zeros((grow, V.shape[1]))])
            self.Wa = np.vstack([self.Wa, np.zeros((grow, self.Wa.shape[1]))])
            self.Wm = np.vstack([self.Wm, np.zeros((grow, self.Wm.shape[1]))])
        V[k] = v
        pa = self.mul_a(v)
        self.Wa[k] = pa[self.sa]
        self.last_m = None  # the previous right-hand side: freed before the next product is formed
        pm = self.mul_m(v)
        self.Wm[k] = pm[self.sm]
        self.last_m = pm
        a, m = V[: k + 1] @ pa, V[: k + 1] @ pm  # column k of the projections
        self.Ar[: k + 1, k] = self.Ar[k, : k + 1] = a
        self.Mr[: k + 1, k] = self.Mr[k, : k + 1] = m
        self.fr[k], self.qr[k] = v @ self.f, v @ self.out
        self.k = k + 1

    def error_bounds(self, Y, G, c: float, v):
        """Certified relative errors of the Galerkin solutions: energy norm and compliance.

        ``v``: the next orthonormalised vector (its Arnoldi column recorded).
        Returns ``(energy (ng,), compliance (ng,))``: bounds on
        ``|u - u_k|_K0 / |u|_K0`` and ``|f^T (u - u_k)| / |f^T u|``
        (module docstring, "Error bounds").
        """
        k = self.k
        Y0 = np.hstack([Y, np.zeros((len(G), 1))])
        S = -Y0 - (G - c)[:, None] * (Y @ self.H[: k + 1, :k].T)
        S[:, 0] += self.beta  # s = beta e1 - [y; 0] - (G - c) H y: K0^-1 r = [V; v]^T s
        Ar, Mr = self.Ar[:k, :k], self.Mr[:k, :k]
        Vr = self.fr[:k] - Y @ Ar - G[:, None] * (Y @ Mr)  # V^T r (Galerkin: ~0)
        pa, pm = self.Wa[:k] @ v[self.sa], self.Wm[:k] @ v[self.sm]  # v^T Ka v_i, v^T Km v_i
        vr = v @ self.f - Y @ pa - G * (Y @ pm)  # v^T r
        zeta2 = np.abs(np.einsum("ij,ij->i", S[:, :k].conj(), Vr) + S[:, k].conj() * vr)  # r^H K0^-1 r
        u2 = np.real(np.einsum("ij,jl,il->i", Y.conj(), Ar + c * Mr, Y))  # |u_k|_K0^2
        kap = np.array([_kappa(g / c) for g in G])
        e = kap * np.sqrt(zeta2)
        comp = kap * zeta2
        with np.errstate(divide="ignore", invalid="ignore"):
            energy = np.where(e < np.sqrt(u2), e / (np.sqrt(u2) - e), np.inf)
            fu = np.abs(Y @ self.fr[:k])
            compliance = np.where(comp < fu, comp / (fu - comp), np.inf)
        return energy, compliance

    def solutions(self, G) -> np.ndarray:
        """Galerkin coefficients ``Y`` (ng, k) of every modulus."""
        k = self.k
        return _reduced_solutions(self.Ar[:k, :k], self.Mr[:k, :k], self.fr[:k], G)

    def residuals(self, Y, G) -> np.ndarray:
        """True relative residuals ``|f - (Ka + G Km) V^T y| / |f|`` from the stored products.

        Per frequency, the real (imaginary) part of ``(Ka + G_j Km) V^T y_j``
        combines the rows of ``Wa`` with ``Re y`` (``Im y``) and those of
        ``Wm`` with ``Re(G y)`` (``Im(G y)``). Exact up to rounding: ``Wa``,
        ``Wm`` hold the sparse products themselves (zero off their rows).
        """
        k = self.k
        GY = G[:, None] * Y
        Wa, Wm = self.Wa[:k], self.Wm[:k]
        n = self.V.shape[1]
        r2 = np.zeros(len(G))
        R = np.empty(n)
        for j in range(len(G)):  # one frequency and part at a time: one n-vector of temporary
            for part, load in ((np.real, self.f), (np.imag, None)):
                R[:] = 0.0 if load is None else -load
                R[self.sa] += part(Y[j]) @ Wa
                R[self.sm] += part(GY[j]) @ Wm
                r2[j] += R @ R
        return np.sqrt(r2) / max(np.linalg.norm(self.f), 1e-300)

    def combine(self, Y):
        return _combine(Y, self.V[: self.k])


def sweep_group(Ka, Km, f, G: np.ndarray, factorize: Callable, *, outputs: np.ndarray | None = None,
                upper: bool = False, combine: Callable | None = None,
                rtol: float = 1e-9, residual_tol: float = 1e-6, energy_tol: float | None = None,
                output_tol: float | None = None, max_basis: int = 40, shift: float | None = None,
                solutions: bool = True):
    """Reduced-basis solve of one group of moduli (see the module docstring).

    ``factorize(K0)`` returns an object with ``solve(b)`` and ``release()``
    (:func:`pfcmc.fem.linalg.solvers.factorize`); ``combine(Ka, Km, c)``, when given,
    forms ``K0 = Ka + c Km`` in what ``factorize`` takes
    (:func:`pfcmc.fem.linalg.solvers.block_upper_sum`: the 2 x 2 block triangle, no CSR
    of the sum), else ``K0`` is the CSR sum. ``outputs`` (n,) is the functional
    whose convergence is watched (default ``f``). ``energy_tol``: None accepts
    on the true residual (``residual_tol``); a number accepts on the
    certified energy-norm error bound instead (module docstring);
    ``output_tol``: a number accepts on the certified bound of the relative
    error of the compliance ``f^T u`` (when only the output is needed, not
    the fields; with both set, the group is accepted as soon as either
    holds). Returns
    ``(U (ng, n) complex, converged bool, residuals (ng,), info dict)``;
    ``U`` is zero unless converged, and None with ``solutions=False`` (only
    ``info["outputs"]``, the functional of each solution, is wanted: the
    (ng, n) solutions are not formed).
    """
    G = np.asarray(G, dtype=complex)
    n = Ka.shape[0]
    out = np.asarray(f if outputs is None else outputs, dtype=float)
    c = float(np.exp(np.mean(np.log(np.abs(G))))) if shift is None else float(shift)
    t0 = time.perf_counter()
    if combine is not None:  # e.g. pfcmc.fem.linalg.solvers.block_upper_sum: no CSR of the sum is kept
        K0 = combine(Ka, Km, c)
        release_free_heap()
    else:
        K0 = upper_sum(Ka, Km, c) if upper else (Ka + c * Km).tocsr()  # upper triangles add to the upper triangle
    F = factorize(K0)
    del K0  # the factor is all the solves need
    release_free_heap()
    factor_s = time.perf_counter() - t0
    B = _Basis(Ka, Km, f, out, upper, min(max_basis, n))
    solves, checks = 1, 0
    v = B.orthonormalise(F.solve(f))
    q_prev, last, next_check = None, None, 0  # last: (k, criterion) of the previous residual check
    last_bound = {}  # per bound ("energy", "output"): (k, bound) of its previous check
    U = np.zeros((len(G), n), complex) if solutions else None
    res = np.full(len(G), np.nan)
    q = np.full(len(G), np.nan, complex)
    bounds = (res, res)
    converged = False
    try:
        while v is not None:
            B.extend(v)
            k = B.k
            Y = B.solutions(G)
            q = Y @ B.qr[:k]
            settled = q_prev is not None and np.all(np.abs(q - q_prev) <= rtol * np.abs(q))
            q_prev = q
            bounded = energy_tol is not None or output_tol is not None
            if not bounded and settled and k >= next_check:
                res = B.residuals(Y, G)
                checks += 1
                if res.max() <= residual_tol:
                    converged = True
                    break
                next_check, last = _next_check(last, k, float(res.max()), residual_tol)
            if k == B.cap:
                break
            v = None  # the extended vector's copy lives in the basis: freed before the solve
            v = B.orthonormalise(F.solve(B.last_m))
            solves += 1
            if bounded and v is not None and k >= next_check:
                bounds = B.error_bounds(Y, G, c, v)
                checks += 1
                ok_e = energy_tol is not None and bounds[0].max() <= energy_tol
                ok_o = output_tol is not None and bounds[1].max() <= output_tol
                if ok_e or ok_o:
                    res = B.residuals(Y, G)  # reported: the true residual of the accepted solution
                    converged = True
                    break
                # skip ahead to the first vector where either criterion may pass
                # (each extrapolated from its own last two checks)
                nxt = []
                for name, bnd, tol in (("energy", bounds[0], energy_tol), ("output", bounds[1], output_tol)):
                    if tol is not None:
                        kk, last_bound[name] = _next_check(last_bound.get(name), k, float(bnd.max()), tol)
                        nxt.append(kk)
                next_check = min(nxt)
        if not converged and B.k:  # invariant space or cap reached: final check on what we have
            Y = B.solutions(G)
            res = B.residuals(Y, G)
            converged = bool(np.all(res <= residual_tol))
        if converged:
            q = Y @ B.qr[: B.k]
    finally:
        F.release()
    if converged and solutions:
        # the factor and the products are released first: the (ng, n) solutions are not held beside them
        # (full window, standard, with fields: the peak 1,496-1,503 -> see README)
        B.Wa = B.Wm = B.last_m = None
        release_free_heap()
        U = B.combine(Y)
    info = {"shift": c, "basis": int(B.k), "converged": converged, "factor_s": factor_s, "triangular_solves": solves,
            "residual_checks": checks, "max_residual": float(np.nanmax(res)) if np.any(np.isfinite(res)) else np.nan,
            "energy_bound": bounds[0].tolist(), "compliance_bound": bounds[1].tolist(), "outputs": q}
    return U, converged, res, info


def sweep(Ka, Km, f, G: Sequence[complex], factorize: Callable, *, outputs: np.ndarray | None = None,
          upper: bool = False, combine: Callable | None = None,
          rtol: float = 1e-9, residual_tol: float = 1e-6, energy_tol: float | None = None,
          output_tol: float | None = None, max_basis: int = 40, group_ratio: float = 4.0,
          solutions: bool = True) -> SweepResult:
    """Solve ``(Ka + G_k Km) u_k = f`` for every ``G_k`` by reduced bases (module docstring).

    ``Ka``, ``Km``: real symmetric sparse, ``Ka + c Km`` positive definite for
    ``c > 0``; ``G_k`` with ``Re G_k >= 0``, ``G_k != 0``. ``upper``: the
    matrices hold only their upper triangles (``factorize`` then receives the
    upper triangle of ``Ka + c Km``). ``energy_tol``: None accepts every
    group on its true residual (``residual_tol``), a number on the certified
    energy-norm error bound (module docstring, "Error bounds"); ``output_tol``
    likewise on the certified bound of the compliance (the output) alone.
    ``solutions=False``: only the outputs ``outputs . u_k`` are returned
    (``SweepResult.outputs``; ``u`` None), the solutions are not formed.
    """
    G = np.asarray(G, dtype=complex)
    if G.ndim != 1 or len(G) == 0 or not np.all(np.isfinite(G)) or np.any(np.abs(G) == 0):
        raise ConfigError("G", G, "a non-empty sequence of finite, non-zero moduli")
    if not (isinstance(max_basis, (int, np.integer)) and max_basis >= 1):
        raise ConfigError("sweep.max_basis", max_basis, "an integer >= 1")
    tols = [("rtol", rtol), ("residual_tol", residual_tol)]
    for name, v in (("energy_tol", energy_tol), ("output_tol", output_tol)):
        if v is not None:
            tols.append((name, v))
    for name, v in tols:
        if not (isinstance(v, (int, float)) and 0 < v < 1):
            raise ConfigError(f"sweep.{name}", v, "0 < value < 1")
    n = Ka.shape[0]
    U = None  # allocated when there is more than one group (one group: its own solutions, no copy)
    Q = np.full(len(G), np.nan, complex)
    conv = np.zeros(len(G), bool)
    res = np.full(len(G), np.nan)
    groups = []
    parts = frequency_groups(G, group_ratio)
    for idx in parts:
        u, ok, r, info = sweep_group(Ka, Km, f, G[idx], factorize, outputs=outputs, upper=upper, combine=combine,
                                     rtol=rtol,
                                     residual_tol=residual_tol, energy_tol=energy_tol, output_tol=output_tol,
                                     max_basis=max_basis, solutions=solutions)
        info["indices"] = idx.tolist()
        groups.append(info)
        q = info.pop("outputs")
        if ok:
            Q[idx] = q
            if solutions and len(parts) == 1 and np.array_equal(idx, np.arange(len(G))):
                U = u  # one group, in the input order: its solutions, no copy
            elif solutions:
                U = np.zeros((len(G), n), complex) if U is None else U
                U[idx] = u
            conv[idx] = True
            res[idx] = r
        else:
            log.info("sweep: group |G| %.4g..%.4g MPa not converged in %d vectors (residual %.2g)",
                     np.abs(G[idx]).min(), np.abs(G[idx]).max(), info["basis"], info["max_residual"])
    if solutions and U is None:
        U = np.zeros((len(G), n), complex)
    return SweepResult(u=U, converged=conv, residual=res, groups=groups, outputs=Q)
