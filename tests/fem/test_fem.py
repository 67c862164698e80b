"""FEM dynamic-modulus solve: analytic cases, bounds, invariances, hard cases.

Meshes are structured triangulations of rectangles (skfem.MeshTri.init_tensor)
whose phases are assigned by element centroid, so that every exact answer is
known independently of the code under test.
"""
import numpy as np
import pytest

from pfcmc.errors import ConfigError, SolverError
from pfcmc.fem.modulus import FemParams, edge_components, peak_von_mises, solve
from pfcmc.fem.materials import Elastic
from pfcmc.meshing.mesher import Mesh
from _fe_meshes import (MORTAR, STONE, block, checkerboard, grid, phases_moduli, uniaxial_strain_modulus,
                        uniaxial_stress_modulus)

FREQS = np.array([0.01, 4.0, 10.0, 16.0, 1000.0])


# ---- independent closed forms ------------------------------------------------
# ---- analytic cases ----------------------------------------------------------
@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("plane", ["stress", "strain"])
def test_homogeneous_block_rollers(order, plane):
    mesh = grid(5, 7)
    r = solve(mesh, [10.0], FemParams(order=order, plane=plane, support="rollers"), aggregate=STONE, fields=True)
    E = STONE.E if plane == "stress" else STONE.E / (1 - STONE.nu**2)
    assert r.E_abs[0] == pytest.approx(E, rel=1e-6)
    assert abs(r.phase_angle[0]) < 1e-9
    s0 = FemParams().amplitude
    # uniform uniaxial stress in every element
    np.testing.assert_allclose(r.stress[0, :, 1].real, -s0, rtol=1e-6)
    np.testing.assert_allclose(np.abs(r.stress[0, :, 0]), 0, atol=1e-6 * s0)
    vm = s0 if plane == "stress" else s0 * np.sqrt(1 - STONE.nu + STONE.nu**2)
    np.testing.assert_allclose(r.von_mises[0], vm, rtol=1e-6)
    np.testing.assert_allclose(r.particle_stress[0, 0, 1].real, -s0, rtol=1e-6)


@pytest.mark.parametrize("plane", ["stress", "strain"])
def test_homogeneous_viscoelastic_block_follows_prony(plane):
    mesh = grid(4, 6, phase_fn=lambda c: np.ones(len(c)))
    r = solve(mesh, FREQS, FemParams(plane=plane, support="rollers"), mortar=MORTAR)
    expect = uniaxial_stress_modulus(MORTAR.G_star(FREQS), MORTAR.nu, plane)
    np.testing.assert_allclose(r.E_star, expect, rtol=1e-6)
    assert np.all(r.phase_angle > 0)


def test_platen_equals_traction_for_homogeneous_block():
    mesh = grid(4, 6)
    a = solve(mesh, [4.0], FemParams(support="rollers", top="traction"), aggregate=STONE)
    b = solve(mesh, [4.0], FemParams(support="rollers", top="platen"), aggregate=STONE)
    assert a.E_abs[0] == pytest.approx(b.E_abs[0], rel=1e-9)


@pytest.mark.parametrize("plane", ["stress", "strain"])
@pytest.mark.parametrize("order", [1, 2, 3])
def test_series_layers_give_reuss(plane, order):
    """Horizontal layers, rollers on bottom and both sides, traction on top.

    Every layer is then in uniaxial strain (eps_xx = 0 everywhere, compatible
    across the interfaces) under the same sigma_yy: the apparent modulus is
    the Reuss (harmonic) mean of the uniaxial-strain moduli, exactly.
    """
    ys = np.array([0, 1.5, 2.0, 2.03, 4.0, 6.0, 6.5, 9.0, 10.0])
    lay = lambda c: ((c[:, 1] > 2.0) & (c[:, 1] < 2.03)) | ((c[:, 1] > 6.0) & (c[:, 1] < 6.5))  # noqa: E731
    mesh = block(np.linspace(0, 5, 4), ys, phase_fn=lay)
    fm = (0.03 + 0.5) / 10.0
    r = solve(mesh, FREQS, FemParams(order=order, plane=plane, support="rollers", sides="rollers"),
              mortar=MORTAR, aggregate=STONE)
    Ma, Mm = phases_moduli(FREQS, plane, uniaxial_strain_modulus)
    np.testing.assert_allclose(r.E_star, 1 / ((1 - fm) / Ma + fm / Mm), rtol=1e-6)


@pytest.mark.parametrize("plane", ["stress", "strain"])
@pytest.mark.parametrize("order", [1, 2, 3])
def test_parallel_strips_give_voigt(plane, order):
    """Vertical strips, bottom rollers, rigid platen on top, free sides.

    The platen imposes the same eps_yy in every strip; with free sides each
    strip is in uniaxial stress (its lateral strain is free: u_x(x) piecewise
    linear is compatible across vertical interfaces, sigma_xx = 0 is
    continuous): the mean stress is the Voigt (arithmetic) mean of the
    uniaxial-stress moduli, exactly.
    """
    xs = np.array([0, 2.0, 2.1, 5.0, 6.0, 8.0])
    strip = lambda c: ((c[:, 0] > 2.0) & (c[:, 0] < 2.1)) | ((c[:, 0] > 5.0) & (c[:, 0] < 6.0))  # noqa: E731
    mesh = block(xs, np.linspace(0, 12, 5), phase_fn=strip)
    fm = 1.1 / 8.0
    r = solve(mesh, FREQS, FemParams(order=order, plane=plane, support="rollers", top="platen"),
              mortar=MORTAR, aggregate=STONE)
    Ea, Em = phases_moduli(FREQS, plane, uniaxial_stress_modulus)
    np.testing.assert_allclose(r.E_star, (1 - fm) * Ea + fm * Em, rtol=1e-6)


# ---- bounds --------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("plane", ["stress", "strain"])
def test_random_microstructure_within_voigt_reuss(seed, plane):
    """Paper BCs (fixed bottom, traction top) on random two-phase checkerboards.

    Elastic energy principles: the uniform-stress field is statically
    admissible, so E >= Reuss mean of the uniaxial-stress moduli; the
    uniaxial-strain field u = (0, -eps y) is kinematically admissible (it
    vanishes on the fixed bottom), so E <= Voigt mean of the uniaxial-strain
    moduli. Checked at every frequency on |E*| with the complex phase moduli.
    """
    mesh = checkerboard(seed)
    a = np.abs(mesh.element_areas())
    fm = a[mesh.phase == 1].sum() / a.sum()
    r = solve(mesh, FREQS, FemParams(plane=plane), mortar=MORTAR, aggregate=STONE)
    Ea, Em = phases_moduli(FREQS, plane, uniaxial_stress_modulus)
    Ma, Mm = phases_moduli(FREQS, plane, uniaxial_strain_modulus)
    reuss = np.abs(1 / ((1 - fm) / Ea + fm / Em))
    voigt = np.abs((1 - fm) * Ma + fm * Mm)
    assert np.all(r.E_abs >= reuss * (1 - 1e-9))
    assert np.all(r.E_abs <= voigt * (1 + 1e-9))
    assert np.all(np.diff(r.E_abs) > 0)  # stiffer at higher frequency


# ---- invariances ----------------------------------------------------------------
def test_translation_mirror_thickness_invariance():
    mesh = checkerboard(3)
    ref = solve(mesh, [10.0], FemParams(), mortar=MORTAR, aggregate=STONE).E_star
    shifted = Mesh(points=mesh.points + [7.0, -3.0], triangles=mesh.triangles, phase=mesh.phase,
                   particle=mesh.particle, window=(7.0, -3.0, 17.0, 12.0))
    mirrored = Mesh(points=mesh.points * [-1.0, 1.0] + [10.0, 0.0], triangles=mesh.triangles[:, ::-1],
                    phase=mesh.phase, particle=mesh.particle, window=mesh.window)
    for m in (shifted, mirrored):
        assert solve(m, [10.0], FemParams(), mortar=MORTAR, aggregate=STONE).E_star == pytest.approx(ref, rel=1e-9)
    thin = solve(mesh, [10.0], FemParams(thickness=1.0, plane="stress"), mortar=MORTAR, aggregate=STONE).E_star
    thick = solve(mesh, [10.0], FemParams(thickness=100.0, plane="stress"), mortar=MORTAR, aggregate=STONE).E_star
    assert thin == pytest.approx(thick, rel=1e-9)


def test_reuse_factorisation_matches_direct():
    mesh = checkerboard(2)
    a = solve(mesh, [4.0, 10.0, 16.0], FemParams(solver={"method": "direct"}))
    b = solve(mesh, [4.0, 10.0, 16.0], FemParams(solver={"method": "reuse"}))
    np.testing.assert_allclose(b.E_star, a.E_star, rtol=1e-8)


# ---- hard cases -------------------------------------------------------------------
def test_low_frequency_thin_bridges_finite_and_bounded():
    """Stone blocks joined by 0.03 mm mortar bridges, 0.01 Hz (mortar ~170 x softer than stone)."""
    xs = np.array([0, 3.0, 3.03, 6.0, 6.03, 10.0])
    ys = np.array([0, 4.0, 4.03, 9.0, 9.03, 15.0])
    joint = lambda c: ((c[:, 0] > 3.0) & (c[:, 0] < 3.03)) | ((c[:, 0] > 6) & (c[:, 0] < 6.03)) | (  # noqa: E731
        (c[:, 1] > 4.0) & (c[:, 1] < 4.03)) | ((c[:, 1] > 9.0) & (c[:, 1] < 9.03))
    mesh = block(xs, ys, phase_fn=joint)
    a = np.abs(mesh.element_areas())
    fm = a[mesh.phase == 1].sum() / a.sum()
    f = np.array([0.01, 10.0])
    assert abs(MORTAR.G_star(0.01)) < STONE.G / 100
    for order in (1, 2, 3):
        r = solve(mesh, f, FemParams(order=order, plane="strain"), mortar=MORTAR, aggregate=STONE, fields=True)
        assert np.all(np.isfinite(r.E_star)) and np.all(np.isfinite(r.von_mises))
        Ea, Em = phases_moduli(f, "strain", uniaxial_stress_modulus)
        Ma, Mm = phases_moduli(f, "strain", uniaxial_strain_modulus)
        assert np.all(r.E_abs >= np.abs(1 / ((1 - fm) / Ea + fm / Em)))
        assert np.all(r.E_abs <= np.abs((1 - fm) * Ma + fm * Mm))
        # softer and lossy at the low frequency, never stiffer than the stone skeleton
        assert r.E_abs[0] < r.E_abs[1] < uniaxial_strain_modulus(STONE.G, STONE.nu, "strain")
        assert np.all(r.phase_angle > 0)


def test_floating_island_raises():
    # right-upper block cut off from the bottom by a removed L-shaped band
    cut = lambda c: ~(((c[:, 0] > 4) & (c[:, 0] < 5) & (c[:, 1] > 5)) | ((c[:, 0] > 4) & (c[:, 1] > 5) & (c[:, 1] < 6)))  # noqa: E731
    mesh = grid(10, 15, keep_fn=cut)
    assert edge_components(mesh.triangles)[0] == 2
    with pytest.raises(SolverError, match="not supported"):
        solve(mesh, [10.0])


def test_hinge_only_link_raises():
    """Two blocks sharing a single vertex: a mechanism, not a connection."""
    keep = lambda c: ((c[:, 0] < 5) & (c[:, 1] < 5)) | ((c[:, 0] > 5) & (c[:, 1] > 5))  # noqa: E731
    mesh = grid(10, 10, W=10.0, H=10.0, keep_fn=keep)
    assert edge_components(mesh.triangles)[0] == 2
    with pytest.raises(SolverError):
        solve(mesh, [10.0])


def test_many_floating_islands_raise_not_nan():
    rng = np.random.default_rng(5)
    holes = rng.random((20, 30)) < 0.55
    keep = lambda c: ~holes[np.minimum((c[:, 0] / 10 * 20).astype(int), 19),  # noqa: E731
                            np.minimum((c[:, 1] / 15 * 30).astype(int), 29)]
    mesh = grid(20, 30, keep_fn=keep)
    with pytest.raises(SolverError):
        solve(mesh, [0.01, 10.0])


def test_degenerate_element_raises():
    mesh = grid(3, 3)
    p = mesh.points.copy()
    t = np.vstack([mesh.triangles, [[0, 1, 1]]])
    bad = Mesh(points=p, triangles=t, phase=np.r_[mesh.phase, 0], particle=np.r_[mesh.particle, 0], window=mesh.window)
    with pytest.raises(SolverError, match="degenerate"):
        solve(bad, [10.0])


def test_unsupported_rollers_component_raises():
    # two separate columns on rollers: only one can hold the horizontal pin
    keep = lambda c: (c[:, 0] < 4) | (c[:, 0] > 6)  # noqa: E731
    mesh = grid(10, 10, keep_fn=keep)
    with pytest.raises(SolverError):
        solve(mesh, [10.0], FemParams(support="rollers"))
    # the same mesh with a fixed bottom is fine
    assert np.isfinite(solve(mesh, [10.0], FemParams()).E_abs).all()


def test_config_validation():
    for kw in (dict(order=4), dict(order=0), dict(solver={"sweep_energy_tol": 0.0}),
               dict(solver={"sweep_energy_tol": 1.5}), dict(solver={"sweep_output_tol": -1.0}), dict(plane="axi"),
               dict(thickness=0.0), dict(support="pinned"), dict(solver={"method": "cg"}), dict(solver="direct"),
               dict(solver={"methods": "direct"}), dict(edge_tol=0.0)):
        with pytest.raises(ConfigError):
            FemParams(**kw)
        with pytest.raises(ConfigError):
            FemParams().replaced(**kw)
    with pytest.raises(ConfigError):
        solve(grid(2, 2), [])


def test_peak_von_mises_matches_time_sampling():
    rng = np.random.default_rng(0)
    s = rng.normal(size=(50, 4)) + 1j * rng.normal(size=(50, 4))
    t = np.linspace(0, 2 * np.pi, 4001)
    st = (s[:, None, :] * np.exp(1j * t)[None, :, None]).real  # (50, nt, 4)
    p = (st[..., 0] + st[..., 1] + st[..., 3]) / 3
    vm = np.sqrt(0.5 * ((st[..., 0] - st[..., 1]) ** 2 + (st[..., 1] - st[..., 3]) ** 2
                        + (st[..., 3] - st[..., 0]) ** 2) + 3 * st[..., 2] ** 2)
    del p
    np.testing.assert_allclose(peak_von_mises(s), vm.max(axis=1), rtol=1e-5)


# ---- convergence -----------------------------------------------------------------
def test_error_decreases_with_refinement():
    """Fixed bottom makes corner singularities; P1 compliance error still falls at a rate > 0.9."""
    ref = solve(grid(32, 48), [10.0], FemParams(order=2), aggregate=STONE).E_abs[0]
    errs = []
    for n in (2, 4, 8):
        e = solve(grid(2 * n, 3 * n), [10.0], FemParams(order=1), aggregate=STONE).E_abs[0]
        errs.append(abs(e - ref) / ref)
    errs = np.array(errs)
    assert np.all(np.diff(errs) < 0)
    rates = np.log2(errs[:-1] / errs[1:])
    assert rates.min() > 0.9
    # P1 overestimates the stiffness (it is too stiff: compliance from below)
    assert solve(grid(4, 6), [10.0], FemParams(order=1), aggregate=STONE).E_abs[0] > ref


def test_higher_order_never_stiffer_on_the_same_mesh():
    """Elastic phases: P1 in P2 in P3 (bubble condensed: the same compliance), so E falls with the order."""
    mortar = Elastic(E=500.0, nu=0.4)
    for seed in range(3):
        mesh = checkerboard(seed, nx=12, ny=18)
        e1, e2, e3 = (solve(mesh, [10.0], FemParams(order=k), mortar=mortar, aggregate=STONE).E_abs[0]
                      for k in (1, 2, 3))
        assert e3 < e2 < e1


def test_p3_converges_faster_than_p2_on_a_two_phase_block():
    """Checkerboard of stone and soft mortar (re-entrant corners): P3 error below P2's on every mesh, both falling."""
    mortar = Elastic(E=500.0, nu=0.4)

    def E(order, n):
        return solve(checkerboard(0, nx=4 * n, ny=6 * n, cx=4, cy=6), [10.0], FemParams(order=order),
                     mortar=mortar, aggregate=STONE).E_abs[0]

    ref = E(3, 16)
    e2 = np.array([abs(E(2, n) / ref - 1) for n in (1, 2, 4)])
    e3 = np.array([abs(E(3, n) / ref - 1) for n in (1, 2, 4)])
    assert np.all(np.diff(e2) < 0) and np.all(np.diff(e3) < 0)
    assert np.all(e3 < e2)


@pytest.mark.parametrize("kw", [dict(), dict(support="rollers", top="platen")])
def test_expand_is_the_reduction_matrix(kw):
    """``System.expand(u)`` equals ``P @ u`` (constrained DOFs zero, the platen's tied DOFs equal)."""
    from pfcmc.fem.modulus import assemble

    s = assemble(checkerboard(0, nx=6, ny=9, cx=2, cy=3), FemParams(order=2, **kw))
    u = np.random.default_rng(0).standard_normal(s.ndof) * (1 + 0.5j)
    full = s.expand(u)
    assert np.array_equal(full, s.P @ u)
    assert np.count_nonzero(full == 0) == np.count_nonzero(s.dof_map < 0)
