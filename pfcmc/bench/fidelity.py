"""What accuracy costs in time: |E*| error against a reference at rising fidelity.

The same microstructures (deposited packings, optionally a sub-window) are
meshed at a sequence of element-size levels, each halving the previous one
(h_bridge, h_mortar, h_stone), solved with P1, P2 and P3, and compared with the
reference: the ``reference_order`` (default: the highest order run) on the
finest level, and its Richardson extrapolation from the three finest levels
of that order,

    p   = log2((E_0 - E_1) / (E_1 - E_2)),   E_R = E_2 + (E_2 - E_1) / (2^p - 1),

reported only when the three differences have one sign (monotone
convergence) and 0.3 <= p <= 6 (otherwise NaN: no asymptotic regime).
The film margin (mortar kept only near bridges and loaded edges) is run at
the chosen levels to measure what it changes; ``margin_dE_pct`` is its |E*|
change against the same level and order without margin (max magnitude over
the frequencies, signed) and ``n_dropped`` the stones the connectivity
filter removed.

Config keys (studies/bench_fidelity.yaml): seeds, friction, drop_height,
window, cache (as in :mod:`pfcmc.bench.fem`); frequencies; levels (list of
{name, h_bridge, h_mortar, h_stone}, coarse to fine); orders; reference_order
(the order whose finest level is the reference); margins (list
of film_margin values, mm, run at each level named in ``margin_levels``,
default the finest; ``margin_level``: one name); mesh (extra MeshParams
keywords for every level, e.g. ``min_angle``); extra (more {name, h_bridge,
h_mortar, h_stone, orders, and any other MeshParams field: grading,
bridge_grading, h_free, neck, film_margin, algorithm, smoothing} cases off
the halving sequence: which size matters); presets (also run the named presets, which then get their
measured error in the table).

Columns: err_ref_pct = 100 (|E*| - |E*|_ref) / |E*|_ref, maximum magnitude
over the frequencies with its sign; err_rich_pct the same against the
Richardson value; solve_3f_s the solve of all frequencies (wall); mesh_s
the mesh stage's wall and mesh_cpu_s its CPU seconds (the machine is shared:
CPU is the comparable figure); peak_MiB the solving process's peak resident
memory; min_angle_deg the mesh's smallest angle (degrees; the benchmark meshes with the quality
gate off, so a case under it is measured rather than refused). Meshes are cached under ``cache`` by
tag and parameters: clear the
``mesh_*.pkl`` files there after a change of the mesh code.
"""
from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from ..errors import ConfigError
from ..fem.modulus import FemParams
from .fem import isolated_solve, mesh_for, packing_for

log = logging.getLogger(__name__)


def richardson(e0: float, e1: float, e2: float) -> tuple[float, float]:
    """(extrapolated value, observed order) from three levels with ratio 2; NaNs if not asymptotic."""
    d1, d2 = e0 - e1, e1 - e2
    if d1 == 0 or d2 == 0 or np.sign(d1) != np.sign(d2):
        return np.nan, np.nan
    p = np.log2(d1 / d2)
    if not (0.3 <= p <= 6):
        return np.nan, p
    return e2 + (e2 - e1) / (2**p - 1), p


def _signed_max(x: np.ndarray) -> float:
    x = np.asarray(x, float)
    if not np.any(np.isfinite(x)):
        return np.nan
    return float(x[np.nanargmax(np.abs(x))])


def run(config: dict) -> pd.DataFrame:
    from ..meshing.mesher import MeshParams
    from ..fem.presets import preset

    seeds = [int(s) for s in config.get("seeds", [0])]
    freqs = [float(f) for f in config.get("frequencies", [4.0, 10.0, 16.0])]
    levels = list(config["levels"])
    orders = [int(o) for o in config.get("orders", [1, 2])]
    margins = list(config.get("margins", []))
    margin_levels = set(config.get("margin_levels", [config.get("margin_level", levels[-1]["name"])]))
    rows = []
    for seed in seeds:
        pk = packing_for(seed, config)
        cases = []
        for lv in levels:
            mpar = MeshParams().replaced_flat(h_bridge=lv["h_bridge"], h_mortar=lv["h_mortar"], h_stone=lv["h_stone"],
                                              **dict(config.get("mesh", {})))
            for o in orders:
                cases.append((lv["name"], None, mpar, FemParams(order=o), lv["name"]))
            if lv["name"] in margin_levels:
                for fm in margins:
                    mm = mpar.replaced(film_margin=float(fm))
                    for o in orders:
                        cases.append((lv["name"], fm, mm, FemParams(order=o), f"{lv['name']}_m{fm:g}"))
        for lv in config.get("extra", []):
            kw = {**dict(config.get("mesh", {})), **{k: v for k, v in lv.items() if k not in ("name", "orders")}}
            mpar = MeshParams().replaced_flat(**kw)
            for o in lv.get("orders", [2]):
                cases.append((lv["name"], mpar.film_margin, mpar, FemParams(order=int(o)), lv["name"]))
        for name in config.get("presets", []):
            mpar, fp = preset(name)
            mpar = mpar.replaced_flat(**dict(config.get("mesh", {})))
            cases.append((f"preset:{name}", mpar.film_margin, mpar, fp, f"preset_{name}"))
        res = []
        for label, fm, mpar, fp, tag in cases:
            m, mesh_s = mesh_for(pk, mpar, config, tag)
            r = isolated_solve(m, fp, freqs)
            res.append(dict(
                seed=seed, level=label, h_bridge=mpar.sizes.h_bridge, h_mortar=mpar.sizes.h_mortar, h_stone=mpar.sizes.h_stone,
                grading=mpar.sizes.grading, bridge_grading=mpar.sizes.bridge_grading_eff, h_free=mpar.sizes.h_free_eff,
                neck=mpar.sizes.neck if mpar.sizes.neck is not None else np.nan, algorithm=mpar.mesher.algorithm,
                smoothing=mpar.mesher.smoothing, film_margin=fm if fm is not None else np.nan, order=fp.order,
                n_elements=m.n_elements, min_angle_deg=round(float(m.info.get("min_angle_deg", np.nan)), 3),
                ndof=r["ndof"], mesh_s=round(mesh_s, 2),
                mesh_cpu_s=round(m.info.get("cpu_mesh_s", np.nan), 2), solve_3f_s=round(r["wall_s"], 2),
                peak_MiB=round(r["peak_MiB"]), n_dropped=len(m.dropped_particles), E=np.array(r["E_abs"]),
            ))
            log.info("fidelity seed %d %s P%d: %s", seed, label, fp.order, res[-1]["E"])
        seq = {lv["name"] for lv in levels}
        ref_order = int(config.get("reference_order", max(orders)))
        if ref_order not in orders:
            raise ConfigError("reference_order", ref_order, f"one of the orders run: {orders}")
        pr = [r for r in res if r["order"] == ref_order and np.isnan(r["film_margin"]) and r["level"] in seq]
        ref = pr[-1]["E"]
        if len(pr) >= 3:
            rich = np.array([richardson(*(pr[k]["E"][i] for k in (-3, -2, -1))) for i in range(len(freqs))])
            e_r, p_obs = rich[:, 0], rich[:, 1]
        else:
            e_r, p_obs = np.full(len(freqs), np.nan), np.full(len(freqs), np.nan)
        base = {(r["level"], r["order"]): r["E"] for r in res if np.isnan(r["film_margin"])}
        for r in res:
            b0 = base.get((r["level"], r["order"])) if not np.isnan(r["film_margin"]) else None
            r["margin_dE_pct"] = round(_signed_max(100 * (r["E"] - b0) / b0), 3) if b0 is not None else np.nan
        for r in res:
            E = r.pop("E")
            r.update({f"E_{f:g}Hz_MPa": round(e, 2) for f, e in zip(freqs, E)})
            r["err_ref_pct"] = round(_signed_max(100 * (E - ref) / ref), 3)
            r["err_rich_pct"] = round(_signed_max(100 * (E - e_r) / e_r), 3)
            r["richardson_order"] = round(float(np.nanmean(p_obs)), 2) if np.any(np.isfinite(p_obs)) else np.nan
            rows.append(r)
    return pd.DataFrame(rows)
