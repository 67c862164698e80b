"""Benchmark of the deposition stage: time per deposit and the run's overlap/settling figures.

Config (``studies/bench_deposit.yaml``): ``seeds``, ``deposit`` (DepositParams
fields shared by all cases) and ``cases`` (``name``, ``n_particles``, optional
``kind`` and any DepositParams field). One row per case and seed. ``cpu_s`` is
the process CPU time of the deposit (one thread), the figure to compare with
the goal on a shared machine; ``wall_s`` is elapsed time.
"""
from __future__ import annotations

import logging

import pandas as pd

from ..deposit import DepositParams, PileTooShort, deposit

log = logging.getLogger(__name__)

_GEN_KEYS = {"n_particles", "kind", "name"}


def run(config: dict) -> pd.DataFrame:
    from ..generator import GeneratorParams, generate
    from ..shapes import ShapeParams

    base = dict(config.get("deposit", {}))
    if "window" in base:
        base["window"] = tuple(base["window"])
    rows = []
    for case in config["cases"]:
        dep_kw = {**base, **{k: v for k, v in case.items() if k not in _GEN_KEYS}}
        dep = DepositParams(**dep_kw)
        gen = GeneratorParams(n_particles=int(case["n_particles"]), shape=ShapeParams(kind=case.get("kind", "polygon")),
                              box=(dep.box_width, 300.0))
        for seed in config.get("seeds", [0]):
            aggs = generate(gen, seed)
            short = float("nan")
            try:
                d = deposit(aggs, dep).diagnostics
            except PileTooShort as exc:
                d, short = exc.diagnostics, exc.shortfall
            rows.append({
                "case": case.get("name", ""),
                "n_particles": len(aggs),
                "shape_model": dep.shape_model,
                "friction": dep.friction,
                "seed": seed,
                "n_pieces": d.n_pieces,
                "dt_s": d.dt,
                "iterations": d.iterations,
                "steps": d.steps,
                "simulated_s": round(d.simulated_time, 4),
                "cpu_s": round(d.cpu_time, 3),
                "wall_s": round(d.wall_time, 3),
                "settled": d.settled,
                "residual_speed_mm_s": d.residual_speed,
                "settle_speed_mm_s": d.settle_speed,
                "core_overlap_max_mm": d.max_overlap,
                "wall_pen_mm": d.max_wall_penetration,
                "shell_pen_end_mm": d.max_shell_penetration,
                "shell_pen_run_mm": d.max_shell_penetration_run,
                "film_mm": dep.film,
                "max_speed_mm_s": round(d.max_speed_run, 1),
                "surface_mm": round(d.surface, 2),
                "short_by_mm": short,
            })
            log.info("bench deposit: %s seed %s: cpu %.2f s", case.get("name"), seed, d.cpu_time)
    return pd.DataFrame(rows)
