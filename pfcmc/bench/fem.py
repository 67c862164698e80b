"""Benchmark of the FEM solve: cost of |E*| at three frequencies per sample.

Config keys (studies/bench_fem.yaml):
    seeds : list of int            replicate seeds of the microstructures
    friction, drop_height          deposition parameters (paper: 0.4, 0 mm)
    film                           the engine's contact radius, mm (0: bare stones; absent: the
                                   deposition stage's default)
    window : [w, h] mm             sub-window sawn from the bottom-left of the
                                   deposited window (null: the whole window)
    cases : list of {window, presets, solvers} (instead of window/presets/
            solvers; the time-domain row runs on the first case only)
    frequencies : list of Hz
    presets : list of preset names (pfcmc.fem.presets)
    solvers : list of "sweep" | "reuse" | "direct"
    timedomain : {preset, steps_per_cycle, cycles, fit_cycles} or null
    mesh : extra MeshParams keywords applied to every preset (e.g. min_angle)
    cache : folder for deposited packings and meshes (pure functions of the
            inputs; gitignored ``results/*/cache/``)
    repeat : solves of each frequency-domain case in its process (default 1);
            ``warm_3f_s`` is the last: the per-sample cost of a study worker
            after its first sample (``solve_3f_s``, the first, also pays the
            process's first allocations)

Every solve runs in a fresh spawned process with BLAS limited to one thread
("one core"); ``peak_MiB`` is that process's peak resident set (interpreter
and imports included; ``baseline_MiB`` is an idle process doing only the
imports). Timings are wall-clock seconds on a machine possibly shared with
other jobs: see the table's header for the machine.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import multiprocessing as mp
import pickle
import re
import resource
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ConfigError

log = logging.getLogger(__name__)


def _key(obj) -> str:
    return hashlib.sha1(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:12]


def code_version() -> str:
    """The fingerprints of every stage (:func:`pfcmc.study.identity.stage_fingerprint`: their code and
    library versions): part of every benchmark cache key, so that a cache built by other code or other
    libraries is not read back."""
    from ..study.identity import STAGE_CODE, digest, stage_fingerprint

    return digest([stage_fingerprint(s) for s in STAGE_CODE])[:16]


def packing_for(seed: int, cfg: dict):
    """Deposited packing of replicate ``seed`` (cached), its window cut to ``cfg['window']``."""
    from ..deposition.engine import DepositParams, make_packing
    from ..aggregates.generator import GeneratorParams

    dep_kw = dict(friction=float(cfg.get("friction", 0.4)), drop_height=float(cfg.get("drop_height", 0.0)))
    if cfg.get("film") is not None:  # the engine's contact radius (0: bare stones); else the stage default
        dep_kw["film"] = float(cfg["film"])
    cache = Path(cfg.get("cache", "results/bench_fem/cache"))
    cache.mkdir(parents=True, exist_ok=True)
    fn = cache / f"packing_{seed}_{_key([dep_kw, code_version()])}.pkl"
    if fn.exists():
        p = pickle.loads(fn.read_bytes())
    else:
        p = make_packing(GeneratorParams(target_area=1.0), DepositParams(**dep_kw), seed)
        fn.write_bytes(pickle.dumps(p))
    win = cfg.get("window")
    if win is not None:
        w, h = (float(x) for x in win)
        x0, y0, x1, y1 = p.window
        if w > x1 - x0 or h > y1 - y0:
            raise ConfigError("window", win, f"a sub-window of the deposited window {p.window}")
        p = dataclasses.replace(p, window=(x0, y0, x0 + w, y0 + h))
    return p


def mesh_for(packing, mesh_params, cfg: dict, tag: str):
    """Mesh (cached by packing window, parameters and tag); returns (mesh, mesh_s)."""
    from ..meshing.mesher import mesh

    cache = Path(cfg.get("cache", "results/bench_fem/cache"))
    # the packing itself enters the key (its stones' coordinates), not only its window:
    # piles of different seeds share the same window
    stones = packing.stones_digest()[:12]
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", tag)  # case names may hold '/' or spaces
    fn = cache / f"mesh_{safe}_{_key([packing.window, dataclasses.asdict(mesh_params), stones, tag, code_version()])}.pkl"
    if fn.exists():
        m, dt = pickle.loads(fn.read_bytes())
        return m, dt
    t0 = time.perf_counter()
    m = mesh(packing, mesh_params)
    dt = time.perf_counter() - t0
    fn.write_bytes(pickle.dumps((m, dt)))
    return m, dt


def _child_solve(mesh_bytes: bytes, fem_params, freqs, kind: str, td: dict | None, repeat: int = 1):
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        m = pickle.loads(mesh_bytes)
        t0 = time.perf_counter()
        if kind == "td":
            from ..fem.modulus import solve
            from ..fem.timedomain import TimeDomainParams, solve_time_domain

            t1 = time.perf_counter()
            ref = solve(m, [freqs[0]], fem_params)
            fd_s = time.perf_counter() - t1
            r = solve_time_domain(m, freqs[0], fem_params, TimeDomainParams(**td))
            out = {"E_abs": [r.E_abs], "phase": [r.phase_angle], "fd_E_abs": float(ref.E_abs[0]),
                   "fd_s": fd_s, "ndof": ref.info["ndof"], "iters": []}
        elif kind == "idle":
            out = {"E_abs": [], "phase": [], "ndof": 0, "iters": []}
        else:
            from ..fem.modulus import solve

            walls = []
            for _ in range(max(1, repeat)):  # the same solve again: what a worker pays once warm
                t1 = time.perf_counter()
                r = solve(m, freqs, fem_params)
                walls.append(time.perf_counter() - t1)
            out = {"E_abs": r.E_abs.tolist(), "phase": r.phase_angle.tolist(), "ndof": r.info["ndof"],
                   "iters": r.info["gmres_iterations"], "assemble_s": r.timings["assemble_s"],
                   "warm_s": walls[-1] if len(walls) > 1 else float("nan")}
        out["wall_s"] = time.perf_counter() - t0 if kind != "fd" else walls[0]
    out["peak_MiB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def isolated_solve(mesh, fem_params, freqs, kind: str = "fd", td: dict | None = None, repeat: int = 1) -> dict:
    """Run one solve in a fresh spawned process; returns its results, wall_s (the first solve), warm_s
    (the last of ``repeat`` solves of the same mesh in that process, NaN for one) and peak_MiB (over all)."""
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx) as ex:
        return ex.submit(_child_solve, pickle.dumps(mesh), fem_params, list(freqs), kind, td, repeat).result()


def run(config: dict) -> pd.DataFrame:
    from ..fem.presets import preset

    seeds = [int(s) for s in config.get("seeds", [0])]
    freqs = [float(f) for f in config.get("frequencies", [4.0, 10.0, 16.0])]
    presets = list(config.get("presets", ["draft", "standard"]))
    solvers = list(config.get("solvers", ["reuse", "direct"]))
    rows = []
    base = isolated_solve(None, None, [], kind="idle")["peak_MiB"]
    cases = config.get("cases", [{"window": config.get("window"), "presets": presets, "solvers": solvers}])
    for seed in seeds:
        for ci, case in enumerate(cases):
            pk = packing_for(seed, {**config, "window": case.get("window")})
            solvers = list(case.get("solvers", solvers))
            for name in case.get("presets", presets):
                mp_, fp = preset(name)
                mp_ = mp_.replaced_flat(**dict(config.get("mesh", {})))
                m, mesh_s = mesh_for(pk, mp_, config, name)
                for solver in solvers:
                    r = isolated_solve(m, fp.replaced(solver={"method": solver}), freqs,
                                       repeat=int(config.get("repeat", 1)))
                    rows.append({
                        "seed": seed, "window_mm": "x".join(f"{v:g}" for v in (pk.window[2] - pk.window[0],
                                                                              pk.window[3] - pk.window[1])),
                        "preset": name, "order": fp.order, "solver": solver, "n_elements": m.n_elements,
                        "ndof": r["ndof"], "mesh_s": round(mesh_s, 2), "solve_3f_s": round(r["wall_s"], 2),
                        "warm_3f_s": round(r["warm_s"], 2),
                        "sample_s": round(mesh_s + r["wall_s"], 2), "gmres_iters": "/".join(map(str, r["iters"])),
                        "peak_MiB": round(r["peak_MiB"]), "baseline_MiB": round(base),
                        **{f"E_{f:g}Hz_MPa": round(e, 2) for f, e in zip(freqs, r["E_abs"])},
                    })
                    log.info("%s", rows[-1])
            td = config.get("timedomain")
            if td and ci == 0:
                td = dict(td)
                name = td.pop("preset", "draft")
                mp_, fp = preset(name)
                mp_ = mp_.replaced_flat(**dict(config.get("mesh", {})))
                m, mesh_s = mesh_for(pk, mp_, config, name)
                r = isolated_solve(m, fp, [freqs[len(freqs) // 2]], kind="td", td=td)
                rows.append({
                    "seed": seed, "window_mm": rows[-1]["window_mm"], "preset": name, "order": fp.order,
                    "solver": f"time domain ({td.get('steps_per_cycle', 200)} steps/cycle x {td.get('cycles', 8)})",
                    "n_elements": m.n_elements, "ndof": r["ndof"], "mesh_s": round(mesh_s, 2),
                    "solve_3f_s": np.nan, "sample_s": np.nan, "gmres_iters": "",
                    "peak_MiB": round(r["peak_MiB"]), "baseline_MiB": round(base),
                    f"E_{freqs[len(freqs) // 2]:g}Hz_MPa": round(r["E_abs"][0], 2),
                    "td_vs_fd_rel_err": float(r["E_abs"][0] / r["fd_E_abs"] - 1),
                    "td_cost_ratio": round(r["wall_s"] / max(r["fd_s"], 1e-9), 1),
                })
    return pd.DataFrame(rows)
