"""Benchmark of the linear solve against the best PyPI direct solvers and an independent FE code.

The solver against the physical limit of this machine: the same
complex symmetric system ``K(w) = Ka + G*(w) Km`` of a deposited sample's
mesh is solved by every backend of :mod:`pfcmc.fem.linalg.solvers` (SuperLU, MKL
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
            ["direct", "reuse", "sweep"], orderings: ["md", "metis"] (PARDISO; default
            linsolve's), ngsolve: bool}
    mesh : extra MeshParams keywords (as bench_fem)

Every row runs in a fresh spawned process (``peak_MiB`` is its peak
resident set, the assembled system included; ``baseline_MiB`` an idle process).
Times: ``analyse_s`` ordering + symbolic factorisation (once per row),
``factor_s`` numerical factorisations summed over the frequencies,
``solve_s`` triangular solves (and GMRES, or the sweep's basis and
projections) summed; for ``strategy: sweep`` (:mod:`pfcmc.fem.linalg.sweep`)
``factor_s`` includes the analysis and ``gmres_iters`` holds the basis size
of each frequency group, ``linear_s`` = all of the
linear algebra for the frequencies, ``cpu_s`` the process CPU time of it
(user + system: more than ``linear_s`` when threads run in parallel).
``dE_rel`` is max over frequencies of ``| |E*| / |E*|_superlu - 1 |``.
"""
from __future__ import annotations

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
    stress (lambda* = 2 G nu / (1 - nu)); bottom fixed, sides free, and on the
    top either a uniform traction ``params.amplitude`` (``top="traction"``:
    ``E* = sigma / eps`` with ``sigma = -amplitude * L_top / W`` and
    ``eps = mean_top(u_y) / H``) or a rigid platen (``top="platen"``), which
    NGSolve does its own way: the top's vertical displacement prescribed
    (Dirichlet, unit), its horizontal one free, and the platen force from the
    residual of the solved system on the top's vertical DOFs (pfcmc ties those
    DOFs to one master DOF loaded by a force instead):
    ``E* = (F / W) / (u_top / H)``, F per unit thickness. Both as
    :mod:`pfcmc.fem.modulus` defines |E*|.

    Returns ``(E_star (nf,) complex, info dict with ndof, assemble_s, solve_s)``.
    """
    import netgen.meshing as ngm
    import ngsolve as ngs

    from ..fem.modulus import FemParams
    from ..fem.materials import paper_aggregate, paper_mortar

    params = FemParams(order=2) if params is None else params
    if (params.support, params.sides) != ("fixed", "free"):
        raise NotImplementedError("the NGSolve check covers the paper's test only (bottom fixed, sides free)")
    platen = params.top == "platen"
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

    if platen:
        fes = ngs.VectorH1(m, order=params.order, dirichletx="bottom", dirichlety="bottom|top", complex=True)
    else:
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
    a += params.thickness * (2 * mu * ngs.InnerProduct(eps(u), eps(v))
                             + lam * ngs.Trace(eps(u)) * ngs.Trace(eps(v))) * ngs.dx
    f = ngs.LinearForm(fes)
    if not platen:
        f += -params.amplitude * params.thickness * v[1] * ngs.ds("top")
    f.Assemble()
    gfu = ngs.GridFunction(fes)
    if platen:  # unit vertical displacement of the top; w: 1 on the top's vertical DOFs, the force's weights
        gfw = ngs.GridFunction(fes)
        gfw.components[1].Set(1.0, definedon=m.Boundaries("top"))
    assemble_s = time.perf_counter() - t0
    out, t_solve, t_asm = [], 0.0, 0.0
    for g in G:
        mu_cf.Set(float(np.real(g)))
        mu_ci.Set(float(np.imag(g)))
        t1 = time.perf_counter()
        a.Assemble()
        t2 = time.perf_counter()
        inv = a.mat.Inverse(fes.FreeDofs(), inverse=inverse)
        if platen:
            gfu.vec[:] = 0
            gfu.components[1].Set(-1.0, definedon=m.Boundaries("top"))
            r = gfu.vec.CreateVector()
            r.data = -1 * (a.mat * gfu.vec)
            gfu.vec.data += inv * r
            r.data = a.mat * gfu.vec  # the reaction: nonzero only on the Dirichlet DOFs
            force = complex(ngs.InnerProduct(r, gfw.vec, conjugate=False)) / params.thickness
            t3 = time.perf_counter()
            out.append((force / W) / (-1.0 / H))
        else:
            gfu.vec.data = inv * f.vec
            t3 = time.perf_counter()
            uy_top = ngs.Integrate(gfu.components[1] * ngs.ds("top"), m)  # VectorH1 = H1 x H1
            eps_m = (uy_top / L_top) / H
            sigma = -params.amplitude * L_top / W
            out.append(sigma / eps_m)
        t_asm += t2 - t1
        t_solve += t3 - t2
    info = {"ndof": int(sum(fes.FreeDofs())), "assemble_s": assemble_s + t_asm, "solve_s": t_solve,
            "inverse": inverse}
    return np.array(out, complex), info


# ----------------------------------------------------------------------------
# the benchmark
# ----------------------------------------------------------------------------
def _rss_MiB() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _child(mesh_bytes, order: int, freqs, job: dict) -> dict:
    """One row: assemble, then the linear algebra of ``job`` for every frequency, in this process."""
    from threadpoolctl import threadpool_limits

    threads = int(job.get("threads", 1))
    os.environ["MKL_NUM_THREADS"] = str(threads)
    with threadpool_limits(threads):
        from ..fem.linalg import solvers as linsolve
        from ..fem.modulus import FemParams, assemble, solve_system
        from ..fem.linalg.solvers import Solver
        from ..fem.materials import paper_mortar

        if job["kind"] == "idle":
            return {"peak_MiB": _rss_MiB()}
        m = pickle.loads(mesh_bytes)
        fp = FemParams(order=order)
        if "ordering" in job:
            linsolve._PARDISO_ORDERING = linsolve.PARDISO_ORDERING[job["ordering"]]
        if job["kind"] == "ngsolve":
            c0, t0 = _cpu(), time.perf_counter()
            E, info = ngsolve_modulus(m, freqs, fp, inverse=job.get("inverse", "sparsecholesky"))
            return {"E": E.tolist(), "ndof": info["ndof"], "assemble_s": info["assemble_s"],
                    "linear_s": info["solve_s"], "wall_s": time.perf_counter() - t0, "cpu_s": _cpu() - c0,
                    "peak_MiB": _rss_MiB()}
        t0 = time.perf_counter()
        s = assemble(m, fp)
        assemble_s = time.perf_counter() - t0
        del m
        G = paper_mortar().G_star(np.asarray(freqs, float))
        f = s.f.astype(complex)
        rss_asm = _rss_MiB()
        c0, t0 = _cpu(), time.perf_counter()
        out = {"analyse_s": 0.0, "factor_s": 0.0, "solve_s": 0.0, "iters": "", "backend_MiB": np.nan}
        if job["strategy"] in ("reuse", "sweep"):  # one real SPD factorisation + GMRES / reduced basis (pfcmc.fem.modulus)
            u, info = solve_system(s, G, FemParams(order=order, solver={"method": job["strategy"], "backend": job["backend"], "threads": threads}))
            out["factor_s"] = float(sum(info["factor_s"]))  # sweep: analysis included
            if job["strategy"] == "reuse":
                out["iters"] = "/".join(map(str, info["gmres_iterations"]))
            else:
                out["iters"] = "/".join(str(g["basis"]) for g in info["sweep_groups"])
                if not all(g["converged"] for g in info["sweep_groups"]):
                    out["iters"] += " (direct fallback)"
            E = [s.modulus(uk) for uk in u]
        else:
            solver = Solver(job["backend"], threads, reuse=job["analysis"] == "reuse")
            E = []
            for g in G:
                K = (s.Ka_upper + g * s.Km_upper).tocsr()  # upper triangle, as pfcmc.fem.modulus's direct route
                t1 = time.perf_counter()
                F = solver.factorize(K, upper=True)
                t2 = time.perf_counter()
                u = F.solve(f)
                t3 = time.perf_counter()
                r = np.linalg.norm(linsolve.symmetric_matvec(K, u) - f) / np.linalg.norm(f)
                if not r < 1e-6:
                    raise RuntimeError(f"residual {r:g}")
                out["analyse_s"] += F.analyse_s
                out["factor_s"] += (t2 - t1) - F.analyse_s
                out["solve_s"] += t3 - t2
                out["nnz_factor"] = F.nnz_factor
                if hasattr(F, "memory_MiB"):
                    out["backend_MiB"] = max(F.memory_MiB(), 0 if np.isnan(out["backend_MiB"]) else out["backend_MiB"])
                E.append(s.modulus(u))
                del F
            solver.release()
        out["linear_s"] = time.perf_counter() - t0
        if job["strategy"] in ("reuse", "sweep"):
            out["solve_s"] = out["linear_s"] - out["factor_s"]
        out.update(E=[complex(e) for e in E], ndof=int(s.Ka_upper.shape[0]), assemble_s=assemble_s,
                   cpu_s=_cpu() - c0, assembled_MiB=rss_asm, peak_MiB=_rss_MiB())
        return out


def _isolated(mesh_bytes, order, freqs, job) -> dict:
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx) as ex:
        return ex.submit(_child, mesh_bytes, order, list(freqs), job).result()


def _r(x, nd: int = 2):
    """Rounded float, NaN kept (pandas writes it as empty/nan)."""
    x = float(x)
    return round(x, nd) if np.isfinite(x) else np.nan


def _jobs(case: dict) -> list[dict]:
    from ..fem.linalg.solvers import available

    have = available()
    jobs = []
    for strategy in case.get("strategies", ["direct"]):
        for backend in case.get("backends", ["superlu", "pardiso"]):
            if backend not in have:
                log.warning("backend %s not available here: skipped", backend)
                continue
            threads = [1] if backend == "superlu" else list(case.get("threads", [1, 2]))
            analyses = ["reuse"] if strategy in ("reuse", "sweep") else list(case.get("analysis", ["fresh", "reuse"]))
            if backend == "superlu" and strategy == "direct":
                analyses = ["fresh"]  # SciPy's SuperLU cannot keep an analysis (pfcmc.fem.linalg.solvers)
            orderings = list(case.get("orderings", [None])) if backend == "pardiso" else [None]
            for th in threads:
                for an in analyses:
                    for order in orderings:
                        if strategy in ("reuse", "sweep") and th != threads[0]:
                            continue
                        job = {"kind": "linear", "strategy": strategy, "backend": backend, "threads": th,
                               "analysis": an}
                        if order is not None:
                            job["ordering"] = order
                        jobs.append(job)
    if case.get("ngsolve", False):
        try:
            import ngsolve  # noqa: F401
            jobs.append({"kind": "ngsolve", "strategy": "NGSolve", "backend": "ngsolve sparsecholesky",
                         "threads": 1, "analysis": "fresh", "inverse": "sparsecholesky"})
        except ImportError:
            log.warning("ngsolve not installed: its row is skipped (pip install ngsolve)")
    return jobs


def run(config: dict) -> pd.DataFrame:
    from ..fem.presets import preset
    from .fem import mesh_for, packing_for

    seeds = [int(s) for s in config.get("seeds", [0])]
    freqs = [float(f) for f in config.get("frequencies", [4.0, 10.0, 16.0])]
    cache_cfg = {**config, "cache": config.get("cache", "results/bench_fem/cache")}
    base = _isolated(None, 1, [], {"kind": "idle"})["peak_MiB"]
    rows = []
    for seed in seeds:
        for case in config.get("cases", [{"window": [30.0, 45.0], "presets": ["draft"]}]):
            pk = packing_for(seed, {**cache_cfg, "window": case.get("window")})
            win = "x".join(f"{v:g}" for v in (pk.window[2] - pk.window[0], pk.window[3] - pk.window[1]))
            for name in case.get("presets", ["draft"]):
                mp_, fp = preset(name)
                mp_ = mp_.replaced_flat(**dict(config.get("mesh", {})))
                m, _ = mesh_for(pk, mp_, cache_cfg, name)
                mb = pickle.dumps(m)
                ref = None
                for job in _jobs(case):
                    try:
                        r = _isolated(mb, fp.order, freqs, job)
                    except Exception as exc:  # noqa: BLE001  (a failed row is reported, not fatal)
                        log.warning("%s %s failed: %s", name, job, exc)
                        rows.append({"seed": seed, "window_mm": win, "preset": name, "strategy": job["strategy"],
                                     "backend": job["backend"], "threads": job["threads"],
                                     "analysis": job["analysis"], "error": str(exc)[:80]})
                        continue
                    E = np.abs(np.asarray(r["E"], complex))
                    if ref is None:
                        ref = (job["backend"], E)
                    row = {
                        "seed": seed, "window_mm": win, "preset": name, "order": fp.order,
                        "n_elements": m.n_elements, "ndof": r["ndof"], "strategy": job["strategy"],
                        "backend": job["backend"], "threads": job["threads"], "analysis": job["analysis"],
                        **({"ordering": job["ordering"]} if "ordering" in job else {}),
                        "assemble_s": round(r["assemble_s"], 2),
                        "analyse_s": _r(r.get("analyse_s", np.nan)),
                        "factor_s": _r(r.get("factor_s", np.nan)),
                        "solve_s": _r(r.get("solve_s", np.nan)),
                        "linear_s": round(r["linear_s"], 2), "cpu_s": round(r["cpu_s"], 2),
                        "gmres_iters": r.get("iters", ""),
                        "nnz_factor_M": _r(r.get("nnz_factor", np.nan) / 1e6),
                        "backend_MiB": _r(r.get("backend_MiB", np.nan), 0),
                        "peak_MiB": round(r["peak_MiB"]), "baseline_MiB": round(base),
                        **{f"E_{f:g}Hz_MPa": round(float(e), 4) for f, e in zip(freqs, E)},
                        "dE_rel": float(np.max(np.abs(E / ref[1] - 1))), "dE_vs": ref[0],
                        "load_1min": round(os.getloadavg()[0], 1),
                    }
                    rows.append(row)
                    log.info("%s", row)
    return pd.DataFrame(rows)
