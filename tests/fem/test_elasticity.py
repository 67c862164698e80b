"""pfcmc.fem.elasticity against scikit-fem's own quadrature assembly, rigid-body modes and a patch test."""
import numpy as np
import pytest
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, MeshTri, asm
from skfem.helpers import ddot, sym_grad, trace

from pfcmc.fem.elasticity import assemble_stiffness, reference_gradient_integrals, vector_dofs


def _mesh(kind):
    if kind == "structured":
        m = MeshTri.init_tensor(np.linspace(0, 3, 5), np.linspace(0, 2, 4))
    elif kind == "distorted":
        m = MeshTri.init_tensor(np.linspace(0, 3, 7), np.linspace(0, 2, 6))
        rng = np.random.default_rng(4)
        p = m.p.copy()
        inner = (p[0] > 0) & (p[0] < 3) & (p[1] > 0) & (p[1] < 2)
        p[:, inner] += rng.uniform(-0.12, 0.12, (2, inner.sum()))
        m = MeshTri(p, m.t)
    else:  # sliver-ish elements and flipped orientation
        p = np.array([[0, 0], [1, 0], [1, 1e-3], [0, 1], [2.5, 0.4]], float).T
        t = np.array([[0, 1, 2], [0, 3, 2], [1, 4, 2]]).T
        m = MeshTri(p, t, sort_t=False)
    return m


def _skfem_K(m, order, lam, mu):
    e = ElementVector(ElementTriP1() if order == 1 else ElementTriP2())
    b = Basis(m, e, intorder=2 * order)

    @BilinearForm
    def a(u, v, w):
        eu, ev = sym_grad(u), sym_grad(v)
        return 2 * w["mu"] * ddot(eu, ev) + w["lam"] * trace(eu) * trace(ev)

    nq = b.X.shape[1]
    L = np.repeat(np.asarray(lam, float)[:, None], nq, axis=1)
    M = np.repeat(np.asarray(mu, float)[:, None], nq, axis=1)
    return asm(a, b, lam=L, mu=M), b


@pytest.mark.parametrize("kind", ["structured", "distorted", "slivers"])
@pytest.mark.parametrize("order", [1, 2])
def test_matches_skfem_quadrature_assembly(kind, order):
    m = _mesh(kind)
    ne = m.t.shape[1]
    rng = np.random.default_rng(0)
    lam = rng.uniform(0.5, 3.0, ne)
    mu = rng.uniform(0.5, 2.0, ne)
    ref, b = _skfem_K(m, order, lam, mu)
    t = m.t.T
    dofs = vector_dofs(m.p.shape[1], t, m.t2f if order == 2 else None, order)
    assert np.array_equal(np.sort(dofs, axis=1), np.sort(b.element_dofs.T, axis=1))
    K = assemble_stiffness(m.p.T, t, dofs, order, lam, mu, n=b.N)
    assert abs(K - ref).max() <= 1e-12 * abs(ref).max()


@pytest.mark.parametrize("order", [1, 2, 3])
def test_rigid_body_modes_and_uniform_strain_energy(order):
    """Rigid motions give no force; a uniform strain gives the exact energy (P3: it does not excite the
    bubble, whose mean gradient is zero, so the condensed energy is exact too)."""
    m = _mesh("distorted")
    t = m.t.T
    dofs = vector_dofs(m.p.shape[1], t, m.t2f if order > 1 else None, order, facets=m.facets)
    lam, mu = 1.7, 0.9
    K = assemble_stiffness(m.p.T, t, dofs, order, lam, mu)
    # node coordinates of every DOF (vertices, then edge midpoints for P2, edge thirds for P3)
    xy = {1: m.p.T, 2: np.vstack([m.p.T, m.p[:, m.facets].mean(axis=1).T])}.get(order)
    xy = _p3_points(m) if order == 3 else xy
    x, y = xy[:, 0], xy[:, 1]

    def field(ux, uy):
        u = np.zeros(2 * len(xy))
        u[0::2], u[1::2] = ux, uy
        return u

    for u in (field(np.ones_like(x), 0 * x), field(0 * x, np.ones_like(x)), field(-y, x)):
        assert np.linalg.norm(K @ u) <= 1e-11 * np.linalg.norm(K.data) * np.linalg.norm(u)
    # uniform strain exx = a, eyy = b, exy = c/2: energy u^T K u = area * (2 mu e:e + lam tr(e)^2)
    a_, b_, c_ = 0.3, -0.2, 0.5
    u = field(a_ * x + c_ * y, b_ * y)
    e = np.array([[a_, c_ / 2], [c_ / 2, b_]])
    area = 3.0 * 2.0
    expect = area * (2 * mu * np.sum(e * e) + lam * np.trace(e) ** 2)
    assert u @ (K @ u) == pytest.approx(expect, rel=1e-11)


def test_reference_integrals_properties():
    for order, nb in ((1, 3), (2, 6)):
        S = reference_gradient_integrals(order)
        assert S.shape == (2, 2, nb, nb)
        # partition of unity: sum_i grad phi_i = 0 -> every row sum vanishes
        assert np.allclose(S.sum(axis=3), 0, atol=1e-14)
        # S_cd = S_dc^T and the Laplacian block is positive semi-definite with a 1D kernel (constants)
        assert np.allclose(S[0, 1], S[1, 0].T)
        w = np.linalg.eigvalsh(S[0, 0] + S[1, 1])
        assert w[0] == pytest.approx(0, abs=1e-14) and w[1] > 1e-3


def test_reduced_map_equals_ptkp():
    m = _mesh("distorted")
    t = m.t.T
    dofs = vector_dofs(m.p.shape[1], t, m.t2f, 2)
    N = int(dofs.max()) + 1
    rng = np.random.default_rng(5)
    col = np.arange(N)
    col[rng.choice(N, 10, replace=False)] = -1  # eliminated
    keep = col >= 0
    col[keep] = np.arange(keep.sum())
    tied = np.flatnonzero(keep)[:4]
    col[tied] = col[tied[0]]  # four DOFs on one column (a rigid tie)
    used = np.unique(col[col >= 0])
    remap = -np.ones(N, np.int64)
    remap[used] = np.arange(len(used))
    col = np.where(col >= 0, remap[np.maximum(col, 0)], -1)
    n = len(used)
    K = assemble_stiffness(m.p.T, t, dofs, 2, 1.2, 0.8)
    rows = np.flatnonzero(col >= 0)
    P = sp.csr_matrix((np.ones(len(rows)), (rows, col[rows])), shape=(N, n))
    Kr = assemble_stiffness(m.p.T, t, dofs, 2, 1.2, 0.8, dof_map=col, n=n)
    assert abs(Kr - P.T @ K @ P).max() <= 1e-13 * abs(K).max()


@pytest.mark.parametrize("order", [1, 2])
def test_element_mean_gradients_match_skfem_interpolation(order):
    from pfcmc.fem.elasticity import element_mean_gradients

    m = _mesh("distorted")
    e = ElementVector(ElementTriP1() if order == 1 else ElementTriP2())
    b = Basis(m, e, intorder=2 * order)
    u = np.random.default_rng(7).normal(size=b.N) + 1j * np.random.default_rng(8).normal(size=b.N)
    dofs = vector_dofs(m.p.shape[1], m.t.T, m.t2f if order == 2 else None, order)
    got = element_mean_gradients(m.p.T, m.t.T, dofs, order, u)
    dx = b.dx
    for part, take in ((u.real, np.real), (u.imag, np.imag)):
        gr = b.interpolate(part).grad  # (2, 2, ne, nq)
        ref = (np.sum(gr * dx, axis=-1) / dx.sum(axis=-1)).transpose(2, 0, 1)
        assert np.allclose(take(got), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_element_mean_gradients_exact_for_linear_field():
    from pfcmc.fem.elasticity import element_mean_gradients

    m = _mesh("distorted")
    xy = np.vstack([m.p.T, m.p[:, m.facets].mean(axis=1).T])
    A = np.array([[0.3, -0.7], [1.1, 0.2]])
    u = np.zeros(2 * len(xy))
    u[0::2], u[1::2] = xy @ A[0], xy @ A[1]
    dofs = vector_dofs(m.p.shape[1], m.t.T, m.t2f, 2)
    got = element_mean_gradients(m.p.T, m.t.T, dofs, 2, u)
    assert np.allclose(got, A[None], atol=1e-13)


def test_system_basis_numbering_matches_the_assembly():
    """System.basis (for notebooks) uses the same DOF numbering as P: skfem's own stiffness equals P^T K P."""
    from pfcmc.fem.modulus import FemParams, assemble
    from _fe_meshes import two_phase_block

    mesh = two_phase_block()
    s = assemble(mesh, FemParams(order=2))
    b = s.basis
    mu = np.where(s.mesh.phase == 0, s.lame.mu_a, 1.0)
    lam = np.where(s.mesh.phase == 0, s.lame.lam_a, s.lame.lam_m_unit)
    K, _ = _skfem_K(s.skmesh, 2, lam, mu)
    ref = (s.P.T @ (K * FemParams().thickness) @ s.P).tocsr()
    Kfull = (s.Ka + s.Km).tocsr()
    used = np.unique(s.dof_map[s.dof_map >= 0])  # the unknowns; the platen's block layout adds dummies
    assert abs(Kfull[used][:, used] - ref[used][:, used]).max() <= 1e-10 * abs(ref).max()
    dummy = np.setdiff1d(np.arange(s.ndof), used)
    assert s.tie is not None and len(dummy) > 0  # the default platen on a fixed bottom keeps node blocks
    D = Kfull[dummy]  # a dummy row holds its positive diagonal only: decoupled, zero in every solution
    assert np.array_equal(D.tocoo().col[D.tocoo().data != 0], dummy[D.tocoo().row[D.tocoo().data != 0]])
    assert np.all(Kfull.diagonal()[dummy] > 0)
    assert b.N == s.P.shape[0]


# ---------------------------------------------------------------------------
# P3 (bubble condensed): against scikit-fem's ElementTriP3 on a sorted-vertex
# mesh (where its edge DOFs are conforming), condensed there globally
# ---------------------------------------------------------------------------
def _p3_points(m):
    """Location of each pfcmc P3 scalar node: vertices, then per facet the points at 1/3 and 2/3 from facets[0]."""
    a, b = m.p[:, m.facets[0]].T, m.p[:, m.facets[1]].T
    edge = np.empty((2 * m.facets.shape[1], 2))
    edge[0::2] = (2 * a + b) / 3
    edge[1::2] = (a + 2 * b) / 3
    return np.vstack([m.p.T, edge])


def _p3_skfem_condensed(m, lam, mu):
    """scikit-fem's P3 stiffness, interior DOFs condensed, permuted to pfcmc's numbering."""
    from scipy.spatial import cKDTree
    from skfem import ElementTriP3

    e = ElementVector(ElementTriP3())
    b = Basis(m, e, intorder=4)

    @BilinearForm
    def a(u, v, w):
        eu, ev = sym_grad(u), sym_grad(v)
        return 2 * w["mu"] * ddot(eu, ev) + w["lam"] * trace(eu) * trace(ev)

    nq = b.X.shape[1]
    K = asm(a, b, lam=np.repeat(lam[:, None], nq, axis=1), mu=np.repeat(mu[:, None], nq, axis=1)).tocsr()
    pts = _p3_points(m)
    perm = -np.ones(2 * len(pts), np.int64)  # pfcmc DOF -> skfem DOF
    tree = cKDTree(pts)
    for comp, idx in enumerate(b.split_indices()):
        d, k = tree.query(b.doflocs[:, idx].T)
        on = d < 1e-12
        perm[2 * k[on] + comp] = idx[on]
    assert np.all(perm >= 0)
    inner = np.setdiff1d(np.arange(b.N), perm)
    assert len(inner) == 2 * m.t.shape[1]  # one bubble per element
    Kbb, Kbi, Kii = K[perm][:, perm], K[perm][:, inner], K[inner][:, inner]
    import scipy.sparse.linalg as spla

    return (Kbb - Kbi @ spla.spsolve(Kii.tocsc(), Kbi.T.tocsc())).toarray()


@pytest.mark.parametrize("kind", ["structured", "distorted", "slivers"])
def test_p3_matches_skfem_after_condensation(kind):
    m = _mesh(kind)
    m = MeshTri(m.p, m.t)  # sorted vertices: scikit-fem's P3 is conforming there
    ne = m.t.shape[1]
    rng = np.random.default_rng(1)
    lam, mu = rng.uniform(0.5, 3.0, ne), rng.uniform(0.5, 2.0, ne)
    ref = _p3_skfem_condensed(m, lam, mu)
    # pfcmc on the same mesh with its vertices in another order per element (orientation handled)
    t = m.t.T[:, [0, 2, 1]] if kind != "slivers" else m.t.T[:, [1, 2, 0]]
    m2 = MeshTri(m.p, t.T.copy(), sort_t=False)
    assert np.array_equal(m2.facets, m.facets)
    dofs = vector_dofs(m.p.shape[1], t, m2.t2f, 3, facets=m2.facets)
    K = assemble_stiffness(m.p.T, t, dofs, 3, lam, mu, n=ref.shape[0]).toarray()
    assert np.abs(K - ref).max() <= 1e-10 * np.abs(ref).max()


def test_p3_reference_integrals_and_mean_gradients():
    from pfcmc.fem.elasticity import element_mean_gradients

    S = reference_gradient_integrals(3)
    assert S.shape == (2, 2, 10, 10)
    assert np.allclose(S.sum(axis=3), 0, atol=1e-13)
    w = np.linalg.eigvalsh(S[0, 0] + S[1, 1])
    assert w[0] == pytest.approx(0, abs=1e-13) and w[1] > 1e-3
    # a cubic field is interpolated exactly: element-mean gradients equal the exact means of grad f
    m = _mesh("distorted")
    f = lambda x, y: x ** 3 - 2 * x * y ** 2 + 0.5 * y
    grad = lambda x, y: np.array([3 * x ** 2 - 2 * y ** 2, -4 * x * y + 0.5])
    xq, wq = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]]), np.full(3, 1 / 3)  # degree 2 (grad f quadratic)
    q = m.p.T[m.t.T]  # (ne, 3, 2)
    X = q[:, 0, None, :] + xq[None, :, 0, None] * (q[:, 1] - q[:, 0])[:, None] \
        + xq[None, :, 1, None] * (q[:, 2] - q[:, 0])[:, None]  # (ne, 3, 2)
    ref = np.einsum("q,cnq->nc", wq, grad(X[..., 0], X[..., 1]))
    xy = _p3_points(m)
    u = np.zeros(2 * len(xy))
    u[0::2] = f(xy[:, 0], xy[:, 1])
    u[1::2] = -f(xy[:, 1], xy[:, 0])
    dofs = vector_dofs(m.p.shape[1], m.t.T, m.t2f, 3, facets=m.facets)
    got = element_mean_gradients(m.p.T, m.t.T, dofs, 3, u)
    assert np.allclose(got[:, 0, :], ref, rtol=1e-11, atol=1e-11)
    ref_y = -np.einsum("q,cnq->nc", wq, grad(X[..., 1], X[..., 0]))[:, ::-1]
    assert np.allclose(got[:, 1, :], ref_y, rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_element_matrices_equal_the_gradient_integral_route(order):
    """The (ne, 16) @ (16, m^2) product route equals lam D_ab + mu (delta_ab lap + D_ba) built from D."""
    from pfcmc.fem.elasticity import condense_bubble, element_gradient_integrals, element_matrices, element_stiffness

    m = _mesh("distorted")
    p, t = m.p.T, m.t.T
    rng = np.random.default_rng(3)
    lam, mu = rng.uniform(0.5, 3.0, len(t)), rng.uniform(0.5, 2.0, len(t))
    D, _ = element_gradient_integrals(p, t, order)
    for lm in ((lam, mu), (1.3, 0.7)):
        ref = 2.5 * element_stiffness(D, *lm)
        if order == 3:
            ref = condense_bubble(ref)
        got = element_matrices(p, t, order, *lm, thickness=2.5)
        assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("order", [1, 2, 3])
def test_element_node_blocks_are_the_element_matrices_pair_blocks(order):
    """``element_node_block_array`` (only the upper node-pair entries formed, P3 condensed on them alone)
    equals the pair blocks cut from the whole element matrices of the gradient-integral route (an
    independent code path), a node's own block with its upper entry in both off-diagonal places."""
    from pfcmc.fem.elasticity import condense_bubble, element_gradient_integrals, element_node_block_array, element_stiffness

    m = _mesh("distorted")
    p, t = m.p.T, m.t.T
    D, _ = element_gradient_integrals(p, t, order)
    K = 2.5 * element_stiffness(D, 1.3, 0.7)
    if order == 3:
        K = condense_bubble(K)
    nk = K.shape[1] // 2
    iu, ju = np.triu_indices(nk)
    Kb = K.reshape(len(K), nk, 2, nk, 2)
    ref = [Kb[:, iu, 0, ju, 0], Kb[:, iu, 0, ju, 1], np.where(iu == ju, Kb[:, iu, 0, ju, 1], Kb[:, iu, 1, ju, 0]),
           Kb[:, iu, 1, ju, 1]]
    got = element_node_block_array(p, t, order, 1.3, 0.7, thickness=2.5)
    assert got.shape == (len(t), len(iu), 4)
    for a, b in zip(np.moveaxis(got, 2, 0), ref):
        assert a.shape == (len(t), len(iu))
        assert np.abs(a - b).max() <= 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("order", [2, 3])
def test_upper_triangle_with_ties_equals_triu_of_ptkp(order):
    m = _mesh("distorted")
    t = m.t.T
    dofs = vector_dofs(m.p.shape[1], t, m.t2f, order, facets=m.facets)
    N = int(dofs.max()) + 1
    rng = np.random.default_rng(6)
    col = -np.ones(N, np.int64)
    free = np.sort(rng.choice(N, N - 12, replace=False))
    col[free] = rng.permutation(len(free))
    tied = free[:5]
    col[tied] = col[tied[0]]  # a rigid tie: several DOFs on one column
    used = np.unique(col[col >= 0])
    remap = -np.ones(N, np.int64)
    remap[used] = np.arange(len(used))
    col = np.where(col >= 0, remap[np.maximum(col, 0)], -1)
    n = len(used)
    full = assemble_stiffness(m.p.T, t, dofs, order, 1.2, 0.8, dof_map=col, n=n)
    up = assemble_stiffness(m.p.T, t, dofs, order, 1.2, 0.8, dof_map=col, n=n, upper=True)
    assert abs(up - sp.triu(full)).max() <= 1e-13 * abs(full).max()



@pytest.mark.parametrize("upper", [False, True])
def test_assembled_csr_holds_no_buffer_beyond_its_entries(upper):
    """The assembled matrix keeps arrays of its summed length, not views of the larger COO
    buffers SciPy sums the duplicates in (which would stay allocated)."""
    m = MeshTri.init_tensor(np.linspace(0, 1, 6), np.linspace(0, 1, 5))
    p, t = m.p.T.copy(), m.t.T.copy()
    from pfcmc.fem.modulus import _edges

    edges, eid = _edges(t)
    d = vector_dofs(len(p), t, eid.T, 3, edges.T)
    A = assemble_stiffness(p, t, d, 3, 1.0, 1.0, upper=upper)
    assert A.nnz < 0.9 * d.shape[1] ** 2 * len(t)  # duplicates were summed
    for arr in (A.data, A.indices):
        base = arr if arr.base is None else arr.base
        assert base.nbytes == A.nnz * arr.itemsize
