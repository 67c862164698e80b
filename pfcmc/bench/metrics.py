"""Benchmark of the metrics stage: time to measure an n-aggregate window.

Synthetic windows (no generator or deposition needed, so the benchmark
measures this stage alone): the cells of a Voronoi tessellation of n random
points in the window (convex, angular polygons of about 6 vertices, a stand-in
for crushed stone), each shrunk by a random inward offset so that neighbour
gaps spread around the contact threshold 2 t; a ``shrink`` factor keeps part
of the area void. Times are the best of ``repeats`` runs of
:func:`pfcmc.microstructure.metrics.measure_polygons` (wall clock, one process).
``deposited_seeds`` adds real windows (default generator and deposition,
minutes each) measured with :func:`pfcmc.microstructure.metrics.measure`.
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd
import shapely

from ..errors import ConfigError


def voronoi_stones(n: int, window, film: float, rng: np.random.Generator, gap_max: float | None = None,
                   void: float = 0.0) -> list:
    """n convex stones (shapely Polygons, mm) tiling ``window`` with gaps.

    A random fraction ``void`` of the cells is left empty (air voids; the
    stones are then n (1 - void)); each kept cell is offset inward by a uniform random distance in [0, gap_max / 2]
    (default gap_max = 3 t), so two neighbours are at gap about
    ``off_1 + off_2``: some below 2 t (contacts), some above.
    """
    xmin, ymin, xmax, ymax = window
    pts = np.column_stack([rng.uniform(xmin, xmax, n), rng.uniform(ymin, ymax, n)])
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(pts), extend_to=shapely.box(*window)))
    cells = shapely.intersection(cells, shapely.box(*window))
    if void > 0:
        cells = cells[rng.random(len(cells)) >= void]
    gm = 3.0 * film if gap_max is None else gap_max
    off = rng.uniform(0.0, gm / 2.0, len(cells))
    out = shapely.buffer(cells, -off, join_style="mitre")
    return [g for g in out if g.geom_type == "Polygon" and not g.is_empty]


def _best(f, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def run(config: dict) -> pd.DataFrame:
    """One row per (n_aggregates, void) case.

    Columns: counts and metrics of the window; ``wall_s`` best and ``mean_s``
    mean of ``repeats`` full measurements, ``cpu_s`` best process CPU time
    (close to the wall time of an idle core); ``av_s``, ``contacts_s``,
    ``network_s`` best times of the three parts (coated union for AV, contact
    geometry, graph); ``load_1min`` the machine's load average when the case
    ran (other processes share the cores: read the times with it).
    """
    import os

    from ..microstructure.coating import coated_union
    from ..microstructure.contacts import EDGE_BOTTOM, EDGE_TOP, find_contacts
    from ..microstructure.metrics import MetricsParams, measure_polygons
    from ..microstructure.network import network_metrics

    sizes = config.get("n_aggregates", [500])
    voids = config.get("void", [0.0])
    repeats = int(config.get("repeats", 5))
    seed = int(config.get("seed", 0))
    window = tuple(float(x) for x in config.get("window", (0.0, 0.0, 100.0, 150.0)))
    params = MetricsParams(film=float(config.get("film", 0.06)), contact_tol=float(config.get("contact_tol", 0.0)))
    if repeats < 1:
        raise ConfigError("repeats", repeats, ">= 1")
    rows = []
    for n in sizes:
        for vd in voids:
            rng = np.random.default_rng([seed, int(n)])
            stones = voronoi_stones(int(round(n / (1.0 - vd))), window, params.film, rng, void=float(vd))
            arr = np.array(stones, dtype=object)
            times, cpu = [], []
            for _ in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                m = measure_polygons(stones, window, params)
                times.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
            t_av = _best(lambda: coated_union(arr, params.film, shapely.box(*window), params.quad_segs), repeats)
            t_c = _best(lambda: find_contacts(arr, window, params.film, params.contact_tol, params.quad_segs), repeats)
            c = find_contacts(arr, window, params.film, params.contact_tol, params.quad_segs)
            k = len(arr)
            t_n = _best(lambda: network_metrics(k, c.pairs, c.touches(k, EDGE_BOTTOM), c.touches(k, EDGE_TOP)),
                        repeats)
            row = _row(m, "voronoi", float(vd), times, cpu)
            row.update(av_s=round(t_av, 4), contacts_s=round(t_c, 4), network_s=round(t_n, 4),
                       load_1min=round(os.getloadavg()[0], 2))
            rows.append(row)
    for seed_d in config.get("deposited_seeds", []) or []:
        rows.append(_deposited_case(int(seed_d), params, repeats))
    return pd.DataFrame(rows)


def _deposited_case(seed: int, params, repeats: int) -> dict:
    """A real window: default generator + deposition (minutes), then measured."""
    import os

    from ..deposition.engine import DepositParams, make_packing
    from ..aggregates.generator import GeneratorParams
    from ..microstructure.metrics import measure

    pk = make_packing(GeneratorParams(), DepositParams(film=params.film), seed)
    times, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        m = measure(pk, params)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    row = _row(m, f"deposited seed {seed}", float("nan"), times, cpu)
    row["load_1min"] = round(os.getloadavg()[0], 2)
    return row


def _row(m, case: str, void: float, times: list, cpu: list) -> dict:
    """One table row: the window's metrics and the best/mean times of its repeats."""
    return {
        "n_aggregates": m.values["n_aggregates"],
        "void": void,
        "case": case,
        "n_contacts": m.values["n_contacts"],
        "AV_pct": round(m.values["AV"], 2),
        "CN": round(m.values["CN"], 3),
        "FA_pct": round(m.values["FA"], 2),
        "wall_s": round(min(times), 4),
        "mean_s": round(float(np.mean(times)), 4),
        "cpu_s": round(min(cpu), 4),
    }
