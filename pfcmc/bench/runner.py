"""Benchmark: samples per hour of a study (default ``studies/monte_carlo.yaml``).

Config keys (``studies/bench_runner.yaml``):

* ``study``: study file to time (its parameter sets, mixture, window, outputs)
* ``preset``: fidelity preset to run it at (overrides ``fem.preset``)
* ``replicates``: replicates per set actually run (the study's hundreds would
  take hours; the rate per sample does not depend on how many are queued)
* ``jobs``: list of worker counts to time (each case in a fresh folder, so no
  stage cache is reused)
* ``cases``: optional list of ``{name, set: {dotted.path: value}}``: the study
  run once per case with those base values changed (e.g. the deposition
  route), side by side in one process; default one case, the study as it is
* ``rounds``: how many times the list of cases is run, in order (A B A B:
  the first case of the first round also pays the process's warm-up)

Columns: ``jobs``, ``samples``, ``done``, ``failed``, ``wall_s`` (whole run:
worker start, all samples, store), ``samples_per_hour`` (samples / wall),
``done_per_hour`` (finished samples only: failed ones stop early, so
``samples_per_hour`` alone would flatter a failing pipeline), and the mean per-sample wall time of each stage (``<stage>_s``, over the
samples that ran it, failed ones included).
"""
from __future__ import annotations

import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..errors import ConfigError

log = logging.getLogger(__name__)


def run(config: dict) -> pd.DataFrame:
    from ..study.runner import run as run_study
    from ..study.schema import parse_study

    path = Path(config.get("study", "studies/monte_carlo.yaml"))
    if not path.exists():
        raise ConfigError("study", str(path), "an existing study file")
    data = yaml.safe_load(path.read_text())
    preset = config.get("preset", "standard")
    reps = int(config.get("replicates", 2))
    if reps < 1:
        raise ConfigError("replicates", reps, "an integer >= 1")
    data.setdefault("fem", {})["preset"] = preset
    data["replicates"] = reps
    rows = []
    for rnd in range(int(config.get("rounds", 1))):
        for case in config.get("cases", [{"name": "study", "set": {}}]):
            d = yaml.safe_load(yaml.safe_dump(data))
            for dotted, value in dict(case.get("set", {})).items():
                section, _, key = dotted.partition(".")
                d.setdefault(section, {})[key] = value
            for row in _time(parse_study(d), path, preset, config, str(case.get("name", ""))):
                rows.append({"round": rnd + 1, **row})
    return pd.DataFrame(rows)


def _time(study, path, preset, config, case: str) -> list[dict]:
    """One row per worker count of ``config['jobs']``: ``study`` run in a fresh folder."""
    from ..study.runner import run as run_study

    rows = []
    for jobs in config.get("jobs", [2]):
        with tempfile.TemporaryDirectory(prefix="pfcmc-bench-") as tmp:
            t0 = time.perf_counter()
            ds = run_study(study, Path(tmp) / study.name, jobs=int(jobs))
            wall = time.perf_counter() - t0
        st = ds["status"].values
        done = st == "done"
        row = {
            "study": path.as_posix(),
            "case": case,
            "preset": preset,
            "jobs": int(jobs),
            "samples": int(st.size),
            "done": int(done.sum()),
            "failed": int((st == "failed").sum()),
            "wall_s": round(wall, 1),
            "samples_per_hour": round(3600.0 * st.size / wall, 1),
            "done_per_hour": round(3600.0 * done.sum() / wall, 1),
        }
        for s in ("generate", "deposit", "measure", "mesh", "solve"):
            v = ds[f"time_{s}"].values  # every sample that ran the stage (a failed mesh still took its time)
            row[f"{s}_s"] = round(float(np.nanmean(v)), 2) if np.isfinite(v).any() else float("nan")
        reasons = sorted(set(ds["reason"].values[st == "failed"].tolist()))
        row["failure_reasons"] = "; ".join(reasons)[:200]
        row["load_avg_1min"] = round(os.getloadavg()[0], 1)  # shared machine: other work slows the run
        for m in ("AV", "CN", "ACL"):
            if m in ds.data_vars:
                row[f"{m}_mean"] = round(float(np.nanmean(ds[m].values[done])), 3) if done.any() else float("nan")
        if "E_abs" in ds.data_vars and done.any():
            f = float(ds["frequency"].values[len(ds["frequency"]) // 2])
            row[f"E_{f:g}Hz_mean_MPa"] = round(float(np.nanmean(ds["E_abs"].sel(frequency=f).values[done])), 1)
        log.info("bench runner: %s", row)
        rows.append(row)
    return rows
