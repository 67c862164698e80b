"""Gravimetric deposition of an aggregate set in a 2D rigid-body engine (pymunk).

The second stage of the paper's pipeline (paper.md, "DEM gravimetric
deposition"): the generated set is dropped under gravity into a box with thick
static walls and floor, the pile is left to settle, and the microstructure
window is sawn out of it.

Unit system inside the engine: mm-kg-s. Gravity is 9810 mm/s^2
(:data:`pfcmc.units.GRAVITY_MM_S2`); density is given in kg/m^3 and converted to
kg/mm^3; lengths (film, collision slop, drop height) are mm. Only geometry
leaves this stage, so the mass unit does not leak.

Definitions
-----------
Drop height DH
    Gap between the floor and the lowest point of the set's contact shells
    (stone + film) when the simulation starts: the set's lowest stone point is
    at ``y = DH + film``. DH = 0 means the lowest stone rests on the floor at
    t = 0. The rest of the set keeps the relative placement of the generation
    box (the paper dropped the 100 x 300 mm generation box as a whole).
Bare stones (default)
    ``film=0``: the stones collide as their own outlines and come to rest
    touching, or overlapping by up to the engine's collision slop; the mortar
    film is added afterwards (the paper's procedure: LMGC90 dropped bare
    aggregates, which were coated before the FE test), and the mesh stage puts
    a mortar layer between touching stones
    (:data:`pfcmc.microstructure.coating.DEFAULT_CONTACT_GAP_MM`).
Coated contact
    ``film=t``: the mortar film thickness t is the engine's ``Poly`` radius:
    every shape is its stone grown by t (rounded corners), so stones settle
    about 2t apart and every contact carries a mortar bridge of thickness
    about 2t. Walls and floor have no film: a stone rests t from them.
Core overlap
    Penetration depth of two stones (not their films) at the end; the engine's
    shells may overlap by about the collision slop, which is a small fraction
    of t, so cores stay apart in a settled coated pile.
Settled
    Over the last ``settle_time``, the stones' mean drift (the displacement of
    each stone's farthest point over that time, divided by it) is below
    ``settle_speed`` and no stone drifted at ten times that
    (:class:`SettleWindow`). Default ``settle_speed = t / settle_time``, t the
    mortar film (the engine's, or for bare stones the 60 um they are coated
    with afterwards): a stone moves less than one film thickness during the
    settling window, so the contact network (bridges where two stones are
    closer than 2 t) is frozen. A pile that has not met the rule at
    ``max_time`` is returned with ``settled = False``.

Assumptions
-----------
- Out-of-plane thickness ``thickness`` (default 1 mm, a unit-depth slab):
  mass = density * thickness * area and moment = density * thickness * J of the
  true (possibly concave) outline. In a gravity-driven rigid-body pile every
  force is proportional to mass, so the thickness does not change the
  kinematics; it only fixes the units of impulses.
- Friction Phi and restitution e are pair properties. Chipmunk combines the two
  shapes' values by multiplication, so every shape (walls included) gets
  sqrt(Phi) and sqrt(e): each pair has exactly Phi and e.
- Chipmunk's Coulomb friction has one coefficient for sticking and sliding.
"""
from __future__ import annotations

import logging
import math
import time
from collections import deque
from dataclasses import dataclass, replace

import numpy as np
import pymunk
import shapely

from .. import geometry as geo
from ..aggregates.aggregate_set import AggregateSet
from ..microstructure.coating import DEFAULT_CONTACT_GAP_MM, DEFAULT_FILM_MM
from .decompose import convex_pieces, min_convex_pieces
from ..errors import ConfigError, DepositionError, GeometryError, check
from .packing import DepositionDiagnostics, Packing
from ..units import GRAVITY_MM_S2, KG_PER_M3_IN_KG_PER_MM3

log = logging.getLogger(__name__)


class PileTooShort(DepositionError):
    """The settled pile's free surface is below the top of the window.

    ``shortfall`` (mm) is how much higher the free surface must be; ``surface`` and ``needed`` the
    reached and needed heights (mm), ``packing_fraction`` the pile's, ``diagnostics`` the run's
    :class:`~pfcmc.deposition.packing.DepositionDiagnostics` (None when not known).
    """

    def __init__(self, shortfall: float, surface: float, needed: float, packing_fraction: float,
                 diagnostics=None):
        self.diagnostics = diagnostics
        self.shortfall = float(shortfall)
        self.surface = float(surface)
        self.needed = float(needed)
        self.packing_fraction = float(packing_fraction)
        super().__init__(
            f"pile too short for the window: free surface at y = {surface:.2f} mm, the window top "
            f"needs y = {needed:.2f} mm (short by {shortfall:.2f} mm); deposit more particles"
        )


@dataclass(frozen=True)
class DepositParams:
    """Parameters of the deposition stage (units in brackets).

    friction : inter-particle (and wall) friction coefficient Phi [1], >= 0
    restitution : restitution coefficient e [1], 0 <= e < 1 (paper: 0.3)
    density : aggregate density [kg/m^3] (paper: 1000)
    drop_height : DH [mm], gap between floor and the set's lowest shell at t = 0
    box_width : inner width of the deposition box [mm]
    window : (width, height) of the sawn microstructure window [mm]
    floor_margin : height above the floor excluded from the window [mm].
        Assumption: the ordered layer a flat floor imposes extends about one
        coarse stone (the 9.5 mm sieve) up; 10 mm excludes it.
    surface_margin : distance the window top keeps below the free surface [mm]
    film : contact radius of the stones [mm]: 0 (default) drops bare stones,
        coated afterwards (the paper's procedure); the mortar film thickness t
        gives the coated-contact route
    thickness : out-of-plane thickness for mass and moment [mm]
    courant : largest displacement per step at the impact speed, as a fraction
        of the smallest particle width [1]
    dt : time step [s]; None chooses it from the scene (see :func:`time_step`)
    iterations : solver iterations per step; None chooses it from the scene
    adaptive_dt : False (default): one step for the whole run, from the
        impact speed of a fall from the top of the set. True: after each
        speed sample the step is re-chosen from the speed bound of the next
        sample period, never below that step and never above the gravity cap
        (see :func:`adaptive_step`). Opt-in. Measured (results/bench_deposit.md,
        3 seeds, Phi 0.4): 250 stones -42 %, 500 stones -34 % CPU, packing
        fraction and band fraction within seed noise, no core overlap.
        Frictionless piles creep at the larger steps until stones sink into
        each other (500 stones: core overlaps 0.06-0.12 mm against the
        0.03 mm tolerance), so it is refused for friction 0
    settle_time : duration of the settling window [s]
    settle_speed : settling threshold on the windowed mean drift speed
        [mm/s] (:class:`SettleWindow`); None means one film thickness per
        settle_time (for bare stones the film of the coating that follows,
        :data:`pfcmc.microstructure.coating.DEFAULT_FILM_MM`)
    max_time : cap on the simulated time [s]
    sample_every : period of the speed samples [s]
    overlap_every : period of the engine-penetration samples [s]
    overlap_tol : core-overlap tolerance [mm]; None means film / 2 (bare: half
        the contact layer, :attr:`default_tolerance`)
    wall_thickness : thickness of the static walls and floor [mm]
    shape_model : "pieces" (default: concave stones as convex pieces, the true
        outline) or "hull" (each stone collides as its convex hull: an
        approximation, several times faster for the generator's mildly concave
        stones; mass and moment stay those of the true outline)
    decomposition : how concave stones are split for ``shape_model="pieces"``:
        "hm" (default: Hertel-Mehlhorn, :func:`pfcmc.deposition.decompose.convex_pieces`)
        or "min" (the fewest convex pieces by diagonals,
        :func:`pfcmc.deposition.decompose.min_convex_pieces`). Both tile the outline
        exactly. Measured (results/bench_deposit.md): "min" has 5 % fewer
        pieces on Table 1 sets but no lower cost per step and a slower
        decomposition, so it is not the default
    broadphase : "hash" (default: Chipmunk's spatial hash, cells of
        ``hash_cell``) or "tree" (Chipmunk's default bounding-box tree). Both
        find every pair of overlapping shape bounding boxes: the choice
        changes the cost and the order of contact resolution, not the
        contact model (see :func:`use_broadphase`)
    hash_cell : spatial-hash cell size [mm]; None: the mean bounding-box
        extent of the stones' shells (stone + 2 film)
    packing_estimate : area fraction of stones in the pile used by
        :func:`make_packing` to size the first set [1]
    height_allowance : extra pile height asked of :func:`make_packing` above
        the window top, for the rough free surface [mm]
    max_attempts : attempts of :func:`make_packing` [1]
    """

    friction: float = 0.4
    restitution: float = 0.3
    density: float = 1000.0
    drop_height: float = 0.0
    box_width: float = 100.0
    window: tuple[float, float] = (100.0, 150.0)
    floor_margin: float = 10.0
    surface_margin: float = 0.0
    film: float = 0.0
    thickness: float = 1.0
    courant: float = 0.5
    dt: float | None = None
    iterations: int | None = None
    adaptive_dt: bool = False
    settle_time: float = 0.05
    settle_speed: float | None = None
    max_time: float = 2.0
    sample_every: float = 0.005
    overlap_every: float = 0.05
    overlap_tol: float | None = None
    wall_thickness: float = 40.0
    shape_model: str = "pieces"
    decomposition: str = "hm"
    broadphase: str = "hash"
    hash_cell: float | None = None
    packing_estimate: float = 0.75
    height_allowance: float = 20.0
    max_attempts: int = 4

    def __post_init__(self):
        f = float(self.friction)
        check(math.isfinite(f) and 0 <= f <= 10, "deposit.friction", self.friction, "0 <= Phi <= 10")
        check(0 <= float(self.restitution) < 1, "deposit.restitution", self.restitution, "0 <= e < 1")
        check(0 < float(self.density) < 1e5, "deposit.density", self.density, "kg/m^3, 0 < rho < 1e5")
        check(0 <= float(self.drop_height) < 1e4, "deposit.drop_height", self.drop_height, "mm, 0 <= DH < 1e4")
        check(0 < float(self.box_width) < 1e4, "deposit.box_width", self.box_width, "mm, > 0")
        w = tuple(float(x) for x in self.window)
        check(len(w) == 2 and w[0] > 0 and w[1] > 0, "deposit.window", self.window, "(width, height) in mm, > 0")
        check(w[0] <= float(self.box_width), "deposit.window", self.window,
              f"width <= box_width = {self.box_width}")
        object.__setattr__(self, "window", w)
        check(float(self.floor_margin) >= 0, "deposit.floor_margin", self.floor_margin, "mm, >= 0")
        check(float(self.surface_margin) >= 0, "deposit.surface_margin", self.surface_margin, "mm, >= 0")
        check(0 <= float(self.film) < 5, "deposit.film", self.film, "mm, 0 <= t < 5")
        check(float(self.thickness) > 0, "deposit.thickness", self.thickness, "mm, > 0")
        check(0 < float(self.courant) <= 2, "deposit.courant", self.courant, "0 < courant <= 2")
        if self.dt is not None:
            check(0 < float(self.dt) < 0.1, "deposit.dt", self.dt, "s, 0 < dt < 0.1, or None")
        check(isinstance(self.adaptive_dt, (bool, np.bool_)), "deposit.adaptive_dt", self.adaptive_dt, "true or false")
        if self.adaptive_dt:
            check(float(self.friction) > 0, "deposit.adaptive_dt", self.adaptive_dt,
                  "false for frictionless piles (friction 0: measured core overlaps above tolerance)")
        if self.iterations is not None:
            check(isinstance(self.iterations, (int, np.integer)) and 1 <= self.iterations <= 1000,
                  "deposit.iterations", self.iterations, "an integer in [1, 1000] or None")
        check(float(self.settle_time) > 0, "deposit.settle_time", self.settle_time, "s, > 0")
        if self.settle_speed is not None:
            check(float(self.settle_speed) > 0, "deposit.settle_speed", self.settle_speed, "mm/s, > 0, or None")
        check(float(self.max_time) > 0, "deposit.max_time", self.max_time, "s, > 0")
        check(0 < float(self.sample_every) <= float(self.settle_time), "deposit.sample_every",
              self.sample_every, f"s, 0 < sample_every <= settle_time = {self.settle_time}")
        check(float(self.overlap_every) > 0, "deposit.overlap_every", self.overlap_every, "s, > 0")
        if self.overlap_tol is not None:
            check(float(self.overlap_tol) > 0, "deposit.overlap_tol", self.overlap_tol, "mm, > 0, or None")
        check(float(self.wall_thickness) > 0, "deposit.wall_thickness", self.wall_thickness, "mm, > 0")
        check(self.shape_model in ("pieces", "hull"), "deposit.shape_model", self.shape_model,
              "one of {'pieces', 'hull'}")
        check(self.decomposition in ("min", "hm"), "deposit.decomposition", self.decomposition,
              "one of {'min', 'hm'}")
        check(self.broadphase in ("hash", "tree"), "deposit.broadphase", self.broadphase,
              "one of {'hash', 'tree'}")
        if self.hash_cell is not None:
            check(math.isfinite(float(self.hash_cell)) and 0 < float(self.hash_cell) < 1e4, "deposit.hash_cell",
                  self.hash_cell, "mm, 0 < cell < 1e4, or None")
        check(0 < float(self.packing_estimate) < 1, "deposit.packing_estimate", self.packing_estimate,
              "0 < fraction < 1")
        check(float(self.height_allowance) >= 0, "deposit.height_allowance", self.height_allowance, "mm, >= 0")
        check(isinstance(self.max_attempts, (int, np.integer)) and self.max_attempts >= 1,
              "deposit.max_attempts", self.max_attempts, "an integer >= 1")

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
        """The core-overlap tolerance without ``overlap_tol`` [mm]: half the film (coated contact), or
        for bare stones half the mortar layer the mesh stage puts between stones that touch
        (:data:`pfcmc.microstructure.coating.DEFAULT_CONTACT_GAP_MM`): an overlap the cleaning gives to one stone then
        changes its outline by less than the modelled layer does."""
        return self.film / 2 if self.film > 0 else DEFAULT_CONTACT_GAP_MM / 2

    @property
    def slop(self) -> float:
        """Chipmunk's collision slop [mm]: a tenth of the default tolerance, whatever ``overlap_tol`` is."""
        return 0.1 * self.default_tolerance

    def tolerance(self, w_min: float) -> float:
        """Core-overlap tolerance [mm]: ``overlap_tol`` or :attr:`default_tolerance` (``w_min``, the
        scene's smallest width in mm, is not used by the default)."""
        if self.overlap_tol is not None:
            return float(self.overlap_tol)
        return self.default_tolerance

    def settle_threshold(self, w_min: float) -> float:
        """Settling threshold on the windowed mean drift speed [mm/s] (:class:`SettleWindow`):
        ``settle_speed``, or one mortar film per ``settle_time`` (the engine's film, or for bare stones
        the film they are coated with afterwards, :data:`pfcmc.microstructure.coating.DEFAULT_FILM_MM`)."""
        if self.settle_speed is not None:
            return float(self.settle_speed)
        d = self.film if self.film > 0 else DEFAULT_FILM_MM
        return d / self.settle_time


# ---------------------------------------------------------------------------
# scene helpers
# ---------------------------------------------------------------------------
def min_width(v: np.ndarray) -> float:
    """Minimum Feret width of a polygon [mm] (rotating calipers on its hull)."""
    hull = np.asarray(shapely.convex_hull(shapely.MultiPoint(v)).exterior.coords)[:-1]
    e = np.roll(hull, -1, axis=0) - hull
    n = np.c_[-e[:, 1], e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
    proj = np.einsum("kj,ij->ki", n, hull)  # (edges, points)
    return float((proj.max(axis=1) - proj.min(axis=1)).min())


def time_step(w_min: float, fall_height: float, params: DepositParams) -> float:
    """Time step [s] from the scene.

    The fastest body is the top of the set after falling ``fall_height`` (mm):
    ``v = sqrt(2 g H)``. The step moves it ``courant * w_min`` at most
    (default courant 0.5): a penetration found at the next step is then less
    than half the smallest grain's width, so the engine still sees the contact
    from the correct side (no tunnelling, correct normal) and pushes the
    stones apart along it. A gravity floor ``sqrt(courant * w_min / g)``
    applies for a drop of zero height.
    """
    if params.dt is not None:
        return float(params.dt)
    v = math.sqrt(2.0 * GRAVITY_MM_S2 * max(fall_height, 0.0))
    dx = params.courant * w_min
    dt_g = math.sqrt(dx / GRAVITY_MM_S2)
    return min(dx / v, dt_g) if v > 0 else dt_g


def adaptive_step_cap(slop: float) -> float:
    """Largest adaptive step [s]: gravity alone moves a resting stone at most the
    collision slop into its support per step, ``g dt^2 <= slop``, so a resting
    contact is corrected inside the slop regime the fixed step has (at the
    fixed step g dt^2 is a fifth of the slop in the Table 1 scenes)."""
    return math.sqrt(max(float(slop), 1e-12) / GRAVITY_MM_S2)


def adaptive_step(v_max: float, w_min: float, dt_min: float, dt_cap: float, params: DepositParams) -> float:
    """Step [s] for the next sample period from the fastest point speed ``v_max`` [mm/s] just sampled.

    The speed bound of the next period: an impact can make a stone at rest
    faster than its striker by at most the factor (1 + e) (a light stone hit
    by a heavy one), and gravity adds at most g x sample_every:
    ``v = (1 + e) v_max + g sample_every``. The step keeps the fixed rule's
    displacement bound ``courant * w_min`` at that speed, clipped to
    [``dt_min`` (the fixed step), ``dt_cap`` (:func:`adaptive_step_cap`)].
    """
    v = (1.0 + float(params.restitution)) * float(v_max) + GRAVITY_MM_S2 * float(params.sample_every)
    h = params.courant * w_min / max(v, 1e-12)
    return float(min(max(h, dt_min), max(dt_cap, dt_min)))


def solver_iterations(areas: np.ndarray, sizes: np.ndarray, params: DepositParams) -> int:
    """Solver iterations from the scene.

    Gauss-Seidel sweeps carry a load about one contact per iteration, so a
    pile of L layers (pile height / median stone size) needs L sweeps for the
    weight of the top layer to reach the floor within one step. We use
    ceil(L), at least Chipmunk's default 10 and at most 100. (Fewer sweeps
    lean on warm starting; that holds for frictional piles but lets
    frictionless piles sink into each other: 250 stones, Phi = 0, 10 sweeps
    left 0.14 mm core overlaps, 40 sweeps none.) Frictionless piles get at
    least 20: without tangential impulses to lock the contacts the sweeps
    converge more slowly (40 bare stones, Phi = 0: 10 sweeps left 39 um core
    overlaps and 12 um through the floor, 20 sweeps 5 um and 1.4 um).
    """
    if params.iterations is not None:
        return int(params.iterations)
    height = float(np.sum(areas)) / (params.box_width * params.packing_estimate)
    layers = height / max(float(np.median(sizes)), 1e-9)
    return int(np.clip(math.ceil(layers), 20 if params.friction == 0 else 10, 100))


#: fraction of the shell overlap beyond the slop corrected per step; Chipmunk's
#: default corrects 10 % per 1/60 s game step; our steps are ~100 times shorter,
#: so the per-second default would leave resting contacts sinking in a deep
#: pile. Keeping 10 % per step keeps Chipmunk's designed (stable) correction.
BIAS_PER_STEP = 0.1


def _space(params: DepositParams, iterations: int, slop: float, dt: float | None = None) -> pymunk.Space:
    """A fresh single-threaded Space with gravity (mm-kg-s), no damping, no sleeping.

    With ``dt``, ``collision_bias`` is set so that :data:`BIAS_PER_STEP` of a
    penetration beyond ``slop`` is corrected per step of ``dt``.
    """
    space = pymunk.Space(threaded=False)
    space.gravity = (0.0, -GRAVITY_MM_S2)
    space.iterations = int(iterations)
    space.collision_slop = float(slop)
    space.damping = 1.0
    if dt is not None:
        space.collision_bias = (1.0 - BIAS_PER_STEP) ** (1.0 / float(dt))
    return space


def hash_cell_size(vertices, params: DepositParams) -> float:
    """Spatial-hash cell size [mm]: ``params.hash_cell`` or the mean shell extent.

    The mean over the stones of the larger side of the bounding box of the
    stone grown by the film (the shell the engine collides). Assumption:
    Chipmunk's documentation advises a cell about the average shape size; a
    body's convex pieces share its cells, so the body's extent is the size
    that matters. Measured on the generator's Table 1 sets (mean extent
    ~5 mm): cells of 4-8 mm cost about the same per step, 3 and 15 mm more.
    """
    if params.hash_cell is not None:
        return float(params.hash_cell)
    ext = [float(np.ptp(np.asarray(v, float), axis=0).max()) for v in vertices]
    return float(np.mean(ext)) + 2.0 * float(params.film)


def use_broadphase(space: pymunk.Space, params: DepositParams, cell: float, n_shapes: int) -> None:
    """Switch ``space`` to the spatial hash when ``params.broadphase == "hash"``.

    Chipmunk's broadphase only proposes candidate pairs (shapes whose
    bounding boxes overlap); the narrow phase and the solver are the same
    for both, so the contact model, the time step and the iterations are
    unchanged. What changes is the cost of finding the pairs and the order in
    which contacts are solved, which moves a chaotic pile to another, equally
    valid, final state (the packing statistics are compared in
    tests/test_deposit_speed.py and results/bench_deposit.md). Table size:
    10 cells per shape, as Chipmunk's documentation advises. Chipmunk keys
    the hash on shape ids and cell coordinates, so the run stays
    deterministic.
    """
    if params.broadphase == "hash":
        space.use_spatial_hash(float(cell), int(max(1000, 10 * n_shapes)))


def _material(shape: pymunk.Shape, params: DepositParams) -> None:
    shape.friction = params.shape_friction
    shape.elasticity = params.shape_elasticity


def add_walls(space: pymunk.Space, params: DepositParams, height: float) -> list[pymunk.Segment]:
    """Floor (surface y = 0) and side walls (surfaces x = 0 and x = box_width), static."""
    r = params.wall_thickness / 2
    w = params.box_width
    segs = [
        pymunk.Segment(space.static_body, (-r, -r), (w + r, -r), r),
        pymunk.Segment(space.static_body, (-r, -r), (-r, height), r),
        pymunk.Segment(space.static_body, (w + r, -r), (w + r, height), r),
    ]
    for s in segs:
        _material(s, params)
    space.add(*segs)
    return segs


def add_particle(space: pymunk.Space, vertices: np.ndarray, params: DepositParams, disk: bool = False,
                 diameter: float | None = None, body_type: int = pymunk.Body.DYNAMIC):
    """Add one aggregate as one body; return ``(body, local_vertices, n_pieces)``.

    The body origin is the area centroid of the true outline (of the disk in
    disk mode); mass and moment are those of the true shape. A concave outline
    becomes several convex ``Poly`` pieces of radius ``film`` on the body.
    """
    v = geo.ccw(geo.as_vertices(vertices))
    c = geo.centroid(v)
    rho = float(params.density) * KG_PER_M3_IN_KG_PER_MM3 * float(params.thickness)  # kg/mm^2
    local = v - c
    if disk:
        r = 0.5 * float(diameter)
        mass = rho * math.pi * r * r
        moment = 0.5 * mass * r * r
    else:
        mass = rho * geo.area(v)
        moment = rho * geo.second_moment_about_centroid(v)
    if body_type == pymunk.Body.DYNAMIC:
        body = pymunk.Body(mass, moment)
    else:
        body = pymunk.Body(body_type=body_type)
    body.position = (float(c[0]), float(c[1]))
    if disk:
        shapes = [pymunk.Circle(body, r + params.film)]
    else:
        if params.shape_model == "hull":
            pieces = [local]  # Poly takes the convex hull
        else:
            pieces = (min_convex_pieces if params.decomposition == "min" else convex_pieces)(local)
        shapes = [pymunk.Poly(body, [tuple(p) for p in piece], radius=params.film) for piece in pieces]
    for s in shapes:
        _material(s, params)
    space.add(body, *shapes)
    return body, local, len(shapes)


def core_overlaps(polys) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of stones whose cores overlap and their penetration depth [mm].

    Depth of a pair: the minimum Feret width of their intersection (of its
    largest part for concave stones). Two stones pushed a distance d into each
    other overlap in a lens whose thickness along the contact normal is d, so
    this is the penetration depth for any contact geometry (vertex into edge,
    edge on edge).
    """
    sp = geo.to_shapely(polys) if not isinstance(polys, np.ndarray) else polys
    tree = shapely.STRtree(sp)
    i, j = tree.query(sp, predicate="intersects")
    keep = i < j
    i, j = i[keep], j[keep]
    depth = np.zeros(len(i))
    if len(i):
        inter = shapely.intersection(sp[i], sp[j])
        for k in np.flatnonzero(shapely.area(inter) > 0):
            parts = [g for g in shapely.get_parts(inter[k]) if isinstance(g, shapely.Polygon) and g.area > 0]
            depth[k] = max(min_width(np.asarray(g.exterior.coords)[:-1]) for g in parts)
    pen = depth > 0
    return np.c_[i[pen], j[pen]], depth[pen]


def free_surface(polys, box_width: float, bin_width: float | None = None) -> float:
    """Lowest column top of the pile [mm]: the height under which every column is filled.

    Columns of width ``bin_width`` (default max(1, box_width / 50) mm); a
    column's top is the highest stone point over it.
    """
    bw = bin_width or max(1.0, box_width / 50.0)
    n = max(1, int(round(box_width / bw)))
    edges = np.linspace(0.0, box_width, n + 1)
    sp = geo.to_shapely(polys)
    u = shapely.union_all(sp)
    strips = shapely.box(edges[:-1], -1e9, edges[1:], 1e9)
    parts = shapely.intersection(u, strips)
    tops = np.where(shapely.is_empty(parts), -np.inf, shapely.bounds(parts)[:, 3])
    return float(tops.min())


def _poses(bodies) -> tuple[np.ndarray, np.ndarray]:
    pos = np.array([tuple(b.position) for b in bodies], float).reshape(-1, 2)
    ang = np.array([b.angle for b in bodies], float)
    return pos, ang


def _world(local: np.ndarray, pos: np.ndarray, ang: float) -> np.ndarray:
    # elementwise, not ``local @ rot.T``: a BLAS product rounds by the CPU's kernel
    # (pfcmc.geometry.signed_area), so the same pile would get other coordinates on another machine
    c, s = math.cos(ang), math.sin(ang)
    x, y = local[:, 0], local[:, 1]
    return np.column_stack([c * x - s * y + pos[0], s * x + c * y + pos[1]])


def _shell_penetration(bodies) -> float:
    """Largest penetration of two contact shells reported by the engine [mm]."""
    worst = [0.0]

    def visit(arb):
        for p in arb.contact_point_set.points:
            if -p.distance > worst[0]:
                worst[0] = -p.distance

    for b in bodies:
        b.each_arbiter(visit)
    return worst[0]


# ---------------------------------------------------------------------------
# the stage
# ---------------------------------------------------------------------------

class SettleWindow:
    """The settling rule of :func:`deposit`, shared with the Box2D comparison
    (:mod:`pfcmc.bench.box2d_scene`) so both engines stop on the same test.

    At each sample the bodies' poses are recorded. A body's drift over the
    last ``n_window`` sample periods is the bound on the displacement of its
    farthest point, ``|x_now - x_then| + |angle_now - angle_then| r`` (``r``
    its largest vertex radius plus its film), divided by that time: a speed
    in mm/s. The pile is settled when the mean drift is below ``v_settle`` and
    no body drifted at ``10 v_settle`` or more. Displacements, not
    instantaneous velocities: the iterative contact solver leaves resting
    frictionless stones jittering at mm/s velocities that alternate in sign
    and move them by microns (measured on a frictionless full window: median
    |v| x 0.05 s = 160-310 um, median displacement over 0.05 s 5-11 um), and
    the contact network is what the rule is about.
    """

    def __init__(self, n_window: int, v_settle: float, radius: np.ndarray):
        self.n_window, self.v_settle, self.radius = n_window, v_settle, radius
        self.poses: deque = deque(maxlen=n_window + 1)
        self.mean_drift, self.max_drift = float("inf"), float("inf")
        self.max_speed_run = self.last_max_speed = 0.0

    def sample(self, vel: np.ndarray, om: np.ndarray, t: float, pos: np.ndarray, ang: np.ndarray,
               engine: str = "rigid-body") -> bool:
        """Record one sample at simulated time ``t`` [s] (velocities mm/s, rad/s; poses mm, rad);
        whether the pile is settled. DepositionError on non-finite values (a diverged run)."""
        if not (np.all(np.isfinite(vel)) and np.all(np.isfinite(om)) and np.all(np.isfinite(pos))):
            raise DepositionError(f"the {engine} run diverged (non-finite velocity or position) at t = {t:.4f} s")
        speed = np.hypot(vel[:, 0], vel[:, 1]) + np.abs(om) * self.radius
        self.last_max_speed = float(speed.max())
        self.max_speed_run = max(self.max_speed_run, self.last_max_speed)
        self.poses.append((float(t), np.array(pos, float), np.array(ang, float)))
        if len(self.poses) <= self.n_window:
            return False
        t0, p0, a0 = self.poses[0]
        d = np.hypot(*(pos - p0).T) + np.abs(ang - a0) * self.radius
        drift = d / max(t - t0, 1e-300)
        self.mean_drift, self.max_drift = float(drift.mean()), float(drift.max())
        return self.mean_drift < self.v_settle and self.max_drift < 10 * self.v_settle

    @property
    def residual(self) -> float:
        """Mean drift speed over the last window, mm/s (inf before the window is full)."""
        return self.mean_drift


def deposit(aggregates: AggregateSet, params: DepositParams) -> Packing:
    """Drop ``aggregates`` under gravity, let them settle and saw the window.

    Returns a :class:`~pfcmc.deposition.packing.Packing` whose ``polygons`` are all stones
    of the pile (mm, box coordinates: floor y = 0, walls x = 0 and box_width)
    and whose diagnostics say whether the pile settled. Raises
    :class:`PileTooShort` when the free surface is below the window top,
    :class:`~pfcmc.errors.DepositionError` when a body leaves the box or the
    run diverges, :class:`~pfcmc.errors.GeometryError` when the set does not
    fit the box or stones overlap at the start.
    """
    t0 = time.perf_counter()
    c0 = time.process_time()
    if not isinstance(params, DepositParams):
        raise ConfigError("deposit.params", type(params).__name__, "a DepositParams")
    n = len(aggregates)
    if n == 0:
        raise GeometryError("cannot deposit an empty aggregate set")
    disk = aggregates.meta.get("kind") == "disk"
    W, t = params.box_width, params.film

    # place the set: lowest stone point at DH + t, x as generated
    xmin, ymin, xmax, ymax = aggregates.bounds()
    if xmin < t - 1e-9 or xmax > W - t + 1e-9:
        raise GeometryError(
            f"aggregate set spans x = [{xmin:.3f}, {xmax:.3f}] mm; with film {t} mm it must lie in "
            f"[{t}, {W - t}] (box_width {W} mm)"
        )
    aggs = aggregates.translated(0.0, params.drop_height + t - ymin)
    sizes = np.asarray(aggs.size, float)
    areas = aggs.areas()
    widths = sizes if disk else np.array([min_width(v) for v in aggs.vertices])
    w_min = float(widths.min())
    _, depth = core_overlaps(aggs.vertices)
    if len(depth):
        raise GeometryError(f"{len(depth)} pairs of stones overlap at the start (deepest {depth.max():.3g} mm)")

    top = ymax - ymin + params.drop_height + t
    dt = time_step(w_min, top, params)
    iters = solver_iterations(areas, sizes, params)
    tol = params.tolerance(w_min)
    slop = params.slop
    v_settle = params.settle_threshold(w_min)
    space = _space(params, iters, slop, dt)
    add_walls(space, params, height=top + 2 * params.wall_thickness + 100.0)
    bodies, locals_, pieces = [], [], 0
    for i, v in enumerate(aggs.vertices):
        b, loc, k = add_particle(space, v, params, disk=disk, diameter=sizes[i] if disk else None)
        bodies.append(b)
        locals_.append(loc)
        pieces += k
    cell = hash_cell_size(aggs.vertices, params)
    use_broadphase(space, params, cell, pieces + 3)
    mass = np.array([b.mass for b in bodies])
    inertia = np.array([b.moment for b in bodies])
    radius = np.array([np.sqrt((loc ** 2).sum(axis=1)).max() for loc in locals_]) + t
    log.info("deposit: %d stones (%d pieces), dt = %.3g s, %d iterations, slop %.3g mm, w_min %.3g mm, "
             "broadphase %s (cell %.3g mm)", n, pieces, dt, iters, slop, w_min, params.broadphase, cell)

    per = max(1, int(round(params.sample_every / dt)))
    per_overlap = max(1, int(round(params.overlap_every / (per * dt))))
    n_window = max(1, int(math.ceil(params.settle_time / (per * dt))))
    max_steps = int(math.ceil(params.max_time / dt))
    window = SettleWindow(n_window, v_settle, radius)
    steps, samples, settled = 0, 0, False
    max_pen_run = 0.0
    h, t_sim = dt, 0.0  # current step, simulated time
    h_cap = adaptive_step_cap(slop) if params.adaptive_dt else dt
    while (steps < max_steps) if not params.adaptive_dt else (t_sim < params.max_time * (1 - 1e-12)):
        k = min(per, max_steps - steps) if not params.adaptive_dt else \
            min(per, max(1, int(math.ceil((params.max_time - t_sim) / h))))
        for _ in range(k):
            space.step(h)
        steps += k
        t_sim += k * h
        samples += 1
        vel = np.array([tuple(b.velocity) for b in bodies]).reshape(-1, 2)
        om = np.array([b.angular_velocity for b in bodies])
        now_settled = window.sample(vel, om, t_sim, *_poses(bodies))
        if params.adaptive_dt:
            h_new = adaptive_step(window.last_max_speed, w_min, dt, h_cap, params)
            if h_new != h:
                h = h_new
                space.collision_bias = (1.0 - BIAS_PER_STEP) ** (1.0 / h)
                per = max(1, int(round(params.sample_every / h)))
        if samples % per_overlap == 0:
            max_pen_run = max(max_pen_run, _shell_penetration(bodies))
        if now_settled:
            settled = True
            break
    ke = float(0.5 * (mass * (vel ** 2).sum(axis=1) + inertia * om ** 2).sum())  # kg mm^2/s^2
    pen_end = _shell_penetration(bodies)
    max_pen_run = max(max_pen_run, pen_end)
    residual = window.residual
    pos, ang = _poses(bodies)
    polys = tuple(_world(locals_[i], pos[i], ang[i]) for i in range(n))

    # sanity: bodies in the box, energies finite
    allv = np.concatenate(polys)
    lo = allv.min(axis=0)
    hi = allv.max(axis=0)
    if not np.all(np.isfinite(allv)):
        raise DepositionError("non-finite stone positions after the run")
    cen = pos  # body origins are the stone centroids
    if np.any(cen[:, 0] < 0) or np.any(cen[:, 0] > W) or np.any(cen[:, 1] < 0):
        raise DepositionError(
            f"a stone left the box: centroids span x = [{cen[:, 0].min():.3f}, {cen[:, 0].max():.3f}], "
            f"y >= {cen[:, 1].min():.3f} mm (box x = [0, {W}], floor y = 0)"
        )
    wall_pen = float(max(-lo[0], hi[0] - W, -lo[1], 0.0))  # stone (core) past a wall or the floor
    if wall_pen > tol:
        log.warning("deposit: a stone core is %.3g mm past a wall (tolerance %.3g mm)", wall_pen, tol)
    _, core_depth = core_overlaps(polys)
    max_core = float(core_depth.max()) if len(core_depth) else 0.0
    if not settled:
        log.warning("deposit: pile not settled after %.3f s simulated (residual mean drift %.3g mm/s > %.3g)",
                    t_sim, residual, v_settle)

    # saw the window
    ww, wh = params.window
    x0 = 0.5 * (W - ww)
    y0 = params.floor_margin
    surface = free_surface(polys, W)
    need = y0 + wh + params.surface_margin
    stone_area = float(areas.sum())
    phi = stone_area / (W * max(surface, 1e-9))
    diag = DepositionDiagnostics(
        steps=steps,
        simulated_time=steps * dt if not params.adaptive_dt else t_sim,
        dt=dt,
        max_overlap=max_core,
        max_wall_penetration=wall_pen,
        residual_speed=residual,
        settled=settled,
        wall_time=time.perf_counter() - t0,
        cpu_time=time.process_time() - c0,
        n_attempts=1,
        iterations=iters,
        collision_slop=slop,
        overlap_tol=tol,
        settle_speed=v_settle,
        max_shell_penetration=pen_end,
        max_shell_penetration_run=max_pen_run,
        max_speed_run=window.max_speed_run,
        kinetic_energy=ke * 1e-6,  # kg mm^2/s^2 -> J
        surface=surface,
        n_pieces=pieces,
        min_width=w_min,
    )
    if surface < need:
        raise PileTooShort(need - surface, surface, need, phi, diagnostics=diag)
    return Packing(
        polygons=polys,
        particle_ids=np.arange(n),
        window=(x0, y0, x0 + ww, y0 + wh),
        film=t,
        box_width=W,
        diagnostics=diag,
        size=aggs.size,
        AI=aggs.AI,
        FI=aggs.FI,
    )


def first_set_area(dep: DepositParams) -> float:
    """Stone area [mm^2] of the first set drawn for a window: ``box_width * (floor_margin + window
    height + surface_margin + height_allowance) * packing_estimate``. It depends on the box and window
    only, never on friction or drop height, so a study's replicate r is the same set in every (Phi, DH)."""
    return dep.box_width * (dep.floor_margin + dep.window[1] + dep.surface_margin + dep.height_allowance) \
        * dep.packing_estimate


def sized_set(gen, area: float):
    """The generator parameters ``gen`` asked for ``area`` mm^2 of stone; a set that would fill its
    generation box beyond ``max_fill`` gets a taller box (same width: the set is dropped from higher up)."""
    g = replace(gen, target_area=float(area))
    w, h = g.box
    if area > g.max_fill * w * h:
        g = replace(g, box=(w, area / (g.max_fill * w) * 1.05))
    return g


def grown_area(area: float, short) -> float:
    """The next set's stone area [mm^2] after a pile came out ``short`` (a :class:`PileTooShort`, or
    anything with its ``needed`` and ``surface`` heights in mm): scaled by the ratio of needed to
    reached surface height (the pile's own packing), plus 5 %."""
    return area * short.needed / max(short.surface, 1e-9) * 1.05


def make_packing(gen, dep: DepositParams, seed, first=None) -> Packing:
    """Generate a set sized for the window, deposit it, retry with more stone when the pile is short.

    The one rule for sizing and retrying (the CLI and the study runner both call it): the first set
    has :func:`first_set_area`, each retry :func:`grown_area`, every set :func:`sized_set`'s box; at
    most ``dep.max_attempts`` sets. ``first``: the first set, already generated (the study's generate
    stage, cached and common to every parameter set); else it is drawn here. Every set drawn here uses
    ``seed`` (same inputs, same result). A generator with a fixed ``n_particles`` is scaled by count
    instead of area. Raises DepositionError when the last pile is still short.
    """
    from ..aggregates.generator import generate

    box = tuple(float(x) for x in getattr(gen, "box", (dep.box_width, 0.0)))
    if abs(box[0] - dep.box_width) > 1e-9:
        raise ConfigError("generator.box", box, f"a width equal to deposit.box_width = {dep.box_width} mm")
    area = first_set_area(dep)
    count = getattr(gen, "n_particles", None)  # a fixed count takes priority in the generator: scale it instead
    last = None
    for attempt in range(1, dep.max_attempts + 1):
        if attempt == 1 and first is not None:
            aggs = first
        elif count is not None:
            aggs = generate(replace(gen, n_particles=int(count)), seed)
        else:
            aggs = generate(sized_set(gen, area), seed)
        try:
            p = deposit(aggs, dep)
        except PileTooShort as exc:
            last = exc
            grown = grown_area(area, exc)
            log.info("make_packing: attempt %d short by %.2f mm; scaling the set by %.3f", attempt, exc.shortfall,
                     grown / area)
            if count is not None:
                count = int(math.ceil(count * grown / area))
            area = grown
            continue
        return replace(p, diagnostics=replace(p.diagnostics, n_attempts=attempt))
    raise DepositionError(f"make_packing: pile still short after {dep.max_attempts} attempts ({last})")
