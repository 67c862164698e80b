"""Benchmark: time to generate and place an aggregate set (goal: 500 particles < 0.5 s on one core).

Config keys (``studies/bench_generate.yaml``): ``seeds`` (list of int),
``cases`` (list of dicts: ``name``, optional ``n_particles``, ``target_area``
[mm^2], ``kind``, ``box`` [mm], ``place`` [bool]), ``repeat`` (timed runs
per seed, the best kept as is usual for timing noise) and ``goal_s``.

Both wall-clock (``time.perf_counter``) and process CPU time
(``time.process_time``) are recorded: on a shared machine the CPU time is
the one-core cost, the wall time includes waiting for the core.
"""
from __future__ import annotations

import os
import time

import numpy as np
import pandas as pd


def run(config: dict) -> pd.DataFrame:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from ..aggregates.generator import GeneratorParams, generate
    from ..aggregates.shapes import ShapeParams

    seeds = list(config.get("seeds", range(10)))
    repeat = int(config.get("repeat", 3))
    goal = float(config.get("goal_s", 0.5))
    rows = []
    generate(GeneratorParams(n_particles=50), 0)  # warm-up: imports, caches
    for case in config.get("cases", [{"name": "500 particles", "n_particles": 500}]):
        kw = {}
        if case.get("n_particles") is not None:
            kw["n_particles"] = int(case["n_particles"])
        if case.get("target_area") is not None:
            kw["target_area"] = float(case["target_area"])
        if case.get("box") is not None:
            kw["box"] = tuple(float(x) for x in case["box"])
        kw["place"] = bool(case.get("place", True))
        kw["shape"] = ShapeParams(kind=case.get("kind", "polygon"))
        p = GeneratorParams(**kw)
        wall, cpu, n, fill = [], [], [], []
        for s in seeds:
            w_best, c_best = np.inf, np.inf
            for _ in range(repeat):
                t0, c0 = time.perf_counter(), time.process_time()
                a = generate(p, s)
                w_best = min(w_best, time.perf_counter() - t0)
                c_best = min(c_best, time.process_time() - c0)
            wall.append(w_best)
            cpu.append(c_best)
            n.append(a.n)
            fill.append(a.meta["fill"])
        rows.append({
            "case": case.get("name", str(kw)),
            "kind": p.shape.kind,
            "placed": p.place,
            "box_mm": f"{p.box[0]:g}x{p.box[1]:g}",
            "n_particles_mean": float(np.mean(n)),
            "fill_mean": round(float(np.mean(fill)), 4),
            "seeds": len(seeds),
            "cpu_s_median": round(float(np.median(cpu)), 4),
            "cpu_s_max": round(float(np.max(cpu)), 4),
            "wall_s_median": round(float(np.median(wall)), 4),
            "wall_s_max": round(float(np.max(wall)), 4),
            "goal_s": goal,
            "meets_goal_cpu_median": bool(np.median(cpu) < goal),
        })
    return pd.DataFrame(rows)
