"""The mesh's nested-dissection elimination order (pfcmc.fem.linalg.ordering): a permutation, deterministic, what PARDISO
is given, solution-neutral, and a fill no worse than PARDISO's own minimum degree; a broken placement rule of the
edge nodes is measurably worse."""

import numpy as np
import pytest
import skfem

from pfcmc.fem.linalg import solvers as linsolve, ordering
from pfcmc.errors import ConfigError
from pfcmc.fem.modulus import FemParams, _node_map, assemble, solve
from pfcmc.meshing.mesher import Mesh

pytestmark = pytest.mark.skipif(not ordering.available() or not linsolve._load_mkl(),
                                reason="needs pymetis and MKL PARDISO")


def _mesh(n=24, seed=0):
    m = skfem.MeshTri.init_tensor(np.linspace(0, 10, n + 1), np.linspace(0, 15, int(1.5 * n) + 1))
    p, t = m.p.T.copy(), m.t.T.copy()
    rng = np.random.default_rng(seed)
    inner = (p[:, 0] > 0) & (p[:, 0] < 10) & (p[:, 1] > 0) & (p[:, 1] < 15)
    p[inner] += rng.uniform(-0.1, 0.1, (inner.sum(), 2)) * 10 / n
    c = p[t].mean(axis=1)
    cell = (np.floor(c[:, 0] / 2.5) + 4 * np.floor(c[:, 1] / 2.5)).astype(int)
    ph = (rng.random(cell.max() + 1) < 0.5)[cell].astype(np.int8)
    return Mesh(points=p, triangles=t, phase=ph, particle=np.where(ph == 0, cell, -1), window=(0.0, 0.0, 10.0, 15.0))


@pytest.mark.parametrize("order", [1, 2, 3])
def test_node_order_is_a_deterministic_permutation_of_the_reduced_nodes(order):
    s = assemble(_mesh(8), FemParams(top="traction", order=order))
    nm = _node_map(s.dof_map)
    perm = ordering.node_order(len(s.mesh.points), s.mesh.facets, order, nm)
    assert perm.dtype == np.int32 and np.array_equal(np.sort(perm), np.arange(s.ndof // 2))
    assert np.array_equal(perm, ordering.node_order(len(s.mesh.points), s.mesh.facets, order, nm))
    # the rule: every edge node sits before the earlier of its two vertices, not after both
    pos = np.empty_like(perm)
    pos[perm] = np.arange(len(perm))
    nv, q = len(s.mesh.points), order - 1
    for f in range(0, s.mesh.facets.shape[1], 7):
        for j in range(q):
            e, (a, b) = nm[nv + q * f + j], nm[s.mesh.facets[:, f]]
            if e >= 0 and a >= 0 and b >= 0:
                assert pos[e] < min(pos[a], pos[b])
    with pytest.raises(ValueError, match="node_map"):
        ordering.node_order(len(s.mesh.points), s.mesh.facets, order + 1 if order < 3 else 1, nm)


def _fill(s, perm):
    K = linsolve.block_upper_sum(s.Ka_stored, s.Km_stored, 1000.0)
    F = linsolve.factorize(K, "pardiso", 1, upper=True, perm=perm)
    try:
        assert (F.h.iparm[4] == 1) == (perm is not None)  # PARDISO was given the order (or not)
        return F.nnz_factor
    finally:
        F.release()


def test_mesh_order_fills_no_more_than_minimum_degree_and_a_broken_rule_fills_more():
    """P3 on a 24 x 36 grid: the composed dissection order fills no more than PARDISO's minimum degree;
    placing the edge nodes after the later of their vertices (edges across a separator then join it) fills
    more: the comparison can fail."""
    s = assemble(_mesh(24), FemParams(top="traction", order=3))
    nm = _node_map(s.dof_map)
    good = ordering.node_order(len(s.mesh.points), s.mesh.facets, 3, nm)
    md = _fill(s, None)
    nd = _fill(s, good)
    assert nd <= 1.02 * md
    pos = ordering.vertex_dissection(len(s.mesh.points), s.mesh.facets)
    f = s.mesh.facets
    key = np.concatenate([2 * pos, np.repeat(2 * np.maximum(pos[f[0]], pos[f[1]]) + 1, 2)])
    red = np.empty(s.ndof // 2, np.int64)
    red[nm[nm >= 0]] = key[nm >= 0]
    late = np.argsort(red, kind="stable").astype(np.int32)
    assert _fill(s, late) > 1.05 * nd


def test_solution_does_not_depend_on_the_ordering():
    m = _mesh(10)
    for solver in ("sweep", "reuse"):
        fp = FemParams(top="traction", order=3, solver={"method": solver})
        a = solve(m, [4.0, 10.0, 16.0], fp.replaced(solver={"ordering": "mesh"}))
        b = solve(m, [4.0, 10.0, 16.0], fp.replaced(solver={"ordering": "solver"}))
        assert np.max(np.abs(a.E_star / b.E_star - 1)) < 1e-9


def test_bad_ordering_is_refused_by_name():
    with pytest.raises(ConfigError, match="fem.solver.ordering"):
        FemParams(solver={"ordering": "metis"})
