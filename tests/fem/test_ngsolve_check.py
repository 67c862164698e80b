"""Independent FE code: NGSolve on the same mesh gives the same |E*| as pfcmc.fem.modulus.

Both top loadings: the rigid platen (the default; NGSolve prescribes the top's displacement and reads
the force, pfcmc ties the DOFs to a master DOF and applies the force) and the uniform traction.

NGSolve's own P1/P2/P3 spaces, assembly, Dirichlet handling and sparse Cholesky
(pfcmc.bench.solver.ngsolve_modulus) share nothing with scikit-fem and
pfcmc.fem.linalg.solvers but the mesh, the materials and the definition of |E*|; on
straight-sided triangles both integrate the stiffness exactly, so the two
must agree to round-off (asserted: 1e-6).
"""
import numpy as np
import pytest

pytest.importorskip("ngsolve")

from pfcmc.bench.solver import ngsolve_modulus  # noqa: E402
from pfcmc.fem.modulus import FemParams, solve  # noqa: E402
from _meshes import checker_mesh  # noqa: E402


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("plane", ["strain", "stress"])
@pytest.mark.parametrize("top", ["platen", "traction"])
def test_ngsolve_same_modulus_on_the_same_mesh(order, plane, top):
    mesh = checker_mesh(nx=8, ny=12, seed=3)
    fp = FemParams(order=order, plane=plane, top=top)
    freqs = [0.01, 4.0, 16.0]
    ours = solve(mesh, freqs, fp)
    E, info = ngsolve_modulus(mesh, freqs, fp)
    # P3: NGSolve keeps the element bubbles (2 DOFs per element) that pfcmc condenses
    bubbles = 2 * mesh.n_elements if order == 3 else 0
    # the platen: NGSolve prescribes the top's vertical DOFs, pfcmc keeps one master DOF for them
    assert info["ndof"] - bubbles == ours.info["ndof"] - (top == "platen")
    np.testing.assert_allclose(E, ours.E_star, rtol=1e-6)


def test_ngsolve_check_sees_a_different_material():
    """The comparison can fail: a mortar twice as stiff in NGSolve only moves |E*| far beyond 1e-6."""
    import dataclasses

    from pfcmc.fem.materials import paper_mortar

    mesh = checker_mesh(nx=8, ny=12, seed=3)
    fp = FemParams(order=2)
    ours = solve(mesh, [10.0], fp)
    m = paper_mortar()
    stiffer = dataclasses.replace(m, G=tuple(2 * g for g in m.G), G_inf=2 * m.G_inf)
    E, _ = ngsolve_modulus(mesh, [10.0], fp, mortar=stiffer)
    assert abs(abs(E[0]) / ours.E_abs[0] - 1) > 1e-2
