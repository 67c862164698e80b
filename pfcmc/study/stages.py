"""The stage table: the one place where the runner meets the physics.

The runner only calls what a :class:`StageTable` holds; :func:`default_stages`
wires in the real stages (generator, deposition, metrics, mesh, FEM), imported
lazily inside each function so that importing the runner stays cheap and a
worker imports only what its sample needs. Tests inject fast fake stages (and
failing ones) through the same table.

Stage signatures (``params`` are the plain dicts of
:func:`pfcmc.study.identity.stage_inputs`; everything a stage reads is in its
params, so its cache key is complete):

* ``generate.compute(params, seed: SeedSequence) -> AggregateSet``
* ``deposit.compute(aggregates, params, seed: SeedSequence) -> Packing``
* ``measure.compute(packing, params) -> Metrics``
* ``mesh.compute(packing, params) -> Mesh``
* ``solve.compute(mesh, frequencies: list[float], params) -> list[dict]``:
  one dict per frequency, ``{"E_abs": MPa, "phase_angle": degree,
  "particle_stress": (n_polygons,) MPa or None}``

``encode(obj) -> (arrays, meta)`` and ``decode(arrays, meta) -> obj`` make a
result cacheable; a stage with ``encode=None`` is never cached.
Extractors turn results into plain store data: ``geometry(packing)``,
``scalars(metrics)`` and ``mechanical_floating(metrics, particle_stress)``.
"""
from __future__ import annotations

import copy
import functools
import json
import logging
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Stage:
    """One stage: how to compute its result and (optionally) how to cache it."""

    name: str
    compute: Callable
    encode: Callable[[Any], tuple[dict, dict]] | None = None
    decode: Callable[[dict, dict], Any] | None = None


@dataclass(frozen=True)
class StageTable:
    """Everything the runner calls. All callables must be picklable (module-level)."""

    generate: Stage
    deposit: Stage
    measure: Stage
    mesh: Stage
    solve: Stage
    #: packing -> {"coords" (N,2) mm, "offsets" (n+1,), "particle_ids" (n,), "size" (n,) mm,
    #:             "AI" (n,), "FI" (n,), "window" (4,) mm, "film" mm}
    geometry: Callable[[Any], dict]
    #: metrics -> {name: (value, units, long_name)}
    scalars: Callable[[Any], dict]
    #: (metrics, particle_stress (n,) MPa) -> FA_mech in %
    mechanical_floating: Callable[[Any, np.ndarray], float] | None = None
    #: (packing, path) -> None: write a picture of the microstructure
    picture: Callable[[Any, Any], None] | None = None
    #: packing -> {name: (value, units, long_name)}: how the deposition ended (settled, time, overlaps)
    deposit_scalars: Callable[[Any], dict] | None = None
    #: (stage name, stage inputs) -> the parameters the stage really runs with, fully resolved (its
    #: defaults and preset contents included): what its cache key holds; None: the inputs as written
    resolve: Callable[[str, dict], dict] | None = None

    def replaced(self, **changes) -> "StageTable":
        """A new table with some entries replaced (``stages.replaced(deposit=Stage(...))``)."""
        return replace(self, **changes)


# =========================================================================== real stages
def _gradation(spec):
    from ..aggregates.gradation import Gradation

    if spec == "fdot":
        return Gradation.fdot()
    return Gradation(tuple(spec["sieves"]), tuple(spec["passing"]), name=spec.get("name", ""))


def _shape(spec: dict):
    from ..aggregates.shapes import ShapeParams

    names = {f.name for f in fields(ShapeParams)}
    return ShapeParams(**{k: v for k, v in spec.items() if k in names})


def _generator_params(params: dict):
    mix = params["mixture"]
    kw = dict(gradation=_gradation(mix["gradation"]), cutoff=mix["cutoff"], shape=_shape(mix["shape"]),
              box=tuple(params["box"]))
    if mix.get("clearance") is not None:
        kw["clearance"] = mix["clearance"]
    return kw


def deposit_params(params):
    """DepositParams of a study's deposition section (a mapping of its fields; the others at the stage's
    defaults). The schema checks every deposition section with it, so the stage takes every value a
    study file may hold."""
    from ..deposition.engine import DepositParams

    return DepositParams(friction=params["friction"], restitution=params["restitution"], density=params["density"],
                         drop_height=params["drop_height"], film=params["film"],
                         box={"width": params["box"][0], "window": tuple(params["window"])})


def _deposit_params_of(params: dict):
    """The DepositParams that size the sets of a window (box and window; the rest at its defaults)."""
    from ..deposition.engine import DepositParams

    return DepositParams(box={"width": params["box"][0], "window": tuple(params["window"])})


def generate_real(params: dict, seed: np.random.SeedSequence):
    """Draw the aggregate set of one replicate, sized for the window
    (:func:`pfcmc.deposition.engine.first_set_area`, :func:`~pfcmc.deposition.engine.sized_set`)."""
    from ..aggregates.generator import GeneratorParams, generate
    from ..deposition.engine import first_set_area, sized_set

    return generate(sized_set(GeneratorParams(**_generator_params(params)),
                              first_set_area(_deposit_params_of(params))), seed)


def deposit_real(aggregates, params: dict, seed: np.random.SeedSequence):
    """Deposit the set; when the pile is short, draw bigger sets and retry, by the deposition stage's own
    rule (:func:`pfcmc.deposition.engine.make_packing`, which the CLI calls too). The retried sets are
    drawn with this stage's seed (derived from the deposit key), so they are reproducible; they are no
    longer common to every parameter set, which only happens for piles that came out short."""
    from ..aggregates.generator import GeneratorParams
    from ..deposition.engine import make_packing

    gen = GeneratorParams(**_generator_params(params["generate"]))
    return make_packing(gen, deposit_params(params["deposition"]), seed, first=aggregates)


def _metrics_params(params: dict):
    from ..microstructure.metrics import MetricsParams

    return MetricsParams(film=params["film"], contact_tol=params.get("contact_tol", 0.0))


def measure_real(packing, params: dict):
    from ..microstructure.metrics import measure

    return measure(packing, _metrics_params(params))


def _presets(name: str):
    from ..fem import presets

    return presets.PRESETS[name]


def _mesh_params(params: dict):
    mp, _ = _presets(params["preset"])
    # coating.closing (mm; absent or None: the mesh stage's default t / 2), coating.contact_gap (mm; absent:
    # the mesh stage's default)
    return replace(mp, film=params["film"], closing=params.get("closing"),
                   contact_gap=params.get("contact_gap", mp.contact_gap))


def mesh_real(packing, params: dict):
    from ..meshing.mesher import mesh

    return mesh(packing, _mesh_params(params))


def _fem_params(params: dict):
    _, fp = _presets(params["preset"])
    return replace(fp, plane=params["plane"], thickness=params["thickness"], top=params.get("top", fp.top))


@functools.lru_cache(maxsize=1024)
def _sized_generator(gen_inputs_json: str) -> dict:
    """The generator parameters a set's inputs resolve to (sized for its window), as plain data; the same
    for every replicate of a parameter set, so computed once per set when a study is planned."""
    from ..aggregates.generator import GeneratorParams
    from ..deposition.engine import first_set_area, sized_set

    gen_inputs = json.loads(gen_inputs_json)
    return asdict(sized_set(GeneratorParams(**_generator_params(gen_inputs)), first_set_area(_deposit_params_of(gen_inputs))))


def resolve_real(stage: str, inputs: dict) -> dict:
    """The parameter objects each real stage runs with, as plain data (every default and the preset's
    contents included): what the stage's cache key holds, so that a changed default is a new key."""
    def generator(gen_inputs):
        rest = json.dumps({k: v for k, v in gen_inputs.items() if k != "replicate"}, sort_keys=True)
        return {**copy.deepcopy(_sized_generator(rest)), "replicate": int(gen_inputs["replicate"])}

    p = inputs[stage]
    if stage == "generate":
        return generator(p)
    if stage == "deposit":
        return {"deposition": asdict(deposit_params(p["deposition"])), "generate": generator(p["generate"])}
    if stage == "measure":
        return asdict(_metrics_params(p))
    if stage == "mesh":
        return asdict(_mesh_params(p))
    if stage == "solve":
        return {**asdict(_fem_params(p)), "fields": bool(p.get("fields", False))}
    raise ValueError(f"unknown stage {stage!r}")


def solve_real(mesh, frequencies, params: dict) -> list[dict]:
    """|E*| and phase per frequency; with fields, the area-mean von Mises stress of
    each stone (MPa, indexed by particle id, NaN for stones not in the mesh)."""
    from ..fem.modulus import solve

    fp = _fem_params(params)
    fields_ = bool(params.get("fields", False))
    m = solve(mesh, list(frequencies), fp, fields=fields_)
    out = []
    for i in range(len(frequencies)):
        rec = {"E_abs": float(m.E_abs[i]), "phase_angle": float(m.phase_angle[i]), "particle_stress": None}
        if fields_ and m.particle_von_mises is not None:
            ids = np.asarray(m.particle_ids, np.int64)
            n = int(max(ids.max() + 1 if ids.size else 0, np.max(mesh.particle, initial=-1) + 1))
            ps = np.full(n, np.nan)
            ps[ids] = m.particle_von_mises[i]
            rec["particle_stress"] = ps
        out.append(rec)
    return out


def mechanical_floating_real(metrics, particle_stress) -> float:
    from ..microstructure.metrics import mechanical_floating

    r = mechanical_floating(metrics, particle_stress)
    if isinstance(r, dict):
        return float(r["FA_mech"])
    return float(getattr(r, "FA_mech", r))


# ---- codecs ---------------------------------------------------------------
def encode_aggregates(a):
    return a.to_arrays(), {"meta": {k: v for k, v in a.meta.items() if isinstance(v, (str, int, float, bool))}}


def decode_aggregates(arrays, meta):
    from ..aggregates.aggregate_set import AggregateSet

    a = AggregateSet.from_arrays(arrays)
    return replace(a, meta=dict(meta.get("meta", {})))


def encode_packing(p):
    from .. import geometry as geo

    coords, offsets = geo.to_ragged(p.polygons)
    arrays = {"coords": coords, "offsets": offsets, "particle_ids": p.particle_ids,
              "size": p.size, "AI": p.AI, "FI": p.FI}
    return arrays, {"window": list(p.window), "film": p.film, "box_width": p.box_width,
                    "diagnostics": asdict(p.diagnostics)}


def decode_packing(arrays, meta):
    from .. import geometry as geo
    from ..deposition.packing import DepositionDiagnostics, Packing

    return Packing(
        polygons=geo.from_ragged(arrays["coords"], arrays["offsets"]),
        particle_ids=arrays["particle_ids"],
        window=tuple(meta["window"]),
        film=float(meta["film"]),
        box_width=float(meta["box_width"]),
        diagnostics=DepositionDiagnostics(**meta["diagnostics"]),
        size=arrays["size"], AI=arrays["AI"], FI=arrays["FI"],
    )


def encode_mesh(m):
    arrays = {"points": m.points, "triangles": m.triangles, "phase": m.phase, "particle": m.particle,
              "dropped_particles": np.asarray(m.dropped_particles, np.int64)}
    info = {k: v for k, v in m.info.items() if isinstance(v, (str, int, float, bool))}
    return arrays, {"window": list(m.window), "dropped_area": float(m.dropped_area), "info": info}


def decode_mesh(arrays, meta):
    from ..meshing.mesher import Mesh

    return Mesh(points=arrays["points"], triangles=arrays["triangles"], phase=arrays["phase"],
                particle=arrays["particle"], window=tuple(meta["window"]),
                dropped_particles=arrays["dropped_particles"], dropped_area=meta["dropped_area"],
                info=dict(meta["info"]))


def encode_solve(rec: dict):
    arrays = {} if rec.get("particle_stress") is None else {"particle_stress": np.asarray(rec["particle_stress"], float)}
    return arrays, {"E_abs": rec["E_abs"], "phase_angle": rec["phase_angle"]}


def decode_solve(arrays, meta) -> dict:
    return {"E_abs": float(meta["E_abs"]), "phase_angle": float(meta["phase_angle"]),
            "particle_stress": arrays.get("particle_stress")}


def geometry_real(p) -> dict:
    arrays, meta = encode_packing(p)
    return {**arrays, "window": np.asarray(meta["window"], float), "film": float(meta["film"])}


def scalars_real(metrics) -> dict:
    return dict(metrics.scalars())


def deposit_scalars_real(packing) -> dict:
    """How the deposition of a sample ended, stored beside its metrics (a pile that hit the time cap
    unsettled is kept, and flagged by ``deposit_settled = 0``)."""
    d = packing.diagnostics
    return {
        "deposit_settled": (float(bool(d.settled)), "1", "1 if the pile met the settling rule, 0 if it hit the time cap"),
        "deposit_time": (float(d.simulated_time), "s", "simulated time of the deposition"),
        "deposit_residual_speed": (float(d.residual_speed), "mm s-1", "windowed mean speed at the end of the deposition"),
        "deposit_max_overlap": (float(d.max_overlap), "mm", "largest stone-stone penetration at the end"),
        "deposit_attempts": (float(d.n_attempts), "1", "aggregate sets drawn until the pile was tall enough"),
    }


def picture_real(packing, path) -> None:
    """PNG of the stones of the pile with the window outline (:func:`pfcmc.plots.deposit.save_packing_png`)."""
    from ..plots.deposit import save_packing_png

    save_packing_png(packing, path, color_by="window", dpi=100)


def default_stages() -> StageTable:
    """The real pipeline (generator A, deposition B, metrics C, mesh D1, FEM D2)."""
    return StageTable(
        generate=Stage("generate", generate_real, encode_aggregates, decode_aggregates),
        deposit=Stage("deposit", deposit_real, encode_packing, decode_packing),
        measure=Stage("measure", measure_real),
        mesh=Stage("mesh", mesh_real, encode_mesh, decode_mesh),
        solve=Stage("solve", solve_real, encode_solve, decode_solve),
        geometry=geometry_real,
        scalars=scalars_real,
        mechanical_floating=mechanical_floating_real,
        picture=picture_real,
        deposit_scalars=deposit_scalars_real,
        resolve=resolve_real,
    )
