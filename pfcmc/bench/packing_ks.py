"""Whether an engine setting changes the piles: packing statistics of two or more deposition settings
over many seeds, compared by two-sample Kolmogorov-Smirnov tests, with what each costs.

For each case and seed the deposition stage makes a full pile the way a study does
(:func:`pfcmc.deposition.engine.make_packing`: the generator's set sized for the window, the stage's
retry rule), and the window is measured (:func:`pfcmc.microstructure.metrics.measure` with the coating
film, :meth:`MetricsParams.for_packing`). Rows: one per case and seed (AV %, CN, ACL mm, the deposit's
CPU seconds in its worker, simulated time, steps, settled, the largest core overlap in mm), then one
summary row per case: the mean and standard deviation of each, the worst pile's core overlap, the CPU
ratio to the first case, and for AV, CN and ACL the KS statistic
and p-value of the case's sample against the first case's (``scipy.stats.ks_2samp``, two-sided, exact
for these sizes). A p-value well above 0.05 for all three says the setting's piles cannot be told
apart from the reference's with that many seeds; it does not prove them equal.

Config (``studies/bench_packing_ks.yaml``): ``seeds`` (how many: seeds 0 .. n-1), ``jobs`` (worker
processes), ``deposit`` (DepositParams fields shared by every case, groups as mappings) and ``cases``
(``name``, ``deposit``, the fields a case changes, and optionally ``engine`` and ``engine_options`` as in
:mod:`pfcmc.bench.deposit`: ``pymunk``, the stage, by default, or a second engine's scene).
"""
from __future__ import annotations

import logging
import time
from dataclasses import asdict

import pandas as pd

from ..errors import ConfigError, check_keys

log = logging.getLogger(__name__)

METRICS = ("AV", "CN", "ACL")


def _pile(dep_dict: dict, seed: int, engine: str = "pymunk", options: dict | None = None) -> dict:
    """One pile of ``dep_dict`` (DepositParams as plain data) and seed in ``engine`` (with its keyword
    ``options``): its metrics and cost."""
    from functools import partial

    from ..aggregates.generator import GeneratorParams
    from ..deposition.engine import DepositParams, make_packing
    from ..microstructure.metrics import MetricsParams, measure
    from .deposit import engine_function

    dep = DepositParams.from_dict(dep_dict)
    fn = partial(engine_function(engine, options or {}), **(options or {}))
    c0 = time.process_time()
    pk = make_packing(GeneratorParams(box=(dep.box.width, 300.0)), dep, seed, deposit_fn=fn)
    cpu = time.process_time() - c0
    sc = {k: float(v[0]) for k, v in measure(pk, MetricsParams.for_packing(pk)).scalars().items()}
    d = pk.diagnostics
    return {"seed": seed, **{m: sc[m] for m in METRICS}, "deposit_cpu_s": round(cpu, 2),
            "simulated_s": round(float(d.simulated_time), 3), "steps": int(d.steps), "settled": bool(d.settled),
            "max_overlap_mm": round(float(d.max_overlap), 5), "n_stones": len(pk.polygons)}


def run(config: dict) -> pd.DataFrame:
    from joblib import Parallel, delayed
    from scipy.stats import ks_2samp

    from ..deposition.engine import DepositParams
    from .deposit import engine_function

    n = int(config.get("seeds", 20))
    if n < 2:
        raise ConfigError("seeds", config.get("seeds"), "an integer >= 2 (piles per case)")
    cases = config.get("cases") or []
    if len(cases) < 2:
        raise ConfigError("cases", cases, "at least two cases (the first is the reference)")
    base = DepositParams.from_dict(config.get("deposit", {}))
    specs = []
    for case in cases:
        check_keys(case, ("name", "deposit", "engine", "engine_options"), "cases")
        engine, options = str(case.get("engine", "pymunk")), dict(case.get("engine_options", {}))
        engine_function(engine, options)  # refuses an unknown engine or option before any pile is made
        specs.append((str(case.get("name", "")), base.replaced(**case.get("deposit", {})), engine, options))
    jobs = [(i, asdict(dep), seed, engine, options) for i, (_, dep, engine, options) in enumerate(specs)
            for seed in range(n)]
    out = Parallel(n_jobs=int(config.get("jobs", 2)))(delayed(_pile)(d, s, e, o) for _, d, s, e, o in jobs)
    piles = [pd.DataFrame([r for (i, *_), r in zip(jobs, out) if i == c]) for c in range(len(specs))]
    ref = piles[0]
    summary = []
    for (name, *_), g in zip(specs, piles):
        row = {"case": name, "seed": f"{n} piles"}
        for m in (*METRICS, "deposit_cpu_s", "simulated_s"):
            row[m] = f"{g[m].mean():.4g} +- {g[m].std(ddof=1):.2g}"
        row["settled"] = int(g["settled"].sum())
        row["max_overlap_mm"] = round(float(g["max_overlap_mm"].max()), 5)  # the worst pile's core overlap
        row["cpu_ratio"] = round(float(g["deposit_cpu_s"].mean() / ref["deposit_cpu_s"].mean()), 3)
        for m in METRICS:
            r = ks_2samp(g[m].to_numpy(), ref[m].to_numpy())
            row[f"KS_{m}"] = round(float(r.statistic), 3)
            row[f"p_{m}"] = round(float(r.pvalue), 3)
        summary.append(row)
        log.info("packing_ks: %s", row)
    df = pd.concat([g.assign(case=name) for (name, *_), g in zip(specs, piles)], ignore_index=True)
    df = df[["case", *(c for c in df.columns if c != "case")]]
    return pd.concat([df.astype({"seed": object}), pd.DataFrame(summary)], ignore_index=True)
