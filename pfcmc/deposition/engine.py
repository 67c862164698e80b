"""Gravimetric deposition of an aggregate set in a 2D rigid-body engine (pymunk).

The second stage of the paper's pipeline (the paper, "DEM gravimetric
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
    Over the last ``settling.time``, the stones' mean drift (the displacement of
    each stone's farthest point over that time, divided by it) is below
    ``settling.speed`` and no stone drifted at ten times that
    (:class:`SettleWindow`). Default ``settling.speed = t / settling.time``, t the
    mortar film (the engine's, or for bare stones the 60 um they are coated
    with afterwards): a stone moves less than one film thickness during the
    settling window, so the contact network (bridges where two stones are
    closer than 2 t) is frozen. A pile that has not met the rule at
    ``settling.max_time`` is returned with ``settled = False``.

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
from typing import Any

import numpy as np
import pymunk
import shapely

from .. import geometry as geo
from ..aggregates.aggregate_set import AggregateSet
from .decompose import convex_pieces, min_convex_pieces
from ..errors import ConfigError, DepositionError, GeometryError
from .packing import DepositionDiagnostics, Packing
from .params import BoxParams, DepositParams, EngineParams, SettlingParams, SizingParams  # noqa: F401 (re-exported)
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
    if params.engine.dt is not None:
        return float(params.engine.dt)
    v = math.sqrt(2.0 * GRAVITY_MM_S2 * max(fall_height, 0.0))
    dx = params.engine.courant * w_min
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
    v = (1.0 + float(params.restitution)) * float(v_max) + GRAVITY_MM_S2 * float(params.settling.sample_every)
    h = params.engine.courant * w_min / max(v, 1e-12)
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
    if params.engine.iterations is not None:
        return int(params.engine.iterations)
    height = float(np.sum(areas)) / (params.box.width * params.sizing.packing_estimate)
    layers = height / max(float(np.median(sizes)), 1e-9)
    return int(np.clip(math.ceil(layers), 20 if params.friction == 0 else 10, 100))


#: fraction of the shell overlap beyond the slop corrected per step; Chipmunk's
#: default corrects 10 % per 1/60 s game step; our steps are ~100 times shorter,
#: so the per-second default would leave resting contacts sinking in a deep
#: pile. Keeping 10 % per step keeps Chipmunk's designed (stable) correction.
BIAS_PER_STEP = 0.1


def _space(params: DepositParams, iterations: int, slop: float, dt: float | None = None) -> pymunk.Space:
    """A fresh single-threaded Space with gravity (mm-kg-s), no damping, sleeping only with
    ``engine.sleep_time``.

    With ``dt``, ``collision_bias`` is set so that :data:`BIAS_PER_STEP` of a
    penetration beyond ``slop`` is corrected per step of ``dt``.
    """
    space = pymunk.Space(threaded=False)
    space.gravity = (0.0, -GRAVITY_MM_S2)
    space.iterations = int(iterations)
    space.collision_slop = float(slop)
    space.damping = 1.0
    if params.engine.sleep_time is not None:
        space.sleep_time_threshold = float(params.engine.sleep_time)
    if dt is not None:
        space.collision_bias = (1.0 - BIAS_PER_STEP) ** (1.0 / float(dt))
    return space


def hash_cell_size(vertices, params: DepositParams) -> float:
    """Spatial-hash cell size [mm]: ``params.engine.hash_cell`` or the mean shell extent.

    The mean over the stones of the larger side of the bounding box of the
    stone grown by the film (the shell the engine collides). Assumption:
    Chipmunk's documentation advises a cell about the average shape size; a
    body's convex pieces share its cells, so the body's extent is the size
    that matters. Measured on the generator's Table 1 sets (mean extent
    ~5 mm): cells of 4-8 mm cost about the same per step, 3 and 15 mm more.
    """
    if params.engine.hash_cell is not None:
        return float(params.engine.hash_cell)
    ext = [float(np.ptp(np.asarray(v, float), axis=0).max()) for v in vertices]
    return float(np.mean(ext)) + 2.0 * float(params.film)


def use_broadphase(space: pymunk.Space, params: DepositParams, cell: float, n_shapes: int) -> None:
    """Switch ``space`` to the spatial hash when ``params.engine.broadphase == "hash"``.

    Chipmunk's broadphase only proposes candidate pairs (shapes whose
    bounding boxes overlap); the narrow phase and the solver are the same
    for both, so the contact model, the time step and the iterations are
    unchanged. What changes is the cost of finding the pairs and the order in
    which contacts are solved, which moves a chaotic pile to another, equally
    valid, final state (the packing statistics are compared in
    tests/deposition/test_deposit_speed.py and results/bench_deposit.md). Table size:
    10 cells per shape, as Chipmunk's documentation advises. Chipmunk keys
    the hash on shape ids and cell coordinates, so the run stays
    deterministic.
    """
    if params.engine.broadphase == "hash":
        space.use_spatial_hash(float(cell), int(max(1000, 10 * n_shapes)))


def _material(shape: pymunk.Shape, params: DepositParams) -> None:
    shape.friction = params.shape_friction
    shape.elasticity = params.shape_elasticity


def add_walls(space: pymunk.Space, params: DepositParams, height: float) -> list[pymunk.Segment]:
    """Floor (surface y = 0) and side walls (surfaces x = 0 and x = box_width), static."""
    r = params.box.wall_thickness / 2
    w = params.box.width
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
        if params.engine.shape_model == "hull":
            pieces = [local]  # Poly takes the convex hull
        else:
            pieces = (min_convex_pieces if params.engine.decomposition == "min" else convex_pieces)(local)
        shapes = [pymunk.Poly(body, [tuple(p) for p in piece], radius=params.film) for piece in pieces]
    for s in shapes:
        _material(s, params)
    space.add(body, *shapes)
    return body, local, len(shapes)


def core_overlaps(polys) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of stones whose cores overlap and their penetration depth [mm].

    Depth of a pair: the largest minimum Feret width of the convex pieces
    (:func:`pfcmc.deposition.decompose.convex_pieces`) of the parts of their
    intersection. Two stones pushed a distance d into each other overlap in a
    lens whose thickness along the contact normal is d, so for a convex lens
    its Feret width is the penetration depth for any contact geometry (vertex
    into edge, edge on edge). Concave stones can touch along two faces at an
    angle at once (a stone resting in a notch): the overlap is then a bent
    sliver, whose Feret width (that of its convex hull) is the width of the
    bend, not the sliver's thickness; each of its convex pieces has the
    thickness of its arm.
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
            depth[k] = max(_lens_depth(g) for g in parts)
    pen = depth > 0
    return np.c_[i[pen], j[pen]], depth[pen]


def _lens_depth(g: shapely.Polygon) -> float:
    """Thickness [mm] of one part of an overlap: the largest minimum Feret width of its convex pieces
    (a convex part is its own one piece; its outline only, holes of a part are ignored)."""
    v = np.asarray(g.exterior.coords)[:-1]
    try:
        pieces = convex_pieces(v)
    except GeometryError:  # pragma: no cover - an intersection of simple polygons is simple
        return min_width(v)
    return max(min_width(q) for q in pieces)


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

    The steps: place the set above the floor (:func:`_placed`), build the engine's scene
    (:func:`_scene`), step it until the settling rule or the time cap ends the run
    (:func:`_settle`), check the pile (:func:`_checked_pile`) and saw the window
    (:func:`_sawn`).
    """
    t0 = time.perf_counter()
    c0 = time.process_time()
    if not isinstance(params, DepositParams):
        raise ConfigError("deposit.params", type(params).__name__, "a DepositParams")
    if len(aggregates) == 0:
        raise GeometryError("cannot deposit an empty aggregate set")
    placed = _placed(aggregates, params)
    scene = _scene(placed, params)
    run = _settle(scene, params, placed.w_min)
    pos, ang = _poses(scene.bodies)
    polys = tuple(_world(scene.locals_[i], pos[i], ang[i]) for i in range(len(aggregates)))
    wall_pen, max_core = _checked_pile(polys, pos, params, scene.tol)
    if not run.settled:
        log.warning("deposit: pile not settled after %.3f s simulated (residual mean drift %.3g mm/s > %.3g)",
                    run.t_sim, run.window.residual, scene.v_settle)
    return _sawn(placed, scene, run, polys, wall_pen, max_core, params, t0, c0)


@dataclass(frozen=True)
class _Placed:
    """The set translated to its drop position, with the sizes the engine's numerics derive from (mm)."""

    aggs: AggregateSet
    disk: bool
    sizes: np.ndarray
    areas: np.ndarray
    w_min: float
    top: float  # height of the set's top above the floor


def _placed(aggregates: AggregateSet, params: DepositParams) -> _Placed:
    """Place the set: lowest stone point at DH + film, x as generated; refuse a set wider than the box or
    stones overlapping at the start."""
    disk = aggregates.meta.get("kind") == "disk"
    W, t = params.box.width, params.film
    xmin, ymin, xmax, ymax = aggregates.bounds()
    if xmin < t - 1e-9 or xmax > W - t + 1e-9:
        raise GeometryError(
            f"aggregate set spans x = [{xmin:.3f}, {xmax:.3f}] mm; with film {t} mm it must lie in "
            f"[{t}, {W - t}] (box_width {W} mm)"
        )
    aggs = aggregates.translated(0.0, params.drop_height + t - ymin)
    sizes = np.asarray(aggs.size, float)
    widths = sizes if disk else np.array([min_width(v) for v in aggs.vertices])
    _, depth = core_overlaps(aggs.vertices)
    if len(depth):
        raise GeometryError(f"{len(depth)} pairs of stones overlap at the start (deepest {depth.max():.3g} mm)")
    return _Placed(aggs=aggs, disk=disk, sizes=sizes, areas=aggs.areas(), w_min=float(widths.min()),
                   top=ymax - ymin + params.drop_height + t)


@dataclass
class _Scene:
    """The engine's space with its bodies and the numerics chosen for this set."""

    space: Any
    bodies: list
    locals_: list
    pieces: int
    mass: np.ndarray
    inertia: np.ndarray
    radius: np.ndarray
    dt: float
    iters: int
    tol: float
    slop: float
    v_settle: float


def _scene(placed: _Placed, params: DepositParams) -> _Scene:
    """Build the space: walls, one body per stone (convex pieces), the broadphase, the time step and
    iteration count for the set's sizes."""
    aggs, sizes, w_min = placed.aggs, placed.sizes, placed.w_min
    dt = time_step(w_min, placed.top, params)
    iters = solver_iterations(placed.areas, sizes, params)
    slop = params.slop
    space = _space(params, iters, slop, dt)
    add_walls(space, params, height=placed.top + 2 * params.box.wall_thickness + 100.0)
    bodies, locals_, pieces = [], [], 0
    for i, v in enumerate(aggs.vertices):
        b, loc, k = add_particle(space, v, params, disk=placed.disk, diameter=sizes[i] if placed.disk else None)
        bodies.append(b)
        locals_.append(loc)
        pieces += k
    cell = hash_cell_size(aggs.vertices, params)
    use_broadphase(space, params, cell, pieces + 3)
    log.info("deposit: %d stones (%d pieces), dt = %.3g s, %d iterations, slop %.3g mm, w_min %.3g mm, "
             "broadphase %s (cell %.3g mm)", len(aggs), pieces, dt, iters, slop, w_min, params.engine.broadphase,
             cell)
    return _Scene(space=space, bodies=bodies, locals_=locals_, pieces=pieces,
                  mass=np.array([b.mass for b in bodies]), inertia=np.array([b.moment for b in bodies]),
                  radius=np.array([np.sqrt((loc ** 2).sum(axis=1)).max() for loc in locals_]) + params.film,
                  dt=dt, iters=iters, tol=params.tolerance(w_min), slop=slop,
                  v_settle=params.settle_threshold(w_min))


@dataclass
class _Run:
    """How the stepping ended: steps, simulated time (s), settled, the largest shell penetration seen (mm),
    the last velocities (mm/s, rad/s) and the settling window."""

    steps: int
    t_sim: float
    settled: bool
    max_pen_run: float
    vel: np.ndarray
    om: np.ndarray
    window: SettleWindow


def _settle(scene: _Scene, params: DepositParams, w_min: float) -> _Run:
    """Step the space, sampling the bodies every ``sample_every`` s, until the settling rule holds or the
    time cap is reached; with ``adaptive_dt`` the step follows the fastest stone (``w_min``: the set's
    smallest width, mm)."""
    dt, bodies, space = scene.dt, scene.bodies, scene.space
    per = max(1, int(round(params.settling.sample_every / dt)))
    per_overlap = max(1, int(round(params.settling.overlap_every / (per * dt))))
    n_window = max(1, int(math.ceil(params.settling.time / (per * dt))))
    max_steps = int(math.ceil(params.settling.max_time / dt))
    window = SettleWindow(n_window, scene.v_settle, scene.radius)
    steps, samples, settled = 0, 0, False
    max_pen_run = 0.0
    h, t_sim = dt, 0.0  # current step, simulated time
    adaptive, t_max = params.engine.adaptive_dt, params.settling.max_time
    h_cap = adaptive_step_cap(scene.slop) if adaptive else dt
    while (steps < max_steps) if not adaptive else (t_sim < t_max * (1 - 1e-12)):
        k = min(per, max_steps - steps) if not adaptive else \
            min(per, max(1, int(math.ceil((t_max - t_sim) / h))))
        for _ in range(k):
            space.step(h)
        steps += k
        t_sim += k * h
        samples += 1
        vel = np.array([tuple(b.velocity) for b in bodies]).reshape(-1, 2)
        om = np.array([b.angular_velocity for b in bodies])
        now_settled = window.sample(vel, om, t_sim, *_poses(bodies))
        if adaptive:
            h_new = adaptive_step(window.last_max_speed, w_min, dt, h_cap, params)
            if h_new != h:
                h = h_new
                space.collision_bias = (1.0 - BIAS_PER_STEP) ** (1.0 / h)
                per = max(1, int(round(params.settling.sample_every / h)))
        if samples % per_overlap == 0:
            max_pen_run = max(max_pen_run, _shell_penetration(bodies))
        if now_settled:
            settled = True
            break
    return _Run(steps=steps, t_sim=t_sim, settled=settled, max_pen_run=max_pen_run, vel=vel, om=om,
                window=window)


def _checked_pile(polys, pos, params: DepositParams, tol: float) -> tuple[float, float]:
    """Sanity of the pile at rest: finite positions, every centroid in the box (else DepositionError); the
    deepest stone core past a wall or the floor and the deepest core overlap of two stones (mm)."""
    W = params.box.width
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
    return wall_pen, float(core_depth.max()) if len(core_depth) else 0.0


def _sawn(placed: _Placed, scene: _Scene, run: _Run, polys, wall_pen: float, max_core: float,
          params: DepositParams, t0: float, c0: float) -> Packing:
    """The diagnostics of the run and the window sawn from the pile's middle; :class:`PileTooShort` when
    the free surface is below the window top plus its margin."""
    W = params.box.width
    ww, wh = params.box.window
    x0 = 0.5 * (W - ww)
    y0 = params.box.floor_margin
    surface = free_surface(polys, W)
    need = y0 + wh + params.box.surface_margin
    phi = float(placed.areas.sum()) / (W * max(surface, 1e-9))
    mass, inertia, vel, om = scene.mass, scene.inertia, run.vel, run.om
    ke = float(0.5 * (mass * (vel ** 2).sum(axis=1) + inertia * om ** 2).sum())  # kg mm^2/s^2
    pen_end = _shell_penetration(scene.bodies)
    diag = DepositionDiagnostics(
        steps=run.steps,
        simulated_time=run.steps * scene.dt if not params.engine.adaptive_dt else run.t_sim,
        dt=scene.dt,
        max_overlap=max_core,
        max_wall_penetration=wall_pen,
        residual_speed=run.window.residual,
        settled=run.settled,
        wall_time=time.perf_counter() - t0,
        cpu_time=time.process_time() - c0,
        n_attempts=1,
        iterations=scene.iters,
        collision_slop=scene.slop,
        overlap_tol=scene.tol,
        settle_speed=scene.v_settle,
        max_shell_penetration=pen_end,
        max_shell_penetration_run=max(run.max_pen_run, pen_end),
        max_speed_run=run.window.max_speed_run,
        kinetic_energy=ke * 1e-6,  # kg mm^2/s^2 -> J
        surface=surface,
        n_pieces=scene.pieces,
        min_width=placed.w_min,
    )
    if surface < need:
        raise PileTooShort(need - surface, surface, need, phi, diagnostics=diag)
    aggs = placed.aggs
    return Packing(
        polygons=polys,
        particle_ids=np.arange(len(aggs)),
        window=(x0, y0, x0 + ww, y0 + wh),
        film=params.film,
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
    b = dep.box
    return b.width * (b.floor_margin + b.window[1] + b.surface_margin + dep.sizing.height_allowance) \
        * dep.sizing.packing_estimate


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


def make_packing(gen, dep: DepositParams, seed, first=None, deposit_fn=deposit) -> Packing:
    """Generate a set sized for the window, deposit it, retry with more stone when the pile is short.

    The one rule for sizing and retrying (the CLI and the study runner both call it): the first set
    has :func:`first_set_area`, each retry :func:`grown_area`, every set :func:`sized_set`'s box; at
    most ``dep.sizing.max_attempts`` sets. ``first``: the first set, already generated (the study's generate
    stage, cached and common to every parameter set); else it is drawn here. Every set drawn here uses
    ``seed`` (same inputs, same result). A generator with a fixed ``n_particles`` is scaled by count
    instead of area. Raises DepositionError when the last pile is still short. ``deposit_fn``: the
    deposition function, ``deposit(aggregates, dep)`` (default :func:`deposit`, the stage; the benchmarks
    pass a second engine's, which raises PileTooShort the same way).
    """
    from ..aggregates.generator import generate

    box = tuple(float(x) for x in getattr(gen, "box", (dep.box.width, 0.0)))
    if abs(box[0] - dep.box.width) > 1e-9:
        raise ConfigError("generator.box", box, f"a width equal to deposit.box.width = {dep.box.width} mm")
    area = first_set_area(dep)
    count = getattr(gen, "n_particles", None)  # a fixed count takes priority in the generator: scale it instead
    last = None
    for attempt in range(1, dep.sizing.max_attempts + 1):
        if attempt == 1 and first is not None:
            aggs = first
        elif count is not None:
            aggs = generate(replace(gen, n_particles=int(count)), seed)
        else:
            aggs = generate(sized_set(gen, area), seed)
        try:
            p = deposit_fn(aggs, dep)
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
    raise DepositionError(f"make_packing: pile still short after {dep.sizing.max_attempts} attempts ({last})")
