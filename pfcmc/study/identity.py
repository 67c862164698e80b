"""Identities and seeds: canonical JSON, sha256 hashes, SeedSequence derivation.

* A sample's identity is the sha256 of the canonical JSON of its resolved
  parameters (mixture, deposition, coating, fem, outputs) and its replicate
  number; it does not depend on the set's position, the worker or the order.
* Each stage result has a key: the sha256 of its stage name, its fully resolved
  parameters, its code and library versions (:func:`stage_fingerprint`) and the
  key of the stage it consumes. The stage's random seed is
  ``SeedSequence([study seed, *key words])`` of its seed key
  (:func:`seed_keys`: parameters as written, no code), so it is reproducible
  from the study alone and survives an edit of the code.
* Common random numbers: the generate key depends only on (study seed,
  mixture, box, window, replicate), so replicate r draws the same aggregate set
  in every parameter set that shares the mixture and box (the paper dropped the
  same three sets with every (Phi, DH)).
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
from pathlib import Path

import numpy as np

#: the source of each stage (paths under pfcmc/): a stage's key holds a digest of these files, so that a
#: change of its code never reuses a result of the old one (no hand-bumped cache version)
STAGE_CODE = {
    "generate": ("aggregates", "geometry.py", "units.py"),
    "deposit": ("aggregates", "deposition", "geometry.py", "units.py", "microstructure/coating.py"),
    "measure": ("microstructure", "geometry.py"),
    "mesh": ("meshing", "microstructure/coating.py", "fem/presets.py", "geometry.py"),
    "solve": ("fem", "meshing/mesher.py"),
}
#: the libraries whose versions can change a stage's result (absent ones are recorded as absent)
STAGE_LIBRARIES = {
    "generate": ("numpy", "scipy", "shapely"),
    "deposit": ("numpy", "pymunk", "shapely"),
    "measure": ("numpy", "shapely"),
    "mesh": ("numpy", "shapely", "gmsh"),
    "solve": ("numpy", "scipy", "scikit-fem", "mkl", "pymetis"),
}


@functools.lru_cache(maxsize=None)
def stage_fingerprint(stage: str) -> str:
    """sha256 of a stage's source files (:data:`STAGE_CODE`) and of the versions of its libraries
    (:data:`STAGE_LIBRARIES`): part of the stage's cache key. Computed once per process."""
    from importlib.metadata import PackageNotFoundError, version

    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in STAGE_CODE[stage]:
        path = root / rel
        files = sorted(path.rglob("*.py")) + sorted(path.rglob("*.pyx")) if path.is_dir() else [path]
        for f in files:
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    for lib in STAGE_LIBRARIES[stage]:
        try:
            v = version(lib)
        except PackageNotFoundError:
            v = "absent"
        h.update(f"{lib}={v};".encode())
    return h.hexdigest()


def _canon(obj):
    if isinstance(obj, dict):
        return {str(k): _canon(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_canon(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        if not math.isfinite(f):
            raise ValueError(f"non-finite number {f} in an identity")
        return f
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def canonical_json(obj) -> str:
    """Deterministic JSON text: sorted keys, no spaces, shortest float repr."""
    return json.dumps(_canon(obj), sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def digest(obj) -> str:
    """sha256 hex digest of the canonical JSON of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()


def sample_id(resolved: dict, outputs: dict, replicate: int) -> str:
    """Identity of a sample (hex sha256)."""
    return digest({"params": resolved, "outputs": outputs, "replicate": int(replicate)})


def seed_sequence(study_seed: int, key: str) -> np.random.SeedSequence:
    """SeedSequence derived from the study seed and a hex key (first 128 bits)."""
    words = [int(key[i: i + 8], 16) for i in range(0, 32, 8)]
    return np.random.SeedSequence([int(study_seed), *words])


def stage_inputs(resolved: dict, outputs: dict, replicate: int) -> dict:
    """Exactly what each stage reads (its cache key covers this and its input's key).

    generate: mixture, box, window, replicate; deposit: the deposition section
    and the generate inputs (to draw a bigger set when the pile is short);
    measure: film thickness; mesh: film thickness, contact layer, preset and
    (when set) the closing radius; solve: the fem
    section without frequencies, plus whether stress fields are wanted.
    """
    mix, dep, coat, fem = resolved["mixture"], resolved["deposition"], resolved["coating"], resolved["fem"]
    gen = {"mixture": mix, "box": list(dep["box"]), "window": list(dep["window"]), "replicate": int(replicate)}
    return {
        "generate": gen,
        # the policy for unsettled piles is the runner's, not the deposition's: it is not in the pile's key
        "deposit": {"deposition": {k: v for k, v in dep.items() if k != "on_unsettled"}, "generate": gen},
        "measure": {"film": coat["thickness"], "contact_tol": coat.get("contact_tol", 0.0)},
        # coating.closing enters the mesh key only when set, so default identities are unchanged
        "mesh": {"film": coat["thickness"], "preset": fem["preset"], "contact_gap": coat["contact_gap"],
                 **({"closing": coat["closing"]} if coat.get("closing") is not None else {})},
        # a solve at a reduced frequency is the same whatever temperature and shift led to it
        "solve": {**{k: fem[k] for k in sorted(fem) if k not in ("frequencies", "temperatures", "shift")},
                  "fields": bool(outputs.get("fields", False))},
    }


def seed_keys(study_seed: int, inputs: dict) -> dict:
    """The keys the stages' random seeds derive from (:func:`seed_sequence`): the stage's inputs as the study
    writes them and the key of the stage before, without the code or library versions, so that an edit of
    the code or an upgrade does not redraw the aggregate sets. ``{"generate": k, "deposit": k}``."""
    v = SEED_DERIVATION
    k_gen = digest({"stage": "generate", "v": v, "seed": int(study_seed), "params": inputs["generate"]})
    k_dep = digest({"stage": "deposit", "v": v, "input": k_gen, "params": inputs["deposit"]})
    return {"generate": k_gen, "deposit": k_dep}


#: a constant of the seed derivation, frozen: a study draws the aggregate sets it drew when its results were
#: published (changing it would redraw every set)
SEED_DERIVATION = 10


def stage_keys(study_seed: int, inputs: dict, frequencies, resolve=None) -> dict:
    """Cache keys of every stage of one sample, from :func:`stage_inputs`.

    A key digests the stage's name, its fingerprint (:func:`stage_fingerprint`: its code and library
    versions), the key of the stage it consumes and its parameters: ``resolve(stage, inputs)``, the
    parameter objects the stage really runs with (defaults and preset contents included), when the stage
    table gives one, else the inputs as written. Returns ``{"generate": k, "deposit": k, "measure": k,
    "mesh": k, "solve": {frequency: k}}``.
    """
    def params(stage):
        return resolve(stage, inputs) if resolve is not None else inputs[stage]

    def key(stage, **kw):
        return digest({"stage": stage, "code": stage_fingerprint(stage), "params": params(stage), **kw})

    k_gen = key("generate", seed=int(study_seed))
    k_dep = key("deposit", input=k_gen)
    k_meas = key("measure", input=k_dep)
    k_mesh = key("mesh", input=k_dep)
    solve = params("solve")
    # the frequencies are solved together (one sweep), and a sweep's result at one frequency depends on the
    # others within its certified tolerance: the key holds the whole group, so a cached value is only ever
    # the one this very group gives (fresh, resumed, repaired or shared-cache runs agree bit for bit)
    group = sorted(float(f) for f in frequencies)
    k_solve = {float(f): digest({"stage": "solve", "code": stage_fingerprint("solve"), "input": k_mesh,
                                 "params": solve, "frequency": float(f), "group": group}) for f in frequencies}
    return {"generate": k_gen, "deposit": k_dep, "measure": k_meas, "mesh": k_mesh, "solve": k_solve}
