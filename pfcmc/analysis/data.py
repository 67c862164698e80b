"""Selection helpers over a study Dataset.

Layout (contract of :func:`pfcmc.study.run`): dims ``set``, ``replicate``,
``frequency`` [Hz], ``particle``; one coordinate per varied parameter on dim
``set`` (``friction(set)``, ``drop_height(set)``); per-sample scalars on
(set, replicate); ``E_abs`` [MPa] and ``phase_angle`` [degree] on
(set, replicate, frequency); ``status`` ("done"/"failed"/"pending").

Only samples whose ``status`` is ``"done"`` enter any analysis (Assumption: a
failed or pending sample carries no valid measurement; including its NaNs or
partial values would bias every statistic).
"""
from __future__ import annotations

import logging

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import ConfigError

log = logging.getLogger(__name__)

#: per-sample microstructure metrics the analyses relate |E*| to
METRICS = ("AV", "CN", "FA", "FA_mech", "ACL", "theta_N", "fabric_anisotropy", "fabric_direction")


def has(ds: xr.Dataset, name: str) -> bool:
    """True when ``name`` is a variable of ``ds`` with at least one finite done value."""
    if name not in ds.variables:
        return False
    v = ds[name]
    if v.dtype.kind not in "fiu":
        return v.size > 0
    v = v.where(done_mask(ds)) if {"set", "replicate"} <= set(v.dims) else v
    return bool(np.isfinite(v.values).any())


def label(ds: xr.Dataset, name: str) -> str:
    """Axis label ``"long_name [units]"`` from the variable's attrs."""
    if name not in ds.variables:
        return name
    a = ds[name].attrs
    ln = a.get("long_name", name)
    u = a.get("units")
    return f"{ln} [{u}]" if u not in (None, "") else ln


def units(ds: xr.Dataset, name: str) -> str:
    return str(ds[name].attrs.get("units", "")) if name in ds.variables else ""


def varied_parameters(ds: xr.Dataset) -> list[str]:
    """Names of the coordinates on dim ``set`` other than ``set`` itself."""
    return [str(c) for c in ds.coords if c != "set" and ds[c].dims == ("set",)]


def done_mask(ds: xr.Dataset) -> xr.DataArray:
    """Boolean (set, replicate) mask of finished samples."""
    shape = (ds.sizes.get("set", 1), ds.sizes.get("replicate", 1))
    if "status" not in ds.variables:
        return xr.DataArray(np.ones(shape, bool), dims=("set", "replicate"))
    st = ds["status"].astype(str)
    return (st == "done").transpose("set", "replicate")


def frequencies(ds: xr.Dataset) -> np.ndarray:
    if "frequency" not in ds.coords:
        return np.zeros(0)
    return np.asarray(ds["frequency"].values, float)


def nearest_frequency(ds: xr.Dataset, f: float) -> float:
    """The study frequency closest to ``f`` [Hz]."""
    fr = frequencies(ds)
    if fr.size == 0:
        raise ConfigError("frequency", f, "a study with a frequency dimension")
    return float(fr[np.argmin(np.abs(fr - f))])


def sample_table(ds: xr.Dataset, frequency: float | None = None) -> pd.DataFrame:
    """One row per done sample: ``set, replicate``, varied parameters, metrics.

    With ``frequency`` [Hz] (nearest study frequency), adds columns ``E_abs``
    [MPa] and ``phase_angle`` [degree] at that frequency.
    """
    mask = done_mask(ds).values
    s_idx, r_idx = np.nonzero(mask)
    cols: dict[str, np.ndarray] = {
        "set": np.asarray(ds["set"].values)[s_idx] if "set" in ds.coords else s_idx,
        "replicate": np.asarray(ds["replicate"].values)[r_idx] if "replicate" in ds.coords else r_idx,
    }
    for p in varied_parameters(ds):
        cols[p] = np.asarray(ds[p].values)[s_idx]
    for name in METRICS + ("n_aggregates", "n_contacts"):
        if name in ds.data_vars and set(ds[name].dims) == {"set", "replicate"}:
            cols[name] = np.asarray(ds[name].transpose("set", "replicate").values, float)[s_idx, r_idx]
    if frequency is not None:
        f = nearest_frequency(ds, frequency)
        for name in ("E_abs", "phase_angle"):
            if name in ds.data_vars:
                v = ds[name].sel(frequency=f).transpose("set", "replicate").values
                cols[name] = np.asarray(v, float)[s_idx, r_idx]
    return pd.DataFrame(cols)


def set_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per parameter set: ``set`` and its varied parameter values."""
    cols = {"set": np.asarray(ds["set"].values)}
    for p in varied_parameters(ds):
        cols[p] = np.asarray(ds[p].values)
    return pd.DataFrame(cols)


def modulus_samples(ds: xr.Dataset, frequency: float) -> dict:
    """``{set: array of done |E*| [MPa] at the nearest frequency}`` (finite only)."""
    if "E_abs" not in ds.data_vars:
        return {}
    f = nearest_frequency(ds, frequency)
    e = ds["E_abs"].sel(frequency=f).transpose("set", "replicate").where(done_mask(ds)).values
    out = {}
    for i, s in enumerate(np.asarray(ds["set"].values)):
        v = np.asarray(e[i], float)
        out[s.item() if hasattr(s, "item") else s] = v[np.isfinite(v)]
    return out


def particle_values(ds: xr.Dataset, name: str, unique: bool = True) -> np.ndarray:
    """Finite values of a per-particle variable (e.g. ``particle_AI``).

    With ``unique`` (default), each generated aggregate counts once: the
    runner stores every sample's particles, and replicate r reuses the same
    aggregate set in every parameter set (common random numbers), so the same
    stone recurs once per set. Duplicates are found by
    (``particle_replicate``, ``particle_aggregate``) when both are stored.
    """
    if name not in ds.data_vars:
        return np.zeros(0)
    v = np.asarray(ds[name].values, float)
    if unique and "particle_aggregate" in ds.data_vars and "particle_replicate" in ds.data_vars:
        key = np.column_stack([np.asarray(ds["particle_replicate"].values, np.int64),
                               np.asarray(ds["particle_aggregate"].values, np.int64)])
        _, first = np.unique(key, axis=0, return_index=True)
        v = v[np.sort(first)]
    return v[np.isfinite(v)]


def sample_outlines(ds: xr.Dataset, set_index: int, replicate: int) -> tuple[list, np.ndarray]:
    """Outlines (list of (n_i, 2) arrays, mm) of one sample's particles and
    their indices on dim ``particle``, from the store's ragged arrays
    (``vertex_x/vertex_y``, ``particle_vertex_start``, ``particle_n_vertices``).
    Empty when the Dataset carries no outlines."""
    need = ("vertex_x", "vertex_y", "particle_vertex_start", "particle_n_vertices", "particle_set", "particle_replicate")
    if not all(k in ds.variables for k in need):
        return [], np.zeros(0, np.int64)
    sel = np.flatnonzero((ds["particle_set"].values == set_index) & (ds["particle_replicate"].values == replicate))
    x, y = ds["vertex_x"].values, ds["vertex_y"].values
    st, nv = ds["particle_vertex_start"].values, ds["particle_n_vertices"].values
    return [np.column_stack([x[st[j]: st[j] + nv[j]], y[st[j]: st[j] + nv[j]]]) for j in sel], sel


def sample_window(ds: xr.Dataset, set_index: int, replicate: int):
    """(xmin, ymin, xmax, ymax) [mm] of one sample, or None when not stored."""
    names = [f"window_{n}" for n in ("xmin", "ymin", "xmax", "ymax")]
    if not all(n in ds.data_vars for n in names):
        return None
    w = tuple(float(ds[n].isel(set=set_index, replicate=replicate).values) for n in names)
    return w if all(np.isfinite(w)) else None


def reference_temperature(ds: xr.Dataset) -> xr.Dataset:
    """The slice of a master-curve Dataset at the mortar's reference temperature (where the reduced
    frequency is the frequency), its ``reference_temperature`` attribute in degree C; the temperature
    nearest to it when the grid lacks it."""
    fr, f = ds["reduced_frequency"].values, ds["frequency"].values[None, :]
    k = int(np.argmin(np.abs(np.log10(fr / f)).max(axis=1)))
    out = ds.isel(temperature=k).drop_vars("reduced_frequency")
    out.attrs["reference_temperature"] = float(ds["temperature"].values[k])
    return out
