"""Parameter sets of a study: full grid, explicit list, Latin hypercube, Sobol.

A parameter set is the base study sections with some leaf fields overridden
(``deposition.friction = 0.35``). Each set is re-validated by the schema, so an
out-of-range grid value is reported with its path
(``parameters.values.deposition.friction[2]``).

Design choices (Assumption): LHS/Sobol sample the unit hypercube with
``scipy.stats.qmc`` (seeded by ``parameters.seed``, scrambled) and scale
linearly to ``[low, high]``; an integer-typed field receives the rounded value
(the schema would reject a float there).
"""
from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from ..errors import ConfigError
from .schema import VARIABLE_SECTIONS, GridSets, ListSets, QmcSets, Study, to_config_error


@dataclass(frozen=True)
class ParameterSet:
    """One parameter set.

    Attributes
    ----------
    index : int
        Position in the study (dim ``set``).
    overrides : dict
        Dotted path -> value of the varied parameters (canonical, validated).
    resolved : dict
        Sections mixture, deposition, coating, fem (JSON-able, validated).
    """

    index: int
    overrides: dict
    resolved: dict


def _leaf_paths(study: Study) -> dict[str, object]:
    """Every variable leaf path -> current value (fem.frequencies, fem.temperatures and fem.shift excluded:
    they are the dims of the modulus)."""
    out = {}

    def walk(prefix, d):
        for k, v in d.items():
            p = f"{prefix}.{k}"
            if isinstance(v, dict):
                walk(p, v)
            else:
                out[p] = v

    base = study.model_dump(mode="json")
    for sec in VARIABLE_SECTIONS:
        walk(sec, base[sec])
    out.pop("fem.frequencies", None)
    for k in [k for k in out if k == "fem.temperatures" or k.startswith("fem.shift.")]:
        del out[k]  # the temperature grid is a dim, and its shift goes with it
    # gradation may be a table; varying it whole is allowed
    out.setdefault("mixture.gradation", base["mixture"]["gradation"])
    return out


def _check_path(study: Study, path: str, where: str) -> None:
    valid = _leaf_paths(study)
    if path not in valid:
        raise ConfigError(where, path, "a dotted parameter path; valid paths: " + ", ".join(sorted(valid)))


def _set(d: dict, path: str, value) -> None:
    parts = path.split(".")
    cur = d
    for p in parts[:-1]:
        if cur.get(p) is None:
            cur[p] = {}
        cur = cur[p]
    cur[parts[-1]] = value


def _get(d: dict, path: str):
    cur = d
    for p in path.split("."):
        cur = cur[p]
    return cur


def _resolve(study: Study, overrides: dict, where: dict[str, str]) -> ParameterSet:
    """Apply overrides to the base study and validate; ``where`` maps path -> error location."""
    base = study.model_dump(mode="json")
    data = {k: copy.deepcopy(base[k]) for k in VARIABLE_SECTIONS}
    for path, value in overrides.items():
        _set(data, path, value)
    try:
        full = Study.model_validate({**{k: base[k] for k in ("name", "seed", "replicates", "outputs")}, **data})
    except ValidationError as exc:
        err = to_config_error(exc)
        for path, loc in where.items():
            if err.field == path or err.field.startswith(path + "."):
                raise ConfigError(loc, err.value, err.allowed, err.hint) from None
        raise ConfigError(f"parameters ({', '.join(where.values())})", err.value,
                          f"{err.field}: {err.allowed}", err.hint) from None
    dumped = full.model_dump(mode="json")
    resolved = {k: dumped[k] for k in VARIABLE_SECTIONS}
    canon = {p: _get(resolved, p) for p in overrides}
    return ParameterSet(index=-1, overrides=canon, resolved=resolved)


def _unit_design(ps: QmcSets) -> np.ndarray:
    from scipy.stats import qmc

    d = len(ps.ranges)
    if ps.method == "lhs":
        eng = qmc.LatinHypercube(d=d, rng=np.random.default_rng(ps.seed))
    else:
        eng = qmc.Sobol(d=d, scramble=True, rng=np.random.default_rng(ps.seed))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Sobol balance warning for n not a power of 2
        return eng.random(ps.n)


def parameter_sets(study: Study) -> list[ParameterSet]:
    """The study's parameter sets, in canonical order (dim ``set``)."""
    ps = study.parameters
    raw: list[tuple[dict, dict]] = []  # (overrides, path -> error location)
    if ps is None:
        raw = [({}, {})]
    elif isinstance(ps, GridSets):
        for p in ps.values:
            _check_path(study, p, f"parameters.values.{p}")
        keys = list(ps.values)
        for combo in itertools.product(*(range(len(ps.values[k])) for k in keys)):
            ov = {k: ps.values[k][i] for k, i in zip(keys, combo)}
            raw.append((ov, {k: f"parameters.values.{k}[{i}]" for k, i in zip(keys, combo)}))
    elif isinstance(ps, ListSets):
        for j, s in enumerate(ps.sets):
            if not s:
                raise ConfigError(f"parameters.sets[{j}]", s, "a non-empty mapping {dotted path: value}")
            for p in s:
                _check_path(study, p, f"parameters.sets[{j}].{p}")
            raw.append((dict(s), {k: f"parameters.sets[{j}].{k}" for k in s}))
    elif isinstance(ps, QmcSets):
        for p in ps.ranges:
            _check_path(study, p, f"parameters.ranges.{p}")
        u = _unit_design(ps)
        base = study.model_dump(mode="json")
        for j in range(ps.n):
            ov = {}
            for c, (p, (lo, hi)) in enumerate(ps.ranges.items()):
                val = float(lo + (hi - lo) * u[j, c])
                if isinstance(_get(base, p), int) and not isinstance(_get(base, p), bool):
                    val = int(round(val))
                ov[p] = val
            raw.append((ov, {k: f"parameters.ranges.{k} (set {j})" for k in ov}))
    out = []
    for i, (ov, where) in enumerate(raw):
        s = _resolve(study, ov, where)
        out.append(ParameterSet(index=i, overrides=s.overrides, resolved=s.resolved))
    return out


def varied_paths(sets: list[ParameterSet]) -> list[str]:
    """Dotted paths varied by at least one set, in first-seen order."""
    seen: dict[str, None] = {}
    for s in sets:
        for p in s.overrides:
            seen.setdefault(p, None)
    return list(seen)


def coord_names(paths: list[str]) -> dict[str, str]:
    """Dataset coordinate name of each varied path: its last component, or the
    underscore-joined path where last components clash (``deposition.film`` vs ...)."""
    last = [p.split(".")[-1] for p in paths]
    return {p: (n if last.count(n) == 1 else p.replace(".", "_")) for p, n in zip(paths, last)}
