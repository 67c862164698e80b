"""Benchmark of the deposition stage: time per deposit and the run's overlap/settling figures.

Config (``studies/bench_deposit.yaml``): ``seeds``, ``deposit`` (DepositParams
fields shared by all cases, groups as mappings: ``box: {window: [100, 20]}``) and
``cases`` (``name``, ``n_particles``, optional ``kind``, ``engine`` and
``deposit``, the DepositParams fields the case changes). One row per case and seed. ``cpu_s`` is
the process CPU time of the deposit (one thread), the figure to compare with
the goal on a shared machine; ``wall_s`` is elapsed time.

Before/after cases share sets and seeds and run in the same process, so the
comparison is on one machine under one load. ``ms_per_step`` (CPU per engine
step) compares the cost rate independently of the settling time, which varies
from run to run of a chaotic pile. Packing statistics for the before/after
comparison: ``packing_fraction`` (stone area / (box width x free-surface
height)), ``phi_band`` (stone area fraction of the band from ``floor_margin``
to 3 mm under the free surface, away from the floor and the rough surface),
the core overlap and the engine's shell penetrations. ``decompose_cpu_s`` is
the CPU time of the convex decomposition of the set alone (included in
``cpu_s``). Rows with seed ``mean`` average each case over its seeds.

``engine`` (per case or for the whole file): ``pymunk`` (the stage,
:func:`pfcmc.deposition.engine.deposit`), ``box2d`` (the same scene in Box2D 2.3,
:func:`pfcmc.bench.box2d_scene.deposit_box2d`) or ``box2d3`` (in Box2D 3,
:func:`pfcmc.bench.box2d3_scene.deposit_box2d3`); for the last two ``n_pieces`` counts
the engine's shapes and the shell penetrations are not measured. ``engine_options``
(per case): keyword arguments of the second engines' functions, e.g. ``{substeps: 8}``.
"""
from __future__ import annotations

import logging

import time

import numpy as np
import pandas as pd
import shapely

from .. import geometry as geo
from ..deposition.decompose import convex_pieces, min_convex_pieces
from ..deposition.engine import DepositParams, PileTooShort, deposit
from ..errors import check_keys

log = logging.getLogger(__name__)

_CASE_KEYS = {"n_particles", "kind", "name", "engine", "engine_options", "deposit"}
#: the keyword options of each engine's deposit function (the stage's own are in ``deposit.engine``)
_ENGINE_OPTIONS = {"pymunk": set(), "box2d": {"position_iterations"}, "box2d3": {"substeps", "damping_ratio"}}


def engine_function(name: str, options: dict):
    """The deposition function of an engine, after checking its keyword ``options``: "pymunk" (the stage,
    no options: its settings are in ``deposit.engine``), "box2d" or "box2d3" (bench-only engines)."""
    from ..errors import ConfigError

    if name not in _ENGINE_OPTIONS:
        raise ConfigError("cases.engine", name, f"one of {sorted(_ENGINE_OPTIONS)}")
    check_keys(options, _ENGINE_OPTIONS[name], f"cases.engine_options (engine {name})")
    if name == "box2d":
        from .box2d_scene import deposit_box2d

        return deposit_box2d
    if name == "box2d3":
        from .box2d3_scene import deposit_box2d3

        return deposit_box2d3
    return deposit


def run(config: dict) -> pd.DataFrame:
    from ..aggregates.generator import GeneratorParams, generate
    from ..aggregates.shapes import ShapeParams

    base = DepositParams.from_dict(config.get("deposit", {}))
    rows = []
    for case in config["cases"]:
        check_keys(case, _CASE_KEYS, "cases")
        dep = base.replaced(**case.get("deposit", {}))
        engine = case.get("engine", config.get("engine", "pymunk"))
        options = dict(case.get("engine_options", {}))
        run_deposit = engine_function(engine, options)
        gen = GeneratorParams(n_particles=int(case["n_particles"]), shape=ShapeParams(kind=case.get("kind", "polygon")),
                              box=(dep.box.width, 300.0))
        for seed in config.get("seeds", [0]):
            aggs = generate(gen, seed)
            c0 = time.process_time()
            if dep.engine.shape_model == "pieces" and aggs.meta.get("kind") != "disk":
                split = min_convex_pieces if dep.engine.decomposition == "min" else convex_pieces
                for v in aggs.vertices:
                    split(v)
            t_dec = time.process_time() - c0
            short = float("nan")
            polys = None
            try:
                pk = run_deposit(aggs, dep, **options)
                d, polys = pk.diagnostics, pk.polygons
            except PileTooShort as exc:
                d, short = exc.diagnostics, exc.shortfall
            area = float(aggs.areas().sum())
            phi_band = float("nan")
            if polys is not None and d.surface - 3.0 > dep.box.floor_margin:
                band = shapely.box(0.0, dep.box.floor_margin, dep.box.width, d.surface - 3.0)
                phi_band = shapely.union_all(geo.to_shapely(polys)).intersection(band).area / band.area
            rows.append({
                "case": case.get("name", ""),
                "engine": engine,
                "engine_options": ", ".join(f"{k} {v}" for k, v in options.items()),
                "n_particles": len(aggs),
                "shape_model": dep.engine.shape_model,
                "decomposition": dep.engine.decomposition,
                "broadphase": dep.engine.broadphase,
                "friction": dep.friction,
                "seed": seed,
                "n_pieces": d.n_pieces,
                "dt_s": d.dt,
                "iterations": d.iterations,
                "steps": d.steps,
                "simulated_s": round(d.simulated_time, 4),
                "cpu_s": round(d.cpu_time, 3),
                "ms_per_step": round(1e3 * d.cpu_time / max(d.steps, 1), 3),
                "decompose_cpu_s": round(t_dec, 3),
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
                "packing_fraction": round(area / (dep.box.width * d.surface), 4),
                "phi_band": round(phi_band, 4),
                "short_by_mm": short,
            })
            log.info("bench deposit: %s seed %s: cpu %.2f s", case.get("name"), seed, d.cpu_time)
    df = pd.DataFrame(rows)
    num = ["cpu_s", "ms_per_step", "decompose_cpu_s", "steps", "simulated_s", "residual_speed_mm_s",
           "core_overlap_max_mm", "shell_pen_run_mm", "packing_fraction", "phi_band"]
    means = []
    for name, g in df.groupby("case", sort=False):
        row = {k: g[k].iloc[0] for k in ("case", "engine", "engine_options", "n_particles", "shape_model", "decomposition", "broadphase", "friction")}
        row.update({k: round(float(np.nanmean(g[k].astype(float))), 4) for k in num})
        row.update(seed="mean", settled=f"{int(g['settled'].sum())}/{len(g)}")
        means.append(row)
    return pd.concat([df, pd.DataFrame(means)], ignore_index=True)
