"""Identities and seeds: canonical JSON, sha256 hashes, SeedSequence derivation.

* A sample's identity is the sha256 of the canonical JSON of its resolved
  parameters (mixture, deposition, coating, fem, outputs) and its replicate
  number; it does not depend on the set's position, the worker or the order.
* Each stage result has a key: the sha256 of its stage name, its own inputs
  (parameters) and the key of the stage it consumes. The stage's random seed is
  ``SeedSequence([study seed, *key words])``, so it is reproducible from the
  key alone.
* Common random numbers: the generate key depends only on (study seed,
  mixture, box, window, replicate), so replicate r draws the same aggregate set
  in every parameter set that shares the mixture and box (the paper dropped the
  same three sets with every (Phi, DH)).
"""
from __future__ import annotations

import hashlib
import json
import math

import numpy as np

#: bump when a stage's cached format or meaning changes (the history is in the commit log)
CACHE_VERSION = 10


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


def stage_keys(study_seed: int, inputs: dict, frequencies) -> dict:
    """Cache keys of every stage of one sample, from :func:`stage_inputs`.

    Returns ``{"generate": k, "deposit": k, "measure": k, "mesh": k,
    "solve": {frequency: k}}``.
    """
    v = CACHE_VERSION
    k_gen = digest({"stage": "generate", "v": v, "seed": int(study_seed), "params": inputs["generate"]})
    k_dep = digest({"stage": "deposit", "v": v, "input": k_gen, "params": inputs["deposit"]})
    k_meas = digest({"stage": "measure", "v": v, "input": k_dep, "params": inputs["measure"]})
    k_mesh = digest({"stage": "mesh", "v": v, "input": k_dep, "params": inputs["mesh"]})
    k_solve = {float(f): digest({"stage": "solve", "v": v, "input": k_mesh, "params": inputs["solve"],
                                 "frequency": float(f)}) for f in frequencies}
    return {"generate": k_gen, "deposit": k_dep, "measure": k_meas, "mesh": k_mesh, "solve": k_solve}
