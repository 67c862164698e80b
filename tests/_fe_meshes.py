"""Structured FE meshes with phases by centroid and the closed forms they are checked against
(shared by the FE tests; not a test module)."""
from __future__ import annotations

import numpy as np
import skfem

from pfcmc.fem.materials import Elastic, paper_mortar
from pfcmc.meshing.mesher import Mesh

STONE = Elastic(10_000.0, 0.25)


MORTAR = paper_mortar()


def block(xs, ys, phase_fn=None, keep_fn=None):
    """Structured mesh of the rectangle spanned by xs x ys; phase 1 where phase_fn(centroids)."""
    m = skfem.MeshTri.init_tensor(np.asarray(xs, float), np.asarray(ys, float))
    p, t = m.p.T.copy(), m.t.T.copy()
    c = p[t].mean(axis=1)
    if keep_fn is not None:
        t = t[keep_fn(c)]
        c = p[t].mean(axis=1)
    ph = np.zeros(len(t), np.int8) if phase_fn is None else np.asarray(phase_fn(c), np.int8)
    part = np.where(ph == 0, 0, -1)
    return Mesh(points=p, triangles=t, phase=ph, particle=part,
                window=(float(xs[0]), float(ys[0]), float(xs[-1]), float(ys[-1])))


def grid(nx, ny, W=10.0, H=15.0, **kw):
    return block(np.linspace(0, W, nx + 1), np.linspace(0, H, ny + 1), **kw)


def young(G, nu):
    return 2 * (1 + nu) * G


def uniaxial_stress_modulus(G, nu, plane):
    """sigma_yy / eps_yy with sigma_xx = 0: E (plane stress), E/(1-nu^2) (plane strain)."""
    E = young(G, nu)
    return E if plane == "stress" else E / (1 - nu**2)


def uniaxial_strain_modulus(G, nu, plane):
    """sigma_yy / eps_yy with eps_xx = 0 (P-wave modulus of the 2D law)."""
    E = young(G, nu)
    return E / (1 - nu**2) if plane == "stress" else E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))


def phases_moduli(f, plane, fn):
    G = MORTAR.G_star(f)
    return fn(STONE.G, STONE.nu, plane), fn(G, MORTAR.nu, plane)


def checkerboard(seed, nx=18, ny=27, cx=6, cy=9, W=10.0, H=15.0):
    rng = np.random.default_rng(seed)
    cells = rng.random((cx, cy)) < rng.uniform(0.2, 0.8)

    def fn(c):
        i = np.minimum((c[:, 0] / W * cx).astype(int), cx - 1)
        j = np.minimum((c[:, 1] / H * cy).astype(int), cy - 1)
        return cells[i, j]

    return grid(nx, ny, W, H, phase_fn=fn)


def two_phase_block():
    """A 10 x 12 mm block: stone disc-like polygon in mortar, structured triangles."""
    from pfcmc.meshing.mesher import Mesh

    nx, ny = 20, 24
    x, y = np.meshgrid(np.linspace(0, 10, nx + 1), np.linspace(0, 12, ny + 1))
    p = np.column_stack([x.ravel(), y.ravel()])
    tri = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 1, a + nx + 2
            tri += [[a, b, d], [a, d, c]]
    tri = np.array(tri)
    cen = p[tri].mean(axis=1)
    stone = np.hypot(cen[:, 0] - 5, cen[:, 1] - 6) < 3.5
    phase = np.where(stone, 0, 1).astype(np.int8)
    return Mesh(points=p, triangles=tri, phase=phase, particle=np.where(stone, 0, -1), window=(0, 0, 10, 12))
