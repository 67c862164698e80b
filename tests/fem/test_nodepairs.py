"""Node-block assembly (pfcmc.fem.linalg.block_assembly) and its compiled kernels (pfcmc.fem.linalg.node_blocks) against direct
enumeration of each element's node pairs and SciPy's own sparse sums."""
import numpy as np
import pytest
import scipy.sparse as sp
import skfem

from pfcmc.fem.linalg import node_blocks as blocks, solvers as linsolve, block_assembly as nodepairs
from pfcmc.fem.elasticity import assemble_stiffness
from pfcmc.fem.modulus import FemParams, _edges, assemble
from pfcmc.meshing.mesher import Mesh


def _mesh(nx=5, ny=4, seed=0):
    m = skfem.MeshTri.init_tensor(np.linspace(0, 5, nx + 1), np.linspace(0, 4, ny + 1))
    p, t = m.p.T.copy(), m.t.T.copy()
    rng = np.random.default_rng(seed)
    p[(p[:, 0] > 0) & (p[:, 0] < 5) & (p[:, 1] > 0) & (p[:, 1] < 4)] += rng.uniform(-0.2, 0.2, (12, 2))
    return p, t


def _reduced_nodes(order, seed=1):
    """Every element's local nodes in an arbitrary reduced numbering with three nodes removed."""
    p, t = _mesh()
    edges, eid = _edges(t)
    nodes = nodepairs.element_nodes(len(p), t, eid.T, edges.T, order)
    nn = len(p) + (order - 1) * len(edges)
    rng = np.random.default_rng(seed)
    node_map = rng.permutation(nn)
    node_map[rng.choice(nn, 3, replace=False)] = -1
    node_map[node_map >= 0] = np.argsort(np.argsort(node_map[node_map >= 0]))  # renumbered 0..m-1
    return node_map[nodes].astype(np.int32), int(node_map.max()) + 1


def _pairs(red):
    """Distinct (min, max) reduced node pairs of the elements, by direct enumeration."""
    out = set()
    for row in red:
        for a in row:
            for b in row:
                if a >= 0 and b >= 0:
                    out.add((min(a, b), max(a, b)))
    return out


@pytest.mark.parametrize("order", [1, 2, 3])
def test_pattern_is_every_distinct_node_pair_once_sorted_and_led_by_the_diagonal(order):
    red, nb = _reduced_nodes(order)
    indptr, indices = blocks.pattern(red, nb)
    rows = np.repeat(np.arange(nb), np.diff(indptr))
    got = list(zip(rows.tolist(), indices.tolist()))
    assert len(got) == len(set(got)) == len(_pairs(red))
    assert set(got) == _pairs(red)
    assert np.array_equal(indices[indptr[:-1]], np.arange(nb))  # every row led by its diagonal block
    assert all(np.all(np.diff(indices[indptr[r]:indptr[r + 1]]) > 0) for r in range(nb))


@pytest.mark.parametrize("order", [1, 2, 3])
def test_accumulated_blocks_equal_the_coo_sum_of_the_element_matrices(order):
    """Random symmetric element matrices summed by ``phase_blocks`` equal SciPy's COO sum of the same
    matrices (an independent route), in any chunking: the transposed storage of ``(b, a)`` pairs and the
    removed nodes included."""
    red, nb = _reduced_nodes(order)
    ne, nloc = red.shape
    rng = np.random.default_rng(3)
    Ke = rng.standard_normal((ne, 2 * nloc, 2 * nloc))
    Ke = Ke + Ke.transpose(0, 2, 1)
    iu, ju = np.triu_indices(nloc)
    Kb = Ke.reshape(ne, nloc, 2, nloc, 2)
    pb = np.stack([Kb[:, iu, 0, ju, 0], Kb[:, iu, 0, ju, 1],
                   np.where(iu == ju, Kb[:, iu, 0, ju, 1], Kb[:, iu, 1, ju, 0]), Kb[:, iu, 1, ju, 1]], axis=2)
    dof = np.where(red[:, :, None] >= 0, 2 * red[:, :, None] + np.arange(2), -1).reshape(ne, -1)
    r = np.broadcast_to(dof[:, :, None], Ke.shape)
    c = np.broadcast_to(dof[:, None, :], Ke.shape)
    keep = (r >= 0) & (c >= 0)
    ref = sp.coo_matrix((Ke[keep], (r[keep], c[keep])), shape=(2 * nb, 2 * nb)).toarray()
    for chunk in (ne, 7):
        indptr, indices, data = nodepairs.phase_blocks(red, nb, lambda s: pb[s], chunk=chunk)
        A = linsolve.NodeBlocks(indptr, indices, data, n=2 * nb)
        full = linsolve.full_from_upper(A.tocsr()).toarray()
        assert np.abs(full - ref).max() <= 1e-13 * np.abs(ref).max()


def test_a_pair_outside_the_pattern_is_reported():
    red, nb = _reduced_nodes(2)
    indptr, indices = blocks.pattern(red[1:], nb)  # the first element's own pairs are not all there
    iu, ju = (a.astype(np.int64) for a in np.triu_indices(red.shape[1]))
    data = np.zeros((len(indices), 4))
    e, c = blocks.accumulate(red[:1], np.ones((1, len(iu), 4)), iu, ju, indptr, indices, data)
    assert e == 0 and c >= 0


def test_merged_sum_and_product_against_scipy():
    """``merged_sum`` equals SciPy's BSR sum of ``A`` and ``c B`` bit for bit (on the union pattern);
    ``symmetric_product`` equals the dense symmetric matrix times real and complex vectors."""
    rng = np.random.default_rng(5)
    red, nb = _reduced_nodes(3)
    mask = rng.random(len(red)) < 0.5
    mats = []
    for sel in (mask, ~mask):
        r = red[sel]
        pb = rng.standard_normal((len(r), r.shape[1] * (r.shape[1] + 1) // 2, 4))
        iu, ju = np.triu_indices(r.shape[1])
        pb[:, iu == ju, 2] = pb[:, iu == ju, 1]  # a node's own block is symmetric
        mats.append(linsolve.NodeBlocks(*nodepairs.phase_blocks(r, nb, lambda s, pb=pb: pb[s]), n=2 * nb))
    A, B = mats
    c = 0.37
    indptr, indices, data = blocks.merged_sum(A.indptr, A.indices, A.data, B.indptr, B.indices, B.data, c)
    ref = A.bsr() + B.bsr() * c
    got = sp.bsr_matrix((data, indices, indptr), shape=A.shape)
    assert np.array_equal(got.toarray(), ref.toarray())
    full = linsolve.full_from_upper(sp.triu(got, format="csr")).toarray()
    x = rng.standard_normal(A.n)
    z = x + 1j * rng.standard_normal(A.n)
    for v in (x, z):
        assert np.abs(blocks.symmetric_product(indptr, indices, data, v) - full @ v).max() <= 1e-13 * np.abs(
            full @ v).max()


def test_repeated_triangle_is_summed_twice_as_the_scalar_route_does():
    """A triangle listed twice (not a mesh pfcmc makes) adds its stiffness twice on the block route,
    as the scalar COO route does."""
    p, t = _mesh()
    t2 = np.vstack([t, t[:1]])
    phase = np.zeros(len(t2), np.int8)
    phase[len(t2) // 2:] = 1
    mesh = Mesh(points=p, triangles=t2, phase=phase, particle=np.where(phase == 0, 0, -1), window=(0, 0, 5, 4))
    s = assemble(mesh, FemParams(top="traction", order=3))
    assert isinstance(s.Ka_stored, linsolve.NodeBlocks)
    col = s.dof_map.astype(np.int64)
    agg = s.mesh.phase == 0
    ref = assemble_stiffness(s.mesh.points, s.mesh.triangles[agg], s.element_dofs()[agg], 3, s.lame.lam_a, s.lame.mu_a,
                             FemParams().thickness, dof_map=col, n=s.ndof, upper=True)
    got = s.Ka_stored.tocsr()
    assert np.abs((got - ref).toarray()).max() <= 1e-13 * np.abs(ref.data).max()


def test_a_kept_node_in_no_element_is_refused():
    """A kept node no element uses would leave its rows empty: the block route declines (None) and the
    caller's scalar route reports the singular system; without it the same mesh assembles."""
    p, t = _mesh()
    edges, eid = _edges(t)
    phases = [(np.ones(len(t), bool), 1.0, 1.0)]
    nn = len(p) + 2 * len(edges)
    assert nodepairs.assemble_blocks(p, t, eid.T, edges.T, 3, np.arange(nn), phases) is not None
    p1 = np.vstack([p, [[9.0, 9.0]]])  # a vertex of no triangle, renumbering the edge nodes after it
    assert nodepairs.assemble_blocks(p1, t, eid.T, edges.T, 3, np.arange(nn + 1), phases) is None


# ---------------------------------------------------------------- the platen tie in node blocks
def _dense_from_blocks(indptr, indices, data, n):
    """The whole symmetric matrix of a node-block upper triangle (diagonal blocks whole)."""
    full = np.zeros((n, n))
    for row in range(len(indptr) - 1):
        for k in range(indptr[row], indptr[row + 1]):
            c = indices[k]
            full[2 * row:2 * row + 2, 2 * c:2 * c + 2] = data[k]
            if c != row:
                full[2 * c:2 * c + 2, 2 * row:2 * row + 2] = data[k].T
    return full


@pytest.mark.parametrize("order", [1, 3])
def test_tie_vertical_is_the_reduction_p_t_k_p_with_decoupled_dummies(order):
    """The tied node-block matrix, dummies dropped, equals the dense P^T K P of the scalar tie (every
    vertical DOF of the tied nodes on one master column); each dummy row holds only its positive pivot.
    Tied nodes are spread over the numbering, and one phase leaves a tied node out (no row there)."""
    red, nb = _reduced_nodes(order)
    rng = np.random.default_rng(7)
    top = rng.choice(nb, 6, replace=False)
    for part in (slice(None), slice(0, len(red) // 2)):  # the whole mesh, and a phase of half the elements
        r = red[part]
        npair = len(np.triu_indices(r.shape[1])[0])

        def element_blocks(sl, r=r):
            return rng.standard_normal((len(r[sl]), npair, 4))

        indptr, indices, data = nodepairs.phase_blocks(r, nb, element_blocks)
        # symmetrise the diagonal blocks (element matrices are symmetric: their node diagonals too)
        for row in range(nb):
            if indptr[row + 1] > indptr[row]:
                d = data[indptr[row]]
                data[indptr[row]] = 0.5 * (d + d.T)
        K = _dense_from_blocks(indptr, indices, data, 2 * nb)
        P = np.zeros((2 * nb, 2 * nb + 2))
        P[np.arange(2 * nb), np.arange(2 * nb)] = 1.0
        P[2 * top + 1] = 0.0
        P[2 * top + 1, 2 * nb] = 1.0  # tied to the master
        ref = P.T @ K @ P
        ti, tj, td = nodepairs.tie_vertical(indptr, indices, data.copy(), top)
        assert np.all(np.diff(ti) >= 0) and all(tj[ti[i]] == i for i in range(nb + 1) if ti[i + 1] > ti[i])
        assert all(np.all(np.diff(tj[ti[i]:ti[i + 1]]) > 0) for i in range(nb + 1))  # rows sorted
        got = _dense_from_blocks(ti, tj, td, 2 * nb + 2)
        dummy = np.r_[2 * top + 1, 2 * nb + 1]
        kept = np.setdiff1d(np.arange(2 * nb + 2), dummy)
        np.testing.assert_allclose(got[np.ix_(kept, kept)], ref[np.ix_(kept, kept)], rtol=0, atol=1e-12)
        off = got[dummy].copy()
        off[np.arange(len(dummy)), dummy] = 0.0
        assert np.abs(off).max() == 0.0 and np.all(got[dummy, dummy] > 0)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_platen_in_node_blocks_solves_as_the_scalar_tie(order):
    """The default platen on a fixed bottom, stored in node blocks, against the scalar reduction built
    independently (assemble_stiffness on the compact tied numbering): the same stiffness on the unknowns,
    the same |E*| to round-off."""
    from pfcmc.fem.modulus import solve
    from _fe_meshes import checkerboard

    m = checkerboard(0, nx=6, ny=9, cx=2, cy=3)
    s = assemble(m, FemParams(order=order))
    assert s.tie is not None and isinstance(s.Ka_stored, linsolve.NodeBlocks)
    used = np.unique(s.dof_map[s.dof_map >= 0])
    compact = -np.ones(s.ndof, np.int64)
    compact[used] = np.arange(len(used))
    col = np.where(s.dof_map >= 0, compact[np.maximum(s.dof_map, 0)], -1)
    agg = s.mesh.phase == 0
    for got, sel, lam, mu in ((s.Ka_stored, agg, s.lame.lam_a, s.lame.mu_a),
                              (s.Km_stored, ~agg, s.lame.lam_m_unit, 1.0)):
        ref = assemble_stiffness(s.mesh.points, s.mesh.triangles[sel], s.element_dofs()[sel], order, lam, mu,
                                 FemParams().thickness, dof_map=col, n=len(used), upper=True)
        g = got.tocsr()[used][:, used]
        assert np.abs((g - ref).toarray()).max() <= 1e-12 * np.abs(ref.data).max()
    # the solve on the scalar tie: K_red u = f on the compact numbering, |E*| = sigma / (u_top / H)
    from pfcmc.fem.materials import paper_mortar

    freqs = [4.0, 10.0, 16.0]
    r = solve(m, freqs, FemParams(order=order, solver={"method": "direct"}), fields=False)
    E_ref = []
    Ka = assemble_stiffness(s.mesh.points, s.mesh.triangles[agg], s.element_dofs()[agg], order, s.lame.lam_a,
                            s.lame.mu_a, FemParams().thickness, dof_map=col, n=len(used), upper=True)
    Km = assemble_stiffness(s.mesh.points, s.mesh.triangles[~agg], s.element_dofs()[~agg], order,
                            s.lame.lam_m_unit, 1.0, FemParams().thickness, dof_map=col, n=len(used), upper=True)
    full = lambda U: (U + sp.triu(U, 1).T).toarray()  # noqa: E731
    for g in paper_mortar().G_star(freqs):
        u = np.linalg.solve(full(Ka) + complex(g) * full(Km), s.f[used])
        E_ref.append(s.sigma / ((s.m[used] @ u) / s.H))
    np.testing.assert_allclose(r.E_star, E_ref, rtol=1e-10)
