"""The deposition scene of :func:`pfcmc.deposition.engine.deposit` rebuilt in a second 2D engine: Box2D.

Benchmark-only ("deposition against a second 2D engine on the same
scene"): the optional PyPI package ``box2d`` (pybox2d 2.3.10, Erin Catto's
Box2D 2.3) is imported lazily; nothing in the pipeline depends on it.

What is the same as the pymunk stage (same function of the same
:class:`~pfcmc.deposition.engine.DepositParams`): the set and its placement (lowest
shell at DH), the convex pieces of each stone (:func:`pfcmc.deposition.decompose.convex_pieces`
or the hull), mass and moment of the true outline (set explicitly, so
overlapping grown pieces do not count twice), pair friction Phi and
restitution e (Box2D mixes friction as sqrt(f1 f2) and restitution as
max(e1, e2), so every fixture gets Phi and e themselves), gravity, thick
static floor and walls, the time step (:func:`pfcmc.deposition.engine.time_step`), the
velocity iterations (:func:`pfcmc.deposition.engine.solver_iterations`), no sleeping,
no damping, and the settling criterion (windowed mean speed, the same
sampling and thresholds) and time cap.

What differs, because Box2D has it differently:

* Coated contact. Box2D polygons have a fixed skin (``b2_polygonRadius``,
  0.01 length units) instead of Chipmunk's free ``Poly`` radius, so the film
  is built into the fixtures: each convex piece is grown by ``t_eff`` (shapely
  buffer, round joins with 2 segments per quarter circle; GEOS rounds the
  segment count of an arc, so a chord spans at most 67.5 degrees and cuts the
  rounded corner by at most 1 - cos(33.75 deg) = 17 % of t_eff, 9 um here) and the grown polygon is split
  into fans of at most ``b2_maxPolygonVertices`` vertices. The union of the
  grown pieces is the grown stone (the Minkowski sum distributes over the
  union). ``t_eff = t - polygonRadius + linearSlop / 2 - slop / 2`` makes two
  stones rest at the pymunk pile's spacing, 2t minus the pymunk collision
  slop (Box2D keeps skins overlapping by ``b2_linearSlop``).
* Position correction: Box2D has separate position iterations (nonlinear
  Gauss-Seidel, default 3), Chipmunk a velocity bias. We keep Box2D's
  default of 3 position iterations.
* Continuous collision (time of impact against static bodies) is off: the
  time step already keeps the per-step displacement below half the smallest
  stone width, which is how the pymunk stage avoids tunnelling.
* Box2D computes in single precision (positions to ~3e-5 mm at 300 mm).

Units are mm-kg-s as in the pymunk stage; Box2D's tuning constants (slop
0.005, skin 0.01, maximum translation 2 per step, restitution threshold
1/s) then read in mm, and the stones (1-19 mm) are in the size range Box2D
is tuned for (0.1-10 units).
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np
import shapely

from .. import geometry as geo
from ..aggregates.aggregate_set import AggregateSet
from ..deposition.decompose import convex_pieces, min_convex_pieces
from ..deposition.engine import (
    DepositParams,
    PileTooShort,
    SettleWindow,
    _placed,
    _world,
    core_overlaps,
    free_surface,
    solver_iterations,
    time_step,
)
from ..errors import ConfigError, DepositionError, GeometryError
from ..deposition.packing import DepositionDiagnostics, Packing
from ..units import GRAVITY_MM_S2, KG_PER_M3_IN_KG_PER_MM3

log = logging.getLogger(__name__)

#: Box2D's default position iterations (its testbed and manual)
POSITION_ITERATIONS = 3


def optional_engine(module: str, engine: str, package: str):
    """Import the optional engine ``module`` (a bench extra), or a ConfigError naming ``engine`` and the
    PyPI ``package`` to install."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:  # pragma: no cover - optional package
        raise ConfigError("engine", engine, f"installed PyPI package '{package}' (pip install {package})") from exc


def fans(poly: np.ndarray, max_vertices: int) -> list[np.ndarray]:
    """Split a convex CCW polygon into convex fans of at most ``max_vertices`` vertices.

    Consecutive fans share the chord from vertex 0; their union is the polygon.
    """
    poly = np.asarray(poly, float)
    n = len(poly)
    if n <= max_vertices:
        return [poly]
    out, i = [], 1
    while i < n - 1:
        j = min(i + max_vertices - 2, n - 1)
        out.append(np.vstack([poly[:1], poly[i:j + 1]]))
        i = j
    return out


def grown_pieces(piece: np.ndarray, grow: float, max_vertices: int) -> list[np.ndarray]:
    """Convex ``piece`` grown by ``grow`` mm (round joins, 2 chords per quarter), split for Box2D."""
    g = shapely.Polygon(piece)
    if grow > 0:
        g = g.buffer(grow, quad_segs=2, join_style="round")
    v = geo.ccw(np.asarray(g.exterior.coords)[:-1])
    return fans(v, max_vertices)


def wall_boxes(params: DepositParams, top: float) -> tuple[tuple[float, float, float, float], ...]:
    """Floor (surface y = 0) and side walls (surfaces x = 0 and x = box_width) as boxes
    ``(half width, half height, centre x, centre y)`` [mm], the walls ``top`` + 100 mm high."""
    W, wt = params.box.width, params.box.wall_thickness
    hgt = top + 2 * wt + 100.0
    return ((W / 2 + wt, wt / 2, W / 2, -wt / 2), (wt / 2, hgt / 2, -wt / 2, hgt / 2 - wt),
            (wt / 2, hgt / 2, W + wt / 2, hgt / 2 - wt))


def effective_growth(film: float, slop: float, B) -> float:
    """Growth of the fixtures [mm] that makes two Box2D stones rest 2 film - slop apart (see module doc)."""
    return max(0.0, film - B.b2_polygonRadius + 0.5 * B.b2_linearSlop - 0.5 * slop)


def deposit_box2d(aggregates: AggregateSet, params: DepositParams,
                  position_iterations: int = POSITION_ITERATIONS) -> Packing:
    """:func:`pfcmc.deposition.engine.deposit` in Box2D: same scene, same stopping rule, same outputs.

    Raises :class:`~pfcmc.deposition.engine.PileTooShort` (with ``diagnostics``) like
    the pymunk stage. The engine's shell penetrations are not measured
    (pybox2d does not expose contact separations): NaN; ``collision_slop``
    is ``b2_linearSlop``; ``n_pieces`` counts Box2D fixtures.
    """
    B = optional_engine("Box2D", "box2d", "box2d")
    t0, c0 = time.perf_counter(), time.process_time()
    aggs, sizes, areas, w_min, top = placed_polygons(aggregates, params, "Box2D")
    n, t = len(aggs), params.film
    dt = time_step(w_min, top, params)
    iters = solver_iterations(areas, sizes, params)
    tol = params.tolerance(w_min)
    slop = params.slop  # the pymunk stage's collision slop
    grow = effective_growth(t, slop, B)
    v_settle = params.settle_threshold(w_min)
    maxv = int(B.b2_maxPolygonVertices)

    world = B.b2World(gravity=(0.0, -GRAVITY_MM_S2), doSleep=False)
    world.continuousPhysics = False
    world.subStepping = False
    walls = world.CreateStaticBody(position=(0.0, 0.0))
    for hx, hy, cx, cy in wall_boxes(params, top):
        walls.CreatePolygonFixture(box=(hx, hy, (cx, cy), 0.0), friction=params.friction,
                                   restitution=params.restitution)
    rho = float(params.density) * KG_PER_M3_IN_KG_PER_MM3 * float(params.thickness)  # kg/mm^2
    split = min_convex_pieces if params.engine.decomposition == "min" else convex_pieces
    bodies, locals_, n_fix = [], [], 0
    for v in aggs.vertices:
        v = geo.ccw(geo.as_vertices(v))
        c = geo.centroid(v)
        local = v - c
        body = world.CreateDynamicBody(position=(float(c[0]), float(c[1])), angle=0.0)
        pieces = [np.asarray(shapely.convex_hull(shapely.MultiPoint(local)).exterior.coords)[:-1]] \
            if params.engine.shape_model == "hull" else split(local)
        for piece in pieces:
            for f in grown_pieces(piece, grow, maxv):
                body.CreatePolygonFixture(vertices=[tuple(map(float, p)) for p in f], density=0.0,
                                          friction=params.friction, restitution=params.restitution)
                n_fix += 1
        body.massData = B.b2MassData(mass=rho * geo.area(v), center=(0.0, 0.0),
                                     I=rho * geo.second_moment_about_centroid(v))
        bodies.append(body)
        locals_.append(local)
    radius = np.array([np.sqrt((loc ** 2).sum(axis=1)).max() for loc in locals_]) + t
    log.info("box2d: %d stones (%d fixtures), dt %.3g s, %d/%d iterations, growth %.4g mm", n, n_fix, dt,
             iters, position_iterations, grow)

    def state():
        vel = np.array([tuple(b.linearVelocity) for b in bodies]).reshape(-1, 2)
        om = np.array([b.angularVelocity for b in bodies])
        pos = np.array([tuple(b.position) for b in bodies]).reshape(-1, 2)
        return vel, om, pos, np.array([b.angle for b in bodies])

    steps, settled, window = settle_loop(lambda: world.Step(dt, iters, position_iterations), state, params, dt,
                                         radius, v_settle, "Box2D")
    return sawn_packing(aggs, locals_, state()[2:], params, dict(
        steps=steps, simulated_time=steps * dt, dt=dt, residual_speed=window.residual, settled=settled,
        iterations=iters, collision_slop=float(B.b2_linearSlop), overlap_tol=tol, settle_speed=v_settle,
        max_shell_penetration=float("nan"), max_shell_penetration_run=float("nan"),
        max_speed_run=window.max_speed_run, n_pieces=n_fix, min_width=w_min), areas, "Box2D", (t0, c0))


def placed_polygons(aggregates: AggregateSet, params: DepositParams, engine: str):
    """The stage's placement (:func:`pfcmc.deposition.engine._placed`: lowest stone at DH + film, the set's
    checks) for a second engine, which has no disk mode: ``(set, sizes, areas, w_min, top)`` in mm."""
    if len(aggregates) == 0:
        raise GeometryError("cannot deposit an empty aggregate set")
    if aggregates.meta.get("kind") == "disk":
        raise ConfigError("aggregates.kind", "disk", f"polygon stones (the {engine} scene has no disk mode)")
    p = _placed(aggregates, params)
    return p.aggs, p.sizes, p.areas, p.w_min, p.top


def settle_loop(step, state, params: DepositParams, dt: float, radius: np.ndarray, v_settle: float, engine: str):
    """The settling loop of :func:`pfcmc.deposition.engine.deposit`, step for step, for a second engine.

    ``step()`` advances the engine by ``dt`` s; ``state()`` returns the bodies' velocities (mm/s),
    angular velocities (rad/s), positions (mm) and angles (rad). Returns ``(steps, settled, window)``.
    """
    per = max(1, int(round(params.settling.sample_every / dt)))
    n_window = max(1, int(math.ceil(params.settling.time / (per * dt))))
    max_steps = int(math.ceil(params.settling.max_time / dt))
    window = SettleWindow(n_window, v_settle, radius)
    steps = 0
    while steps < max_steps:
        k = min(per, max_steps - steps)
        for _ in range(k):
            step()
        steps += k
        vel, om, pos, ang = state()
        if window.sample(vel, om, steps * dt, pos, ang, engine=engine):
            return steps, True, window
    return steps, False, window


def sawn_packing(aggs: AggregateSet, locals_, poses, params: DepositParams, diag: dict, areas: np.ndarray,
                 engine: str, clocks: tuple[float, float]) -> Packing:
    """The pile of a second engine as the stage's :class:`~pfcmc.deposition.packing.Packing`.

    ``poses``: the bodies' positions (mm) and angles (rad); ``diag``: the run's
    :class:`~pfcmc.deposition.packing.DepositionDiagnostics` fields other than the pile's
    (overlaps, wall penetration, free surface) and the clocks; ``clocks``: ``perf_counter`` and
    ``process_time`` at the start of the deposit (the times include the pile's checks, as the stage's do).
    Raises PileTooShort like the stage.
    """
    W, t = params.box.width, params.film
    pos, ang = poses
    polys = tuple(_world(loc, p, a) for p, a, loc in zip(pos, ang, locals_))
    allv = np.concatenate(polys)
    if not np.all(np.isfinite(allv)):
        raise DepositionError(f"non-finite stone positions after the {engine} run")
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    _, depth = core_overlaps(polys)
    surface = free_surface(polys, W)
    diag = DepositionDiagnostics(max_overlap=float(depth.max()) if len(depth) else 0.0,
                                 max_wall_penetration=float(max(-lo[0], hi[0] - W, -lo[1], 0.0)),
                                 surface=surface, wall_time=time.perf_counter() - clocks[0],
                                 cpu_time=time.process_time() - clocks[1], **diag)
    ww, wh = params.box.window
    need = params.box.floor_margin + wh + params.box.surface_margin
    if surface < need:
        raise PileTooShort(need - surface, surface, need, float(areas.sum()) / (W * max(surface, 1e-9)),
                           diagnostics=diag)
    x0 = 0.5 * (W - ww)
    return Packing(polygons=polys, particle_ids=np.arange(len(polys)),
                   window=(x0, params.box.floor_margin, x0 + ww, params.box.floor_margin + wh),
                   film=t, box_width=W, diagnostics=diag, size=aggs.size, AI=aggs.AI, FI=aggs.FI)
