"""Benchmarks are studies too: ``studies/bench_<name>.yaml`` files.

A benchmark file has ``kind: benchmark`` and ``benchmark: <name>``; the
module ``pfcmc.bench.<name>`` provides ``run(config: dict) -> pandas.DataFrame``
(one row per measured case; columns carry units in their names, e.g.
``wall_s``, ``peak_MiB``). ``pfcmc bench FILE`` writes the table to
``results/<file stem>.csv`` and ``results/<file stem>.md`` (Markdown, quoted in
README), with the machine it ran on.
"""
from __future__ import annotations

import importlib
import importlib.util
import logging
import os
import platform
import time
from pathlib import Path

import yaml

from ..errors import ConfigError

log = logging.getLogger(__name__)


def load_config(path) -> dict:
    path = Path(path)
    try:
        cfg = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError("benchmark file", str(path), "an existing YAML file") from None
    if not isinstance(cfg, dict) or cfg.get("kind") != "benchmark":
        raise ConfigError("kind", (cfg or {}).get("kind") if isinstance(cfg, dict) else cfg, "'benchmark'")
    name = cfg.get("benchmark")
    if not isinstance(name, str) or importlib.util.find_spec(f"{__name__}.{name}") is None:
        raise ConfigError("benchmark", name, f"one of {available()}")
    return cfg


def available() -> list[str]:
    """Benchmark kinds: the modules of this package that define ``run(cfg)`` (helpers such as
    ``box2d_scene`` do not)."""
    here = Path(__file__).parent
    return sorted(p.stem for p in here.glob("*.py")
                  if not p.stem.startswith("_") and "\ndef run(" in p.read_text())


def _cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (Linux), else ``platform.processor()``; "" when unknown.

    Benchmarks on two machines differ by more than the code's changes (the
    same solve read 4.7 s on one 2-core box and 6-8 s on another), so the
    table names the CPU it ran on.
    """
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""


def machine() -> str:
    cpu = _cpu_model() or platform.machine()
    return f"{platform.system()} {platform.machine()} {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def run_file(path, out_dir="results"):
    """Run a benchmark study and write ``<out_dir>/<stem>.csv`` and ``.md``."""
    cfg = load_config(path)
    mod = importlib.import_module(f"{__name__}.{cfg['benchmark']}")
    t0 = time.perf_counter()
    df = mod.run(cfg)
    elapsed = time.perf_counter() - t0
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(path).stem
    df.to_csv(out / f"{stem}.csv", index=False)
    md = [
        f"# {stem}",
        "",
        f"Measured with `pfcmc bench {Path(path).as_posix()}` on {machine()}; total {elapsed:.1f} s.",
        "",
        f"Versions: {_versions_line()}. Code: commit {commit_label()}.",
        "",
        df.to_markdown(index=False) if _has_tabulate() else df.to_string(index=False),
        "",
    ]
    (out / f"{stem}.md").write_text("\n".join(md))
    return df


def commit_label() -> str:
    """The commit a table is computed at, as its header prints it."""
    from ..study.store import git_commit

    return git_commit() or "unknown (not a git checkout)"


def _has_tabulate() -> bool:
    return importlib.util.find_spec("tabulate") is not None


#: the benchmarks' comparison codes (bench extras), named in a table's versions when installed
COMPARISON_CODES = ("box2d", "pyb2d3", "ngsolve", "meshpy", "cgal")


def _versions_line() -> str:
    """The libraries whose versions change results or timings (the study store records the same set), and
    the comparison codes of :data:`COMPARISON_CODES` that are installed."""
    from ..study.store import versions

    return ", ".join(f"{k} {v}" for k, v in sorted(versions(COMPARISON_CODES).items()))
