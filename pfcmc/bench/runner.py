"""Benchmark: samples per hour of a study (default ``studies/monte_carlo.yaml``).

Config keys (``studies/bench_runner.yaml``):

* ``study``: study file to time (its parameter sets, mixture, window, outputs)
* ``preset``: fidelity preset to run it at (overrides ``fem.preset``)
* ``replicates``: replicates per set actually run (the study's hundreds would
  take hours; each run also pays a fixed few seconds for the process, the workers' start and the
  store, which a short run spreads over fewer samples: samples_per_hour slightly understates the rate
  of a study of hundreds)
* ``jobs``: list of worker counts to time (each case in a fresh folder, so no
  stage cache is reused)
* ``cases``: optional list of ``{name, set: {dotted.path: value}, code: rev}``:
  the study run once per case with those base values changed (e.g. the
  deposition route) and, with ``code``, by the pfcmc of that git revision (a
  worktree built in a temporary folder: a version side by side with this
  one, on the same machine in the same run); default one case, the study as
  it is. Every case runs as ``pfcmc run`` in a fresh process and folder, so
  nothing comes from a stage cache; ``code`` in the table is the commit the
  run's dataset records
* ``rounds``: how many times the list of cases is run, in order (A B A B:
  the first case of the first round also pays the process's warm-up)

Columns: ``jobs``, ``samples``, ``done``, ``failed``, ``wall_s`` (whole run:
worker start, all samples, store), ``samples_per_hour`` (samples / wall),
``done_per_hour`` (finished samples only: failed ones stop early, so
``samples_per_hour`` alone would flatter a failing pipeline), ``peak_MiB`` (the largest peak resident set
of one process of the run, the main process or a worker, MiB), the mean per-sample wall time of each stage
(``<stage>_s``, over the samples that ran it, failed ones included) and ``ratio_to_first_case``
(``samples_per_hour`` over that of the round's first case at the same worker count).
"""
from __future__ import annotations

import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..errors import ConfigError, check_keys

log = logging.getLogger(__name__)


def run(config: dict) -> pd.DataFrame:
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
    cases = config.get("cases", [{"name": "study", "set": {}}])
    for case in cases:
        check_keys(case, ("name", "set", "code"), "cases")
    rows = []
    with tempfile.TemporaryDirectory(prefix="pfcmc-bench-code-") as code_tmp:
        checkouts: dict[str, Path] = {}
        try:
            for rnd in range(int(config.get("rounds", 1))):
                for case in cases:
                    d = yaml.safe_load(yaml.safe_dump(data))
                    for dotted, value in dict(case.get("set", {})).items():
                        section, _, key = dotted.partition(".")
                        d.setdefault(section, {})[key] = value
                    parse_study(d)  # a bad value is refused here, by name, before any run
                    code = _checkout(case["code"], Path(code_tmp), checkouts) if case.get("code") else None
                    for row in _time(d, path, preset, config, str(case.get("name", "")), code):
                        rows.append({"round": rnd + 1, **row})
                        first = next(r for r in rows if r["round"] == rnd + 1 and r["jobs"] == row["jobs"])
                        rows[-1]["ratio_to_first_case"] = round(row["samples_per_hour"] / first["samples_per_hour"], 3)
        finally:
            for wt in checkouts.values():
                subprocess.run(["git", "worktree", "remove", "--force", str(wt)], cwd=_repo_root(), check=False,
                               capture_output=True)
    return pd.DataFrame(rows)


def _repo_root() -> Path:
    """The checkout this pfcmc is imported from."""
    return Path(__file__).resolve().parents[2]


def _checkout(rev: str, tmp: Path, cache: dict) -> Path:
    """A ``git worktree`` of this repository at ``rev`` with its compiled module built in place (one per
    revision and run), or a ConfigError naming the revision."""
    if rev in cache:
        return cache[rev]
    dest = tmp / f"code-{len(cache)}"
    r = subprocess.run(["git", "worktree", "add", "--detach", str(dest), str(rev)], cwd=_repo_root(),
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise ConfigError("cases.code", rev, "a git revision of this repository", hint=r.stderr.strip()[-200:])
    cache[rev] = dest
    b = subprocess.run([sys.executable, "setup.py", "build_ext", "--inplace"], cwd=dest, capture_output=True,
                       text=True)
    if b.returncode != 0:
        raise ConfigError("cases.code", rev, "a revision whose compiled module builds",
                          hint=b.stderr.strip()[-200:])
    return dest


def _run_measured(cmd: list[str], cwd: Path, env: dict, tmp: Path) -> tuple[int, str, float]:
    """Run ``cmd`` and return (exit code, its stderr, peak resident set in MiB of the largest process of its
    tree). The peak comes from ``wait4``: on Linux a child's ``ru_maxrss`` is the largest of its own and of
    every descendant it reaped, so a run's worker processes (which the runner shuts down and joins before it
    exits) are counted; it is the resident set of one process, not the sum over workers."""
    err_file = tmp / "stderr.txt"
    with open(err_file, "w") as err:
        p = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait for it again
    return p.returncode, err_file.read_text(errors="replace"), usage.ru_maxrss / 1024.0


def _time(data: dict, path, preset, config, case: str, code: Path | None) -> list[dict]:
    """One row per worker count of ``config['jobs']``: the study ``data`` run by ``pfcmc run`` in a fresh
    process and a fresh folder, with this checkout's pfcmc or the one at ``code``."""
    import xarray as xr

    code_dir = _repo_root() if code is None else code
    rows = []
    for jobs in config.get("jobs", [2]):
        with tempfile.TemporaryDirectory(prefix="pfcmc-bench-") as tmp:
            study_file = Path(tmp) / "study.yaml"
            study_file.write_text(yaml.safe_dump(data, sort_keys=False))
            out = Path(tmp) / "out"
            env = {**os.environ, "PYTHONPATH": str(code_dir)}  # and cwd: ``-m`` puts the cwd first on the path
            t0 = time.perf_counter()
            rc, stderr, peak_mib = _run_measured([sys.executable, "-m", "pfcmc", "run", str(study_file), "--out",
                                                  str(out), "--jobs", str(int(jobs))], code_dir, env, Path(tmp))
            wall = time.perf_counter() - t0
            if rc != 0:
                raise RuntimeError(f"bench runner: case {case!r} failed ({rc}): {stderr.strip()[-400:]}")
            ds = xr.load_dataset(out / f"{data['name']}.nc")
        st = ds["status"].values
        done = st == "done"
        row = {
            "study": path.as_posix(),
            "case": case,
            "code": str(ds.attrs.get("git_commit", ""))[:12],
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
        row["peak_MiB"] = round(peak_mib)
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
