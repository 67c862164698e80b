"""Study file schema (pydantic v2): what a ``studies/*.yaml`` file may contain.

Every field documents its unit in its description (mm, N, MPa, s, Hz, degree,
kg/m^3 for the user-facing density). Unknown keys are rejected
(``extra="forbid"``); a :class:`pydantic.ValidationError` is turned into a
:class:`pfcmc.errors.ConfigError` naming the dotted field path, the value and
what is allowed (for unknown keys: the list of valid keys).

A study file::

    name: quick                 # results/<name>/ and <name>.nc
    seed: 2026                  # study seed (int >= 0)
    replicates: 2               # random microstructures per parameter set
    mixture: {...}              # gradation, cut-off, shape controls (generator)
    deposition: {...}           # Phi, DH, restitution, density, box, window, film
    coating: {thickness: 0.06}  # mortar film and the layer between touching stones, mm
    fem: {preset: draft, plane: stress, thickness: 100, frequencies: [10]}
    outputs: {metrics: true, modulus: true, fields: false, pictures: false}
    parameters:                 # parameter sets (default: one set, the base values)
      method: grid              # grid | list | lhs | sobol
      values: {deposition.friction: [0.0, 0.4], deposition.drop_height: [0, 10]}
"""
from __future__ import annotations

import re
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, PrivateAttr, Tag, ValidationError,
                      field_validator, model_serializer, model_validator)

from ..microstructure.coating import DEFAULT_CONTACT_GAP_MM
from ..errors import ConfigError


class _Model(BaseModel):
    # strict: a YAML true, or the string "5", is not a number (an int is a float, a list is a pair)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _pair(v):
    """A YAML list of two numbers as the (a, b) tuple a strict model wants."""
    return tuple(v) if isinstance(v, list) else v


#: two numbers, from a YAML list
Pair = Annotated[tuple[float, float], BeforeValidator(_pair)]


# --------------------------------------------------------------------------- mixture
class GradationTable(_Model):
    """A sieve table (cumulative % passing)."""

    sieves: list[float] = Field(description="sieve openings, mm, strictly descending, > 0")
    passing: list[float] = Field(description="cumulative passing at each sieve, %, in [0, 100], non-increasing")
    name: str = Field("", description="label of the gradation (no unit)")

    @model_validator(mode="after")
    def _table(self):
        s, p = self.sieves, self.passing
        if len(s) < 2:
            raise ValueError(f"at least two sieves (got {len(s)})")
        if len(p) != len(s):
            raise ValueError(f"one passing value per sieve ({len(s)} sieves, {len(p)} passing values)")
        if min(s) <= 0:
            raise ValueError(f"sieve openings > 0 mm (got {min(s)})")
        for a, b in zip(s, s[1:]):
            if a <= b:
                raise ValueError(f"sieves listed from the largest opening down, strictly (got {a} then {b} mm)")
        for si, pi in zip(s, p):
            if not 0 <= pi <= 100:
                raise ValueError(f"passing in [0, 100] % (got {pi} % at the {si} mm sieve)")
        for (s1, a), (s2, b) in zip(zip(s, p), zip(s[1:], p[1:])):
            if b > a:
                raise ValueError(
                    f"cumulative passing that does not increase as the sieve gets smaller "
                    f"(got {a} % at {s1} mm, then {b} % at {s2} mm)"
                )
        return self


#: the gradation tables pfcmc ships, by name
GRADATION_NAMES = ("fdot",)


def _named_gradation(v):
    """A gradation named by a string: one of :data:`GRADATION_NAMES`."""
    if not isinstance(v, str) or v not in GRADATION_NAMES:
        raise ValueError(
            f"a gradation pfcmc ships ({', '.join(map(repr, GRADATION_NAMES))}: FDOT 2018) "
            "or a sieve table {sieves: [mm], passing: [%]}"
        )
    return v


def _gradation_kind(v) -> str:
    """Which form a gradation is given in: a table's name (a string) or a sieve table (anything else)."""
    return "table" if isinstance(v, (dict, GradationTable)) else "named"


#: a gradation: the name of a table pfcmc ships, or a sieve table; the form decides which rule applies,
#: so a bad table is told what is wrong with it (not that it is not the string 'fdot')
Gradation = Annotated[
    Union[Annotated[str, BeforeValidator(_named_gradation), Tag("named")], Annotated[GradationTable, Tag("table")]],
    Discriminator(_gradation_kind),
]


class ShapeSpec(_Model):
    """Shape controls of the microstructure generator (the paper, MG)."""

    kind: Literal["polygon", "disk"] = Field("polygon", description="'polygon' (MG aggregates) or 'disk' (circles)")
    v_min: int = Field(7, ge=3, description="fewest vertices per polygon (count)")
    v_max: int = Field(15, ge=3, description="most vertices per polygon (count)")
    r_min: float = Field(0.38, gt=0, description="smallest vertex radius of the unit shape (1, scaled by sieve size)")
    r_max: float = Field(0.6, gt=0, description="largest vertex radius of the unit shape (1, scaled by sieve size)")
    elong: float = Field(2.6, ge=0, description="elongation: x scaled by f in [1, 1 + elong] (1)")

    @model_validator(mode="after")
    def _ranges(self):
        if self.v_min > self.v_max:
            raise ValueError(f"v_min = {self.v_min} must be <= v_max = {self.v_max}")
        if self.r_min >= self.r_max:
            raise ValueError(f"r_min = {self.r_min} must be < r_max = {self.r_max}")
        return self


class ShapeTargets(_Model):
    """Target morphology pdfs, the study-file form of :class:`pfcmc.aggregates.fitting.ShapeTargets` (same
    fields): AI normal, FI log-normal; a field left out takes the default targets' value. Used by shape
    fitting (:meth:`to_targets`), not by ``run``."""

    ai_mean: float | None = Field(None, gt=0, description="mean angularity index AI (rad)")
    ai_std: float | None = Field(None, gt=0, description="standard deviation of AI (rad)")
    fi_median: float | None = Field(None, gt=0, description="median form index FI (1)")
    fi_sigma: float | None = Field(None, gt=0, description="standard deviation of ln(FI) (1)")

    def to_targets(self):
        """The :class:`pfcmc.aggregates.fitting.ShapeTargets` these fields give over the default targets."""
        from dataclasses import replace

        from ..aggregates.fitting import DEFAULT_TARGETS

        return replace(DEFAULT_TARGETS, **{k: v for k, v in self.model_dump().items() if v is not None})


class Mixture(_Model):
    """Coarse-aggregate mixture: what the generator draws."""

    gradation: Gradation = Field(
        "fdot", description="'fdot' (FDOT 2018 table of the paper) or a sieve table {sieves [mm], passing [%]}"
    )
    cutoff: float = Field(1.18, gt=0, description="coarse/fine cut-off sieve, mm (particles retained on it are stones)")
    shape: ShapeSpec = Field(default_factory=ShapeSpec, description="shape controls of the generator")
    targets: ShapeTargets | None = Field(None, description="shape targets for calibration (ignored by run)")
    clearance: float | None = Field(
        None, ge=0, description="minimum gap between particles when placed in the box, mm (None: generator default)"
    )


# --------------------------------------------------------------------------- deposition
class Deposition(_Model):
    """Gravity deposition (DEM) inputs (the paper)."""

    friction: float = Field(0.4, ge=0, le=5, description="inter-particle friction coefficient Phi (1)")
    drop_height: float = Field(0.0, ge=0, description="drop height DH, mm")
    restitution: float = Field(0.3, ge=0, le=1, description="restitution coefficient (1)")
    density: float = Field(1000.0, gt=0, description="aggregate density, kg/m^3")
    box: Pair = Field((100.0, 300.0), description="generation/deposition box (width, height), mm")
    window: Pair = Field((100.0, 150.0), description="sawn microstructure window (width, height), mm")
    film: float = Field(
        0.0, ge=0, lt=5,
        description="contact radius of the stones in the engine, mm (0, the default: bare stones dropped, coated "
        "afterwards with coating.thickness, the paper's procedure; coating.thickness: the coated-contact route, "
        "stones rest about two films apart)",
    )

    on_unsettled: Literal["keep", "fail"] = Field(
        "keep", description="a pile that hits the time cap without meeting the settling rule: 'keep' it (the "
        "default; the sample is done and flagged deposit_settled = 0) or 'fail' the sample with that reason")

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # the default policy is left out of the dump: it decides nothing about a pile's geometry, so
        # studies that do not set it keep their sample identities and cached piles
        d = handler(self)
        if isinstance(d, dict) and d.get("on_unsettled") == "keep":
            del d["on_unsettled"]
        return d

    @field_validator("box", "window")
    @classmethod
    def _positive(cls, v):
        if not (v[0] > 0 and v[1] > 0):
            raise ValueError("width and height must be > 0 mm")
        return v

    @model_validator(mode="after")
    def _fits(self):
        if self.window[0] > self.box[0]:
            raise ValueError(f"window width {self.window[0]} mm exceeds the box width {self.box[0]} mm")
        from .stages import deposit_params

        try:  # the deposition stage owns the limits: every value the schema takes, the stage takes
            deposit_params(self.model_dump())
        except ConfigError as exc:
            name = {"deposit.box.width": "box", "deposit.box.window": "window"}.get(exc.field, exc.field)
            raise ValueError(f"{name.removeprefix('deposit.')} = {exc.value!r}: expected {exc.allowed}") from None
        return self


class Coating(_Model):
    """Mortar film around every stone."""

    thickness: float = Field(0.06, gt=0, lt=10, description="mortar film thickness t, mm (paper: 0.060)")
    contact_tol: float = Field(
        0.0, ge=0, lt=10,
        description="contact tolerance, mm: two stones are in contact where their gap is <= 2 t + contact_tol "
        "(0: where the films meet; see pfcmc.microstructure.metrics.contact_tolerance_sensitivity)",
    )
    closing: float | None = Field(
        None, ge=0, lt=10,
        description="radius of the mortar meniscus filled where two films meet (morphological closing of the film "
        "union inside the bridge zones of the mesh stage), mm; None: t / 2. 0: films only, no meniscus. "
        "A physical choice, not a fidelity knob: |E*| depends strongly on it (results/closing_radius.md). "
        "To vary it in `parameters`, give a base value here (an unset closing is not a parameter path)",
    )

    contact_gap: float = Field(
        DEFAULT_CONTACT_GAP_MM, ge=0, lt=1,
        description="thickness of the mortar layer left between two stones that touch after a bare-stone "
        "deposition, mm (one binder film; pfcmc.microstructure.coating.DEFAULT_CONTACT_GAP_MM). 0: touching stones stay "
        "touching (a zero-thickness wedge the mesh cannot fill); else at least 4 x the mesh snap grid and "
        "below 2 x thickness",
    )

    @model_validator(mode="after")
    def _layer_fits(self):
        from ..meshing.mesher import MeshParams

        try:  # the mesh stage owns the limits
            MeshParams(film=self.thickness, contact_gap=self.contact_gap)
        except ConfigError as exc:
            raise ValueError(f"contact_gap = {self.contact_gap!r}: expected {exc.allowed}") from None
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # An unset closing is left out of the dump, so that a study which does
        # not set it keeps the sample identities (sha256 of the dumped
        # sections) it had before the field existed.
        d = handler(self)
        if isinstance(d, dict) and d.get("closing", 0) is None:
            del d["closing"]
        return d


#: named test-temperature grids, degree C: the master-curve temperatures of AASHTO R 84 / T 342, and a
#: smaller one for routine studies
TEMPERATURE_GRIDS = {"aashto": (-10.0, 4.4, 21.1, 37.8, 54.4), "routine": (4.4, 21.1, 37.8)}


class Fem(_Model):
    """FEM dynamic-modulus test."""

    preset: Literal["draft", "standard", "fine", "reference"] = Field(
        "standard", description="mesh/solver fidelity preset (pfcmc.fem.presets.PRESETS)"
    )
    plane: Literal["strain", "stress"] = Field("stress", description="2D condition: plane 'stress' or 'strain'")
    thickness: float = Field(100.0, gt=0, description="out-of-plane thickness, mm (plane stress)")
    top: Literal["platen", "traction"] = Field(
        "platen", description="loading of the top edge: 'platen' (a rigid platen, as in the laboratory) or "
        "'traction' (a uniform pressure on its material; pfcmc.fem.modulus.FemParams says why the platen)")
    frequencies: list[float] = Field([10.0], min_length=1, description="loading frequencies, Hz (> 0, distinct)")
    temperatures: list[float] | Literal["aashto", "routine"] | None = Field(
        None, description="test temperatures, degree C, or a grid: 'aashto' (-10, 4.4, 21.1, 37.8, 54.4) or "
        "'routine' (4.4, 21.1, 37.8); None: the mortar's reference temperature only. Needs fem.shift: every "
        "(temperature, frequency) is solved at its reduced frequency (pfcmc.fem.shift)")
    shift: dict[str, Any] | None = Field(
        None, description="shift factor of the mortar, {model: wlf, C1, C2 (degree C), T_ref (degree C)}, "
        "{model: arrhenius, Ea (kJ/mol), T_ref} or {model: polynomial, a1, a2, T_ref}; pfcmc.fem.shift."
        "EXAMPLE_SHIFT is an example for asphalt binders, not a property of the paper's mortar")

    @field_validator("frequencies")
    @classmethod
    def _freqs(cls, v):
        if any(not (f > 0) for f in v):
            raise ValueError("frequencies must be > 0 Hz")
        if len(set(v)) != len(v):
            raise ValueError("frequencies must be distinct")
        return sorted(v)

    @model_validator(mode="after")
    def _master(self):
        if (self.temperatures is None) != (self.shift is None):
            raise ValueError("temperatures = "
                             f"{self.temperatures!r}: expected both fem.temperatures and fem.shift, or neither "
                             "(the paper gives no shift factor: a study states it)")
        if self.temperatures is not None:
            from ..fem.shift import reduced_frequencies, shift_from

            T = self.temperature_list
            if len(set(T)) != len(T):
                raise ValueError(f"temperatures = {T!r}: expected distinct temperatures")
            try:
                reduced_frequencies(shift_from(self.shift), T, self.frequencies)
            except ConfigError as exc:
                raise ValueError(f"{exc.field.removeprefix('fem.')} = {exc.value!r}: expected {exc.allowed}") from None
        return self

    @property
    def temperature_list(self) -> list[float] | None:
        """The test temperatures in degree C (a named grid expanded), ascending; None without."""
        if self.temperatures is None:
            return None
        if isinstance(self.temperatures, str):
            return list(TEMPERATURE_GRIDS[self.temperatures])
        return sorted(float(t) for t in self.temperatures)

    def reduced_grid(self):
        """(n_T, n_f) reduced frequencies [Hz] of the (temperature, frequency) grid; None without
        temperatures."""
        if self.temperatures is None:
            return None
        from ..fem.shift import reduced_frequencies, shift_from

        return reduced_frequencies(shift_from(self.shift), self.temperature_list, self.frequencies)

    def solve_frequencies(self) -> tuple[float, ...]:
        """The frequencies the FE stage solves at, Hz: the study's, or the distinct reduced frequencies of
        its (temperature, frequency) grid (the mortar at its reference temperature)."""
        grid = self.reduced_grid()
        if grid is None:
            return tuple(float(f) for f in self.frequencies)
        return tuple(sorted({float(f) for f in grid.ravel()}))

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # without temperatures the section dumps as before they existed: identities and caches unchanged
        d = handler(self)
        if isinstance(d, dict) and d.get("temperatures") is None and d.get("shift") is None:
            d.pop("temperatures", None)
            d.pop("shift", None)
        return d


class Outputs(_Model):
    """What to compute and keep: only these stages run."""

    metrics: bool = Field(True, description="microstructure metrics (AV, CN, FA, ACL, theta_N, fabric)")
    modulus: bool = Field(True, description="|E*| and phase angle at every frequency (meshes and solves)")
    fields: bool = Field(False, description="per-particle mean stress (MPa) and FA_mech (%) (needs modulus)")
    pictures: bool = Field(False, description="a PNG of every microstructure in <out>/pictures/")

    @model_validator(mode="after")
    def _needs(self):
        if self.fields and not self.modulus:
            raise ValueError("fields: true needs modulus: true (stresses come from the FEM solve)")
        if not (self.metrics or self.modulus or self.pictures):
            raise ValueError("nothing to compute: enable at least one of metrics, modulus, pictures")
        return self


# --------------------------------------------------------------------------- parameter sets
#: sections whose leaf fields may be varied across parameter sets
VARIABLE_SECTIONS = ("mixture", "deposition", "coating", "fem")


class GridSets(_Model):
    """Full factorial grid: the Cartesian product of the listed values (first key varies slowest)."""

    method: Literal["grid"] = Field(description="'grid': full factorial over 'values'")
    values: dict[str, list[Any]] = Field(
        min_length=1, description="dotted parameter path (e.g. 'deposition.friction') -> list of values (its units)"
    )

    @field_validator("values")
    @classmethod
    def _non_empty(cls, v):
        for k, vals in v.items():
            if len(vals) == 0:
                raise ValueError(f"grid for {k!r} is empty: give at least one value")
        return v


class ListSets(_Model):
    """Explicit list of parameter sets (each a mapping dotted path -> value)."""

    method: Literal["list"] = Field(description="'list': the parameter sets given in 'sets'")
    sets: list[dict[str, Any]] = Field(min_length=1, description="list of {dotted path: value (its units)}")


class QmcSets(_Model):
    """Latin hypercube ('lhs') or scrambled Sobol ('sobol') design over ranges (scipy.stats.qmc)."""

    method: Literal["lhs", "sobol"] = Field(description="'lhs' (Latin hypercube) or 'sobol' (scrambled Sobol)")
    n: int = Field(ge=1, description="number of parameter sets (count; Sobol is balanced for powers of 2)")
    seed: int = Field(0, ge=0, description="seed of the design (int)")
    ranges: dict[str, Pair] = Field(
        min_length=1, description="dotted parameter path -> [low, high] (its units), low < high"
    )

    @field_validator("ranges")
    @classmethod
    def _ordered(cls, v):
        for k, (lo, hi) in v.items():
            if not lo < hi:
                raise ValueError(f"range of {k!r} must have low < high, got [{lo}, {hi}]")
        return v


ParameterSets = Annotated[Union[GridSets, ListSets, QmcSets], Field(discriminator="method")]


# --------------------------------------------------------------------------- study
#: default limit on the samples of a study (parameter sets x replicates)
MAX_SAMPLES = 100_000


class Study(_Model):
    """A study: parameter sets x replicates of random microstructures."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", description="study name: results/<name>/<name>.nc")
    description: str = Field("", description="free text")
    seed: int = Field(ge=0, description="study seed (int): every random draw derives from it")
    replicates: int = Field(ge=1, description="random microstructures per parameter set (count)")
    mixture: Mixture = Field(default_factory=Mixture, description="mixture / generator")
    deposition: Deposition = Field(default_factory=Deposition, description="gravity deposition")
    coating: Coating = Field(default_factory=Coating, description="mortar coating")
    fem: Fem = Field(default_factory=Fem, description="FEM dynamic-modulus test")
    outputs: Outputs = Field(default_factory=Outputs, description="outputs wanted")
    parameters: ParameterSets | None = Field(None, description="parameter sets (default: one set of base values)")
    max_samples: int = Field(
        MAX_SAMPLES, ge=1, description="largest number of samples (parameter sets x replicates) the study may "
        "plan (count): a guard against a typo such as replicates: 100000; raise it for a study that big")

    _source: str | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _size(self):
        n = self.n_sets * self.replicates
        if n > self.max_samples:
            raise ValueError(f"at most max_samples = {self.max_samples} samples, not {n} ({self.n_sets} parameter "
                             f"sets x {self.replicates} replicates); raise max_samples if that is intended")
        return self

    @property
    def n_sets(self) -> int:
        """Number of parameter sets, counted without building them."""
        ps = self.parameters
        if ps is None:
            return 1
        if ps.method == "grid":
            n = 1
            for vals in ps.values.values():
                n *= len(vals)
            return n
        if ps.method == "list":
            return len(ps.sets)
        return ps.n

    @property
    def source(self) -> str:
        """The study file text (YAML); a canonical dump when built in code."""
        if self._source is not None:
            return self._source
        return yaml.safe_dump(self.model_dump(mode="json", exclude_none=True), sort_keys=False)


# --------------------------------------------------------------------------- errors
def _models_in(tp) -> list[type[BaseModel]]:
    """BaseModel classes inside an annotation (unwrapping Optional, Union, Annotated, list, dict)."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    out = []
    for a in typing.get_args(tp):
        out += _models_in(a)
    return out


def _valid_keys(root: type[BaseModel], loc: tuple) -> list[str] | None:
    """Field names of the model found at ``loc`` (None if not a model)."""
    cands = [root]
    for part in loc:
        if part in ("named", "table"):
            continue  # the gradation's form tag
        nxt = []
        for m in cands:
            if part in m.model_fields:
                nxt += _models_in(m.model_fields[part].annotation)
            elif "method" in m.model_fields and part in typing.get_args(m.model_fields["method"].annotation):
                nxt.append(m)  # discriminated-union tag in the location
        if not nxt:
            return None
        cands = nxt
    return sorted(cands[0].model_fields) if cands else None


#: union tags pydantic puts in an error's location (the sampling methods, the gradation's forms)
_TAGS = ("grid", "list", "lhs", "sobol", "named", "table")

#: "<field> = <value>: expected <allowed>", how a section's validator names one of its fields
_FIELD_RULE = re.compile(r"^(?P<name>\w+) = (?P<value>.*?): expected (?P<allowed>.*)$", re.S)


def to_config_error(exc: ValidationError, root: type[BaseModel] = Study, prefix: str = "") -> ConfigError:
    """Turn a pydantic ValidationError into a ConfigError naming the first field (others in the hint)."""
    errs = exc.errors()
    items = []
    for e in errs:
        loc = tuple(e["loc"])
        path = prefix + ".".join(str(p) for p in loc if not (isinstance(p, str) and p in _TAGS))
        if e["type"] == "extra_forbidden":
            keys = _valid_keys(root, loc[:-1])
            allowed = f"a known key (unknown key {loc[-1]!r}); valid keys: {', '.join(keys) if keys else '?'}"
        elif e["type"] == "missing":
            allowed = "a value (required field)"
        else:
            allowed = e["msg"].removeprefix("Value error, ")
        # a missing field has no value, a whole-study rule's input is the study: echo neither
        value = "(missing)" if e["type"] == "missing" else ("(the study)" if not loc else e.get("input"))
        m = _FIELD_RULE.match(allowed)
        if m:  # a section's rule that names its field (the stages' own limits): report that field
            path = f"{path}.{m['name']}" if path else m["name"]
            value, allowed = m["value"], m["allowed"]
        items.append((path or "<study>", value, allowed))
    field, value, allowed = items[0]
    hint = None
    if len(items) > 1:
        hint = f"{len(items) - 1} more problem(s): " + "; ".join(f"{p}: {a}" for p, _, a in items[1:])
    return ConfigError(field, value, allowed, hint, problems=items)


def parse_study(data: Any, source: str | None = None) -> Study:
    """Validate a mapping (parsed YAML) into a :class:`Study` or raise ConfigError."""
    if not isinstance(data, dict):
        raise ConfigError("<study>", type(data).__name__, "a YAML mapping with keys " + ", ".join(sorted(Study.model_fields)))
    try:
        st = Study.model_validate(data)
    except ValidationError as exc:
        raise to_config_error(exc) from None
    st._source = source
    return st


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader refusing a key given twice in one mapping (YAML keeps the last one silently)."""


def _unique_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise ConfigError(str(key), "given twice", f"a key given once in its mapping (lines {seen[key]} and "
                              f"{key_node.start_mark.line + 1})")
        seen[key] = key_node.start_mark.line + 1
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def load_study(path) -> Study:
    """Read and validate a study YAML file (its text is kept as ``Study.source``): UTF-8 text, every key
    once, then the schema."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except (FileNotFoundError, IsADirectoryError):
        raise ConfigError("study file", str(path), "an existing YAML file") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError("study file", str(path), f"UTF-8 text (byte {exc.start} is not; a binary file?)") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ConfigError("study file", str(path), f"valid YAML ({exc})") from None
    return parse_study(data, source=text)


def json_schema() -> dict:
    """JSON Schema of a study file."""
    return Study.model_json_schema()
