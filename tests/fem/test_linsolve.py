"""Sparse direct backends (pfcmc.fem.linalg.solvers) against SciPy's SuperLU and each other.

The reference is an independent dense solve (numpy.linalg.solve) of a small
complex symmetric FE system (stones + viscoelastic mortar, assembled by
pfcmc.fem.modulus) and SuperLU, the long-standing default; singular systems are an FE
stiffness without any support (three rigid-body modes) and a matrix with an
empty row.
"""
import numpy as np
import pytest
import scipy.sparse as sp

from pfcmc.fem.linalg import solvers as linsolve
from pfcmc.errors import ConfigError, SolverError
from pfcmc.fem.modulus import FemParams, _check_solution, assemble, solve
from pfcmc.fem.materials import paper_mortar
from _meshes import checker_mesh

BACKENDS = linsolve.available()
needs_pardiso = pytest.mark.skipif("pardiso" not in BACKENDS, reason="MKL (pip package 'mkl') not installed")


@pytest.fixture(scope="module")
def fe_system():
    s = assemble(checker_mesh(), FemParams(top="traction", order=2))
    G = complex(paper_mortar().G_star(np.array([10.0]))[0])
    K = (s.Ka + G * s.Km).tocsr()
    return s, G, K, s.f.astype(complex)


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_system_is_complex_symmetric_not_hermitian(fe_system):
    _, G, K, _ = fe_system
    scale = abs(K).max()
    assert abs((K - K.T)).max() < 1e-12 * scale  # symmetric up to assembly round-off
    assert abs((K - K.conj().T)).max() > 1e-3 * scale  # not Hermitian


@pytest.mark.parametrize("backend", BACKENDS)
def test_backend_matches_dense_and_superlu(fe_system, backend):
    _, _, K, f = fe_system
    x_dense = np.linalg.solve(K.toarray(), f)
    x_slu = linsolve.factorize(K, "superlu").solve(f)
    x = linsolve.factorize(K, backend).solve(f)
    assert rel(x, x_slu) < 1e-8
    assert rel(x, x_dense) < 1e-8
    assert np.linalg.norm(K @ x - f) / np.linalg.norm(f) < 1e-10


@pytest.mark.parametrize("backend", BACKENDS)
def test_real_spd_factor_with_complex_and_multiple_rhs(fe_system, backend):
    s, _, _, f = fe_system
    A = (s.Ka + 3.0 * s.Km).tocsr()
    rng = np.random.default_rng(1)
    B = rng.standard_normal((A.shape[0], 3)) + 1j * rng.standard_normal((A.shape[0], 3))
    X_dense = np.linalg.solve(A.toarray(), B)
    F = linsolve.factorize(A, backend)
    X = F.solve(B)
    assert X.shape == B.shape and np.iscomplexobj(X)
    assert rel(X, X_dense) < 1e-9
    assert rel(F.solve(B[:, 1]), X_dense[:, 1]) < 1e-9


@pytest.mark.parametrize("backend", BACKENDS)
def test_solver_reuses_analysis_and_restarts_on_new_pattern(fe_system, backend):
    s, _, _, f = fe_system
    solver = linsolve.Solver(backend, reuse=True)
    for k, G in enumerate(paper_mortar().G_star(np.array([0.01, 4.0, 16.0, 1000.0]))):
        K = (s.Ka + G * s.Km).tocsr()
        F = solver.factorize(K)
        if k > 0 and backend == "pardiso":
            assert F.analyse_s == 0.0  # nothing recomputed
        assert rel(F.solve(f), linsolve.factorize(K, "superlu").solve(f)) < 1e-8
    # another pattern (smaller matrix) must not reuse the old analysis
    K2 = (s.Ka + 2.0 * s.Km).tocsr()[:-4, :-4]
    b2 = f[:-4]
    x2 = solver.factorize(K2).solve(b2)
    assert rel(x2, np.linalg.solve(K2.toarray(), b2)) < 1e-8
    solver.release()


@pytest.mark.parametrize("backend", BACKENDS)
def test_unsupported_fe_stiffness_raises(fe_system, backend):
    """No boundary condition: rigid-body modes, singular. Factorisation or the residual check must refuse it."""
    s, G, _, _ = fe_system
    mesh = checker_mesh()
    from skfem import MeshTri

    from pfcmc.fem.elasticity import assemble_stiffness, vector_dofs
    m = MeshTri(mesh.points.T.copy(), mesh.triangles.T.copy())
    t = m.t.T
    dofs = vector_dofs(len(mesh.points), t, m.t2f, 2)
    n = 2 * (len(mesh.points) + m.facets.shape[1])
    agg = mesh.phase == 0
    Ka = assemble_stiffness(mesh.points, t[agg], dofs[agg], 2, s.lame.lam_a, s.lame.mu_a, n=n)
    Km = assemble_stiffness(mesh.points, t[~agg], dofs[~agg], 2, s.lame.lam_m_unit, 1.0, n=n)
    K = (Ka + G * Km).tocsr()
    b = np.random.default_rng(2).standard_normal(K.shape[0]) + 0j  # not in the range of K
    with pytest.raises(SolverError):
        x = linsolve.factorize(K, backend).solve(b)
        _check_solution(K, x, b, 1e-6, "test")


@pytest.mark.parametrize("backend", BACKENDS)
def test_empty_row_raises_at_factorisation(fe_system, backend):
    _, _, K, _ = fe_system
    L = K.tolil()
    L[7, :] = 0
    L[:, 7] = 0
    with pytest.raises(SolverError):
        linsolve.factorize(L.tocsr(), backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_finite_entries_raise(fe_system, backend):
    _, _, K, _ = fe_system
    K = K.copy()
    K.data[3] = np.nan
    with pytest.raises(SolverError):
        linsolve.factorize(K, backend)


@needs_pardiso
def test_pardiso_two_threads_same_solution(fe_system):
    _, _, K, f = fe_system
    x1 = linsolve.factorize(K, "pardiso", threads=1).solve(f)
    x2 = linsolve.factorize(K, "pardiso", threads=2).solve(f)
    assert rel(x2, x1) < 1e-12


def test_default_threads_follow_environment(monkeypatch):
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert linsolve.default_threads() == 1
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert linsolve.default_threads() == 3
    monkeypatch.setenv("MKL_NUM_THREADS", "2")
    assert linsolve.default_threads() == 2


def test_bad_backend_and_threads_are_config_errors():
    K = sp.eye(3, format="csr")
    with pytest.raises(ConfigError, match="superlu"):
        linsolve.factorize(K, "mumps")
    with pytest.raises(ConfigError):
        linsolve.factorize(K, "auto", threads=0)
    with pytest.raises(ConfigError, match="fem.solver.backend"):
        FemParams(solver={"backend": "umfpack"})
    with pytest.raises(ConfigError, match="fem.solver.threads"):
        FemParams(solver={"threads": 0})
    assert linsolve.resolve("auto") in BACKENDS


@pytest.mark.parametrize("strategy", ["direct", "reuse"])
def test_fem_solve_same_modulus_with_every_backend(strategy):
    mesh = checker_mesh(seed=3)
    freqs = [0.01, 4.0, 10.0, 16.0]
    ref = solve(mesh, freqs, FemParams(top="traction", order=2, solver={"backend": "superlu", "method": "direct"}))
    for backend in BACKENDS:
        r = solve(mesh, freqs, FemParams(top="traction", order=2, solver={"backend": backend, "method": strategy}))
        assert r.info["backend"] == backend
        np.testing.assert_allclose(r.E_star, ref.E_star, rtol=1e-8)


def test_upper_triangle_helpers():
    import scipy.sparse as sp

    rng = np.random.default_rng(3)
    A = sp.random(40, 40, density=0.2, random_state=4)
    A = (A + A.T + 40 * sp.eye(40)).tocsr()
    U = sp.triu(A, format="csr")
    U.sort_indices()
    assert linsolve._is_sorted_upper(U)
    assert not linsolve._is_sorted_upper(A.tocsr())  # entries below the diagonal
    assert abs(linsolve.full_from_upper(U) - A).max() < 1e-14
    x = rng.normal(size=40) + 1j * rng.normal(size=40)
    assert np.allclose(linsolve.symmetric_matvec(U, x), A @ x, rtol=1e-13)
    b = rng.normal(size=40)
    for backend in linsolve.available():
        xu = linsolve.factorize(U, backend, upper=True).solve(b)
        assert np.allclose(A @ xu, b, rtol=1e-10)


@needs_pardiso
@pytest.mark.parametrize("kw", [dict(top="traction"), dict(support="rollers", top="platen")])
def test_pardiso_block_format_for_node_paired_spd_systems(kw):
    """Fixed bottom and a traction top: every node keeps both DOFs, PARDISO gets 2 x 2 blocks; rollers + platen
    tie: plain CSR.

    Both must solve the real SPD system to round-off (against the dense solve),
    from the upper triangle, with one or several right-hand sides.
    """
    s = assemble(checker_mesh(), FemParams(order=3, **kw))
    A = (s.Ka_upper + 3.0 * s.Km_upper).tocsr()
    full = linsolve.full_from_upper(A).toarray()
    h = linsolve._Pardiso(A, 1, upper=True)
    paired = kw["top"] == "traction"
    assert h.block == (2 if paired else 1)
    h.factor(A)
    rng = np.random.default_rng(2)
    B = rng.standard_normal((A.shape[0], 2))
    X = h.solve(B)
    assert rel(X, np.linalg.solve(full, B)) < 1e-10
    assert h.nnz_factor > A.nnz  # scalar entries of the factor, blocks counted as 4
    h.release()


def test_block_upper_mirrors_diagonal_blocks_and_refuses_unpaired():
    rng = np.random.default_rng(4)
    node = (sp.random(5, 5, density=0.4, random_state=5) + sp.eye(5)).toarray() != 0
    node = node | node.T
    Sb = np.kron(node, np.ones((2, 2))) * rng.uniform(0.5, 1.5, (10, 10))
    Sb = Sb + Sb.T + 10 * np.eye(10)  # symmetric, node-paired pattern
    U = sp.triu(sp.csr_matrix(Sb), format="csr")
    U.sort_indices()
    indptr, indices, data = linsolve._block_upper(U)
    D = sp.bsr_matrix((data, indices, indptr), shape=(10, 10)).toarray()
    assert np.allclose(np.triu(D), np.triu(Sb))  # the upper triangle, unchanged
    assert np.allclose([D[2 * i + 1, 2 * i] for i in range(5)], [Sb[2 * i + 1, 2 * i] for i in range(5)])
    assert np.allclose(np.tril(D, -1)[np.kron(np.eye(5), np.ones((2, 2))) == 0], 0)  # nothing else below
    # a pattern that does not come in node pairs is refused, as is an odd size
    P = sp.triu(sp.diags([4.0] * 10) + sp.diags([1.0] * 7, 3) + sp.diags([1.0] * 7, -3), format="csr")
    P.sort_indices()
    assert linsolve._block_upper(P) is None
    assert linsolve._block_upper(sp.triu(sp.eye(9), format="csr")) is None


def test_block_upper_object_round_trips_and_passes_unpaired_through():
    """:func:`linsolve.block_upper`: node-paired real upper triangles become BlockUpper (whose
    ``tocsr`` gives the same upper triangle back); unpaired, complex or unsorted ones come back as given."""
    s = assemble(checker_mesh(), FemParams(top="traction", order=3))
    U = (s.Ka_upper + 3.0 * s.Km_upper).tocsr()
    B = linsolve.block_upper(U)
    assert isinstance(B, linsolve.BlockUpper)
    assert B.shape == U.shape
    assert abs(B.tocsr() - U).max() == 0
    Uc = (s.Ka_upper + (3.0 + 1.0j) * s.Km_upper).tocsr()
    assert linsolve.block_upper(Uc) is Uc
    sr = assemble(checker_mesh(), FemParams(order=3, support="rollers", top="platen"))
    Ur = (sr.Ka_upper + 3.0 * sr.Km_upper).tocsr()
    assert linsolve.block_upper(Ur) is Ur


@pytest.mark.parametrize("backend", BACKENDS)
def test_factor_of_block_upper_solves_after_its_values_are_dropped(backend):
    """A BlockUpper factorised by every backend solves the system to round-off (dense reference).

    PARDISO's real Cholesky drops its copy of the matrix values after the
    factorisation (a zero-filled placeholder stands in: the solve phase reads
    only the factor when no pivot was perturbed and no refinement is asked
    for). Were the placeholder read, the solutions would be wrong here."""
    s = assemble(checker_mesh(), FemParams(top="traction", order=3))
    U = (s.Ka_upper + 3.0 * s.Km_upper).tocsr()
    full = linsolve.full_from_upper(U).toarray()
    B = linsolve.block_upper(U)
    F = linsolve.factorize(B, backend, upper=True)
    if backend == "pardiso":
        assert not np.any(F.h._a)  # the values are no longer held
    rng = np.random.default_rng(3)
    b = rng.standard_normal((U.shape[0], 3))
    assert rel(F.solve(b), np.linalg.solve(full, b)) < 1e-10
    F.release()


@pytest.mark.parametrize("kw", [dict(top="traction"), dict(support="rollers", top="platen")])
def test_block_upper_sum_equals_the_scalar_sum(kw):
    """``block_upper_sum(Ka, Km, c)`` is ``Ka + c Km``: node-paired systems (fixed bottom) come as
    BlockUpper built by index arithmetic, the others through the CSR sum; the same matrix either way."""
    s = assemble(checker_mesh(), FemParams(order=3, **kw))
    c = 3.7
    ref = linsolve.full_from_upper((s.Ka_upper + c * s.Km_upper).tocsr()).toarray()
    K = linsolve.block_upper_sum(s.Ka_upper, s.Km_upper, c)
    paired = kw["top"] == "traction"
    assert isinstance(K, linsolve.BlockUpper) == paired
    got = linsolve.full_from_upper(K.tocsr() if isinstance(K, linsolve.BlockUpper) else K).toarray()
    assert np.array_equal(got, ref)
    if paired:
        assert linsolve._paired_blocks(s.Ka_upper) is not None and linsolve._paired_blocks(s.Km_upper) is not None


def test_paired_blocks_keep_entries_that_sum_to_zero_and_refuse_broken_pairs():
    """The CSR sum drops an entry whose two terms cancel (its pattern is then not node-paired); the
    block sum keeps it as a stored zero. A pattern missing one entry of a node block is refused."""
    A = sp.csr_matrix(np.array([[4.0, 1.0, 2.0, 0.5], [0.0, 4.0, 0.3, 0.2], [0, 0, 4.0, 1.0], [0, 0, 0, 4.0]]))
    A.sort_indices()  # node-paired upper triangle (no zero inside a stored block)
    B = np.array([[1.0, 0.0, -1.0, 0.1], [0.0, 1.0, 0.2, 0.1], [0, 0, 1.0, 0.0], [0, 0, 0, 1.0]])
    Bfull = sp.triu(sp.csr_matrix(np.ones((4, 4))), format="csr")  # B's upper triangle, stored zeros kept
    Bfull.data = B[np.triu_indices(4)]
    K = linsolve.block_upper_sum(A, Bfull, 2.0)
    assert (A + 2.0 * Bfull).tocsr().nnz == 9  # the (0, 2) entry cancels: the CSR sum drops it
    assert isinstance(K, linsolve.BlockUpper) and K.data.shape == (3, 2, 2)
    assert np.array_equal(linsolve.full_from_upper(K.tocsr()).toarray(),
                          linsolve.full_from_upper(A + 2.0 * Bfull).toarray())
    broken = sp.csr_matrix(Bfull.toarray() * (np.arange(16).reshape(4, 4) != 3))  # (0, 3) missing
    broken.sort_indices()
    assert linsolve._paired_blocks(broken) is None


def test_block_upper_sum_refuses_a_node_without_its_diagonal_block():
    """A node in neither matrix (no diagonal block in the sum) is not a valid SPD triangle: the CSR route."""
    A = sp.csr_matrix(np.array([[4.0, 1.0, 0, 0], [0.0, 4.0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]))
    A.sort_indices()
    assert linsolve._paired_blocks(A) is not None  # paired as far as it goes
    K = linsolve.block_upper_sum(A, A.copy(), 2.0)
    assert not isinstance(K, linsolve.BlockUpper)
    assert np.array_equal(K.toarray(), 3.0 * A.toarray())


@pytest.mark.parametrize("order", [1, 2, 3])
def test_node_blocks_are_what_a_fixed_bottom_system_stores_and_round_trip(order):
    """Fixed bottom: System keeps Ka and Km as NodeBlocks (assembled by node pairs, pfcmc.fem.linalg.block_assembly);
    their scalar CSR is the scalar assembly's upper triangle (the COO route of pfcmc.fem.elasticity, an
    independent code): the same pattern, the values to summation-order rounding; the diagonal too; and
    the block sum equals the CSR route bit for bit. Rollers + platen (unpaired): plain CSR."""
    from pfcmc.fem.elasticity import assemble_stiffness

    m = checker_mesh()
    s = assemble(m, FemParams(top="traction", order=order))
    assert isinstance(s.Ka_stored, linsolve.NodeBlocks) and isinstance(s.Km_stored, linsolve.NodeBlocks)
    # the CSR the assembly gives, built again here through the scalar route
    col = np.full(s.P.shape[0], -1)
    Pc = s.P.tocoo()
    col[Pc.row] = Pc.col
    agg = s.mesh.phase == 0
    dofs = s.element_dofs()
    for U, sel, lam, mu in ((s.Ka_stored, agg, s.lame.lam_a, s.lame.mu_a), (s.Km_stored, ~agg, s.lame.lam_m_unit, 1.0)):
        ref = assemble_stiffness(s.mesh.points, s.mesh.triangles[sel], dofs[sel], order, lam, mu, 100.0, dof_map=col,
                                 n=s.ndof, upper=True)
        got = U.tocsr()
        assert got.has_sorted_indices and np.array_equal(got.indptr, ref.indptr)
        assert np.array_equal(got.indices, ref.indices)
        assert np.abs(got.data - ref.data).max() <= 1e-14 * np.abs(ref.data).max()
        assert got.nnz == U.nnz
        assert np.abs(U.diagonal() - ref.diagonal()).max() <= 1e-14 * np.abs(ref.data).max()
    c = 2.3
    K = linsolve.block_upper_sum(s.Ka_stored, s.Km_stored, c)
    K_csr = linsolve.block_upper_sum(s.Ka_upper, s.Km_upper, c)
    assert isinstance(K, linsolve.BlockUpper) and isinstance(K_csr, linsolve.BlockUpper)
    # the same values bit for bit; the merged pattern is the union of both phases' (SciPy's BSR sum drops
    # blocks that are exactly zero, which P2 on this right-angled mesh has)
    assert np.array_equal(K.tocsr().toarray(), K_csr.tocsr().toarray())
    for X in (s.Ka_stored, s.Km_stored):
        rows = np.repeat(np.arange(len(X.indptr) - 1), np.diff(X.indptr))
        Krows = np.repeat(np.arange(len(K.indptr) - 1), np.diff(K.indptr))
        assert set(zip(rows, X.indices)) <= set(zip(Krows, K.indices))
    assert len(K.indices) <= len(s.Ka_stored.indices) + len(s.Km_stored.indices)
    sr = assemble(m, FemParams(order=order, support="rollers", top="platen"))
    assert sp.isspmatrix_csr(sr.Ka_stored) and linsolve.NodeBlocks.from_upper(sr.Ka_stored) is None


def test_node_blocks_matvec_and_support_match_the_scalar_matrix():
    """``NodeBlocks.matvec`` is the whole symmetric matrix times x (real and complex, dense reference);
    ``support`` marks exactly the rows of the whole matrix that hold an entry."""
    s = assemble(checker_mesh(), FemParams(top="traction", order=3))
    rng = np.random.default_rng(7)
    for B in (s.Ka_stored, s.Km_stored):
        full = linsolve.full_from_upper(B.tocsr()).toarray()
        x = rng.standard_normal(B.n)
        z = x + 1j * rng.standard_normal(B.n)
        assert rel(B.matvec(x), full @ x) < 1e-14
        assert rel(B.matvec(z), full @ z) < 1e-14
        assert np.array_equal(B.support(), np.any(full != 0, axis=1))
        assert B.support().sum() < B.n  # each phase covers part of the window only
    assert not linsolve.NodeBlocks.from_upper(sp.csr_matrix(np.eye(4) * (1 + 1j)))
