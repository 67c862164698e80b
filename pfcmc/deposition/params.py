"""Parameters of the deposition stage: the physics of the drop at the top level, and four groups a
user rarely touches (the box and window, the engine's numerics, the settling rule, the pile sizing).

Units: mm, s, kg/m^3 (density). Every group is a frozen dataclass that checks its own values and
raises :class:`pfcmc.errors.ConfigError` naming the field (``deposit.box.width``), the value and what
is allowed. ``p.replaced(friction=0, box={"width": 60})`` returns a copy with some fields changed and
``DepositParams.from_dict`` inverts :func:`dataclasses.asdict` (:class:`pfcmc.params.Grouped`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..errors import check
from ..microstructure.coating import DEFAULT_CONTACT_GAP_MM, DEFAULT_FILM_MM
from ..params import Grouped


@dataclass(frozen=True)
class BoxParams:
    """The deposition box and the window sawn out of the pile (mm).

    width : inner width of the deposition box
    window : (width, height) of the sawn microstructure window; width <= ``width``
    floor_margin : height above the floor excluded from the window. Assumption: the ordered layer a
        flat floor imposes extends about one coarse stone (the 9.5 mm sieve) up; 10 mm excludes it.
    surface_margin : distance the window top keeps below the free surface
    wall_thickness : thickness of the static walls and floor
    """

    width: float = 100.0
    window: tuple[float, float] = (100.0, 150.0)
    floor_margin: float = 10.0
    surface_margin: float = 0.0
    wall_thickness: float = 40.0

    def __post_init__(self):
        check(0 < float(self.width) < 1e4, "deposit.box.width", self.width, "mm, > 0")
        w = tuple(float(x) for x in self.window)
        check(len(w) == 2 and w[0] > 0 and w[1] > 0, "deposit.box.window", self.window,
              "(width, height) in mm, > 0")
        check(w[0] <= float(self.width), "deposit.box.window", self.window, f"width <= box width = {self.width}")
        object.__setattr__(self, "window", w)
        check(float(self.floor_margin) >= 0, "deposit.box.floor_margin", self.floor_margin, "mm, >= 0")
        check(float(self.surface_margin) >= 0, "deposit.box.surface_margin", self.surface_margin, "mm, >= 0")
        check(float(self.wall_thickness) > 0, "deposit.box.wall_thickness", self.wall_thickness, "mm, > 0")


@dataclass(frozen=True)
class EngineParams:
    """Numerics of the rigid-body engine (Chipmunk through pymunk).

    courant : largest displacement per step at the impact speed, as a fraction of the smallest
        particle width [1]
    dt : time step [s]; None chooses it from the scene (:func:`pfcmc.deposition.engine.time_step`)
    iterations : solver iterations per step; None chooses it from the scene
    adaptive_dt : False (default): one step for the whole run, from the impact speed of a fall from
        the top of the set. True: after each speed sample the step is re-chosen from the speed bound
        of the next sample period, never below that step and never above the gravity cap
        (:func:`pfcmc.deposition.engine.adaptive_step`). Opt-in; refused for frictionless piles,
        which creep at the larger steps until stones sink into each other (results/bench_deposit.md)
    shape_model : "pieces" (default: concave stones as convex pieces, the true outline) or "hull"
        (each stone collides as its convex hull: an approximation, several times faster for the
        generator's mildly concave stones; mass and moment stay those of the true outline)
    decomposition : how concave stones are split for "pieces": "hm" (default, Hertel-Mehlhorn,
        :func:`pfcmc.deposition.decompose.convex_pieces`) or "min" (the fewest convex pieces by
        diagonals, :func:`pfcmc.deposition.decompose.min_convex_pieces`). Both tile the outline
        exactly; "min" is no cheaper per step (results/bench_deposit.md)
    broadphase : "hash" (default: Chipmunk's spatial hash, cells of ``hash_cell``) or "tree"
        (Chipmunk's bounding-box tree). Both find every pair of overlapping bounding boxes: the
        choice changes the cost and the order of contact resolution, not the contact model
    hash_cell : spatial-hash cell size [mm]; None: the mean bounding-box extent of the stones'
        shells (stone + 2 film)
    sleep_time : Chipmunk's sleeping [s]: a group of touching stones every one of which has stayed
        idle this long (speed below Chipmunk's idle threshold, the speed gravity adds in one step) is
        no longer integrated until a moving stone touches it. None (default): no stone sleeps. Opt-in:
        whether it changes the piles is measured in results/bench_packing_ks_engine.md
    """

    courant: float = 0.5
    dt: float | None = None
    iterations: int | None = None
    adaptive_dt: bool = False
    shape_model: str = "pieces"
    decomposition: str = "hm"
    broadphase: str = "hash"
    hash_cell: float | None = None
    sleep_time: float | None = None

    def __post_init__(self):
        check(0 < float(self.courant) <= 2, "deposit.engine.courant", self.courant, "0 < courant <= 2")
        if self.dt is not None:
            check(0 < float(self.dt) < 0.1, "deposit.engine.dt", self.dt, "s, 0 < dt < 0.1, or None")
        check(isinstance(self.adaptive_dt, (bool, np.bool_)), "deposit.engine.adaptive_dt", self.adaptive_dt,
              "true or false")
        if self.iterations is not None:
            check(isinstance(self.iterations, (int, np.integer)) and 1 <= self.iterations <= 1000,
                  "deposit.engine.iterations", self.iterations, "an integer in [1, 1000] or None")
        check(self.shape_model in ("pieces", "hull"), "deposit.engine.shape_model", self.shape_model,
              "one of {'pieces', 'hull'}")
        check(self.decomposition in ("min", "hm"), "deposit.engine.decomposition", self.decomposition,
              "one of {'min', 'hm'}")
        check(self.broadphase in ("hash", "tree"), "deposit.engine.broadphase", self.broadphase,
              "one of {'hash', 'tree'}")
        if self.hash_cell is not None:
            check(math.isfinite(float(self.hash_cell)) and 0 < float(self.hash_cell) < 1e4,
                  "deposit.engine.hash_cell", self.hash_cell, "mm, 0 < cell < 1e4, or None")
        if self.sleep_time is not None:
            check(math.isfinite(float(self.sleep_time)) and 0 < float(self.sleep_time) <= 10,
                  "deposit.engine.sleep_time", self.sleep_time, "s, 0 < sleep_time <= 10, or None")


@dataclass(frozen=True)
class SettlingParams:
    """When a pile counts as settled, and what is checked while it settles.

    time : duration of the settling window [s]
    speed : threshold on the windowed mean drift speed [mm/s]
        (:class:`pfcmc.deposition.engine.SettleWindow`); None means one film thickness per ``time``
        (:meth:`DepositParams.settle_threshold`)
    max_time : cap on the simulated time [s]
    sample_every : period of the speed samples [s], <= ``time``
    overlap_every : period of the engine-penetration samples [s]
    overlap_tol : core-overlap tolerance [mm]; None means :attr:`DepositParams.default_tolerance`
    """

    time: float = 0.05
    speed: float | None = None
    max_time: float = 2.0
    sample_every: float = 0.005
    overlap_every: float = 0.05
    overlap_tol: float | None = None

    def __post_init__(self):
        check(float(self.time) > 0, "deposit.settling.time", self.time, "s, > 0")
        if self.speed is not None:
            check(float(self.speed) > 0, "deposit.settling.speed", self.speed, "mm/s, > 0, or None")
        check(float(self.max_time) > 0, "deposit.settling.max_time", self.max_time, "s, > 0")
        check(0 < float(self.sample_every) <= float(self.time), "deposit.settling.sample_every",
              self.sample_every, f"s, 0 < sample_every <= settling time = {self.time}")
        check(float(self.overlap_every) > 0, "deposit.settling.overlap_every", self.overlap_every, "s, > 0")
        if self.overlap_tol is not None:
            check(float(self.overlap_tol) > 0, "deposit.settling.overlap_tol", self.overlap_tol,
                  "mm, > 0, or None")


@dataclass(frozen=True)
class SizingParams:
    """How :func:`pfcmc.deposition.engine.make_packing` sizes the set it drops.

    packing_estimate : area fraction of stones in the pile used to size the first set [1]
    height_allowance : extra pile height asked above the window top, for the rough free surface [mm]
    max_attempts : attempts before the stage gives up [1]
    """

    packing_estimate: float = 0.75
    height_allowance: float = 20.0
    max_attempts: int = 4

    def __post_init__(self):
        check(0 < float(self.packing_estimate) < 1, "deposit.sizing.packing_estimate", self.packing_estimate,
              "0 < fraction < 1")
        check(float(self.height_allowance) >= 0, "deposit.sizing.height_allowance", self.height_allowance,
              "mm, >= 0")
        check(isinstance(self.max_attempts, (int, np.integer)) and self.max_attempts >= 1,
              "deposit.sizing.max_attempts", self.max_attempts, "an integer >= 1")


#: the groups of :class:`DepositParams`, by field name
GROUPS = {"box": BoxParams, "engine": EngineParams, "settling": SettlingParams, "sizing": SizingParams}


@dataclass(frozen=True)
class DepositParams(Grouped):
    """Parameters of the deposition stage (units in brackets).

    friction : inter-particle (and wall) friction coefficient Phi [1], >= 0
    restitution : restitution coefficient e [1], 0 <= e < 1 (paper: 0.3)
    density : aggregate density [kg/m^3] (paper: 1000)
    drop_height : DH [mm], gap between floor and the set's lowest shell at t = 0
    film : contact radius of the stones [mm]: 0 (default) drops bare stones, coated afterwards (the
        paper's procedure); the mortar film thickness t gives the coated-contact route
    thickness : out-of-plane thickness for mass and moment [mm]
    box : :class:`BoxParams` (box width, window, margins, walls)
    engine : :class:`EngineParams` (time step, iterations, shape model, broad phase)
    settling : :class:`SettlingParams` (settling rule, time cap, overlap checks)
    sizing : :class:`SizingParams` (how the dropped set is sized)
    """

    friction: float = 0.4
    restitution: float = 0.3
    density: float = 1000.0
    drop_height: float = 0.0
    film: float = 0.0
    thickness: float = 1.0
    box: BoxParams = field(default_factory=BoxParams)
    engine: EngineParams = field(default_factory=EngineParams)
    settling: SettlingParams = field(default_factory=SettlingParams)
    sizing: SizingParams = field(default_factory=SizingParams)

    PREFIX: ClassVar[str] = "deposit"
    GROUPS: ClassVar[dict] = GROUPS

    def __post_init__(self):
        f = float(self.friction)
        check(math.isfinite(f) and 0 <= f <= 10, "deposit.friction", self.friction, "0 <= Phi <= 10")
        check(0 <= float(self.restitution) < 1, "deposit.restitution", self.restitution, "0 <= e < 1")
        check(0 < float(self.density) < 1e5, "deposit.density", self.density, "kg/m^3, 0 < rho < 1e5")
        check(0 <= float(self.drop_height) < 1e4, "deposit.drop_height", self.drop_height, "mm, 0 <= DH < 1e4")
        check(0 <= float(self.film) < 5, "deposit.film", self.film, "mm, 0 <= t < 5")
        check(float(self.thickness) > 0, "deposit.thickness", self.thickness, "mm, > 0")
        self._coerce_groups()
        if self.engine.adaptive_dt:
            check(f > 0, "deposit.engine.adaptive_dt", self.engine.adaptive_dt,
                  "false for frictionless piles (friction 0: measured core overlaps above tolerance)")

    # ---- derived values ---------------------------------------------
    @property
    def shape_friction(self) -> float:
        """Per-shape friction sqrt(Phi): Chipmunk multiplies the pair's values."""
        return math.sqrt(float(self.friction))

    @property
    def shape_elasticity(self) -> float:
        """Per-shape elasticity sqrt(e): Chipmunk multiplies the pair's values."""
        return math.sqrt(float(self.restitution))

    @property
    def default_tolerance(self) -> float:
        """The core-overlap tolerance without ``settling.overlap_tol`` [mm]: half the film (coated
        contact), or for bare stones half the mortar layer the mesh stage puts between stones that touch
        (:data:`pfcmc.microstructure.coating.DEFAULT_CONTACT_GAP_MM`): an overlap the cleaning gives to
        one stone then changes its outline by less than the modelled layer does."""
        return self.film / 2 if self.film > 0 else DEFAULT_CONTACT_GAP_MM / 2

    @property
    def slop(self) -> float:
        """Chipmunk's collision slop [mm]: a tenth of the default tolerance, whatever ``overlap_tol`` is."""
        return 0.1 * self.default_tolerance

    def tolerance(self, w_min: float) -> float:
        """Core-overlap tolerance [mm]: ``settling.overlap_tol`` or :attr:`default_tolerance`
        (``w_min``, the scene's smallest width in mm, is not used by the default)."""
        if self.settling.overlap_tol is not None:
            return float(self.settling.overlap_tol)
        return self.default_tolerance

    def settle_threshold(self, w_min: float) -> float:
        """Settling threshold on the windowed mean drift speed [mm/s]
        (:class:`pfcmc.deposition.engine.SettleWindow`): ``settling.speed``, or one mortar film per
        settling time (the engine's film, or for bare stones the film they are coated with afterwards,
        :data:`pfcmc.microstructure.coating.DEFAULT_FILM_MM`)."""
        if self.settling.speed is not None:
            return float(self.settling.speed)
        d = self.film if self.film > 0 else DEFAULT_FILM_MM
        return d / self.settling.time

