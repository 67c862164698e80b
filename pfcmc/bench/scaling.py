"""Benchmark: cost of each stage against the particle count (goal n^1.3).

Config keys (``studies/bench_scaling.yaml``):

* ``windows``: list of ``[width, height]`` mm; each window is deposited in a
  box of its width (paper mixture: Table 1 gradation, cutoff ``cutoff``), the
  set sized by the deposition stage's own rule (:func:`pfcmc.deposition.engine.make_packing`)
* ``seeds``: replicate seeds
* ``stages``: subset of generate, deposit, measure, mesh, solve (in that order)
* ``preset`` (mesh + solve, default ``draft``), ``frequency`` (Hz, one)
* ``friction``, ``drop_height``, ``cutoff``
* ``memory_limit_GiB``: mesh and solve are skipped at a size whose peak memory,
  extrapolated from the smaller sizes (power law through the last two), exceeds
  it; the child also runs under an address-space limit of twice it, so a run
  that would exceed it fails (``MemoryError``) instead of swapping the machine
* ``mesh``: extra MeshParams keywords (e.g. ``min_angle: 0``)
* ``parallel`` (default 1): cases run side by side in generate .. mesh (each
  stage is still its own process with its own CPU clock); the solves always
  run one at a time, smallest first, for the memory guard
* ``cache`` (optional folder): generated sets and deposited piles are kept
  there with the timings measured when they were made (key: generator and
  deposition parameters, seed, the project's stage-cache version and the
  pymunk version), so a rerun for the mesh and solve rows repeats neither; rows
  taken from it say ``cached``

Every stage of every case runs in a fresh spawned process with BLAS limited to
one thread; ``<stage>_cpu_s`` is that process's CPU time for the stage
(``time.process_time``, the figure to compare on a shared machine), ``_wall_s``
its elapsed time, ``_peak_MiB`` its peak resident set minus that of an idle
process that did only the imports (``baseline_MiB``). The inputs of a stage
(set, packing, mesh) are handed over as pickles and not timed.

``n_particles`` is the deposited set (every stone of the pile), the count the
deposition cost depends on. The last rows (``case`` ``fit``) hold, per stage,
the least-squares slope of log(cost) against log(n_particles) over the sizes
measured (``<stage>_cpu_s``: CPU-time exponent, ``<stage>_peak_MiB``: peak
memory exponent) and ``fit_points`` how many sizes entered; a slope above
1.3 misses the goal.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import multiprocessing as mp
import os
import pickle
import resource
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ConfigError

log = logging.getLogger(__name__)

STAGES = ("generate", "deposit", "measure", "mesh", "solve")
GOAL_EXPONENT = 1.3


def fit_exponent(n, cost) -> float:
    """Least-squares slope of log(cost) on log(n) (NaN with fewer than 2 finite points)."""
    n = np.asarray(n, float)
    c = np.asarray(cost, float)
    ok = np.isfinite(n) & np.isfinite(c) & (n > 0) & (c > 0)
    if ok.sum() < 2 or np.ptp(np.log(n[ok])) == 0:
        return float("nan")
    return float(np.polyfit(np.log(n[ok]), np.log(c[ok]), 1)[0])


def predicted_peak(n_done, peak_done, n_next) -> float:
    """Peak memory at ``n_next`` extrapolated by the power law through the last two sizes (MiB)."""
    pts = [(a, b) for a, b in zip(n_done, peak_done) if np.isfinite(b) and b > 0]
    if not pts:
        return 0.0
    if len(pts) == 1:
        return pts[0][1] * n_next / pts[0][0]
    (n1, p1), (n2, p2) = pts[-2], pts[-1]
    k = math.log(p2 / p1) / math.log(n2 / n1) if n2 != n1 and p2 > 0 and p1 > 0 else 1.0
    return p2 * (n_next / n2) ** max(k, 1.0)


# ---------------------------------------------------------------- child side
def _stage(name: str, inp: str | None, out: str, args: dict, as_limit: int | None) -> dict:
    """Run one stage in this (fresh) process; pickle its result to ``out``."""
    if as_limit:
        resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
    from threadpoolctl import threadpool_limits

    import pfcmc.deposition.engine, pfcmc.fem.modulus, pfcmc.aggregates.generator, pfcmc.meshing.mesher, pfcmc.microstructure.metrics  # noqa: F401,E401 (same as "idle")

    with threadpool_limits(1):
        obj = pickle.loads(Path(inp).read_bytes()) if inp else None
        info: dict = {}
        c0, t0 = time.process_time(), time.perf_counter()
        if name == "idle":
            res = None
        elif name == "generate":
            from ..aggregates.generator import generate

            res = generate(args["gen"], args["seed"])
            info["n_particles"] = len(res)
        elif name == "deposit":
            from ..deposition.engine import PileTooShort, deposit

            try:
                res = deposit(obj, args["dep"])
                d = res.diagnostics
                info.update(settled=bool(d.settled), steps=d.steps, iterations=d.iterations,
                            n_pieces=d.n_pieces, core_overlap_max_mm=d.max_overlap)
            except PileTooShort as exc:
                res = None
                info.update(short_needed=exc.needed, short_surface=exc.surface)
        elif name == "measure":
            from ..microstructure.metrics import MetricsParams, measure

            res = measure(obj, MetricsParams.for_packing(obj))
            info["n_in_window"] = int(len(np.unique(res.particle)))
        elif name == "mesh":
            from ..meshing.mesher import mesh

            res = mesh(obj, args["mesh"])
            info["n_elements"] = int(res.n_elements)
        elif name == "solve":
            from ..fem.modulus import solve

            r = solve(obj, [args["frequency"]], args["fem"])
            res = None
            info.update(ndof=int(r.info["ndof"]), E_MPa=float(r.E_abs[0]))
        else:  # pragma: no cover
            raise ValueError(name)
        info["cpu_s"] = time.process_time() - c0
        info["wall_s"] = time.perf_counter() - t0
        if res is not None:
            Path(out).write_bytes(pickle.dumps(res))
    info["peak_MiB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return info


def isolated(name, inp, out, args, as_limit=None) -> dict:
    """One stage in a fresh spawned process; ``{"error": ...}`` when it raised."""
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx) as ex:
        try:
            return ex.submit(_stage, name, inp, out, args, as_limit).result()
        except MemoryError as exc:
            return {"error": f"MemoryError {exc}"[:120]}
        except Exception as exc:  # a stage failure is a measured outcome, not a crash of the table
            return {"error": f"{type(exc).__name__}: {exc}"[:160]}


# ---------------------------------------------------------------- parent side
def _params(cfg: dict, window):
    from ..aggregates.generator import GeneratorParams
    from ..deposition.engine import DepositParams, first_set_area

    w, h = (float(x) for x in window)
    dep = DepositParams(friction=float(cfg.get("friction", 0.4)), drop_height=float(cfg.get("drop_height", 0.0)),
                        box={"width": w, "window": (w, h)})
    return dep, first_set_area(dep), GeneratorParams(cutoff=float(cfg.get("cutoff", 1.18)), box=(w, 300.0))


def run(config: dict) -> pd.DataFrame:
    from ..fem.presets import preset

    windows = config.get("windows")
    if not windows:
        raise ConfigError("windows", windows, "a list of [width, height] in mm")
    stages = list(config.get("stages", STAGES))
    bad = [s for s in stages if s not in STAGES]
    if bad:
        raise ConfigError("stages", bad, f"a subset of {list(STAGES)}")
    seeds = [int(s) for s in config.get("seeds", [0])]
    pname = config.get("preset", "draft")
    mesh_p, fem_p = preset(pname)
    mesh_p = mesh_p.replaced_flat(**dict(config.get("mesh", {})))
    freq = float(config.get("frequency", 10.0))
    limit_mib = float(config.get("memory_limit_GiB", 6.0)) * 1024.0
    as_limit = int(2 * limit_mib * 2 ** 20)
    base = isolated("idle", None, os.devnull, {})["peak_MiB"]
    cache = Path(config["cache"]) if config.get("cache") else None
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
    ctx = dict(cache=cache, base=base, stages=stages, pname=pname, limit_mib=limit_mib, as_limit=as_limit,
               args={"mesh": mesh_p, "fem": fem_p, "frequency": freq})
    done: dict[str, list] = {s: [] for s in ("mesh", "solve")}  # (n, peak above baseline) measured so far
    cases = [(w, seed) for w in windows for seed in seeds]
    with tempfile.TemporaryDirectory(prefix="pfcmc-scaling-") as tmp:
        tmp = Path(tmp)
        # phase 1: generate, deposit, measure, mesh of every case (``parallel`` cases at a time: each stage is
        # its own process and measures its own CPU time, so running cases side by side only shortens the wall)
        par = int(config.get("parallel", 1))
        job = lambda i_c: _phase1(cases[i_c[0]], tmp / f"case{i_c[0]}", config, ctx, done)  # noqa: E731
        if par > 1:
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(par) as ex:
                out = list(ex.map(job, enumerate(cases)))
        else:
            out = [job(ic) for ic in enumerate(cases)]
        # phase 2: solves one at a time, smallest first, so the memory guard extrapolates from measured sizes
        for row, files in sorted(out, key=lambda rf: rf[0].get("n_particles") or 0):
            if "solve" in stages:
                _run_stage("solve", "mesh", row, files, ctx, done)
            row.pop("_mesh", None)
            log.info("bench scaling: %s", row)
        rows = [r for r, _ in out]
    df = pd.DataFrame(rows).drop(columns=["_ok"], errors="ignore")
    fit = {"case": "fit", "seed": "all", "preset": pname}
    for s in stages:
        for col in (f"{s}_cpu_s", f"{s}_peak_MiB"):
            if col in df:
                fit[col] = round(fit_exponent(df["n_particles"], df[col]), 3)
        if f"{s}_cpu_s" in df:
            fit[f"{s}_note"] = (f"{int(df[f'{s}_cpu_s'].notna().sum())} points; goal n^{GOAL_EXPONENT}: "
                                + ("met" if fit[f"{s}_cpu_s"] <= GOAL_EXPONENT else "missed"
                                   if np.isfinite(fit[f"{s}_cpu_s"]) else "n/a"))
    return pd.concat([df, pd.DataFrame([fit])], ignore_index=True)


def _phase1(case, folder: Path, config: dict, ctx: dict, done: dict):
    from types import SimpleNamespace

    from ..deposition.engine import grown_area, sized_set

    window, seed = case
    folder.mkdir(parents=True, exist_ok=True)
    cache, base = ctx["cache"], ctx["base"]
    dep, area, gen = _params(config, window)
    row = {"case": f"{dep.box.window[0]:g}x{dep.box.window[1]:g}", "seed": seed, "window_mm": row_window(dep),
           "cached": False, "preset": ctx["pname"], "baseline_MiB": round(base)}
    files = {s: str(folder / f"{s}.pkl") for s in STAGES}
    # generate + deposit, retried with a bigger set when the pile is short (make_packing's rule)
    for attempt in range(1, dep.sizing.max_attempts + 1):
        gp = sized_set(gen, area)
        key = _key([repr(gp), repr(dep), seed, _code_version()])
        hit = cache / f"pile_{key}.pkl" if cache else None
        if hit is not None and hit.exists():
            g, d, blobs = pickle.loads(hit.read_bytes())
            for s_, b in blobs.items():
                Path(files[s_]).write_bytes(b)
            row["cached"] = True
        else:
            g = isolated("generate", None, files["generate"], {"gen": gp, "seed": seed})
            if "error" in g:
                break
            d = isolated("deposit", files["generate"], files["deposit"], {"dep": dep})
            if hit is not None and "error" not in d:
                blobs = {s_: Path(files[s_]).read_bytes() for s_ in ("generate", "deposit")
                         if Path(files[s_]).exists()}
                hit.write_bytes(pickle.dumps((g, d, blobs)))
        if "short_needed" not in d:
            break
        area = grown_area(area, SimpleNamespace(needed=d["short_needed"], surface=d["short_surface"]))
    if "error" in g:
        d = {"error": "no set"}
    row["attempts"] = attempt
    row["n_particles"] = g.get("n_particles")
    for s, r in (("generate", g), ("deposit", d)):
        _put(row, s, r, base)
    row.update({k: d.get(k) for k in ("settled", "iterations", "steps", "n_pieces")})
    row["_ok"] = "error" not in d and "short" not in d
    for s, src in (("measure", "deposit"), ("mesh", "deposit")):
        _run_stage(s, src, row, files, ctx, done)
    row["load_avg_1min"] = round(os.getloadavg()[0], 1)
    return row, files


def _run_stage(s: str, src: str, row: dict, files: dict, ctx: dict, done: dict) -> None:
    if s not in ctx["stages"]:
        return
    if not row.get("_ok") or (s == "solve" and "error" in row.get("_mesh", {"error": 1})):
        row[f"{s}_note"] = "skipped: no input"
        return
    base = ctx["base"]
    if s in done and done[s]:
        pts = sorted(p for p in done[s] if p[0] < row["n_particles"])
        pred = predicted_peak(*zip(*pts), row["n_particles"]) + base if pts else 0.0
        if pred > ctx["limit_mib"]:
            row[f"{s}_note"] = f"skipped: predicted peak {pred / 1024:.1f} GiB > limit"
            if s == "mesh":
                row["_mesh"] = {"error": "skipped"}
            return
    r = isolated(s, files[src], files[s], ctx["args"], ctx["as_limit"] if s in done else None)
    _put(row, s, r, base)
    if s == "measure" and "error" not in r:
        row["n_in_window"] = r["n_in_window"]
    if s == "mesh":
        row["_mesh"] = r
        row["n_elements"] = r.get("n_elements")
    if s == "solve":
        row.update(ndof=r.get("ndof"), E_MPa=round(r["E_MPa"], 2) if "E_MPa" in r else None)
    if s in done and "error" not in r:
        done[s].append((row["n_particles"], max(r["peak_MiB"] - base, 1.0)))


def _key(obj) -> str:
    return hashlib.sha1(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _code_version() -> str:
    """:func:`pfcmc.bench.fem.code_version` (one definition for every benchmark cache)."""
    from .fem import code_version

    return code_version()


def row_window(dep) -> str:
    return f"{dep.box.window[0]:g}x{dep.box.window[1]:g} (box {dep.box.width:g})"


def _put(row: dict, stage: str, r: dict, base: float) -> None:
    if "error" in r:
        row[f"{stage}_note"] = r["error"]
        return
    row[f"{stage}_cpu_s"] = round(r["cpu_s"], 3)
    row[f"{stage}_wall_s"] = round(r["wall_s"], 3)
    row[f"{stage}_peak_MiB"] = round(max(r["peak_MiB"] - base, 0.0), 1)
