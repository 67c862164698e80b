"""``pfcmc run STUDY.yaml``: run (or resume) a study, write its Dataset and a figure."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("run", help="run or resume a study file (parameter sets x replicates) into results/<name>/",
                       description="Exit code 0 when every sample is done, 3 when some failed (their reasons are "
                       "stored; `pfcmc status DIR` lists them), 2 on a usage or input error.")
    p.add_argument("study", help="study file (YAML), see `pfcmc schema`")
    p.add_argument("--out", default=None, help="output folder (default: results/<study name>/)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--backend", choices=("loky", "dask"), default="loky", help="joblib backend (default: loky)")
    p.add_argument("--scheduler", default=None, help="dask scheduler address (tcp://host:port); default: local cluster")
    p.add_argument("--cluster", choices=("local", "slurm", "pbs"), default=None,
                   help="with --backend dask: start the cluster, a local one (processes) or a batch one through "
                   "dask-jobqueue (pip install dask-jobqueue), of --jobs workers")
    p.add_argument("--cluster-config", default=None, metavar="FILE.yaml",
                   help="keyword arguments of the dask-jobqueue cluster (cores, memory, queue, walltime, account, ...)")
    p.add_argument("--retry-failed", action="store_true", help="recompute samples stored as failed")
    p.add_argument("--no-cache", action="store_true", help="do not reuse or write stage results under <out>/cache/")
    p.add_argument("--no-figure", action="store_true", help="skip the summary figure")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (for logs of nightly runs)")
    p.add_argument("--stages", default=None, metavar="MODULE:FUNCTION",
                   help="advanced: a function returning a pfcmc.study.StageTable (default: the real pipeline)")
    p.set_defaults(func=_main)


def _main(args) -> int:
    import sys
    from pathlib import Path

    from ..study.figure import summary_figure
    from ..study.runner import dataset_path, default_out_dir, plan, run

    stages = _load_stages(args.stages) if args.stages else None
    p = plan(args.study, stages)
    cluster = _cluster(args) if args.cluster else None
    if cluster is not None:
        args.scheduler = cluster
    out = Path(args.out) if args.out else default_out_dir(p.study)
    nc = dataset_path(out, p.study)
    before = nc.stat().st_mtime_ns if nc.exists() else None
    try:
        ds = run(p.study, out, jobs=args.jobs, backend=args.backend, scheduler=args.scheduler,
                 progress=not args.no_progress, retry_failed=args.retry_failed, cache=not args.no_cache,
                 stages=stages)
    finally:
        if cluster is not None:
            cluster.close()
    st = ds["status"].values.ravel().tolist()
    n_done, n_failed = st.count("done"), st.count("failed")
    unsettled = 0
    if "deposit_settled" in ds.data_vars:
        v = ds["deposit_settled"].values.ravel()
        unsettled = int(((v == 0) & (ds["status"].values.ravel() == "done")).sum())
    changed = before is None or nc.stat().st_mtime_ns != before
    fig = out / f"{p.study.name}.png"
    if not args.no_figure and (changed or not fig.exists()):
        summary_figure(ds, fig)
    why = ""
    if n_failed:
        reasons = {}
        for r in ds["reason"].values.ravel()[ds["status"].values.ravel() == "failed"].tolist():
            key = ": ".join(part.strip() for part in str(r).split(":", 2)[:2])  # stage: error type
            reasons[key] = reasons.get(key, 0) + 1
        why = " (" + "; ".join(f"{n} x {k}" for k, n in sorted(reasons.items(), key=lambda kv: -kv[1])) + ")"
    print(f"{p.study.name}: {n_done} done, {n_failed} failed{why} of {len(st)} samples"
          + (f"; {unsettled} done with a pile that hit the time cap unsettled (deposit_settled = 0)"
             if unsettled else "") + ("" if changed else " (nothing to do)"))
    print(f"dataset: {nc}")
    if not args.no_figure:
        print(f"figure:  {fig}")
    if n_failed:
        print(f"see `pfcmc status {out}` for the failure reasons", file=sys.stderr)
        return FAILED_SAMPLES
    return 0


#: exit code of a run that finished with failed samples (2 is a usage or input error)
FAILED_SAMPLES = 3


def _cluster(args):
    """The dask cluster of --cluster: a LocalCluster of processes, or a SLURM / PBS cluster of dask-jobqueue
    with the keyword arguments of --cluster-config, scaled to --jobs workers."""
    import os

    from ..errors import ConfigError

    if args.backend != "dask":
        raise ConfigError("--cluster", args.cluster, "--backend dask with it")
    jobs = args.jobs or os.cpu_count() or 1
    if args.cluster == "local":
        from dask.distributed import LocalCluster

        return LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        import dask_jobqueue
    except ImportError:
        raise ConfigError("--cluster", args.cluster, "dask-jobqueue installed (pip install 'pfcmc[cluster]')") from None
    kw = {}
    if args.cluster_config:
        import yaml

        try:
            kw = yaml.safe_load(open(args.cluster_config)) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError("--cluster-config", args.cluster_config, f"a readable YAML mapping ({exc})") from None
        if not isinstance(kw, dict):
            raise ConfigError("--cluster-config", args.cluster_config, "a YAML mapping of cluster keyword arguments")
    kw.setdefault("cores", 1)
    kw.setdefault("processes", 1)
    kw.setdefault("memory", "4GB")
    cls = {"slurm": dask_jobqueue.SLURMCluster, "pbs": dask_jobqueue.PBSCluster}[args.cluster]
    try:
        cluster = cls(**kw)
    except (TypeError, ValueError) as exc:
        raise ConfigError("--cluster-config", kw, f"keyword arguments of {cls.__name__} ({exc})") from None
    cluster.scale(jobs=jobs)
    return cluster


def _load_stages(spec: str):
    import importlib

    from ..errors import ConfigError
    from ..study.stages import StageTable

    mod, _, fn = spec.partition(":")
    try:
        table = getattr(importlib.import_module(mod), fn)()
    except (ImportError, AttributeError, ValueError) as exc:
        raise ConfigError("--stages", spec, f"MODULE:FUNCTION importable here ({exc})") from None
    if not isinstance(table, StageTable):
        raise ConfigError("--stages", spec, "a function returning a pfcmc.study.StageTable")
    return table
