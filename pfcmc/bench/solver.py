"""Benchmark of the linear solve against the best PyPI direct solvers and an independent FE code.

Issue 9, "the solver against the physical limit of this machine": the same
complex symmetric system ``K(w) = Ka + G*(w) Km`` of a deposited sample's
mesh is solved by every backend of :mod:`pfcmc.linsolve` (SuperLU, MKL
PARDISO) at 1 and 2 threads, fresh analysis at every frequency or the first
frequency's ordering/symbolic analysis reused, and with the ``reuse``
strategy (one real SPD factorisation as the GMRES preconditioner). Then NGSolve
(an independent FE code: its own P2 space, assembly and sparse Cholesky,
``pip install ngsolve``) solves the *same mesh* with the same materials and
boundary conditions, and |E*| of both codes is compared.

Config keys (studies/bench_solver.yaml):
    seeds, friction, drop_height, cache : as in :mod:`pfcmc.bench.fem`
    frequencies : list of Hz
    cases : list of {window: [w, h] or null, presets: [...], backends: [...],
            threads: [...], analysis: ["fresh", "reuse"], strategies:
            ["direct", "reuse"], ngsolve: bool}
    mesh : extra MeshParams keywords (as bench_fem)

Every row runs in a fresh spawned process (``peak_MiB`` is its peak
resident set, the assembled system included; ``baseline_MiB`` an idle process).
Times: ``analyse_s`` ordering + symbolic factorisation (once per row),
``factor_s`` numerical factorisations summed over the frequencies,
``solve_s`` triangular solves (and GMRES) summed, ``linear_s`` = all of the
linear algebra for the frequencies, ``cpu_s`` the process CPU time of it
(user + system: more than ``linear_s`` when threads run in parallel).
``dE_rel`` is max over frequencies of ``| |E*| / |E*|_superlu - 1 |``.
"""
from __future__ import annotations

import dataclasses
import logging
import multiprocessing as mp
import os
import pickle
import resource
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

log = logging.getLogger(__name__)


# ----------------------------------------------------------------------------
# independent FE code: NGSolve on the same mesh
# ----------------------------------------------------------------------------
def _boundary_segments(points, tri, y, tol):
    """Boundary edges (used by one triangle) with both ends on the line ``y``."""
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    s = np.sort(e, axis=1)
    _, inv, cnt = np.unique(s, axis=0, return_inverse=True, return_counts=True)
    bnd = cnt[inv.ravel()] == 1
    on = bnd & (np.abs(points[e[:, 0], 1] - y) < tol) & (np.abs(points[e[:, 1], 1] - y) < tol)
    return e[on]


def ngsolve_modulus(mesh, frequencies, params=None, mortar=None, aggregate=None, inverse: str = "sparsecholesky"):
    """|E*| of ``mesh`` computed by NGSolve (independent assembly and solver).

    The mesh's nodes and triangles are imported into a ``netgen.meshing.Mesh``
    (regions "stone"/"mortar", boundaries "bottom"/"top"); ``VectorH1`` of
    ``params.order`` (complex); stones elastic, mortar ``G*(w)`` with constant
    Poisson ratio; plane strain (Lame lambda = 2 G nu / (1 - 2 nu)) or plane
    stress (lambda* = 2 G nu / (1 - nu)); bottom fixed, uniform traction
    ``params.amplitude`` on the top. Only ``support="fixed"``,
    ``top="traction"``, ``sides="free"`` (the paper's test) are implemented.
    ``E* = sigma / eps`` with ``sigma = -amplitude * L_top / W`` and
    ``eps = mean_top(u_y) / H`` exactly as :mod:`pfcmc.fem` defines them.

    Returns ``(E_star (nf,) complex, info dict with ndof, assemble_s, solve_s)``.
    """
    import netgen.meshing as ngm
    import ngsolve as ngs

    from ..fem import FemParams
    from ..materials import paper_aggregate, paper_mortar

    params = FemParams(order=2) if params is None else params
    if (params.support, params.top, params.sides) != ("fixed", "traction", "free"):
        raise NotImplementedError("the NGSolve check covers the paper's test only (fixed/traction/free)")
    mortar = paper_mortar() if mortar is None else mortar
    aggregate = paper_aggregate() if aggregate is None else aggregate
    freq = np.atleast_1d(np.asarray(frequencies, float))
    G = np.atleast_1d(mortar.G_star(freq))
    xmin, ymin, xmax, ymax = mesh.window
    W, H = xmax - xmin, ymax - ymin
    tol = params.edge_tol * H
    p = np.asarray(mesh.points, float)
    t = np.asarray(mesh.triangles, np.int64)
    used = np.unique(t)
    remap = -np.ones(len(p), np.int64)
    remap[used] = np.arange(len(used))
    p, t = p[used], remap[t]
    q = p[t]
    area = 0.5 * ((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                  - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1]))
    t = np.where((area < 0)[:, None], t[:, [0, 2, 1]], t)  # netgen wants counter-clockwise triangles
    phase = np.asarray(mesh.phase)

    t0 = time.perf_counter()
    ngmesh = ngm.Mesh(dim=2)
    ngmesh.AddPoints(np.ascontiguousarray(np.column_stack([p, np.zeros(len(p))])))
    for name, ph in (("stone", 0), ("mortar", 1)):
        idx = ngmesh.AddRegion(name, dim=2)
        sel = t[phase == ph]
        if len(sel):
            ngmesh.AddElements(dim=2, index=idx, data=np.ascontiguousarray(sel.astype(np.int32)), base=0)
    segs = {}
    for name, yv in (("bottom", ymin), ("top", ymax)):
        s = _boundary_segments(p, t, yv, tol)
        segs[name] = s
        idx = ngmesh.AddRegion(name, dim=1)
        if len(s):
            ngmesh.AddElements(dim=1, index=idx, data=np.ascontiguousarray(s.astype(np.int32)), base=0)
    m = ngs.Mesh(ngmesh)
    L_top = float(np.sum(np.linalg.norm(p[segs["top"][:, 0]] - p[segs["top"][:, 1]], axis=1)))

    def lam_of(Gv, nu):
        return 2 * Gv * nu / (1 - 2 * nu) if params.plane == "strain" else 2 * Gv * nu / (1 - nu)

    fes = ngs.VectorH1(m, order=params.order, dirichlet="bottom", complex=True)
    u, v = fes.TnT()
    mu_cf = ngs.Parameter(1.0)  # mortar shear modulus: real and imaginary parts set per frequency
    mu_ci = ngs.Parameter(0.0)
    Gm = mu_cf + 1j * mu_ci
    mu = ngs.IfPos(m.MaterialCF({"stone": 1.0, "mortar": -1.0}), aggregate.G, Gm)
    lam = ngs.IfPos(m.MaterialCF({"stone": 1.0, "mortar": -1.0}), lam_of(aggregate.G, aggregate.nu),
                    Gm * lam_of(1.0, mortar.nu))

    def eps(w):
        return ngs.Sym(ngs.Grad(w))

    a = ngs.BilinearForm(fes, symmetric=True)
    a += params.thickness * (2 * mu * ngs.InnerProduct(eps(u), eps(v)) + lam * ngs.Trace(eps(u)) * ngs.Trace(eps(v))) * ngs.dx
    f = ngs.LinearForm(fes)
    f += -params.amplitude * params.thickness * v[1] * ngs.ds("top")
    f.Assemble()
    gfu = ngs.GridFunction(fes)
    assemble_s = time.perf_counter() - t0
    out, t_solve, t_asm = [], 0.0, 0.0
    for g in G:
        mu_cf.Set(float(np.real(g)))
        mu_ci.Set(float(np.imag(g)))
        t1 = time.perf_counter()
        a.Assemble()
        t2 = time.perf_counter()
        inv = a.mat.Inverse(fes.FreeDofs(), inverse=inverse)
        gfu.vec.data = inv * f.vec
        t3 = time.perf_counter()
        t_asm += t2 - t1
        t_solve += t3 - t2
        uy_top = ngs.Integrate(gfu.components[1] * ngs.ds("top"), m)  # VectorH1 = H1 x H1
        eps_m = (uy_top / L_top) / H
        sigma = -params.amplitude * L_top / W
        out.append(sigma / eps_m)
    info = {"ndof": int(sum(fes.FreeDofs())), "assemble_s": assemble_s + t_asm, "solve_s": t_solve,
            "inverse": inverse}
    return np.array(out, complex), info
