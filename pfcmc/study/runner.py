"""Study runner: parameter sets x replicates, in parallel, resumable.

``run(study, out_dir)`` expands the study into samples (set, replicate), skips
those already stored in ``<out>/samples/``, runs the others through the stage
table (joblib/loky across the cores, or a dask.distributed cluster), writes
each finished sample atomically as it arrives and assembles ``<out>/<name>.nc``
in canonical order.

Only what the outputs call for runs: generation and deposition always (the
geometry is stored), metrics when ``outputs.metrics``, mesh and solve when
``outputs.modulus`` and only for frequencies not already in the stage cache.

Workers compute and write stage cache entries; the parent process alone
writes sample files and the Dataset. With ``backend="dask"`` on a remote
cluster the output folder must be on a filesystem the workers share, or the
stage cache is simply not reused (sample files are written by the parent).
"""
from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, DepositionError, StudyError
from . import identity as ident
from .cache import StageCache, atomic_write_bytes
from .sampling import coord_names, parameter_sets, varied_paths
from .schema import Fem, Study, load_study, parse_study
from .stages import StageTable, default_stages
from .store import assemble, digest_ids, newer_records, open_dataset, read_records, write_dataset, write_record

log = logging.getLogger(__name__)

BACKENDS = ("loky", "dask")


@dataclass(frozen=True)
class Sample:
    """One unit of work (picklable)."""

    sample_id: str
    set_index: int
    replicate: int
    seed: int
    inputs: dict
    keys: dict
    frequencies: tuple
    outputs: dict
    label: str
    on_unsettled: str = "keep"  # deposition.on_unsettled of its parameter set
    seed_keys: dict | None = None  # identity.seed_keys: what the random seeds derive from


@dataclass(frozen=True)
class Plan:
    """A study expanded into samples."""

    study: Study
    sets: list
    samples: list  # canonical order, set-major
    coord_names: dict

    @property
    def ids(self) -> list[str]:
        return [s.sample_id for s in self.samples]

    def unique(self) -> list[Sample]:
        seen, out = set(), []
        for s in self.samples:
            if s.sample_id not in seen:
                seen.add(s.sample_id)
                out.append(s)
        return out


def as_study(study) -> Study:
    """A Study from a Study, a path to a YAML file, or a mapping."""
    if isinstance(study, Study):
        return study
    if isinstance(study, dict):
        return parse_study(study)
    if isinstance(study, (str, os.PathLike)):
        return load_study(study)
    raise ConfigError("study", type(study).__name__, "a Study, a YAML file path or a mapping")


#: studies of at least this many samples show a progress bar while they are planned (about 1-2 ms each)
PLAN_PROGRESS_MIN = 2000


def plan(study, stages: StageTable | None = None, progress: bool = False) -> Plan:
    """Expand a study into its samples (no computation). The stage keys hold the parameters the stages of
    ``stages`` (default: the real pipeline) resolve the inputs to. ``progress``: a progress bar (stderr)
    for studies of at least :data:`PLAN_PROGRESS_MIN` samples."""
    study = as_study(study)
    resolve = (stages or default_stages()).resolve
    sets = parameter_sets(study)
    outputs = study.outputs.model_dump(mode="json")
    samples = []
    n = len(sets) * study.replicates
    bar = None
    if progress and n >= PLAN_PROGRESS_MIN:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, unit="sample", desc=f"planning {study.name}", leave=False)
    for s in sets:
        freqs = Fem.model_validate(s.resolved["fem"]).solve_frequencies()  # reduced ones with temperatures
        for r in range(study.replicates):
            inputs = ident.stage_inputs(s.resolved, outputs, r)
            samples.append(Sample(
                sample_id=ident.sample_id(s.resolved, outputs, r),
                set_index=s.index, replicate=r, seed=int(study.seed), inputs=inputs,
                keys=ident.stage_keys(study.seed, inputs, freqs, resolve), frequencies=freqs,
                seed_keys=ident.seed_keys(study.seed, inputs),
                outputs=outputs, label=f"set{s.index:03d}_r{r:03d}",
                on_unsettled=s.resolved["deposition"].get("on_unsettled", "keep")))
        if bar is not None:
            bar.update(study.replicates)
    if bar is not None:
        bar.close()
    return Plan(study=study, sets=sets, samples=samples, coord_names=coord_names(varied_paths(sets)))


# =========================================================================== one sample
class _Cached:
    """Cache-through helper bound to one sample (records the compute times)."""

    def __init__(self, cache: StageCache, stage, key: str, seed_base: int, seed_key: str | None = None):
        self.cache, self.stage, self.key, self.seed_base = cache, stage, key, seed_base
        self.seed_key = seed_key or key
        self.time = np.nan

    def seed(self) -> np.random.SeedSequence:
        return ident.seed_sequence(self.seed_base, self.seed_key)

    def get(self, compute, prepare=None):
        """The cached result, or ``compute(prepare())`` (only compute is timed).

        ``prepare`` yields the stage's input (e.g. the aggregates of a
        deposit); it runs only on a cache miss and is not part of this
        stage's time.
        """
        st = self.stage
        if st.encode is not None:
            hit = self.cache.load(st.name, self.key)
            if hit is not None:
                arrays, meta = hit
                try:
                    obj = st.decode(arrays, meta)
                except Exception as exc:  # noqa: BLE001 - an outdated entry is recomputed
                    log.warning("recomputing %s %s: cache entry does not decode (%s)", st.name, self.key[:12], exc)
                else:
                    self.time = float(meta.get("__time__", np.nan))
                    return obj
        args = () if prepare is None else (prepare(),)
        t0 = time.perf_counter()
        try:
            obj = compute(*args)
        finally:  # a failed stage still reports how long it ran
            self.time = time.perf_counter() - t0
        if st.encode is not None:
            arrays, meta = st.encode(obj)
            self.cache.save(st.name, self.key, arrays, {**meta, "__time__": self.time})
        return obj

    def cached_time(self) -> float:
        """Original compute time from the cache entry (without loading its arrays)."""
        if self.stage.encode is None:
            return np.nan
        hit = self.cache.load(self.stage.name, self.key, meta_only=True)
        return np.nan if hit is None else float(hit[1].get("__time__", np.nan))


def run_sample(sample: Sample, stages: StageTable, cache_root, pictures_dir=None) -> dict:
    """Compute one sample; never raises for a stage failure (recorded as 'failed')."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _run_sample(sample, stages, StageCache(cache_root), pictures_dir)


def _run_sample(sample: Sample, stages: StageTable, cache: StageCache, pictures_dir) -> dict:
    meta = {"sample_id": sample.sample_id, "replicate": sample.replicate, "seed": sample.seed,
            "status": "done", "reason": "", "scalars": {}, "times": {}, "frequency": [], "E_abs": [],
            "phase_angle": [], "FA_mech": np.nan, "window": None, "film": np.nan,
            "keys": {**{k: v for k, v in sample.keys.items() if k != "solve"},
                     "solve": sorted(sample.keys["solve"].values())}}
    arrays: dict = {}
    k, inp, out = sample.keys, sample.inputs, sample.outputs
    sk = sample.seed_keys or {}
    c_gen = _Cached(cache, stages.generate, k["generate"], sample.seed, sk.get("generate"))
    c_dep = _Cached(cache, stages.deposit, k["deposit"], sample.seed, sk.get("deposit"))
    c_meas = _Cached(cache, stages.measure, k["measure"], sample.seed)
    c_mesh = _Cached(cache, stages.mesh, k["mesh"], sample.seed)
    current = ["generate"]  # the stage running now, named in a failure's reason
    try:
        def aggregates():
            current[0] = "generate"
            a = c_gen.get(lambda: stages.generate.compute(inp["generate"], c_gen.seed()))
            current[0] = "deposit"
            return a

        current[0] = "deposit"
        packing = c_dep.get(lambda aggs: stages.deposit.compute(aggs, inp["deposit"], c_dep.seed()), aggregates)
        if sample.on_unsettled == "fail" and not packing.diagnostics.settled:
            raise DepositionError(f"the pile hit the time cap unsettled at {packing.diagnostics.simulated_time:.3g} s "
                                  "(deposition.on_unsettled: fail)")
        if np.isnan(c_gen.time):
            c_gen.time = c_gen.cached_time()
        geo = stages.geometry(packing)
        meta["window"] = [float(x) for x in geo["window"]]
        meta["film"] = float(geo["film"])
        for name in ("coords", "offsets", "particle_ids", "size", "AI", "FI"):
            arrays[name] = np.asarray(geo[name])
        if stages.deposit_scalars is not None:
            meta["scalars"].update({n: [float(v), str(u), str(ln)]
                                    for n, (v, u, ln) in stages.deposit_scalars(packing).items()})
        if out.get("pictures") and pictures_dir is not None and stages.picture is not None:
            current[0] = "picture"
            p = Path(pictures_dir) / f"{sample.label}.png"
            p.parent.mkdir(parents=True, exist_ok=True)
            stages.picture(packing, p)
        metrics = None
        if out.get("metrics"):
            current[0] = "measure"
            metrics = c_meas.get(lambda: stages.measure.compute(packing, inp["measure"]))
            meta["scalars"].update({n: [None if v is None else float(v), str(u), str(ln)]
                                    for n, (v, u, ln) in stages.scalars(metrics).items()})
            meta["reason"] = _degraded_metrics(meta["scalars"])
        if out.get("modulus"):
            current[0] = "solve"
            results, t_solve = _solve(sample, stages, cache, c_mesh, packing, current)
            meta["times"]["solve"] = t_solve
            freqs = list(sample.frequencies)
            meta["frequency"] = freqs
            meta["E_abs"] = [results[f]["E_abs"] for f in freqs]
            meta["phase_angle"] = [results[f]["phase_angle"] for f in freqs]
            if out.get("fields"):
                ps = results[freqs[0]].get("particle_stress")
                if ps is not None:
                    ps = _per_polygon(np.asarray(ps, float), len(arrays["offsets"]) - 1)
                    arrays["particle_stress"] = ps
                    if metrics is not None and stages.mechanical_floating is not None:
                        current[0] = "mechanical_floating"
                        meta["FA_mech"] = float(stages.mechanical_floating(metrics, ps))
    except Exception as exc:  # noqa: BLE001 - any failure is recorded and the sweep goes on
        meta["status"] = "failed"
        meta["reason"] = f"{current[0]}: {type(exc).__name__}: {exc}"
        log.warning("sample %s (%s) failed: %s", sample.label, sample.sample_id[:12], meta["reason"])
    meta["times"].update({"generate": c_gen.time, "deposit": c_dep.time, "measure": c_meas.time,
                          "mesh": c_mesh.time})
    meta["times"].setdefault("solve", np.nan)
    return {"meta": meta, "arrays": arrays}


def _degraded_metrics(scalars: dict) -> str:
    """Why a done sample's network metrics are NaN, or "": the reason its record gives (status stays done)."""
    cn = scalars.get("CN", [None])[0]
    if cn is None or np.isfinite(cn):
        return ""
    fa = scalars.get("FA", [None])[0]
    if fa is not None and np.isfinite(fa) and fa >= 100.0:
        return "measure: every stone is floating (no stone-stone path links the bottom to the top): CN, ACL and theta_N are NaN"
    return "measure: no load-carrying backbone: CN, ACL and theta_N are NaN"


def _per_polygon(ps: np.ndarray, n: int) -> np.ndarray:
    """Stress per packing polygon (NaN-padded: stones absent from the mesh carry none)."""
    if len(ps) > n:
        raise StudyError(f"particle_stress has {len(ps)} entries for {n} polygons")
    return np.concatenate([ps, np.full(n - len(ps), np.nan)])


def _solve(sample: Sample, stages: StageTable, cache: StageCache, c_mesh: _Cached, packing, stage: list):
    """Per-frequency results: all from the cache, or all solved together (a sweep's value at one frequency
    depends on the group it was solved with, within its tolerance; the key holds the group). ``stage``: a
    one-item list that holds the name of the stage running now (for the reason of a failure)."""
    st = stages.solve
    results, t_total, missing = {}, 0.0, []
    for f in sample.frequencies:
        hit = cache.load(st.name, sample.keys["solve"][f]) if st.encode is not None else None
        try:
            rec = None if hit is None else st.decode(*hit)
        except Exception as exc:  # noqa: BLE001 - an outdated entry is recomputed
            log.warning("recomputing solve at %g Hz: cache entry does not decode (%s)", f, exc)
            rec = None
        if rec is None:
            missing.append(f)
        else:
            results[f] = rec
            t_total += float(hit[1].get("__time__", np.nan))
    if missing:
        missing, results, t_total = list(sample.frequencies), {}, 0.0  # the whole group, together
        stage[0] = "mesh"  # a failure's reason names the stage that failed
        mesh = c_mesh.get(lambda: stages.mesh.compute(packing, sample.inputs["mesh"]))
        stage[0] = "solve"
        t0 = time.perf_counter()
        recs = st.compute(mesh, list(missing), sample.inputs["solve"])
        dt = time.perf_counter() - t0
        if len(recs) != len(missing):
            raise StudyError(f"solve returned {len(recs)} results for {len(missing)} frequencies")
        for f, rec in zip(missing, recs):
            results[f] = rec
            if st.encode is not None:
                arrays, meta = st.encode(rec)
                cache.save(st.name, sample.keys["solve"][f], arrays, {**meta, "__time__": dt / len(missing)})
        t_total += dt
    elif np.isnan(c_mesh.time):
        c_mesh.time = c_mesh.cached_time()
    return results, t_total


# =========================================================================== parallel map
def _executor(fn, items, jobs: int, backend: str, scheduler):
    """Yield fn(item) for every item, in completion order."""
    if backend not in BACKENDS:
        raise ConfigError("backend", backend, f"one of {BACKENDS}")
    if not items:
        return
    if backend == "loky" and jobs == 1:
        for it in items:
            yield fn(it)
        return
    from joblib import Parallel, delayed, parallel_config

    if backend == "loky":
        with parallel_config(backend="loky", inner_max_num_threads=1):
            yield from Parallel(n_jobs=jobs, return_as="generator_unordered")(delayed(fn)(it) for it in items)
        return
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise StudyError("backend 'dask' needs dask.distributed (pip install 'pfcmc[dask]')") from None
    own = []
    if scheduler is None:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, host="127.0.0.1", dashboard_address=None)
        own.append(cluster)
        client = Client(cluster, set_as_default=False)
    elif isinstance(scheduler, Client):
        client = scheduler
    else:
        address = getattr(scheduler, "scheduler_address", scheduler)
        client = _connect(Client, address)
    if client is not scheduler:
        own.insert(0, client)
    try:
        yield from _dask_map(client, fn, items)
    finally:
        for o in own:
            o.close()


def _connect(Client, address):
    """A client of the dask scheduler at ``address``, or a ConfigError naming it (unreachable or not an
    address); the wait is dask's connect timeout (``distributed.comm.timeouts.connect``)."""
    from distributed.comm.addressing import parse_address
    from distributed.comm.registry import get_backend

    try:
        if isinstance(address, str):
            get_backend(parse_address(address)[0])  # a scheme dask knows, before a client half exists
        return Client(address, set_as_default=False)
    except (OSError, ValueError, TypeError) as exc:
        raise ConfigError(
            "scheduler", str(address), "the address of a running dask scheduler reachable from here "
            "(tcp://host:port)", hint=f"{type(exc).__name__}: {exc}"
        ) from None


def _dask_map(client, fn, items):
    """fn(item) on the cluster's workers, in completion order. The workers must see the study folder (a
    shared filesystem: they write the cache and pictures there); a sample whose worker died (out of
    memory, node lost) is yielded as a failed record with that reason, and the others go on."""
    from dask.distributed import as_completed

    _check_workers_see(client, getattr(fn, "out_dir", None))
    futures = {client.submit(fn, it, pure=False): it for it in items}
    for fut in as_completed(list(futures), loop=client.loop):
        try:
            yield fut.result()
        except Exception as exc:  # noqa: BLE001 - a lost worker is one sample's failure, not the study's
            yield _failed_record(futures[fut], f"worker: {type(exc).__name__}: {exc}")


def _can_see(path: str) -> bool:
    return os.path.isdir(path) and os.access(path, os.W_OK)


def _check_workers_see(client, out_dir) -> None:
    """StudyError naming the workers that cannot write ``out_dir`` (no shared filesystem)."""
    if out_dir is None:
        return
    seen = client.run(_can_see, str(out_dir))
    blind = sorted(w for w, ok in seen.items() if not ok)
    if blind:
        raise StudyError(f"{len(blind)} of {len(seen)} dask workers cannot write the study folder {out_dir} "
                         f"({', '.join(blind[:3])}{' ...' if len(blind) > 3 else ''}): run on a filesystem every "
                         "worker mounts at that path")


def _failed_record(sample: Sample, reason: str) -> dict:
    """The record of a sample that produced none (its worker died)."""
    log.warning("sample %s (%s) failed: %s", sample.label, sample.sample_id[:12], reason)
    return {"meta": {"sample_id": sample.sample_id, "replicate": sample.replicate, "seed": sample.seed,
                     "status": "failed", "reason": reason, "scalars": {}, "times": {}, "frequency": [],
                     "E_abs": [], "phase_angle": [], "FA_mech": np.nan, "window": None, "film": np.nan,
                     "keys": {**{k: v for k, v in sample.keys.items() if k != "solve"},
                              "solve": sorted(sample.keys["solve"].values())}},
            "arrays": {}}


class _Task:
    """Picklable callable: one sample through the stage table (absolute paths: workers elsewhere)."""

    def __init__(self, stages, cache_root, pictures_dir, out_dir=None):
        self.stages, self.cache_root, self.pictures_dir, self.out_dir = stages, cache_root, pictures_dir, out_dir

    def __call__(self, sample: Sample) -> dict:
        return run_sample(sample, self.stages, self.cache_root, self.pictures_dir)


# =========================================================================== run
def default_out_dir(study: Study) -> Path:
    return Path("results") / study.name


def dataset_path(out_dir, study: Study) -> Path:
    return Path(out_dir) / f"{study.name}.nc"


def run(study, out_dir=None, jobs: int | None = None, backend: str = "loky", scheduler=None,
        stages: StageTable | None = None, progress: bool = False, retry_failed: bool = False,
        cache: bool = True):
    """Run a study; returns the assembled :class:`xarray.Dataset`.

    Parameters
    ----------
    study : Study, path to a YAML file, or mapping
    out_dir : folder of results (default ``results/<name>/``)
    jobs : worker processes (default: all cores; dask: workers of a local cluster)
    backend : 'loky' (joblib processes) or 'dask' (dask.distributed)
    scheduler : dask scheduler address, ``Client`` or ``LocalCluster`` (None: a local cluster)
    stages : stage table (default: the real pipeline)
    progress : show a tqdm progress bar with ETA (stderr)
    retry_failed : recompute samples stored as failed
    cache : reuse/write stage results under ``<out>/cache/``

    A finished study run again computes nothing and returns the stored Dataset.
    """
    from ..fem.presets import route_warning

    p = plan(study, stages, progress=progress)
    st = p.study
    for msg in sorted({route_warning(s.resolved["fem"]["preset"], s.resolved["deposition"].get("film", 0.0))
                       for s in p.sets} - {None}):
        log.warning(msg)
    if jobs is None:
        jobs = os.cpu_count() or 1
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ConfigError("jobs", jobs, "an integer >= 1")
    if backend not in BACKENDS:
        raise ConfigError("backend", backend, f"one of {BACKENDS}")
    if scheduler is not None and backend != "dask":
        raise ConfigError("scheduler", str(scheduler), "no scheduler unless backend is 'dask'")
    # absolute: the workers of a cluster do not share this process's working directory
    out = (Path(out_dir) if out_dir is not None else default_out_dir(st)).resolve()
    out.mkdir(parents=True, exist_ok=True)
    with _RunLock(out):
        return _run_locked(p, out, jobs, backend, scheduler, stages, progress, retry_failed, cache)


def _stale(rec: dict, sample: Sample) -> bool:
    """Whether a stored record was computed with other stage keys than the plan's (other code, library
    versions or resolved parameters): it is recomputed, never silently reused."""
    keys = rec["meta"].get("keys")
    if keys is None:
        return True
    return keys != {**{k: v for k, v in sample.keys.items() if k != "solve"},
                    "solve": sorted(sample.keys["solve"].values())}


class _RunLock:
    """``<out>/run.lock``, holding the pid and host of the run that owns the folder: a second run on the same
    folder is refused (never double work); a lock left by a process that is gone from this host is taken
    over. Released when the run ends, however it ends."""

    def __init__(self, out: Path):
        self.path = Path(out) / "run.lock"

    def __enter__(self):
        import json
        import socket

        me = {"pid": os.getpid(), "host": socket.gethostname()}
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    other = json.loads(self.path.read_text())
                except (OSError, ValueError):
                    other = {}
                if other.get("host") == me["host"] and not _alive(int(other.get("pid", -1))):
                    log.warning("taking over %s left by process %s, which is gone", self.path, other.get("pid"))
                    self.path.unlink(missing_ok=True)
                    continue
                raise StudyError(f"{self.path.parent} is being run by process {other.get('pid', '?')} on "
                                 f"{other.get('host', '?')} ({self.path}): wait for it, or delete the lock "
                                 "if that run is gone") from None
            with os.fdopen(fd, "w") as fh:
                json.dump(me, fh)
            return self
        raise StudyError(f"could not take {self.path}")

    def __exit__(self, *exc):
        self.path.unlink(missing_ok=True)
        return False


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _run_locked(p: Plan, out: Path, jobs, backend, scheduler, stages, progress, retry_failed, cache):
    """The body of :func:`run`, with the folder's lock held."""
    st = p.study
    stages = stages or default_stages()
    atomic_write_bytes(out / "study.yaml", st.source.encode())

    records = read_records(out, p.ids, seed=st.seed)
    stale = [s for s in p.unique() if s.sample_id in records and _stale(records[s.sample_id], s)]
    if stale:
        log.warning("study %s: %d stored samples were computed with other code, libraries or parameters: "
                    "recomputing them", st.name, len(stale))
        for s in stale:
            del records[s.sample_id]
    todo = [s for s in p.unique()
            if s.sample_id not in records or (retry_failed and records[s.sample_id]["meta"]["status"] == "failed")]
    nc = dataset_path(out, st)
    if not todo and nc.exists() and not newer_records(out, nc, p.ids):
        try:
            ds = open_dataset(nc)
            grid = [[s.sample_id for s in p.samples if s.set_index == i] for i in range(len(p.sets))]
            if ds.attrs.get("samples_digest") == digest_ids(grid) and ds.attrs.get("study") == st.source:
                log.info("study %s: all %d samples done; nothing to do", st.name, len(p.samples))
                return ds
        except Exception as exc:  # noqa: BLE001 - a corrupt dataset is re-assembled
            log.warning("re-assembling %s (%s)", nc, exc)
    log.info("study %s: %d samples, %d stored, %d to run (jobs=%d, backend=%s)",
             st.name, len(p.unique()), len(records), len(todo), jobs, backend)
    task = _Task(stages, str(out / "cache") if cache else None,
                 str(out / "pictures") if st.outputs.pictures else None, str(out))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), unit="sample", desc=st.name, smoothing=0.1)
    n_failed = 0
    try:
        for rec in _executor(task, todo, jobs, backend, scheduler):
            write_record(out, rec)
            records[rec["meta"]["sample_id"]] = rec
            n_failed += rec["meta"]["status"] == "failed"
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failed=n_failed)
    finally:
        if bar is not None:
            bar.close()
    ds = assemble(st, p.sets, records, p.coord_names)
    write_dataset(ds, nc)
    return open_dataset(nc)


def status(out_dir) -> dict:
    """Counts of done / failed / pending samples of the study stored in ``out_dir``, the failure reasons,
    and the labels of the done samples whose pile hit the time cap unsettled."""
    out = Path(out_dir)
    y = out / "study.yaml"
    if not y.exists():
        raise StudyError(f"{out} holds no study (no study.yaml): run `pfcmc run STUDY.yaml --out {out}` first")
    p = plan(load_study(y))
    records = read_records(out, p.ids, seed=p.study.seed)
    counts = {"done": 0, "failed": 0, "pending": 0}
    reasons: dict[str, int] = {}
    unsettled = []
    for s in p.samples:
        rec = records.get(s.sample_id)
        if rec is None:
            counts["pending"] += 1
        else:
            counts[rec["meta"]["status"]] = counts.get(rec["meta"]["status"], 0) + 1
            if rec["meta"]["status"] == "failed":
                reasons[rec["meta"]["reason"]] = reasons.get(rec["meta"]["reason"], 0) + 1
            settled = rec["meta"].get("scalars", {}).get("deposit_settled")
            if rec["meta"]["status"] == "done" and settled is not None and settled[0] == 0:
                unsettled.append(s.label)
    return {"study": p.study.name, "total": len(p.samples), **counts, "reasons": reasons, "unsettled": unsettled,
            "dataset": str(dataset_path(out, p.study)) if dataset_path(out, p.study).exists() else None}
