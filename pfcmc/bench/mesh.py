"""Benchmark of the mesh stage: wall time, size and quality per 100 x 150 mm sample.

``run(config)`` meshes ``samples`` microstructures with each mesh-parameter case
of ``cases`` (dicts of :class:`pfcmc.meshing.mesher.MeshParams` fields) and returns one
row per (case, sample): geometry and gmsh times (wall s, and CPU s per part:
geometry, gmsh setup + 1D, gmsh 2D, post-processing), elements, nodes,
smallest angle (degree), phase areas (mm^2), dropped stones and peak memory
(MiB). A case may carry a ``label``, ``sources`` (the subset of the
config's sources it runs on), ``solve: true`` (then, on deposited
samples only, also the solve
of ``frequencies`` in a fresh process, backend ``config["backend"]``,
default "auto": ndof, solve_3f_s wall, solve_peak_MiB, E_10Hz_MPa) and
``order`` (element order of that solve, default 3 as the presets), ``mesher`` and
``mesher_options`` (the 2D mesher given the stage's geometry and 1D mesh: "gmsh", the stage's, by
default; "triangle" or "cgal", :mod:`pfcmc.bench.meshers`; its 2D seconds are then the
``cpu_gmsh_2d_s`` column); none of them is a MeshParams field.

Samples come from the deposition stage (``deposit`` in ``sources``:
``pfcmc.deposition.engine.make_packing`` with the default generator, friction
``friction``) and/or from :func:`voronoi_packing` (``voronoi``), a synthetic stone skeleton with the features that cost
mesh time: a few hundred angular stones, gaps between neighbours spread across
[0, 2 t] (bridges of every thickness), near-parallel faces and air voids.
"""
from __future__ import annotations

import logging
import resource
import time

import numpy as np
import pandas as pd
import shapely

from ..errors import ConfigError
from ..deposition.packing import DepositionDiagnostics, Packing

log = logging.getLogger(__name__)


def voronoi_packing(n: int, window=(0.0, 0.0, 100.0, 150.0), film: float = 0.06,
                    void_fraction: float = 0.15, gap: tuple | None = None,
                    tilt_deg: float = 4.0, seed=0) -> Packing:
    """Synthetic packing: shrunk, slightly tilted Voronoi cells of ``n`` random sites.

    Each cell is shrunk by ``delta_i ~ U(gap[0] / 2, gap[1] / 2)`` (default
    ``gap = (t, 4 t)``, so neighbour gaps ``delta_i + delta_j`` span bridges
    (< 2 t) and open gaps),
    rotated by ``U(-tilt, tilt)`` degrees about its centroid (gaps then vary
    along a face: partial bridges) and ``void_fraction`` of the cells are
    removed (air voids, floating stones). Units: mm. Not a physical deposition;
    used to exercise the mesher at realistic size.
    """
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = window
    gap = (film, 4.0 * film) if gap is None else gap
    sites = np.column_stack([rng.uniform(xmin, xmax, n), rng.uniform(ymin, ymax, n)])
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(sites),
                                                        extend_to=shapely.box(*window)))
    cells = shapely.intersection(cells, shapely.box(*window))
    delta = rng.uniform(0.5 * gap[0], 0.5 * gap[1], len(cells))
    cells = shapely.buffer(cells, -delta, join_style="mitre")
    keep = rng.random(len(cells)) >= void_fraction
    polys = []
    for c, k in zip(cells, keep):
        if not k or c.is_empty or c.geom_type != "Polygon":
            continue
        ang = np.radians(rng.uniform(-tilt_deg, tilt_deg))
        cen = np.asarray(c.centroid.coords[0])
        xy = np.asarray(c.exterior.coords)[:-1] - cen
        rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        polys.append(xy @ rot.T + cen)
    diag = DepositionDiagnostics(steps=0, simulated_time=0.0, dt=0.0, max_overlap=0.0,
                                 residual_speed=0.0, settled=True)
    return Packing(polygons=tuple(polys), particle_ids=np.arange(len(polys)), window=tuple(window),
                   film=film, box_width=xmax - xmin, diagnostics=diag)


def _samples(cfg: dict):
    """(source name, Packing) pairs for every ``sources`` entry and sample index."""
    sources = cfg.get("sources", [cfg.get("source", "voronoi")])
    n = int(cfg.get("samples", 1))
    seed = int(cfg.get("seed", 0))
    out = []
    for source in sources:
        if source == "voronoi":
            n_st = int(cfg.get("stones", 400))
            out += [("voronoi", voronoi_packing(n_st, seed=seed + i, film=float(cfg.get("film", 0.06))))
                    for i in range(n)]
        elif source == "deposit":
            from .fem import packing_for  # noqa: PLC0415
            # make_packing(default generator, friction), cached in cfg["cache"]
            # (shared with the fem/fidelity benchmarks: the same piles)
            sub = {"friction": float(cfg.get("friction", 0.4)), "drop_height": 0.0,
                   "cache": cfg.get("cache", "results/bench_mesh/cache")}
            out += [("deposit", packing_for(seed + i, sub)) for i in range(n)]
        else:
            raise ConfigError("sources", source, "'voronoi' or 'deposit'")
    return out


def _solve_columns(m, case: dict, config: dict, freqs) -> dict:
    """DOFs, solve wall s (all frequencies) and peak MiB of a case with ``solve: true`` (NaN otherwise)."""
    if not case.get("solve"):
        return {"ndof": np.nan, "solve_3f_s": np.nan, "solve_peak_MiB": np.nan, "E_10Hz_MPa": np.nan}
    from ..fem.modulus import FemParams  # noqa: PLC0415
    from .fem import isolated_solve  # noqa: PLC0415

    fp = FemParams(order=int(case.get("order", 3)), solver={"backend": config.get("backend", "auto")})
    r = isolated_solve(m, fp, freqs)
    e10 = r["E_abs"][freqs.index(10.0)] if 10.0 in freqs else np.nan
    return {"ndof": r["ndof"], "solve_3f_s": r["wall_s"], "solve_peak_MiB": r["peak_MiB"], "E_10Hz_MPa": e10}


def run(config: dict) -> pd.DataFrame:
    from ..meshing.mesher import MeshParams, mesh  # noqa: PLC0415
    from .meshers import graph_mesher  # noqa: PLC0415

    cases = config.get("cases") or [{}]
    rows = []
    packs = _samples(config)
    freqs = [float(f) for f in config.get("frequencies", [4.0, 10.0, 16.0])]
    meta = ("label", "sources", "solve", "order", "mesher", "mesher_options")
    meshers = [graph_mesher(c.get("mesher", "gmsh"), c.get("mesher_options")) for c in cases]  # checked first
    for ci, case in enumerate(cases):
        params = MeshParams().replaced_flat(**{k: v for k, v in case.items() if k not in meta})
        for si, (src, p) in enumerate(packs):
            if src not in case.get("sources", [src]):
                continue
            t0, c0 = time.perf_counter(), time.process_time()
            m = mesh(p, params, graph_mesher=meshers[ci])
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            a = m.phase_areas()
            rows.append({
                "case": ci,
                "label": case.get("label", ""),
                "mesher": case.get("mesher", "gmsh"),
                "h_bridge": params.sizes.h_bridge, "h_mortar": params.sizes.h_mortar,
                "h_stone": params.sizes.h_stone, "grading": params.sizes.grading,
                "short_angle": params.sizes.short_angle if params.sizes.short_angle is not None else np.nan,
                "film_margin": params.film_margin, "algorithm": params.mesher.algorithm,
                "mortar": params.mesher.mortar,
                "bridge_grading": params.sizes.bridge_grading_eff,
                "h_free": params.sizes.h_free_eff,
                "smoothing": params.mesher.smoothing,
                "source": src,
                "sample": si,
                "stones": p.n,
                "wall_s": wall,
                "cpu_s": cpu,
                "geometry_s": m.info["time_geometry_s"],
                "gmsh_mesh_s": m.info["time_gmsh_mesh_s"],
                # CPU seconds per part (the machine is shared: wall is inflated)
                "cpu_geometry_s": m.info["cpu_geometry_s"],
                "cpu_gmsh_setup_1d_s": m.info["cpu_gmsh_setup_s"] + m.info["cpu_gmsh_1d_s"],
                "cpu_gmsh_2d_s": m.info["cpu_gmsh_2d_s"],
                # part of cpu_gmsh_setup_1d_s: the 1D nodes and the mortar's triangulation (mortar "cdt")
                "cpu_mortar_cdt_s": m.info.get("cpu_mortar_cdt_s", np.nan),
                "cpu_post_s": m.info["cpu_post_s"],
                "us_per_element_2d": 1e6 * m.info["cpu_gmsh_2d_s"] / max(m.n_elements, 1),
                "elements": m.n_elements,
                "nodes": m.n_nodes,
                "mortar_elements": int(np.sum(m.phase == 1)),
                "min_angle_deg": m.info["min_angle_deg"],
                "frac_below_20deg": m.info["frac_angle_below_20deg"],
                "stone_mm2": a.get(0, 0.0),
                "mortar_mm2": a.get(1, 0.0),
                "dropped_stones": len(m.dropped_particles),
                "dropped_mm2": m.dropped_area,
                "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                **_solve_columns(m, case if src == "deposit" else {}, config, freqs),
            })
            log.info("case %d sample %d: %d elements in %.2f s", ci, si, m.n_elements, wall)
    return pd.DataFrame(rows)
