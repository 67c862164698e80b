"""Reduced-basis frequency sweep (pfcmc.fem.linalg.sweep) against dense and direct solves."""
import numpy as np
import pytest
import scipy.sparse as sp

from _fe_meshes import two_phase_block
from pfcmc.fem.linalg import solvers as linsolve
from pfcmc.errors import ConfigError
from pfcmc.fem.modulus import FemParams, solve
from pfcmc.fem.materials import paper_mortar
from pfcmc.fem.linalg.sweep import frequency_groups, sweep, sweep_group


def _pencil(n=120, seed=0, mortar_frac=0.4):
    """A 1D two-phase chain (springs) fixed at one end: Ka (stone springs), Km (unit mortar springs)."""
    rng = np.random.default_rng(seed)
    k = rng.uniform(0.5, 2.0, n)
    mortar = rng.random(n) < mortar_frac
    ka = np.where(mortar, 0.0, 10.0 * k)
    km = np.where(mortar, k, 0.0)

    def chain(s):
        d = s + np.append(s[1:], 0.0)
        return sp.diags([d, -s[1:], -s[1:]], [0, 1, -1], format="csr")

    # plus a weak coupling of every node to its second neighbour, so that the
    # pencil is not tridiagonal (fill in the factor)
    extra = sp.diags([np.full(n - 2, 0.1), np.full(n - 2, 0.1)], [2, -2], shape=(n, n))
    lap2 = sp.diags(np.full(n, 0.4)) - extra
    Ka = (chain(ka) + lap2).tocsr()
    Km = chain(km).tocsr()
    f = rng.normal(size=n)
    return Ka, Km, f


def _factor(K):
    return linsolve.factorize(K, "superlu")


def test_sweep_matches_dense_solves():
    Ka, Km, f = _pencil()
    G = paper_mortar().G_star(np.array([4.0, 10.0, 16.0])) / 100.0  # moduli comparable to the stone springs
    r = sweep(Ka, Km, f, G, _factor, residual_tol=1e-10)
    assert r.converged.all()
    for g, u in zip(G, r.u):
        ref = np.linalg.solve((Ka + g * Km).toarray(), f.astype(complex))
        assert np.linalg.norm(u - ref) <= 1e-8 * np.linalg.norm(ref)
    assert np.all(r.residual <= 1e-10)


def test_reported_residuals_are_the_true_residuals():
    """The residuals from the stored products equal |f - (Ka + G Km) u| / |f| recomputed from u."""
    Ka, Km, f = _pencil(seed=2)
    G = paper_mortar().G_star(np.array([4.0, 10.0, 16.0])) / 100.0
    U, ok, res, info = sweep_group(Ka, Km, f, G, _factor, residual_tol=1e-3)  # stops early: residuals ~1e-4
    assert ok and info["basis"] < 10
    ref = [np.linalg.norm((Ka + g * Km) @ u - f) / np.linalg.norm(f) for g, u in zip(G, U)]
    assert np.all(res > 1e-8)  # far above rounding: the comparison is meaningful
    assert np.allclose(res, ref, rtol=1e-8, atol=0)


def _energy_errors(Ka, Km, f, G, U, c):
    """Dense reference: relative K0-norm errors and relative compliance errors of the rows of U."""
    K0 = (Ka + c * Km).toarray()
    ref = np.array([np.linalg.solve((Ka + g * Km).toarray(), f.astype(complex)) for g in G])
    E = ref - U
    energy = np.sqrt(np.real(np.einsum("ij,jk,ik->i", E.conj(), K0, E) / np.einsum("ij,jk,ik->i", ref.conj(), K0, ref)))
    return energy, np.abs(E @ f) / np.abs(ref @ f)


@pytest.mark.parametrize("seed", [0, 2])
@pytest.mark.parametrize("tol", [1e-2, 1e-4, 1e-6, 1e-8])
def test_energy_bound_certifies_the_error(seed, tol):
    """Accepted on the energy bound: the dense error is below the bound, the bound below the tolerance."""
    Ka, Km, f = _pencil(seed=seed)
    G = paper_mortar().G_star(np.array([4.0, 10.0, 16.0])) / 100.0
    U, ok, res, info = sweep_group(Ka, Km, f, G, _factor, energy_tol=tol)
    assert ok
    energy, compliance = _energy_errors(Ka, Km, f, G, U, info["shift"])
    bound = np.array(info["energy_bound"])
    assert np.all(energy <= bound) and np.all(bound <= tol)
    cb = np.array(info["compliance_bound"])
    sure = cb > 1e-12  # the dense reference's own rounding is ~1e-15 relative
    assert np.all(compliance[sure] <= cb[sure])
    ref_res = [np.linalg.norm((Ka + g * Km) @ u - f) / np.linalg.norm(f) for g, u in zip(G, U)]
    assert np.allclose(res, ref_res, rtol=1e-6, atol=1e-14)  # the reported residual is the true one


CRITERIA = [dict(), dict(energy_tol=1e-8)]  # the residual criterion, the energy bound


@pytest.mark.parametrize("crit", CRITERIA)
def test_sweep_wide_range_uses_groups_and_agrees(crit):
    Ka, Km, f = _pencil(seed=3)
    freqs = np.array([0.01, 0.1, 1.0, 10.0, 100.0, 1000.0])
    G = paper_mortar().G_star(freqs) / 100.0
    r = sweep(Ka, Km, f, G, _factor, group_ratio=4.0, **crit)
    assert len(r.groups) > 1
    a = np.abs(G)
    for grp in r.groups:
        idx = grp["indices"]
        assert a[idx].max() <= 4.0 * a[idx].min() + 1e-12
    assert sorted(i for grp in r.groups for i in grp["indices"]) == list(range(len(G)))
    assert r.converged.all()
    for g, u in zip(G, r.u):
        ref = np.linalg.solve((Ka + g * Km).toarray(), f.astype(complex))
        assert np.linalg.norm(u - ref) <= 1e-6 * np.linalg.norm(ref)


@pytest.mark.parametrize("crit", CRITERIA)
def test_sweep_invariant_space_when_mortar_is_absent(crit):
    """Km = 0: the first vector is the solution at every G (Krylov space invariant)."""
    Ka, _, f = _pencil()
    Km = sp.csr_matrix(Ka.shape)
    r = sweep(Ka, Km, f, [1.0 + 1j, 5.0], _factor, **crit)
    assert r.converged.all()
    assert r.groups[0]["basis"] == 1
    ref = np.linalg.solve(Ka.toarray(), f)
    assert np.allclose(r.u, ref[None, :], rtol=1e-10, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("crit", CRITERIA)
def test_sweep_reports_non_convergence(crit):
    Ka, Km, f = _pencil()
    G = np.array([1.0 + 0.5j, 3.0 + 1.0j])
    r = sweep(Ka, Km, f, G, _factor, max_basis=1, **crit)
    assert not r.converged.any()
    assert np.all(np.isnan(r.residual))


@pytest.mark.parametrize("ratio", [1.0, 2.0, 10.0])
def test_frequency_groups_partition(ratio):
    rng = np.random.default_rng(1)
    G = rng.uniform(1, 100, 30) * np.exp(1j * rng.uniform(0, 1.4, 30))
    groups = frequency_groups(G, ratio)
    a = np.abs(G)
    assert sorted(np.concatenate(groups).tolist()) == list(range(30))
    for g in groups:
        assert a[g].max() <= ratio * a[g].min() * (1 + 1e-12)
    # groups in increasing |G|, and no two neighbouring groups could have been one
    for g0, g1 in zip(groups, groups[1:]):
        assert a[g0].max() <= a[g1].min()
        assert a[g1].max() > ratio * a[g0].min()


@pytest.mark.parametrize("kw", [dict(max_basis=0), dict(rtol=0.0), dict(residual_tol=2.0), dict(group_ratio=0.5),
                                dict(energy_tol=0.0), dict(energy_tol=1.5)])
def test_sweep_bad_parameters(kw):
    Ka, Km, f = _pencil(n=10)
    with pytest.raises(ConfigError):
        sweep(Ka, Km, f, [1.0 + 1j], _factor, **kw)


@pytest.mark.parametrize("kw", [dict(method="cholesky"), dict(sweep_basis=0), dict(sweep_basis=2.5),
                                dict(sweep_group_ratio=0.9)])
def test_fem_params_sweep_validation(kw):
    with pytest.raises(ConfigError, match="fem.solver"):
        FemParams(solver=kw)


@pytest.mark.parametrize("freqs", [[4.0, 10.0, 16.0], [0.01, 1.0, 100.0, 1000.0]])
def test_fem_sweep_equals_direct(freqs):
    m = two_phase_block()
    a = solve(m, freqs, FemParams(top="traction", order=2, solver={"method": "direct"}))
    b = solve(m, freqs, FemParams(top="traction", order=2, solver={"method": "sweep"}))
    assert all(h == "sweep" for h in b.info["method"])
    # only |E*| asked for: accepted on the certified compliance bound, which bounds the |E*| error
    bound = max(max(g["compliance_bound"]) for g in b.info["sweep_groups"])
    assert bound <= FemParams().solver.sweep_output_tol
    err = np.abs(b.E_star / a.E_star - 1)
    assert err.max() <= bound * (1 + 1e-6) + 1e-12
    tight = solve(m, freqs, FemParams(top="traction", order=2, solver={"method": "sweep", "sweep_output_tol": 1e-12, "sweep_energy_tol": None}))
    assert np.allclose(tight.E_star, a.E_star, rtol=1e-9, atol=0)
    # fields asked for: on the certified energy bound, with at least as many vectors
    e = solve(m, freqs, FemParams(top="traction", order=2, solver={"method": "sweep"}), fields=True)
    be = max(max(g["energy_bound"]) for g in e.info["sweep_groups"])
    assert be <= FemParams().solver.sweep_energy_tol
    # the compliance error is the squared energy error (Galerkin): |E*| to about the bound squared
    assert np.abs(e.E_star / a.E_star - 1).max() <= 2 * be**2 + 1e-12
    assert sum(g["basis"] for g in b.info["sweep_groups"]) <= sum(g["basis"] for g in e.info["sweep_groups"])
    # on the residual when asked
    c = solve(m, freqs, FemParams(top="traction", order=2, solver={"method": "sweep", "sweep_energy_tol": None, "sweep_output_tol": None}))
    assert np.allclose(c.E_star, a.E_star, rtol=1e-8, atol=0)
    assert max(c.info["relative_residual"]) <= FemParams().solver.residual_tol


def test_fem_system_energy_criterion_equals_direct():
    """The fem system swept with the energy criterion: |E*| equal to the direct route's, and fewer
    vectors than the residual criterion at the same tolerance (the residual is dominated by stiff modes)."""
    from pfcmc.fem.modulus import assemble

    m = two_phase_block()
    freqs = [4.0, 10.0, 16.0]
    a = solve(m, freqs, FemParams(top="traction", order=2, solver={"method": "direct"}))
    s = assemble(m, FemParams(top="traction", order=2))
    G = paper_mortar().G_star(np.array(freqs))
    kw = dict(outputs=s.m, upper=True, residual_tol=1e-6)
    args = (s.Ka_upper, s.Km_upper, s.f, G, lambda K: linsolve.factorize(K, "superlu", upper=True))
    r = sweep(*args, energy_tol=1e-6, **kw)
    assert r.converged.all()
    E = np.array([s.modulus(u) for u in r.u])
    assert np.allclose(E, a.E_star, rtol=1e-8, atol=0)
    assert r.groups[0]["basis"] < sweep(*args, **kw).groups[0]["basis"]


def test_fem_sweep_falls_back_to_direct():
    m = two_phase_block()
    a = solve(m, [4.0, 16.0], FemParams(top="traction", order=1, solver={"method": "direct"}))
    b = solve(m, [4.0, 16.0], FemParams(top="traction", order=1, solver={"method": "sweep", "sweep_basis": 1}))
    assert all("sweep not converged" in h for h in b.info["method"])
    assert np.allclose(b.E_star, a.E_star, rtol=1e-10, atol=0)


@pytest.mark.parametrize("crit", CRITERIA)
def test_sweep_on_upper_triangles_equals_full(crit):
    Ka, Km, f = _pencil(seed=5)
    G = paper_mortar().G_star(np.array([4.0, 16.0])) / 100.0
    full = sweep(Ka, Km, f, G, _factor, **crit)
    up = sweep(sp.triu(Ka, format="csr"), sp.triu(Km, format="csr"), f, G,
               lambda K: linsolve.factorize(K, "superlu", upper=True), upper=True, **crit)
    assert up.converged.all()
    assert np.allclose(up.u, full.u, rtol=1e-10, atol=1e-12 * np.abs(full.u).max())


@pytest.mark.parametrize("crit", CRITERIA)
def test_sweep_on_node_blocks_equals_the_csr_sweep(crit):
    """The fem system's NodeBlocks (fixed bottom) and their scalar CSR give the same sweep: solutions,
    residuals (from the products stored on each phase's rows) and basis size."""
    from pfcmc.fem.modulus import assemble

    s = assemble(two_phase_block(), FemParams(top="traction", order=2))
    assert isinstance(s.Ka_stored, linsolve.NodeBlocks)
    G = paper_mortar().G_star(np.array([4.0, 10.0, 16.0]))
    fac = lambda K: linsolve.factorize(K, "superlu", upper=True)  # noqa: E731
    b = sweep(s.Ka_stored, s.Km_stored, s.f, G, fac, upper=True, **crit)
    c = sweep(s.Ka_upper, s.Km_upper, s.f, G, fac, upper=True, **crit)
    assert b.converged.all() and c.converged.all()
    assert b.groups[0]["basis"] == c.groups[0]["basis"]
    assert np.allclose(b.u, c.u, rtol=0, atol=1e-11 * np.abs(c.u).max())
    assert np.allclose(b.residual, c.residual, rtol=1e-6, atol=1e-14)


@pytest.mark.parametrize("freqs", [[4.0, 10.0, 16.0], [0.01, 1.0, 100.0, 1000.0]])
def test_outputs_only_sweep_equals_the_functional_of_its_solutions(freqs):
    """``solutions=False`` forms no solution but returns ``outputs . u`` of each frequency (one group
    or several), equal to the functional of the solutions a full sweep returns."""
    Ka, Km, f = _pencil(seed=7)
    out = np.random.default_rng(8).normal(size=len(f))
    G = paper_mortar().G_star(np.array(freqs)) / 100.0
    kw = dict(outputs=out, output_tol=1e-10, energy_tol=1e-8)
    full = sweep(Ka, Km, f, G, _factor, **kw)
    lean = sweep(Ka, Km, f, G, _factor, solutions=False, **kw)
    assert full.converged.all() and lean.converged.all()
    assert lean.u is None
    assert len(lean.groups) == len(full.groups) >= (2 if len(freqs) == 4 else 1)
    q = full.u @ out
    assert np.allclose(lean.outputs, q, rtol=1e-12, atol=0)
    assert np.allclose(full.outputs, q, rtol=1e-12, atol=0)
    assert np.array_equal(lean.residual, full.residual)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_with_both_bounds_the_output_bound_stops_as_early_as_alone(seed):
    """Energy and output tolerances together: the checks follow whichever criterion can pass first,
    so the basis is no larger than with the output tolerance alone (the output converges at the
    square of the energy's rate)."""
    Ka, Km, f = _pencil(n=400, seed=seed)
    G = paper_mortar().G_star(np.array([4.0, 10.0, 16.0])) / 100.0
    both = sweep(Ka, Km, f, G, _factor, energy_tol=1e-10, output_tol=1e-6)
    alone = sweep(Ka, Km, f, G, _factor, output_tol=1e-6)
    assert both.converged.all()
    assert both.groups[0]["basis"] <= alone.groups[0]["basis"]
