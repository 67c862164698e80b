"""Result store: one atomic file per finished sample, one netCDF Dataset per study.

Layout of ``<out>/``::

    study.yaml            the study file text of the last run
    samples/<id>.npz      one finished (or failed) sample: arrays + JSON meta
    cache/<stage>/...     stage cache (pfcmc.study.cache)
    <name>.nc             the assembled Dataset (netCDF4)

The Dataset is assembled from the sample files in canonical order (set-major,
then replicate), so its content depends only on the study and the sample
files, never on the order in which samples finished: a run killed and resumed
ends with the same Dataset as an uninterrupted one (wall times aside, which
are those of the original computations).

Dataset layout (dims ``set``, ``replicate``, ``frequency``, ``particle``,
``vertex``): parameter coordinates on ``set``; per-sample scalars on
(set, replicate); ``E_abs``, ``phase_angle`` on (set, replicate, frequency);
per-particle data on ``particle`` (all samples concatenated, with
``particle_set``/``particle_replicate`` saying whose); the outline of particle
``j`` is ``vertex_x/vertex_y[particle_vertex_start[j] :
particle_vertex_start[j] + particle_n_vertices[j]]`` (ragged arrays), so any
microstructure can be redrawn or re-meshed (see :func:`sample_polygons`).
"""
from __future__ import annotations

import json
import logging
import os
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import xarray as xr

from .. import __version__
from ..errors import StudyError
from .cache import atomic_write_bytes, pack, unpack

log = logging.getLogger(__name__)

#: per-sample scalar variables always present: name -> (units, long_name)
SCALARS = {
    "AV": ("%", "air-void content of the window"),
    "CN": ("1", "coordination number (floating aggregates excluded)"),
    "FA": ("%", "floating aggregates (geometric)"),
    "ACL": ("mm", "average contact length"),
    "theta_N": ("degree", "mean orientation of contact normals from horizontal"),
    "fabric_anisotropy": ("1", "contact fabric anisotropy"),
    "fabric_direction": ("degree", "principal direction of the contact fabric"),
    "n_aggregates": ("1", "aggregates in the window"),
    "n_contacts": ("1", "aggregate-aggregate contacts"),
}
STAGES = ("generate", "deposit", "measure", "mesh", "solve")
DEPENDENCIES = ("numpy", "scipy", "shapely", "pymunk", "gmsh", "scikit-fem", "xarray", "netCDF4", "pydantic", "joblib")


# --------------------------------------------------------------------------- sample files
def sample_path(out_dir, sid: str) -> Path:
    return Path(out_dir) / "samples" / f"{sid}.npz"


def write_record(out_dir, record: dict) -> Path:
    """Write one sample record atomically; returns its path."""
    p = sample_path(out_dir, record["meta"]["sample_id"])
    atomic_write_bytes(p, pack(record.get("arrays", {}), record["meta"]))
    return p


def read_record(path) -> dict:
    arrays, meta = unpack(Path(path))
    return {"meta": meta, "arrays": arrays}


def read_records(out_dir, ids, seed: int | None = None) -> dict:
    """Records of the given ids found in ``out_dir`` (unreadable or other-seed files skipped)."""
    out = {}
    for sid in dict.fromkeys(ids):
        p = sample_path(out_dir, sid)
        if not p.exists():
            continue
        try:
            rec = read_record(p)
        except Exception as exc:  # noqa: BLE001 - a corrupt file is recomputed, never fatal
            log.warning("ignoring unreadable sample file %s (%s)", p, exc)
            continue
        if seed is not None and rec["meta"].get("seed") != seed:
            continue
        out[sid] = rec
    return out


def newer_records(out_dir, nc, ids=None) -> int:
    """How many sample files in ``out_dir/samples`` (of the samples ``ids``, default all) were written after
    the dataset ``nc`` (all of them when it does not exist): a dataset older than its records (a run
    stopped between a sample and the assembly) is out of date. By modification time (the file system's
    resolution: nanoseconds on ext4, xfs, tmpfs)."""
    folder = Path(out_dir) / "samples"
    if not folder.is_dir():
        return 0
    files = list(folder.glob("*.npz")) if ids is None else [f for f in map(lambda i: sample_path(out_dir, i),
                                                                           dict.fromkeys(ids)) if f.exists()]
    if not Path(nc).exists():
        return len(files)
    t = Path(nc).stat().st_mtime_ns
    return sum(f.stat().st_mtime_ns > t for f in files)


# --------------------------------------------------------------------------- provenance
def versions(extra=()) -> dict:
    """pfcmc's version and those of :data:`DEPENDENCIES` and of the ``extra`` distributions that are
    installed (absent ones are left out)."""
    out = {"pfcmc": __version__}
    for d in (*DEPENDENCIES, *extra):
        try:
            out[d] = version(d)
        except PackageNotFoundError:
            pass
    return out


def git_commit() -> str:
    """Commit of the pfcmc source tree, or '' when not in a git checkout.

    ``-dirty`` is appended when the package's files differ from that commit
    (uncommitted changes under ``pfcmc/``): a result computed then is not what
    the commit gives.
    """
    here = Path(__file__).resolve().parent.parent
    try:
        r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
        if r.returncode != 0:
            return ""
        d = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", "."], cwd=here,
                           capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return ""
    return r.stdout.strip() + ("-dirty" if d.returncode == 0 and d.stdout.strip() else "")


# --------------------------------------------------------------------------- assembly
def _str_array(values, shape=None) -> np.ndarray:
    a = np.empty(len(values), dtype=object)
    a[:] = [str(v) for v in values]
    return a if shape is None else a.reshape(shape)


def assemble(study, sets, records: dict, coord_names: dict) -> xr.Dataset:
    """Build the study Dataset.

    Parameters
    ----------
    study : Study
    sets : list of ParameterSet
    records : dict sample_id -> record (missing ids are 'pending')
    coord_names : dotted path -> coordinate name of the varied parameters

    The per-sample variables (:func:`_sample_vars`), the particles and their outlines
    (:func:`_particle_vars`), the coordinates (:func:`_coords`) and the provenance attributes.
    """
    from .identity import sample_id

    outputs = study.outputs.model_dump(mode="json")
    ids = [[sample_id(s.resolved, outputs, r) for r in range(study.replicates)] for s in sets]
    dv, parts = _sample_vars(study, ids, records)
    dv.update(_particle_vars(parts, study))
    attrs = {
        "title": f"pfcmc study {study.name}",
        "study_name": study.name,
        "study": study.source,
        "seed": int(study.seed),
        "replicates": int(study.replicates),
        "pfcmc_version": __version__,
        "versions": json.dumps(versions(), sort_keys=True),
        "git_commit": git_commit(),
        "samples_digest": digest_ids(ids),
        "Conventions": "CF-1.8",
    }
    return xr.Dataset(dv, coords=_coords(study, sets, coord_names, dv), attrs=attrs)


def _nan(*shape) -> np.ndarray:
    return np.full(shape, np.nan)


def _sample_vars(study, ids, records: dict) -> tuple[dict, dict]:
    """The (set, replicate[, temperature], frequency) variables of the samples' records, and the particles'
    arrays gathered sample by sample (for :func:`_particle_vars`)."""
    S, R = len(ids), study.replicates
    freqs = np.asarray(study.fem.frequencies, float)
    grid = study.fem.reduced_grid()  # (n_T, n_f) reduced frequencies with temperatures, else None
    mdim = ("temperature", "frequency") if grid is not None else ("frequency",)
    mshape = grid.shape if grid is not None else (len(freqs),)
    solved_at = grid if grid is not None else freqs  # the (reduced) frequency of every cell
    status = np.full((S, R), "pending", dtype=object)
    reason = np.full((S, R), "", dtype=object)
    times = {s: _nan(S, R) for s in STAGES}
    E = _nan(S, R, *mshape)
    ph = _nan(S, R, *mshape)
    fam = _nan(S, R)
    win = _nan(S, R, 4)
    film = _nan(S, R)
    sc_units = {k: v for k, v in SCALARS.items()}
    sc_vals: dict[str, np.ndarray] = {k: _nan(S, R) for k in SCALARS}
    parts = {k: [] for k in ("set", "replicate", "id", "aggregate", "AI", "FI", "size", "nv", "stress", "vx", "vy")}
    for i in range(S):
        for r in range(R):
            rec = records.get(ids[i][r])
            if rec is None:
                continue
            m, a = rec["meta"], rec["arrays"]
            status[i, r] = m["status"]
            reason[i, r] = m.get("reason", "")
            for s in STAGES:
                times[s][i, r] = m.get("times", {}).get(s, np.nan)
            for name, (val, units, long_name) in sorted(m.get("scalars", {}).items()):
                if name not in sc_vals:
                    sc_vals[name] = _nan(S, R)
                    sc_units[name] = (units, long_name)
                sc_vals[name][i, r] = np.nan if val is None else float(val)
            mf = dict(zip(m.get("frequency", []), zip(m.get("E_abs", []), m.get("phase_angle", []))))
            for idx in np.ndindex(*mshape):
                f = float(solved_at[idx])
                if f in mf:
                    E[(i, r, *idx)], ph[(i, r, *idx)] = mf[f]
            fam[i, r] = m.get("FA_mech", np.nan)
            if m.get("window") is not None:
                win[i, r] = m["window"]
                film[i, r] = m["film"]
            if "offsets" in a:
                _gather_particles(parts, a, i, r)

    sr = ("set", "replicate")
    dv = {}
    for name, vals in sc_vals.items():
        u, ln = sc_units[name]
        dv[name] = (sr, vals, {"units": u, "long_name": ln})
    dv["FA_mech"] = (sr, fam, {"units": "%", "long_name": "floating aggregates (mechanical, FEM stress)"})
    dv["status"] = (sr, status, {"units": "1", "long_name": "sample status (done/failed/pending)"})
    dv["reason"] = (sr, reason, {"units": "1", "long_name": "failure reason (stage: exception: message)"})
    dv["sample_id"] = (sr, np.array(ids, dtype=object).reshape(S, R),
                       {"units": "1", "long_name": "sample identity (sha256 of parameters + replicate)"})
    for s in STAGES:
        dv[f"time_{s}"] = (sr, times[s], {"units": "s", "long_name": f"wall time of the {s} stage (original computation)"})
    for k, nm in enumerate(("xmin", "ymin", "xmax", "ymax")):
        dv[f"window_{nm}"] = (sr, win[:, :, k], {"units": "mm", "long_name": f"microstructure window {nm}"})
    dv["film"] = (sr, film, {"units": "mm", "long_name": "contact radius (film) the stones were deposited with"})
    dv["E_abs"] = (("set", "replicate", *mdim), E, {"units": "MPa", "long_name": "dynamic modulus |E*|"})
    dv["phase_angle"] = (("set", "replicate", *mdim), ph, {"units": "degree", "long_name": "phase angle of E*"})
    if grid is not None:
        dv["reduced_frequency"] = (mdim, grid, {"units": "Hz", "long_name": "reduced frequency f a_T(T) at the "
                                                "mortar's reference temperature"})
        dv.update(_master_curves(grid, E))
    return dv, parts


def _gather_particles(parts: dict, a: dict, i: int, r: int) -> None:
    """Append the particles of sample (set i, replicate r) from its record's arrays ``a``."""
    n = len(a["offsets"]) - 1
    parts["set"].append(np.full(n, i))
    parts["replicate"].append(np.full(n, r))
    parts["id"].append(np.arange(n))
    parts["aggregate"].append(np.asarray(a["particle_ids"], np.int64))
    for k in ("AI", "FI", "size"):
        parts[k].append(np.asarray(a[k], float))
    parts["nv"].append(np.diff(a["offsets"]).astype(np.int64))
    parts["stress"].append(np.asarray(a["particle_stress"], float) if "particle_stress" in a else np.full(n, np.nan))
    parts["vx"].append(a["coords"][:, 0])
    parts["vy"].append(a["coords"][:, 1])


def _particle_vars(parts: dict, study) -> dict:
    """The (particle,) and (vertex,) variables: every stone of every stored sample, its outline as a run
    of counter-clockwise vertices."""
    def cat(k, dtype):
        return np.concatenate(parts[k]).astype(dtype) if parts[k] else np.zeros(0, dtype)

    nv = cat("nv", np.int64)
    start = np.zeros(len(nv), np.int64)
    if len(nv):
        start[1:] = np.cumsum(nv)[:-1]
    P = ("particle",)
    dv = {}
    dv["particle_set"] = (P, cat("set", np.int64), {"units": "1", "long_name": "parameter set of the particle's sample"})
    dv["particle_replicate"] = (P, cat("replicate", np.int64), {"units": "1", "long_name": "replicate of the particle's sample"})
    dv["particle_index"] = (P, cat("id", np.int64), {"units": "1", "long_name": "index of the polygon in its packing"})
    dv["particle_aggregate"] = (P, cat("aggregate", np.int64), {"units": "1", "long_name": "index in the generated aggregate set"})
    dv["particle_AI"] = (P, cat("AI", float), {"units": "rad", "long_name": "angularity index AI"})
    dv["particle_FI"] = (P, cat("FI", float), {"units": "1", "long_name": "form index FI"})
    dv["particle_size"] = (P, cat("size", float), {"units": "mm", "long_name": "sieve size of the particle"})
    dv["particle_vertex_start"] = (P, start, {"units": "1", "long_name": "first vertex of the particle outline"})
    dv["particle_n_vertices"] = (P, nv, {"units": "1", "long_name": "vertices of the particle outline"})
    if study.outputs.fields:
        f0 = float(study.fem.frequencies[0])
        dv["particle_stress"] = (P, cat("stress", float), {"units": "MPa",
                                 "long_name": f"mean stress in the particle at {f0:g} Hz"})
    dv["vertex_x"] = (("vertex",), np.concatenate(parts["vx"]) if parts["vx"] else np.zeros(0),
                      {"units": "mm", "long_name": "outline vertex x (counter-clockwise)"})
    dv["vertex_y"] = (("vertex",), np.concatenate(parts["vy"]) if parts["vy"] else np.zeros(0),
                      {"units": "mm", "long_name": "outline vertex y (counter-clockwise)"})
    return dv


def _coords(study, sets, coord_names: dict, dv: dict) -> dict:
    """The set, replicate, frequency (and temperature) coordinates and one coordinate along ``set`` for
    every varied parameter (renamed to its dotted path where it would clash with a variable)."""
    coords = {
        "set": ("set", np.arange(len(sets), dtype=np.int64), {"units": "1", "long_name": "parameter set"}),
        "replicate": ("replicate", np.arange(study.replicates, dtype=np.int64),
                      {"units": "1", "long_name": "replicate (same aggregate set across parameter sets)"}),
        "frequency": ("frequency", np.asarray(study.fem.frequencies, float),
                      {"units": "Hz", "long_name": "loading frequency"}),
    }
    if "reduced_frequency" in dv:  # a (temperature, frequency) grid (_sample_vars)
        coords["temperature"] = ("temperature", np.asarray(study.fem.temperature_list, float),
                                 {"units": "degree_Celsius", "long_name": "test temperature"})
    for path, cname in coord_names.items():
        if cname in dv or cname in coords:  # e.g. varied deposition.film vs the per-sample 'film' variable
            cname = path.replace(".", "_")
        vals = [s.overrides.get(path, _get(s.resolved, path)) for s in sets]
        coords[cname] = ("set", _coord_array(vals), {"units": _param_units(path), "long_name": path})
    return coords


def _get(d, path):
    for p in path.split("."):
        d = d[p]
    return d


def _coord_array(vals) -> np.ndarray:
    if all(isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=np.int8)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=float)
    # tables, tuples, strings: their canonical JSON / text
    from .identity import canonical_json

    return _str_array([v if isinstance(v, str) else canonical_json(v) for v in vals])


def _param_units(path: str) -> str:
    """Unit of a parameter from its schema description ('..., mm')."""
    from . import schema

    model = schema.Study
    field = None
    for part in path.split("."):
        field = model.model_fields.get(part)
        if field is None:
            return ""
        sub = schema._models_in(field.annotation)
        model = sub[0] if sub else model
    desc = (field.description or "") if field else ""
    for u in ("kg/m^3", "mm", "Hz", "MPa", "degree", "s"):
        if desc.endswith(f", {u}") or f", {u} " in desc or f", {u}," in desc or f"({u})" in desc:
            return {"kg/m^3": "kg m-3"}.get(u, u)
    return "1"


def digest_ids(ids) -> str:
    """sha256 of the sample ids of a study grid (its dataset's ``samples_digest``)."""
    from .identity import digest

    return digest(ids)


def _master_curves(grid: np.ndarray, E: np.ndarray) -> dict:
    """The sigmoid master curve of every sample's FE points (:mod:`pfcmc.analysis.mastercurve`): its four
    parameters and their standard errors, and the rms residual, as (set, replicate) variables."""
    from ..analysis.mastercurve import PARAMS, fit

    S, R = E.shape[:2]
    vals = {k: np.full((S, R), np.nan) for k in [*PARAMS, *(f"{p}_se" for p in PARAMS), "rmse"]}
    for i in range(S):
        for r in range(R):
            if np.isfinite(E[i, r]).any():
                res = fit(grid, E[i, r])
                for k in vals:
                    vals[k][i, r] = res[k]
    what = {"delta": ("log10 MPa", "master curve: log10 of the lower asymptote"),
            "alpha": ("log10 MPa", "master curve: span of log10 |E*| between the asymptotes"),
            "beta": ("1", "master curve: location of the transition"),
            "gamma": ("1", "master curve: steepness of the transition (per decade of reduced frequency)")}
    out = {}
    for p in PARAMS:
        u, ln = what[p]
        out[f"master_{p}"] = (("set", "replicate"), vals[p], {"units": u, "long_name": ln})
        out[f"master_{p}_se"] = (("set", "replicate"), vals[f"{p}_se"], {"units": u, "long_name": f"standard error: {ln}"})
    out["master_rmse"] = (("set", "replicate"), vals["rmse"], {"units": "log10 MPa",
                          "long_name": "rms residual of the master curve fit (the FE points about one curve)"})
    return out


def write_dataset(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to netCDF4 atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    enc = {k: {"zlib": True, "complevel": 4} for k, v in ds.data_vars.items() if v.dtype.kind in "fiu"}
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=enc)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def open_dataset(path) -> xr.Dataset:
    """Load a study Dataset fully into memory (file closed)."""
    path = Path(path)
    if not path.exists():
        raise StudyError(f"no dataset at {path}")
    return xr.load_dataset(path, engine="netcdf4")


def sample_polygons(ds: xr.Dataset, set_index: int, replicate: int) -> list[np.ndarray]:
    """Outlines (list of (n_i, 2) arrays, mm) of one sample's packing, from the ragged arrays."""
    sel = np.flatnonzero((ds["particle_set"].values == set_index) & (ds["particle_replicate"].values == replicate))
    x, y = ds["vertex_x"].values, ds["vertex_y"].values
    st, nv = ds["particle_vertex_start"].values, ds["particle_n_vertices"].values
    return [np.column_stack([x[st[j]: st[j] + nv[j]], y[st[j]: st[j] + nv[j]]]) for j in sel]
