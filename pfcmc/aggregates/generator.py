"""The aggregate generator stage: gradation + shapes + placement -> AggregateSet.

Units: mm, mm^2. ``generate(params, seed)`` is a pure function of its
arguments: all randomness comes from the ``seed`` (int, SeedSequence or
Generator).

Sizing (see :mod:`pfcmc.aggregates.gradation` for the size definition: minimum Feret
width, log-uniform within a class):

* ``target_area`` mode (default): for each coarse class k, coarsest first,
  particles are drawn (size, then shape scaled to that size) until the class
  area is closest to ``share_k * target_area`` (the last particle is kept only
  if that brings the class total nearer its target), so each class's share of
  the stone area matches its mass share; achieved vs target shares are
  reported in ``meta``.
* ``n_particles`` mode (takes priority when given): class counts are the
  largest-remainder rounding of ``n * number_fractions`` (the count fractions
  whose *expected* area shares equal the mass shares).

Then the set is sorted largest first and placed at random without overlap in
``box`` (:mod:`pfcmc.aggregates.placement`). The box is never changed: a fill the box
cannot take raises :class:`~pfcmc.errors.ConfigError`.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from .aggregate_set import AggregateSet
from ..errors import ConfigError, check
from .gradation import Gradation, achieved_shares
from .placement import MAX_FILL, place
from .shapes import ShapeParams, angularity_index, draw_uniforms, form_index, polygon_areas, unit_shapes

log = logging.getLogger(__name__)

#: default stone area, mm^2: 0.65 x a 100 x 150 mm window (stated assumption:
#: a typical coarse-aggregate area fraction of a PFC section, 60-70 %)
DEFAULT_TARGET_AREA = 0.65 * 100.0 * 150.0


@dataclass(frozen=True)
class GeneratorParams:
    """Parameters of :func:`generate`.

    Attributes
    ----------
    gradation : Gradation
        Sieve table (default FDOT 2018 of the paper).
    cutoff : float
        Coarse cut-off sieve, mm (particles retained on it are generated).
    target_area : float or None
        Total stone area to generate, mm^2 (used unless ``n_particles`` is set).
    n_particles : int or None
        Number of particles; takes priority over ``target_area`` when given.
    shape : ShapeParams
    box : (width, height)
        Placement box, mm (paper: 100 x 300).
    clearance : float
        Minimum gap between particles and to the walls, mm. Assumption: 0.2 mm,
        above twice the 0.06 mm mortar film that the deposition stage uses as
        contact radius, so inflated shapes start apart.
    max_attempts : int
        Random positions tried per particle before placement gives up.
    max_fill : float
        Largest stone area / box area accepted (random-placement limit).
    place : bool
        False skips placement (particles centred at the origin); for morphology work.
    """

    gradation: Gradation = field(default_factory=Gradation.fdot)
    cutoff: float = 1.18
    target_area: float | None = DEFAULT_TARGET_AREA
    n_particles: int | None = None
    shape: ShapeParams = field(default_factory=ShapeParams)
    box: tuple = (100.0, 300.0)
    clearance: float = 0.2
    max_attempts: int = 3000
    max_fill: float = MAX_FILL
    place: bool = True

    def __post_init__(self):
        check(isinstance(self.gradation, Gradation), "gradation", type(self.gradation).__name__, "a Gradation")
        check(isinstance(self.shape, ShapeParams), "shape", type(self.shape).__name__, "a ShapeParams")
        self.gradation.classes(self.cutoff)  # validates the cut-off
        if self.n_particles is None:
            check(self.target_area is not None and np.isfinite(self.target_area) and self.target_area > 0,
                  "target_area", self.target_area, "> 0 mm^2 (or give n_particles)")
        else:
            check(isinstance(self.n_particles, (int, np.integer)) and self.n_particles >= 1,
                  "n_particles", self.n_particles, "an integer >= 1")
        try:
            box = (float(self.box[0]), float(self.box[1]))
        except (TypeError, ValueError, IndexError):
            box = None
        check(box is not None and len(self.box) == 2 and all(np.isfinite(box)) and min(box) > 0,
              "box", self.box, "(width, height) > 0 mm")
        object.__setattr__(self, "box", box)
        check(np.isfinite(self.clearance) and self.clearance >= 0, "clearance", self.clearance, ">= 0 mm")
        check(isinstance(self.max_attempts, (int, np.integer)) and self.max_attempts >= 1,
              "max_attempts", self.max_attempts, "an integer >= 1")
        check(0 < self.max_fill <= 1, "max_fill", self.max_fill, "in (0, 1]")


def _rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def _largest_remainder(n: int, frac: np.ndarray) -> np.ndarray:
    raw = n * np.asarray(frac, float)
    cnt = np.floor(raw).astype(int)
    rest = n - cnt.sum()
    if rest > 0:
        cnt[np.argsort(-(raw - cnt), kind="stable")[:rest]] += 1
    return cnt


def sample_particles(params: GeneratorParams, rng: np.random.Generator):
    """Sizes (mm), size classes and outlines (centred at the origin, mm) of a set.

    Returns ``(size, size_class, vertices)``, classes coarsest first.
    """
    grad, cut, sp = params.gradation, params.cutoff, params.shape
    classes = grad.classes(cut)
    width = max(sp.v_max, 3)
    sizes, klass, verts = [], [], []

    def draw(k: int, m: int):
        d = grad.sample_in_class(k, rng.random(m), cut)
        u = unit_shapes(draw_uniforms(rng, m, width), sp)
        return d, [s * di for s, di in zip(u, d)]

    if params.n_particles is not None:
        counts = _largest_remainder(int(params.n_particles), grad.number_fractions(cut))
        for c, m in zip(classes, counts):
            if m == 0:
                continue
            d, v = draw(c.index, int(m))
            sizes.append(d)
            klass.append(np.full(len(d), c.index))
            verts.extend(v)
    else:
        coef = 0.8  # initial guess of area / size^2 for the batch size only; updated from draws
        for c in classes:
            goal = c.share * params.target_area
            acc = 0.0
            ds, vs = [], []
            while goal > 0:
                need = goal - acc
                m = int(np.ceil(1.2 * need / (coef * c.mean_size_sq()))) + 2
                d, v = draw(c.index, m)
                a = polygon_areas(v)
                coef = float(np.mean(a / d ** 2))
                cum = acc + np.cumsum(a)
                j = int(np.searchsorted(cum, goal))  # first index with cum >= goal
                if j >= m:  # not there yet: keep all, draw more
                    ds.append(d)
                    vs.extend(v)
                    acc = float(cum[-1])
                    continue
                before = acc if j == 0 else float(cum[j - 1])
                keep = j + 1 if (cum[j] - goal) <= (goal - before) else j
                ds.append(d[:keep])
                vs.extend(v[:keep])
                break
            if ds:
                d = np.concatenate(ds)
                sizes.append(d)
                klass.append(np.full(len(d), c.index))
                verts.extend(vs)
    size = np.concatenate(sizes) if sizes else np.zeros(0)
    size_class = np.concatenate(klass).astype(np.int64) if klass else np.zeros(0, np.int64)
    return size, size_class, verts


def generate(params: GeneratorParams, seed) -> AggregateSet:
    """Generate and place a random aggregate set.

    Parameters
    ----------
    params : GeneratorParams
    seed : int | numpy.random.SeedSequence | numpy.random.Generator
        The only source of randomness; equal seeds give bit-identical sets.

    Returns
    -------
    AggregateSet
        Particles sorted largest first (by size), vertices in box coordinates
        (mm), ``meta`` with kind, class shares target/achieved, fill, seed
        (deterministic: no timings, so equal seeds give identical files).
    """
    rng = _rng(seed)
    size, size_class, verts = sample_particles(params, rng)
    if len(verts) == 0:
        raise ConfigError("target_area", params.target_area, "an area large enough for at least one particle")
    order = np.argsort(-size, kind="stable")
    size, size_class = size[order], size_class[order]
    verts = [verts[i] for i in order]
    fill = float(polygon_areas(verts).sum() / (params.box[0] * params.box[1]))
    attempts = 0
    if params.place:
        res = place(verts, params.box, rng, params.clearance, params.max_attempts, params.max_fill)
        verts = list(res.vertices)
        attempts = res.attempts
    AI = angularity_index(verts)
    FI = form_index(verts)
    areas = polygon_areas(verts)
    n_cls = len(params.gradation.classes(params.cutoff))
    meta = {
        "kind": params.shape.kind,
        "cutoff_mm": params.cutoff,
        "target_area_mm2": None if params.n_particles is not None else float(params.target_area),
        "area_mm2": float(areas.sum()),
        "class_shares_target": params.gradation.class_shares(params.cutoff).tolist(),
        "class_shares_achieved": achieved_shares(size_class, areas, n_cls).tolist(),
        "fill": fill,
        "placed": bool(params.place),
        "placement_attempts": int(attempts),
        "size_definition": "minimum Feret width (mm)" if params.shape.kind == "polygon" else "diameter (mm)",
    }
    if isinstance(seed, (int, np.integer)):
        meta["seed"] = int(seed)
    log.info("generated %d particles, %.0f mm^2, fill %.3f", len(verts), areas.sum(), fill)
    return AggregateSet(
        vertices=tuple(verts), size=size, size_class=size_class, box=params.box,
        AI=np.asarray(AI, float), FI=np.asarray(FI, float), meta=meta,
    )

