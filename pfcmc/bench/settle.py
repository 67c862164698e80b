"""What settling costs: the pile's metrics against the simulated deposition time.

For each friction and seed, a full-window set is deposited to fixed simulated
times (the settling rule switched off: ``settling.speed`` 1e-12 mm/s, so every
run goes to its cap) and once with the stage's own rule; each pile's AV, CN,
ACL and FA are measured (:func:`pfcmc.microstructure.metrics.measure`, the coating film).
``dAV``, ``dCN``, ``dACL`` are the differences to the longest fixed time of
the same seed: how far a pile stopped earlier is from one left to run. The
rule's row says when it stopped, whether the pile met it, and what that
cost in wall seconds.

Config (``studies/bench_settle.yaml``): ``seeds``, ``frictions``, ``times``
(s, ascending), ``deposit`` (DepositParams fields shared by every run).
"""
from __future__ import annotations

import logging
import time

import pandas as pd

log = logging.getLogger(__name__)


def _set_for(dep, seed: int):
    """One set for every run of a seed: 10 % more stone than the deposition stage's first set
    (:func:`pfcmc.deposition.engine.first_set_area`), so that no run comes out short and draws another."""
    from ..aggregates.generator import GeneratorParams, generate
    from ..deposition.engine import first_set_area, sized_set

    return generate(sized_set(GeneratorParams(box=(dep.box.width, 300.0)), 1.1 * first_set_area(dep)), seed)


def run(config: dict) -> pd.DataFrame:
    from ..deposition.engine import DepositParams, deposit
    from ..microstructure.metrics import MetricsParams, measure

    seeds = [int(s) for s in config.get("seeds", [0])]
    frictions = [float(f) for f in config.get("frictions", [0.0, 0.35])]
    times = sorted(float(t) for t in config.get("times", [0.5, 1.0, 2.0, 4.0]))
    base = DepositParams.from_dict(config.get("deposit", {}))
    rows = []
    for phi in frictions:
        for seed in seeds:
            cases = [(f"fixed {T:g} s", {"settling": {"max_time": T, "speed": 1e-12}}) for T in times]
            cases.append(("settling rule", {"settling": {"max_time": times[-1]}}))
            res = []
            for name, kw in cases:
                dep = base.replaced(friction=phi, **kw)
                aggs = _set_for(dep, seed)
                t0 = time.perf_counter()
                pk = deposit(aggs, dep)
                wall = time.perf_counter() - t0
                d = pk.diagnostics
                sc = {k: v[0] for k, v in measure(pk, MetricsParams()).scalars().items()}
                res.append(dict(friction=phi, seed=seed, case=name, simulated_s=round(d.simulated_time, 3),
                                settled=bool(d.settled), wall_s=round(wall, 1),
                                residual_drift_mm_s=round(d.residual_speed, 4), max_overlap_mm=round(d.max_overlap, 4),
                                AV_pct=sc["AV"], CN=sc["CN"], ACL_mm=sc["ACL"], FA_pct=sc["FA"]))
                log.info("settle: %s", res[-1])
            ref = next(r for r in res if r["case"] == f"fixed {times[-1]:g} s")
            for r in res:
                r["dAV_pct"] = round(r["AV_pct"] - ref["AV_pct"], 3)
                r["dCN"] = round(r["CN"] - ref["CN"], 4)
                r["dACL_mm"] = round(r["ACL_mm"] - ref["ACL_mm"], 4)
                for k in ("AV_pct", "CN", "ACL_mm", "FA_pct"):
                    r[k] = round(r[k], 4)
            rows += res
    return pd.DataFrame(rows)
