"""Isotropic linear-elastic stiffness on straight-sided Lagrange triangles (P1, P2, P3), vectorised.

Why this module: on straight-sided triangles the gradients of the P1/P2/P3
shape functions are the constant inverse Jacobian times the reference
gradients, so every element matrix is an exact, fixed combination of a few
reference integrals

    int_e d_a phi_i d_b phi_j dx = |det J| sum_cd Jinv[c, a] Jinv[d, b] S_cd[i, j],
    S_cd[i, j] = int_ref d_c phi^_i d_d phi^_j dxi

(no quadrature loop, no basis values stored per element). The element
matrix of ``2 mu eps(u):eps(v) + lam div u div v`` is then

    K[(i, a), (j, b)] = lam D_ab[i, j] + mu (delta_ab (D_xx + D_yy)[i, j] + D_ba[i, j]).

The global DOFs follow scikit-fem's numbering for ``ElementVector(ElementTriP1
/ ElementTriP2)`` on ``MeshTri(p, t, sort_t=False)`` (vertex DOFs node-
interleaved ``2 k + c``, then edge DOFs ``2 (n_vertices + facet) + c``), so the
matrices are interchangeable with scikit-fem's own assembly, which
tests/fem/test_elasticity.py checks entry by entry. The element matrix is linear
in the 16 products ``|det J| Jinv[c, a] Jinv[d, b]``, so all element matrices
of one material are one ``(ne, 16) @ (16, m^2)`` product
(:func:`element_matrices`). Measured on the full 100 x 150 mm window: the
scikit-fem quadrature assembly of P2 took 7.5 s CPU (255k elements; basis
1.8 s, einsum 1 s, two sparse conversions, DOF elimination by fancy indexing
1.3 s); this one 2.5 s for 295k P2 elements and 2.4 s for the 169k P3
elements of ``standard`` (results/bench_sweep.md), upper triangles only.

P3 (cubic, 10 nodes: vertices, two points per edge at 1/3 and 2/3, the
centroid bubble ``27 L0 L1 L2``) is numbered by pfcmc, not scikit-fem (whose
P3 edge DOFs need the sorted-vertex mesh, ``sort_t=True``): vertex DOFs
``2 k + c``, edge DOFs ``2 (n_vertices + 2 facet + j) + c`` with ``j = 0``
the point nearer the facet's lower-numbered vertex. The bubble is
condensed out element by element (static condensation, exact: it couples
to nothing outside its element and carries no load; the element mean of
its gradient is zero, so element-mean stresses do not need it either):
``K_c = K_bb - K_bi K_ii^-1 K_ib``. A mortar element's matrix is ``G*(w)``
times its unit-modulus matrix, so its condensed matrix is ``G*(w)`` times
the condensed unit matrix: condensation commutes with the frequency.

Entries can be mapped straight to reduced coordinates (``dof_map``: a DOF's
column in the reduced system, -1 when eliminated, several DOFs on one column
for a rigid tie), so ``P^T K P`` is assembled without forming ``K``.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from .linalg.node_blocks import condense_pairs

__all__ = ["reference_gradient_integrals", "element_gradient_integrals", "element_stiffness",
           "condense_bubble", "element_matrices", "vector_dofs", "assemble_stiffness", "element_mean_gradients"]

# reference triangle (0,0), (1,0), (0,1); barycentric L0 = 1 - x - y, L1 = x, L2 = y
_GRAD_L = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])  # d L_k / d (x, y)
# edges in scikit-fem's order (P2 functions 4 L0 L1, 4 L1 L2, 4 L0 L2; P3 points along each)
_P2_EDGES = ((0, 1), (1, 2), (0, 2))
#: basis functions per element (scalar), and those kept after condensing the P3 bubble
N_BASIS = {1: 3, 2: 6, 3: 10}
N_KEPT = {1: 3, 2: 6, 3: 9}


def _ref_grads(order: int, xi: np.ndarray) -> np.ndarray:
    """Reference gradients ``(nb, 2, nq)`` of the P1/P2/P3 basis at points ``xi`` (nq, 2).

    P3 in scikit-fem's local order: vertices, then per edge (a, b) of
    :data:`_P2_EDGES` the points at 1/3 from a, 1/3 from b
    (``9/2 L_a L_b (3 L_a - 1)``, ``9/2 L_a L_b (3 L_b - 1)``), then the bubble.
    """
    L = np.stack([1.0 - xi[:, 0] - xi[:, 1], xi[:, 0], xi[:, 1]])  # (3, nq)
    G = _GRAD_L[:, :, None]  # (3, 2, 1)
    if order == 1:
        return np.repeat(G, len(xi), axis=2)
    if order == 2:
        g = [(4.0 * L[k] - 1.0) * G[k] for k in range(3)]  # L(2L - 1)
        g += [4.0 * (L[a] * G[b] + L[b] * G[a]) for a, b in _P2_EDGES]
        return np.stack(g)
    # P3: d[L (3L - 1)(3L - 2) / 2] = (27 L^2 - 18 L + 2) / 2 dL
    g = [0.5 * (27.0 * L[k] ** 2 - 18.0 * L[k] + 2.0) * G[k] for k in range(3)]
    for a, b in _P2_EDGES:
        for near, far in ((a, b), (b, a)):  # 9/2 L_n L_f (3 L_n - 1)
            g.append(4.5 * ((6.0 * L[near] - 1.0) * L[far] * G[near] + L[near] * (3.0 * L[near] - 1.0) * G[far]))
    g.append(27.0 * (L[1] * L[2] * G[0] + L[0] * L[2] * G[1] + L[0] * L[1] * G[2]))
    return np.stack(g)


def _triangle_rule(degree: int):
    """Points (nq, 2) and weights of a reference-triangle rule exact to ``degree`` (scikit-fem's)."""
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTri

    X, W = get_quadrature(RefTri, degree)
    return X.T, W


def reference_gradient_integrals(order: int) -> np.ndarray:
    """``S[c, d, i, j] = int_ref d_c phi_i d_d phi_j`` (2, 2, nb, nb), exact.

    The gradients have degree ``order - 1``, their products ``2 (order - 1)``:
    a rule of that degree integrates them exactly (P2: the edge-midpoint
    rule; P3: a degree-4 rule).
    """
    if order <= 2:
        xi = np.array([[0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
        w = np.full(3, 1.0 / 6.0)
    else:
        xi, w = _triangle_rule(2 * (order - 1))
    g = _ref_grads(order, xi)  # (nb, 2, nq)
    return np.einsum("icq,jdq,q->cdij", g, g, w)


def _inv2(A: np.ndarray):
    """``(inverse, determinant)`` of a stack of 2 x 2 matrices ``(n, 2, 2)``, in closed form."""
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    inv = np.empty_like(A)
    inv[:, 0, 0] = A[:, 1, 1] / det
    inv[:, 0, 1] = -A[:, 0, 1] / det
    inv[:, 1, 0] = -A[:, 1, 0] / det
    inv[:, 1, 1] = A[:, 0, 0] / det
    return inv, det


def _inverse_jacobians(points: np.ndarray, triangles: np.ndarray):
    """``(inv, det)``: ``inv[e, c, a] = d xi_c / d x_a`` of the affine map of each triangle, and its Jacobian."""
    q = points[triangles]  # (ne, 3, 2)
    J = np.stack([q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]], axis=2)  # J[e, a, c] = d x_a / d xi_c
    return _inv2(J)


def element_gradient_integrals(points: np.ndarray, triangles: np.ndarray, order: int):
    """``D[e, a, b, i, j] = int_e d_a phi_i d_b phi_j dx`` (ne, 2, 2, nb, nb) and element areas."""
    inv, det = _inverse_jacobians(points, triangles)
    S = reference_gradient_integrals(order)
    # T[e, a, b, c, d] = |det| inv[c, a] inv[d, b]; D = T : S
    T = np.abs(det)[:, None, None, None, None] * inv.transpose(0, 2, 1)[:, :, None, :, None] \
        * inv.transpose(0, 2, 1)[:, None, :, None, :]
    nb = S.shape[-1]
    D = (T.reshape(len(det), 4, 4) @ S.reshape(4, nb * nb)).reshape(len(det), 2, 2, nb, nb)
    return D, 0.5 * np.abs(det)


def element_stiffness(D: np.ndarray, lam, mu) -> np.ndarray:
    """Element matrices ``(ne, 2 nb, 2 nb)``, local index ``2 i + a`` (basis i, component a).

    ``lam``, ``mu`` scalars or (ne,) arrays [MPa]; per unit thickness.
    """
    ne, _, _, nb, _ = D.shape
    lam = np.broadcast_to(np.asarray(lam, float), (ne,))[:, None, None]
    mu = np.broadcast_to(np.asarray(mu, float), (ne,))[:, None, None]
    lap = D[:, 0, 0] + D[:, 1, 1]
    K = np.empty((ne, nb, 2, nb, 2))
    for a in range(2):
        for b in range(2):
            blk = lam * D[:, a, b] + mu * D[:, b, a]
            if a == b:
                blk = blk + mu * lap
            K[:, :, a, :, b] = blk
    return K.reshape(ne, 2 * nb, 2 * nb)


def vector_dofs(n_vertices: int, triangles: np.ndarray, t2f: np.ndarray | None, order: int,
                facets: np.ndarray | None = None) -> np.ndarray:
    """Global vector DOFs of every element ``(ne, 2 nb)`` in local order ``2 i + a``.

    ``t2f`` (3, ne): scikit-fem's element-to-facet map (P2, P3); ``facets``
    (2, n_facets): each facet's vertices, lower-numbered first (P3: it sets
    which edge point is ``j = 0``). P3 returns the 18 DOFs kept after
    condensing the bubble (module docstring).
    """
    tri = np.asarray(triangles, np.int64)
    if order == 1:
        s = tri
    elif order == 2:
        s = np.concatenate([tri, n_vertices + np.asarray(t2f, np.int64).T], axis=1)
    else:
        t2f = np.asarray(t2f, np.int64)
        cols = [tri]
        for k, (a, b) in enumerate(_P2_EDGES):
            f = t2f[k]
            # local point nearer a is the facet's j = 0 point when a is the facet's first vertex
            a_first = tri[:, a] == np.asarray(facets)[0, f]
            base = n_vertices + 2 * f
            cols.append(np.column_stack([np.where(a_first, base, base + 1), np.where(a_first, base + 1, base)]))
        s = np.concatenate(cols, axis=1)
    return (2 * s[:, :, None] + np.arange(2)[None, None, :]).reshape(len(s), -1)


def condense_bubble(K: np.ndarray) -> np.ndarray:
    """Static condensation of the last two local DOFs (the P3 bubble): ``(ne, 20, 20) -> (ne, 18, 18)``.

    ``K_bb - K_bi K_ii^-1 K_ib``; ``K_ii`` (2 x 2) is the bubble's own
    stiffness, positive definite for positive moduli (the bubble vanishes on
    the boundary: no rigid motion in its span); its inverse in closed form.
    """
    Kbb, Kbi = K[:, :-2, :-2], K[:, :-2, -2:]
    inv, _ = _inv2(np.ascontiguousarray(K[:, -2:, -2:]))
    return Kbb - (Kbi @ inv) @ Kbi.transpose(0, 2, 1)


@lru_cache(maxsize=None)
def _stiffness_maps(order: int):
    """``(M_lam, M_mu)``, each ``(16, (2 nb)^2)``: the element matrix (module docstring) is linear in
    ``C[e, (a, b, c, d)] = |det J| Jinv[c, a] Jinv[d, b]``, ``K_e = C_e @ (lam M_lam + mu M_mu)``."""
    S = reference_gradient_integrals(order)
    nb = S.shape[-1]
    Ml = np.zeros((2, 2, 2, 2, nb, 2, nb, 2))
    Mm = np.zeros_like(Ml)
    for a in range(2):
        for b in range(2):
            for c in range(2):
                for d in range(2):
                    Ml[a, b, c, d, :, a, :, b] += S[c, d]  # lam D_ab in block (a, b)
                    Mm[a, b, c, d, :, b, :, a] += S[c, d]  # mu D_ba in block (a, b)
                    if a == b:  # mu (D_xx + D_yy) in the diagonal blocks
                        for k in range(2):
                            Mm[a, b, c, d, :, k, :, k] += S[c, d]
    shape = (16, (2 * nb) ** 2)
    return Ml.reshape(shape), Mm.reshape(shape)


def _metric_products(points, triangles, thickness: float) -> np.ndarray:
    """``C[e, (a, b, c, d)] = thickness |det J| Jinv[c, a] Jinv[d, b]`` (ne, 16): the element matrices are
    linear in it (:func:`_stiffness_maps`)."""
    inv, det = _inverse_jacobians(points, triangles)
    ne = len(det)
    it = inv.transpose(0, 2, 1).reshape(ne, 4)  # [a, c] -> inv[c, a]
    C = (it[:, :, None] * it[:, None, :]).reshape(ne, 2, 2, 2, 2).transpose(0, 1, 3, 2, 4).reshape(ne, 16)
    C *= (thickness * np.abs(det))[:, None]
    return C


def element_matrices(points, triangles, order: int, lam, mu, thickness: float = 1.0) -> np.ndarray:
    """Element stiffness matrices ``(ne, 2 nk, 2 nk)`` on the kept DOFs (P3: bubble condensed).

    One ``(ne, 16) @ (16, (2 nb)^2)`` product per material parameter
    (:func:`_stiffness_maps`), equal to :func:`element_stiffness` of
    :func:`element_gradient_integrals` (tests/fem/test_elasticity.py).
    """
    C = _metric_products(points, triangles, thickness)
    ne = len(C)
    Ml, Mm = _stiffness_maps(order)
    lam, mu = np.asarray(lam, float), np.asarray(mu, float)
    if lam.ndim == 0 and mu.ndim == 0:
        K = C @ (float(lam) * Ml + float(mu) * Mm)
    else:
        lam, mu = np.broadcast_to(lam, (ne,)), np.broadcast_to(mu, (ne,))
        K = lam[:, None] * (C @ Ml) + mu[:, None] * (C @ Mm)
    nb2 = int(round(np.sqrt(K.shape[1])))
    K = K.reshape(ne, nb2, nb2)
    return condense_bubble(K) if order == 3 else K


@lru_cache(maxsize=None)
def _block_columns(order: int):
    """Flat indices into the ``(2 nb)^2`` element matrix of what :func:`element_node_block_array` needs.

    Returns ``(cols, n_pairs)``: ``cols`` lists the block entries of every
    local node pair (:func:`_pair_entries`, ``nk`` the kept nodes); for P3
    then the bubble coupling ``K[2 i + a, 2 nk + r]`` (``i`` < nk, ``a``,
    ``r`` in 0, 1; row by row) and the bubble's own ``2 x 2`` block.
    """
    nb = N_BASIS[order]
    nk = nb - 1 if order == 3 else nb
    m = 2 * nb
    r, c = _pair_entries(nk)
    cols = [r * m + c]
    if order == 3:
        cols.append([q * m + 2 * nk + k for q in range(2 * nk) for k in range(2)])
        cols.append([(2 * nk + a) * m + 2 * nk + b for a in range(2) for b in range(2)])
    return np.concatenate(cols), len(r) // 4


@lru_cache(maxsize=None)
def _block_maps(order: int):
    """The stiffness maps (:func:`_stiffness_maps`) restricted to :func:`_block_columns`, contiguous."""
    cols, _ = _block_columns(order)
    Ml, Mm = _stiffness_maps(order)
    return np.ascontiguousarray(Ml[:, cols]), np.ascontiguousarray(Mm[:, cols])


def _pair_entries(nk: int):
    """Local DOF row and column of the entries ``00, 01, 10, 11`` of every node pair ``(i, j)``, ``i <= j``.

    ``np.triu_indices(nk)`` order, a pair's four entries consecutive; a
    node's own block reads its upper entry ``01`` for ``10``.
    """
    iu, ju = np.triu_indices(nk)
    r = np.stack([2 * iu, 2 * iu, np.where(iu == ju, 2 * iu, 2 * iu + 1), 2 * iu + 1], axis=1).ravel()
    c = np.stack([2 * ju, 2 * ju + 1, np.where(iu == ju, 2 * ju + 1, 2 * ju), 2 * ju + 1], axis=1).ravel()
    return r, c


def element_node_block_array(points, triangles, order: int, lam, mu, thickness: float = 1.0) -> np.ndarray:
    """The local upper node-pair blocks of the element matrices: ``(ne, n_pairs, 4)``.

    Components ``00, 01, 10, 11`` of the block of every local node pair
    ``(i, j)``, ``i <= j`` (``np.triu_indices`` order of the kept nodes; P3:
    the bubble condensed), equal to those of :func:`element_matrices` (a
    node's own block with its upper entry ``01`` for ``10``); only these
    entries are formed: the product with the stiffness maps is restricted to
    them and, for P3, to the bubble coupling, and the condensation
    ``K_ij - K_ib K_bb^-1 K_bj`` is applied to them alone (what the
    node-block assembly, :mod:`pfcmc.fem.linalg.block_assembly`, sums).
    """
    _, npair = _block_columns(order)
    C = _metric_products(points, triangles, thickness)
    ne = len(C)
    Ml, Mm = _block_maps(order)
    K = C @ (float(lam) * Ml + float(mu) * Mm)  # (ne, len(cols))
    nblk = 4 * npair
    B = K[:, :nblk]  # (ne, 4 npair): the four entries of each pair consecutive
    if order == 3:
        # K_ij - (K_ib K_bb^-1) K_bj on the pair entries alone, K_bb (the bubble's 2 x 2) inverted in closed
        # form: one compiled pass per element (pfcmc/fem/linalg/_node_blocks.pyx; NumPy's batched (ne, 18, 18) product and
        # the selection of its entries were 0.4 s of the full window's assembly)
        n2 = 2 * (N_BASIS[3] - 1)
        B = condense_pairs(K, nblk, n2, *_pair_entries(n2 // 2))
    return np.ascontiguousarray(B).reshape(ne, npair, 4)


def _upper_entries(K: np.ndarray, d: np.ndarray, ties: bool = True):
    """Rows, columns and values of the upper-triangle contributions (``row <= col``) of element matrices.

    ``K`` (ne, m, m) symmetric, ``d`` (ne, m) their global columns (-1:
    eliminated; int32 keeps the index arrays half the size). The local upper
    triangle ``i <= j`` holds every distinct
    entry; ``K_ij`` goes to ``(min, max)`` of its two columns (its mirror
    ``K_ji`` would land below the diagonal). A local off-diagonal pair on one
    column (a rigid tie) stands for both ``K_ij`` and ``K_ji`` and counts twice;
    ``ties=False``: the caller knows no two DOFs share a column (the check skipped).
    """
    m = d.shape[1]
    iu, ju = np.triu_indices(m)
    r, c = d[:, iu], d[:, ju]
    vals = K[:, iu, ju]
    lo, hi = np.minimum(r, c), np.maximum(r, c)
    tie = ((lo == hi) & (iu != ju)[None, :]) if ties else None
    if tie is not None and tie.any():
        vals = np.where(tie, 2.0 * vals, vals)
    keep = lo >= 0
    if not keep.all():
        return lo[keep], hi[keep], vals[keep]
    return lo.ravel(), hi.ravel(), vals.ravel()


def assemble_stiffness(points, triangles, dofs, order: int, lam, mu, thickness: float = 1.0,
                       dof_map: np.ndarray | None = None, n: int | None = None, chunk: int = 5000,
                       upper: bool = False):
    """Sparse stiffness ``sum_e thickness * K_e`` (CSR), optionally in reduced coordinates.

    ``dofs`` (ne, 2 nb) from :func:`vector_dofs`; ``lam``, ``mu`` scalars or
    per-element arrays. ``dof_map`` (N,): column of each global DOF in the
    reduced system (-1: eliminated; entries on eliminated rows or columns are
    dropped, entries of DOFs sharing a column summed: ``P^T K P`` for the 0/1
    matrix ``P`` the map describes); ``n`` the reduced size. Elements are
    processed ``chunk`` at a time to bound the temporary memory (5000: the
    temporaries stay below glibc's largest mmap threshold, 32 MiB, so the
    heap reuses them instead of mapping fresh pages for every chunk; first
    assembly of the full standard window 2.15 -> 2.09 s, a repeated one
    1.92 -> 1.75 s); the entries go into arrays allocated once. ``upper``:
    only the upper triangle (diagonal included) of the symmetric result,
    about half the entries to sort and store (what PARDISO factorises;
    :func:`pfcmc.fem.linalg.solvers.symmetric_matvec` multiplies with it).
    """
    ne = len(triangles)
    lam = np.asarray(lam, float)
    mu = np.asarray(mu, float)
    if dof_map is None:
        n = int(dofs.max()) + 1 if n is None else n
    idx = np.int32 if n < 2**31 else np.int64
    kept = None if dof_map is None else dof_map[dof_map >= 0]
    ties = kept is not None and len(kept) > 0 and int(np.bincount(kept).max()) > 1  # DOFs sharing a column
    m = dofs.shape[1]
    per = m * (m + 1) // 2 if upper else m * m  # entries per element, at most
    rows, cols, vals = np.empty(ne * per, idx), np.empty(ne * per, idx), np.empty(ne * per)
    at = 0  # filled in place: no concatenation (a copy of every entry) at the end
    for s in range(0, ne, chunk):
        e = slice(s, min(ne, s + chunk))
        K = element_matrices(points, triangles[e], order, lam if lam.ndim == 0 else lam[e],
                             mu if mu.ndim == 0 else mu[e], thickness)
        d = (dofs[e] if dof_map is None else dof_map[dofs[e]]).astype(idx)
        if upper:
            r, c, v = _upper_entries(K, d, ties)
        elif dof_map is not None:
            r = np.broadcast_to(d[:, :, None], K.shape)
            c = np.broadcast_to(d[:, None, :], K.shape)
            keep = (r >= 0) & (c >= 0)
            r, c, v = r[keep], c[keep], K[keep]
        else:
            r = np.broadcast_to(d[:, :, None], K.shape).ravel()
            c = np.broadcast_to(d[:, None, :], K.shape).ravel()
            v = K.ravel()
        k = len(v)
        rows[at: at + k], cols[at: at + k], vals[at: at + k] = r.ravel(), c.ravel(), v.ravel()
        at += k
    if ne == 0:
        return sp.csr_matrix((n, n))
    A = sp.coo_matrix((vals[:at], (rows[:at], cols[:at])), shape=(n, n))
    del rows, cols, vals
    A = A.tocsr()
    A.sum_duplicates()
    # SciPy sums the duplicates in place and keeps views of the COO-sized buffers
    # (about 1.3x the summed entries here): copies of the summed length free them
    A.data, A.indices = A.data[: A.nnz].copy(), A.indices[: A.nnz].copy()
    return A


def element_mean_gradients(points, triangles, dofs, order: int, u: np.ndarray) -> np.ndarray:
    """Element means of the displacement gradient, ``(ne, 2, 2)``: ``[e, c, a] = mean d u_c / d x_a``.

    Exact: the mean of ``grad phi_i`` over a straight triangle is the inverse
    Jacobian times the reference mean (P1: ``grad L_k``; P2: ``grad L_k / 3``
    at the vertices, ``4/3 (grad L_a + grad L_b)`` on the edges; P3: the
    gradients are quadratic, which the edge-midpoint rule averages exactly,
    and the bubble's mean gradient is zero, so its DOFs are not needed).
    ``u`` real or complex, indexed by the global DOFs of ``dofs``.
    """
    xi = np.array([[0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
    nb = dofs.shape[1] // 2
    mref = _ref_grads(order, xi).mean(axis=2)[:nb]  # (nb, 2): exact (gradients at most quadratic)
    inv, _ = _inverse_jacobians(points, triangles)
    # optimize=True: NumPy's BLAS-backed contraction, 2.9x faster than its plain einsum loop here
    gphi = np.einsum("ic,eca->eia", mref, inv, optimize=True)  # (ne, nb, 2) mean grad of each basis function
    ue = np.asarray(u)[dofs].reshape(len(dofs), -1, 2)  # (ne, nb, component)
    return np.einsum("eic,eia->eca", ue, gphi, optimize=True)
