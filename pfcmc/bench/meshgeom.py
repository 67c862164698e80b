"""Benchmark of the mesh stage's geometry (shapely planar graph): CPU per stage, before / after.

``run(config)`` builds, for every sample and case, what :func:`pfcmc.meshing.mesher.mesh`
takes from :mod:`pfcmc.meshing.graph` before gmsh starts: ``build_geometry``, the face
areas, ``face_segments`` + ``connected_faces`` + ``subgraph``, and
``split_segments`` of the kept faces at ``h_mortar`` (the first cut of
``pfcmc.meshing.mesher.split_for_sizes``; the second, with ``h_free > h_mortar``, is not
timed). CPU seconds (``time.process_time``, one thread) per stage and in total.

With ``reference: <path of a module>`` (e.g. the frozen previous
implementation ``tests/reference/mesh_geometry_v0.py``), the same pipeline also runs
with that module's functions, its CPU goes into the ``ref_*`` columns, and
the outputs are compared: ``identical`` (every output equal bit for bit:
points, segments, face loops, phases, particles, gaps, on_stone, info, cleaned
stones, the connectivity mask, face-segment references and split segments),
``within_tolerance`` (:func:`tolerance_failures`: the same geometry up to
snap rounding, for the graph, the kept faces and the split graph), and the
measures behind it (:func:`graph_diff`): points only in the reference / the
new graph, ``max_vertex_disp_mm`` (such a point to the other graph's nearest
point), ``hausdorff_mm`` (linework distance, worst of graph, kept faces and
split graph), ``mortar_symdiff_rel`` (symmetric-difference area of the mortar
over the reference's mortar area), ``stone_symdiff_mm2``, ``gap_mismatch``
(shared segments whose gap or on_stone differ) and ``faces_same`` (the same
faces up to loop starts and order).

Config: ``sources`` (``deposit``: :func:`pfcmc.bench.fem.packing_for`, piles
``seeds``, friction ``friction``, drop height 0, cached in ``cache``;
``voronoi``: :func:`pfcmc.bench.mesh.voronoi_packing` with ``stones`` cells in
``voronoi_window`` (xmin, ymin, xmax, ymax; default the 100 x 150 mm window)),
``windows`` (list of ``null`` = the full sawn window or ``[w, h]`` sub-windows
at its lower-left corner, deposit only), ``cases`` (dicts of
:class:`pfcmc.meshing.mesher.MeshParams` fields plus an optional ``label``). The machine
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
from scipy.spatial import cKDTree

from ..errors import ConfigError

log = logging.getLogger(__name__)

STAGES = ("build", "areas", "connect", "split")


def _load_module(path: str):
    p = Path(path)
    if not p.is_file():
        raise ConfigError("reference", path, "the path of a Python module (e.g. tests/reference/mesh_geometry_v0.py)")
    spec = importlib.util.spec_from_file_location(f"_meshgeom_reference_{p.stem}", p)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def pipeline(mod, packing, params) -> tuple[dict, dict]:
    """Outputs and CPU seconds per stage of the geometry part of the mesh stage, with ``mod``'s functions."""
    cpu, out = {}, {}
    c = time.process_time()
    g = mod.build_geometry(packing, params.film, params.closing_eff, params.film_margin, params.cleaning.snap,
                           params.cleaning.min_face_area, params.edge_snap_eff, params.sizes.bridge_gap)
    cpu["build"], c = time.process_time() - c, time.process_time()
    out["graph"], out["areas"] = g, g.face_areas()
    cpu["areas"], c = time.process_time() - c, time.process_time()
    out["refs"] = mod.face_segments(g)
    out["keep"] = mod.connected_faces(g, out["refs"], tol=1e-9 * max(g.size))
    out["sub"] = sub = mod.subgraph(g, out["keep"])
    cpu["connect"], c = time.process_time() - c, time.process_time()
    out["split"] = mod.split_segments(sub, params.sizes.h_mortar)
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


# --------------------------------------------------------------------------- tolerance comparison

def _seg_keys(g) -> list:
    """Each segment as its two end points' coordinates, the lexicographically smaller end first."""
    e = g.points[g.segments]  # (m, 2, 2)
    swap = (e[:, 0, 0] > e[:, 1, 0]) | ((e[:, 0, 0] == e[:, 1, 0]) & (e[:, 0, 1] > e[:, 1, 1]))
    e = np.where(swap[:, None, None], e[:, ::-1], e)
    return [tuple(r) for r in e.reshape(-1, 4).tolist()]


def _label_regions(g) -> dict:
    """Union of the faces of each label: particle id for stones, -1 for mortar."""
    polys = np.asarray(g.face_polygons(), dtype=object).reshape(-1)
    lab = np.where(g.phase == 1, -1, g.particle)
    return {int(k): shapely.union_all(polys[lab == k]) for k in np.unique(lab)}


def _canonical_loops(g) -> list:
    """Faces as (phase, particle, exterior, sorted holes), each ring a coordinate tuple rotated to start at
    its lexicographically smallest vertex: equal for two faces that differ only by where their loops start."""
    out = []
    for f, rings in enumerate(g.loops):
        key = []
        for r in rings:
            c = [tuple(x) for x in g.points[r].tolist()]
            k = min(range(len(c)), key=c.__getitem__)
            key.append(tuple(c[k:] + c[:k]))
        out.append((int(g.phase[f]), int(g.particle[f]), key[0], tuple(sorted(key[1:]))))
    return out


def _linework_distance(a, b, only, step: float) -> float:
    """Largest distance from the segments of ``a`` listed in ``only`` (sampled every ``step`` mm, ends
    included) to the segments of ``b``: the directed Hausdorff distance of that linework, to ``step`` / 2."""
    if len(only) == 0:
        return 0.0
    if len(b.segments) == 0:
        return float("inf")
    e = a.points[a.segments[only]]
    n = np.maximum(1, np.ceil(np.linalg.norm(e[:, 1] - e[:, 0], axis=1) / step)).astype(np.int64)
    s_of = np.repeat(np.arange(len(e)), n + 1)
    f = (np.arange(int((n + 1).sum())) - np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)) / np.repeat(n, n + 1)
    pts = e[s_of, 0] + (e[s_of, 1] - e[s_of, 0]) * f[:, None]
    tree = shapely.STRtree(shapely.linestrings(b.points[b.segments]))
    _, d = tree.query_nearest(shapely.points(pts), return_distance=True, all_matches=False)
    return float(d.max())


def graph_diff(ref, new) -> dict:
    """How far planar graph ``new`` is from ``ref`` (both of one packing and parameters).

    Keys: ``stones_same`` (cleaned stones and ids equal bit for bit), ``labels_same`` (same set of face
    labels: stone ids and mortar), ``points_only_ref`` / ``points_only_new`` (points, by exact coordinates,
    in one graph only), ``max_vertex_disp_mm`` (largest distance of such a point to the nearest point of the
    other graph), ``hausdorff_mm`` (largest distance of a segment of one graph that the other lacks to the
    other's linework, both ways, sampled every snap / 4), ``unshared_length_mm`` (total length of those
    segments, both graphs), ``mortar_area_mm2`` (ref), ``mortar_symdiff_mm2``
    and ``stone_symdiff_mm2`` (symmetric-difference area of the mortar, and summed over the stones, each
    label's faces united), ``gap_mismatch`` (segments present in both graphs whose gap or on_stone differ),
    ``faces_same`` (faces equal up to where their loops start), ``same_order`` (and in the same order),
    ``points_equal`` (points arrays equal bit for bit).
    """
    pa, pb = {tuple(x) for x in ref.points.tolist()}, {tuple(x) for x in new.points.tolist()}
    only_a = np.array(sorted(pa - pb), float).reshape(-1, 2)
    only_b = np.array(sorted(pb - pa), float).reshape(-1, 2)
    disp = 0.0
    if len(only_b) and len(ref.points):
        disp = max(disp, float(cKDTree(ref.points).query(only_b)[0].max()))
    if len(only_a) and len(new.points):
        disp = max(disp, float(cKDTree(new.points).query(only_a)[0].max()))
    ka, kb = _seg_keys(ref), _seg_keys(new)
    ia, ib = {k: i for i, k in enumerate(ka)}, {k: i for i, k in enumerate(kb)}
    shared = [(i, ib[k]) for k, i in ia.items() if k in ib]
    sa = np.array([i for i, _ in shared], np.int64)
    sb = np.array([j for _, j in shared], np.int64)
    mism = int(np.sum((ref.gap[sa] != new.gap[sb]) | (ref.on_stone[sa] != new.on_stone[sb]))) if len(sa) else 0
    step = 0.25 * float(ref.info.get("snap_mm", 0.004))
    only_sa, only_sb = np.setdiff1d(np.arange(len(ka)), sa), np.setdiff1d(np.arange(len(kb)), sb)
    haus = max(_linework_distance(ref, new, only_sa, step), _linework_distance(new, ref, only_sb, step))

    def length(g, idx):
        return float(np.linalg.norm(g.points[g.segments[idx, 1]] - g.points[g.segments[idx, 0]], axis=1).sum())
    ra, rb = _label_regions(ref), _label_regions(new)
    empty = shapely.Polygon()
    sym = {k: float(shapely.area(shapely.symmetric_difference(ra.get(k, empty), rb.get(k, empty))))
           for k in set(ra) | set(rb)}
    ca, cb = _canonical_loops(ref), _canonical_loops(new)
    same_st = (ref.stones is None) == (new.stones is None) and (
        ref.stones is None or (shapely.to_wkb(ref.stones).tolist() == shapely.to_wkb(new.stones).tolist()
                               and _same(ref.stone_ids, new.stone_ids)))
    return {"stones_same": bool(same_st), "labels_same": set(ra) == set(rb),
            "points_only_ref": len(only_a), "points_only_new": len(only_b), "max_vertex_disp_mm": disp,
            "hausdorff_mm": haus, "unshared_length_mm": length(ref, only_sa) + length(new, only_sb),
            "mortar_area_mm2": float(shapely.area(ra.get(-1, empty))),
            "mortar_symdiff_mm2": sym.get(-1, 0.0), "stone_symdiff_mm2": float(sum(v for k, v in sym.items() if k >= 0)),
            "gap_mismatch": mism, "faces_same": sorted(ca) == sorted(cb), "same_order": ca == cb,
            "points_equal": _same(ref.points, new.points)}


def diff(o_ref: dict, o_new: dict) -> dict:
    """:func:`graph_diff` of the geometry (keys as there), the worst of it over the kept faces
    (``sub_*``) and the split graph (``split_*``): how far :func:`pipeline`'s outputs are apart."""
    d = graph_diff(o_ref["graph"], o_new["graph"])
    for pre in ("sub", "split"):
        e = graph_diff(o_ref[pre], o_new[pre])
        d.update({f"{pre}_{k}": e[k] for k in e})
    return d


#: Tolerances of :func:`tolerance_failures` (reasons in its docstring): linework within
#: HAUSDORFF_SNAPS * snap, mortar area within MORTAR_REL of the reference's
HAUSDORFF_SNAPS = 3.0 * np.sqrt(2.0)
MORTAR_REL = 2e-3


def tolerance_failures(d: dict, snap: float) -> list:
    """The bounds a :func:`graph_diff` result ``d`` breaks (empty: the same geometry up to snap rounding).

    Meant for two implementations of the same geometry whose GEOS calls differ only in order (float
    noise ~1e-15 mm before rounding):

    - ``hausdorff_mm <= 3 sqrt(2) snap`` (0.017 mm at snap 0.004): the geometry is snap-rounded three
      times (set_precision of the coating, its union with the stones on the grid, the noding union of
      all boundaries), and hot-pixel snap rounding keeps every output point within half a pixel
      diagonal, sqrt(2) / 2 snap, of its input; two graphs from inputs equal up to float noise are then
      at most 2 x 3 x sqrt(2) / 2 snap apart. Measured: at most 2.24 snap (film_margin 0.2, where the
      margin arcs cut films at grazing angles), 1.0 snap without film_margin. A meniscus of radius
      ``closing`` (0.03 mm) missing or added in a cusp of opening theta moves the boundary by
      closing (1 / sin(theta / 2) - 1), above the bound for any cusp sharper than 79 degrees
      (near-touching films meet at a few degrees).
    - ``mortar_symdiff + stone_symdiff <= (bound above) * unshared_length``: what differs must be
      strips that thin between segments that only one graph has. A face labelled otherwise, or
      dropped as air or debris or by connectivity, lies on shared linework with a positive area.
    - ``stone_symdiff <= 2 snap^2 * (points_only_ref + points_only_new)``: the stones are the same
      (checked below); a stone face can only differ where the final snap rounding bends a stone edge
      to a hot pixel that moved, i.e. by at most a pixel's diagonal squared per point that is not in
      both graphs. Catches stone faces shaped by something that differs (e.g. a stones' union that
      fills sub-grid slivers differently: 0.35 mm^2 on a 400-cell Voronoi window with film_margin).
    - ``mortar_symdiff <= 2e-3 mortar area``: |E*| moves at most about one to one with the mortar area
      (the mortar carries the load in series with the stones), so geometry noise may take at most a
      tenth of the 2 % budget (measured: at most 1.03e-3 on a 20 x 30 mm skeleton with film_margin 0.5,
      2.1e-4 without film_margin; 7e-7 on deposited full windows).
    - the same cleaned stones and face labels (cleaning comes before anything that may reorder), and
      equal gap and on_stone on every segment both graphs have (functions of the segment and the stones).
    """
    out = []
    if not d["stones_same"]:
        out.append("cleaned stones differ")
    if not d["labels_same"]:
        out.append("face labels differ")
    if d["gap_mismatch"]:
        out.append(f"gap/on_stone differ on {d['gap_mismatch']} shared segments")
    h = HAUSDORFF_SNAPS * snap
    if not d["hausdorff_mm"] <= h:
        out.append(f"linework {d['hausdorff_mm']:.3g} mm apart (> {h:.3g})")
    area = d["mortar_symdiff_mm2"] + d["stone_symdiff_mm2"]
    if not area <= h * d["unshared_length_mm"]:
        out.append(f"regions differ by {area:.3g} mm^2, more than strips {h:.3g} mm wide along the "
                   f"{d['unshared_length_mm']:.3g} mm of unshared segments")
    moved = d["points_only_ref"] + d["points_only_new"]
    if not d["stone_symdiff_mm2"] <= 2.0 * snap**2 * moved:
        out.append(f"stone faces differ by {d['stone_symdiff_mm2']:.3g} mm^2, more than {moved} moved points explain")
    if not d["mortar_symdiff_mm2"] <= MORTAR_REL * d["mortar_area_mm2"]:
        out.append(f"mortar differs by {d['mortar_symdiff_mm2']:.3g} of {d['mortar_area_mm2']:.3g} mm^2")
    return out


def within_tolerance(d: dict, snap: float) -> bool:
    """:func:`tolerance_failures` of the geometry, the kept faces and the split graph (:func:`diff`) all empty."""
    parts = [{k[len(pre):]: v for k, v in d.items() if k.startswith(pre)} for pre in ("sub_", "split_")]
    parts.append({k: v for k, v in d.items() if not k.startswith(("sub_", "split_"))})
    return not any(tolerance_failures(x, snap) for x in parts)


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
    from ..meshing import graph as meshgeom  # noqa: PLC0415
    from ..meshing.mesher import MeshParams  # noqa: PLC0415

    ref = _load_module(config["reference"]) if config.get("reference") else None
    rows = []
    for case in config.get("cases") or [{}]:
        params = MeshParams().replaced_flat(**{k: v for k, v in case.items() if k != "label"})
        for source, seed, window, p in _samples(config):
            load = os.getloadavg()[0]
            out, cpu = pipeline(meshgeom, p, params)
            row = {"label": case.get("label", ""), "source": source, "seed": seed, "window": window,
                   "stones": p.n, "points": len(out["graph"].points), "segments": len(out["graph"].segments),
                   "faces": out["graph"].n_faces, "split_segments": len(out["split"].segments),
                   **{f"cpu_{k}_s": cpu[k] for k in STAGES}, "cpu_s": sum(cpu.values())}
            if ref is not None:
                out0, cpu0 = pipeline(ref, p, params)
                d = diff(out0, out)
                row.update({**{f"ref_cpu_{k}_s": cpu0[k] for k in STAGES}, "ref_cpu_s": sum(cpu0.values()),
                            "speedup": sum(cpu0.values()) / max(sum(cpu.values()), 1e-12),
                            "identical": identical(out0, out), "within_tolerance": within_tolerance(d, params.cleaning.snap),
                            "points_only_ref": d["points_only_ref"], "points_only_new": d["points_only_new"],
                            "max_vertex_disp_mm": d["max_vertex_disp_mm"],
                            "hausdorff_mm": max(d["hausdorff_mm"], d["sub_hausdorff_mm"], d["split_hausdorff_mm"]),
                            "mortar_symdiff_rel": d["mortar_symdiff_mm2"] / max(d["mortar_area_mm2"], 1e-300),
                            "stone_symdiff_mm2": d["stone_symdiff_mm2"],
                            "gap_mismatch": d["gap_mismatch"] + d["sub_gap_mismatch"] + d["split_gap_mismatch"],
                            "faces_same": d["faces_same"]})
            row["load_1min"] = load
            rows.append(row)
            log.info("%s %s seed %d %s: %.2f s CPU", case.get("label", ""), source, seed, window, row["cpu_s"])
    return pd.DataFrame(rows)
