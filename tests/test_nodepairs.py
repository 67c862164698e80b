"""Node-pair numbering of pfcmc.nodepairs against direct enumeration of each element's node pairs."""
import numpy as np
import pytest
import skfem

from pfcmc import nodepairs
from pfcmc.elasticity import vector_dofs
from pfcmc.fem import FemParams, _edges, assemble
from pfcmc.mesh import Mesh


def _mesh(nx=5, ny=4, seed=0):
    m = skfem.MeshTri.init_tensor(np.linspace(0, 5, nx + 1), np.linspace(0, 4, ny + 1))
    p, t = m.p.T.copy(), m.t.T.copy()
    rng = np.random.default_rng(seed)
    p[(p[:, 0] > 0) & (p[:, 0] < 5) & (p[:, 1] > 0) & (p[:, 1] < 4)] += rng.uniform(-0.2, 0.2, (12, 2))
    return p, t


@pytest.mark.parametrize("order", [1, 2, 3])
def test_every_element_pair_lands_on_the_block_of_its_two_nodes(order):
    """The block each element pair is summed into joins exactly that pair's two (reduced) nodes, every
    distinct pair has one block, and the count is the module docstring's table."""
    p, t = _mesh()
    edges, eid = _edges(t)
    facets, t2f = edges.T, eid.T
    nodes = vector_dofs(len(p), t, t2f, order, facets)[:, 0::2] // 2  # scalar nodes, pfcmc's DOF numbering
    nn = len(p) + (order - 1) * len(edges)
    rng = np.random.default_rng(1)
    node_map = rng.permutation(nn)  # an arbitrary reduced numbering
    node_map[rng.choice(nn, 3, replace=False)] = -1  # and three nodes removed
    node_map[node_map >= 0] = np.argsort(np.argsort(node_map[node_map >= 0]))  # renumbered 0..m-1
    pat = nodepairs.pair_pattern(t, t2f, facets, order, len(p), node_map)
    iu, ju = np.triu_indices(nodes.shape[1])
    r1, r2 = node_map[nodes[:, iu]], node_map[nodes[:, ju]]
    row = np.repeat(np.arange(len(pat.indptr) - 1), np.diff(pat.indptr))
    kept = (r1 >= 0) & (r2 >= 0)
    assert np.all(pat.pos[~kept] == pat.n_blocks)
    got = np.stack([row[pat.pos[kept]], pat.indices[pat.pos[kept]]])
    assert np.array_equal(got, np.stack([np.minimum(r1, r2)[kept], np.maximum(r1, r2)[kept]]))
    assert np.array_equal(pat.flip[kept], (r1 > r2)[kept])
    distinct = {(min(a, b), max(a, b)) for a, b in zip(r1[kept], r2[kept])}
    assert pat.n_blocks == len(distinct)
    q = order - 1
    full = nodepairs.pair_pattern(t, t2f, facets, order, len(p), np.arange(nn))
    assert full.n_blocks == nn + len(edges) * (1 + 2 * q + q * (q - 1) // 2) + len(t) * (3 * q + 3 * q * q)


def test_repeated_triangle_is_refused_and_fem_assembles_the_scalar_way():
    """A triangle listed twice repeats its pairs: pair_pattern refuses, and the assembly falls back to
    the scalar route (CSR), which sums the double element as the block route would."""
    p, t = _mesh()
    t2 = np.vstack([t, t[:1]])
    edges, eid = _edges(t2)
    nn = len(p) + 2 * len(edges)
    assert nodepairs.pair_pattern(t2, eid.T, edges.T, 3, len(p), np.arange(nn)) is None
    phase = np.zeros(len(t2), np.int8)
    phase[len(t2) // 2:] = 1
    mesh = Mesh(points=p, triangles=t2, phase=phase, particle=np.where(phase == 0, 0, -1), window=(0, 0, 5, 4))
    s = assemble(mesh, FemParams(order=3))
    assert not hasattr(s.Ka_stored, "matvec")  # scalar CSR
