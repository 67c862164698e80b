"""Benchmark of the mesh stage's geometry (shapely planar graph): CPU per stage, before / after.

``run(config)`` builds, for every sample and case, what :func:`pfcmc.mesh.mesh`
takes from :mod:`pfcmc.meshgeom` before gmsh starts: ``build_geometry``, the face
areas, ``face_segments`` + ``connected_faces`` + ``subgraph``, and
``split_segments`` of the kept faces at ``h_mortar`` (the first cut of
``pfcmc.mesh.split_for_sizes``; the second, with ``h_free > h_mortar``, is not
timed). CPU seconds (``time.process_time``, one thread) per stage and in total.

With ``reference: <path of a module>`` (e.g. the frozen previous
implementation ``tests/test_mesh_geometry_v0.py``), the same pipeline also runs
with that module's functions, its CPU goes into the ``ref_*`` columns, and
``identical`` says whether every output is equal bit for bit (points, segments,
face loops, phases, particles, gaps, on_stone, info, cleaned stones, the
connectivity mask, face-segment references and split segments).

Config: ``sources`` (``deposit``: :func:`pfcmc.bench.fem.packing_for`, piles
``seeds``, friction ``friction``, drop height 0, cached in ``cache``;
``voronoi``: :func:`pfcmc.bench.mesh.voronoi_packing` with ``stones`` cells in
``voronoi_window`` (xmin, ymin, xmax, ymax; default the 100 x 150 mm window)),
``windows`` (list of ``null`` = the full sawn window or ``[w, h]`` sub-windows
at its lower-left corner, deposit only), ``cases`` (dicts of
:class:`pfcmc.mesh.MeshParams` fields plus an optional ``label``). The machine
is shared: each row carries the 1-minute load average when it ran.
"""
from __future__ import annotations

import importlib.util
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import shapely

from ..errors import ConfigError

log = logging.getLogger(__name__)

STAGES = ("build", "areas", "connect", "split")


def _load_module(path: str):
    p = Path(path)
    if not p.is_file():
        raise ConfigError("reference", path, "the path of a Python module (e.g. tests/test_mesh_geometry_v0.py)")
    spec = importlib.util.spec_from_file_location(f"_meshgeom_reference_{p.stem}", p)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def pipeline(mod, packing, params) -> tuple[dict, dict]:
    """Outputs and CPU seconds per stage of the geometry part of the mesh stage, with ``mod``'s functions."""
    cpu, out = {}, {}
    c = time.process_time()
    g = mod.build_geometry(packing, params.film, params.closing_eff, params.film_margin, params.snap,
                           params.min_face_area, params.edge_snap_eff, params.bridge_gap)
    cpu["build"], c = time.process_time() - c, time.process_time()
    out["graph"], out["areas"] = g, g.face_areas()
    cpu["areas"], c = time.process_time() - c, time.process_time()
    out["refs"] = mod.face_segments(g)
    out["keep"] = mod.connected_faces(g, out["refs"], tol=1e-9 * max(g.size))
    sub = mod.subgraph(g, out["keep"])
    cpu["connect"], c = time.process_time() - c, time.process_time()
    out["split"] = mod.split_segments(sub, params.h_mortar)
    cpu["split"] = time.process_time() - c
    return out, cpu


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _same_graph(a, b) -> bool:
    if not all(_same(getattr(a, k), getattr(b, k)) for k in ("points", "segments", "phase", "particle", "gap",
                                                              "on_stone", "stone_ids")):
        return False
    if len(a.loops) != len(b.loops) or any(len(x) != len(y) or not all(_same(r, s) for r, s in zip(x, y))
                                           for x, y in zip(a.loops, b.loops)):
        return False
    if a.size != b.size or a.origin != b.origin or list(a.info) != list(b.info):
        return False
    for k in a.info:
        x, y = a.info[k], b.info[k]
        if isinstance(x, np.ndarray):
            if not _same(x, y):
                return False
        elif not (x == y or (x != x and y != y)):
            return False
    return shapely.to_wkb(a.stones).tolist() == shapely.to_wkb(b.stones).tolist()


def identical(o1: dict, o2: dict) -> bool:
    """Every output of :func:`pipeline` equal bit for bit."""
    return (_same_graph(o1["graph"], o2["graph"]) and _same(o1["areas"], o2["areas"]) and o1["refs"] == o2["refs"]
            and _same(o1["keep"], o2["keep"]) and _same_graph(o1["split"], o2["split"]))


def _samples(cfg: dict):
    from .fem import packing_for  # noqa: PLC0415
    from .mesh import voronoi_packing  # noqa: PLC0415

    out = []
    for source in cfg.get("sources", ["deposit"]):
        if source == "deposit":
            sub = {"friction": float(cfg.get("friction", 0.4)), "drop_height": 0.0,
                   "cache": cfg.get("cache", "results/bench_fidelity/cache")}
            for seed in cfg.get("seeds", [0]):
                for win in cfg.get("windows", [None]):
                    p = packing_for(int(seed), {**sub, "window": win})
                    name = "full" if win is None else f"{win[0]:g} x {win[1]:g}"
                    out.append(("deposit", int(seed), name, p))
        elif source == "voronoi":
            win = cfg.get("voronoi_window")  # default: the 100 x 150 mm window
            kw = {} if win is None else {"window": tuple(float(x) for x in win)}
            for seed in cfg.get("seeds", [0]):
                out.append(("voronoi", int(seed), "full" if win is None else "x".join(f"{x:g}" for x in win),
                            voronoi_packing(int(cfg.get("stones", 400)), seed=int(seed), **kw)))
        else:
            raise ConfigError("sources", source, "'deposit' or 'voronoi'")
    return out


def run(config: dict) -> pd.DataFrame:
    from .. import meshgeom  # noqa: PLC0415
    from ..mesh import MeshParams  # noqa: PLC0415

    ref = _load_module(config["reference"]) if config.get("reference") else None
    rows = []
    for case in config.get("cases") or [{}]:
        params = MeshParams(**{k: v for k, v in case.items() if k != "label"})
        for source, seed, window, p in _samples(config):
            load = os.getloadavg()[0]
            out, cpu = pipeline(meshgeom, p, params)
            row = {"label": case.get("label", ""), "source": source, "seed": seed, "window": window,
                   "stones": p.n, "points": len(out["graph"].points), "segments": len(out["graph"].segments),
                   "faces": out["graph"].n_faces, "split_segments": len(out["split"].segments),
                   **{f"cpu_{k}_s": cpu[k] for k in STAGES}, "cpu_s": sum(cpu.values())}
            if ref is not None:
                out0, cpu0 = pipeline(ref, p, params)
                row.update({**{f"ref_cpu_{k}_s": cpu0[k] for k in STAGES}, "ref_cpu_s": sum(cpu0.values()),
                            "speedup": sum(cpu0.values()) / max(sum(cpu.values()), 1e-12),
                            "identical": identical(out0, out)})
            row["load_1min"] = load
            rows.append(row)
            log.info("%s %s seed %d %s: %.2f s CPU", case.get("label", ""), source, seed, window, row["cpu_s"])
    return pd.DataFrame(rows)
