"""The deposition scene of :func:`pfcmc.deposition.engine.deposit` in a third 2D engine: Box2D 3.

Benchmark-only, like :mod:`pfcmc.bench.box2d_scene`: the optional PyPI package ``pyb2d3``
(Box2D 3.1, MIT) is imported lazily; nothing in the pipeline depends on it. The question it
answers is whether Box2D 3's solver, built for large stacks, deposits a pile faster than the
stage at the stage's accuracy.

What is the same as the pymunk stage (and as the Box2D 2.3 scene): the set and its placement,
the convex pieces of each stone, mass and moment of the true outline (set explicitly), pair
friction Phi and restitution e on every shape, gravity, thick static floor and walls, the time
step (:func:`pfcmc.deposition.engine.time_step`), no sleeping, no damping, continuous collision
off (the time step is what keeps the stage from tunnelling), and the settling rule and time cap
(:func:`pfcmc.bench.box2d_scene.settle_loop`).

What Box2D 3 has differently, and how the scene sets it:

* Film. Box2D 3 polygons carry a rounding radius, as Chipmunk's ``Poly`` does: each convex piece
  (split into fans of at most 8 vertices, Box2D's limit) gets radius ``film``. No grown fixtures.
* Solver. Box2D 3 takes ``substeps`` sub-steps per step, each one relaxed Gauss-Seidel sweep with
  soft contacts (a spring of ``contact_hertz`` with damping ratio ``damping_ratio``), instead of
  the stage's ``iterations`` sweeps of hard contacts per step. The contact frequency is set to the
  largest Box2D allows, a quarter of the sub-step rate, so that the stones are as rigid as the
  solver can make them. The damping ratio is a case option: Box2D's default 10, or 1 (critical).
* Push-out speed. Box2D caps the speed at which an overlap is pushed apart (3 length units per
  second by default). In mm that is 3 mm/s, which would leave overlaps that the fall creates
  standing when the pile settles; the scene lifts the cap to the displacement bound of the time
  step, ``courant * w_min / dt`` (the stage's own rule: a stone moves at most that much per step).
* Speed cap. Box2D's ``maximum_linear_speed`` (400 units/s by default) would clip the fall
  (2-3 m/s here), so it is lifted to 1e6 mm/s.
* Units. mm-kg-s as in the stage, with Box2D's length units per metre left at 1: its slop
  (5 um) and speculative distance (20 um) then read in mm, for stones of 1-19 mm.
* Single precision, like Box2D 2.3.
"""
from __future__ import annotations

import logging
import time

import numpy as np
import shapely

from .. import geometry as geo
from ..aggregates.aggregate_set import AggregateSet
from ..deposition.decompose import convex_pieces, min_convex_pieces
from ..deposition.engine import DepositParams, time_step
from ..errors import ConfigError
from ..deposition.packing import Packing
from ..units import GRAVITY_MM_S2, KG_PER_M3_IN_KG_PER_MM3
from .box2d_scene import fans, optional_engine, placed_polygons, sawn_packing, settle_loop, wall_boxes

log = logging.getLogger(__name__)

#: Box2D 3's vertex limit of a polygon (B2_MAX_POLYGON_VERTICES)
MAX_VERTICES = 8
#: Box2D 3's default sub-steps per step and contact damping ratio
SUBSTEPS = 4
DAMPING_RATIO = 10.0
#: Box2D 3's linear slop in length units (B2_LINEAR_SLOP, 0.005 m per metre; mm here)
LINEAR_SLOP = 0.005


def contact_hertz(dt: float, substeps: int) -> float:
    """The stiffest contact Box2D 3 allows [Hz]: a quarter of the sub-step rate (its b2_contactHertz cap)."""
    return 0.25 * substeps / dt


def deposit_box2d3(aggregates: AggregateSet, params: DepositParams, substeps: int = SUBSTEPS,
                   damping_ratio: float = DAMPING_RATIO) -> Packing:
    """:func:`pfcmc.deposition.engine.deposit` in Box2D 3: same scene, same stopping rule, same outputs.

    ``substeps``: Box2D's sub-steps per time step; ``damping_ratio``: of its soft contacts. The
    engine's shell penetrations are not measured: NaN; ``iterations`` reports the sub-steps,
    ``collision_slop`` Box2D's linear slop and ``n_pieces`` its polygons.
    """
    b2 = optional_engine("pyb2d3", "box2d3", "pyb2d3")
    t0, c0 = time.perf_counter(), time.process_time()
    if int(substeps) < 1:
        raise ConfigError("box2d3.substeps", substeps, "an integer >= 1")
    if not float(damping_ratio) > 0:
        raise ConfigError("box2d3.damping_ratio", damping_ratio, "a number > 0")
    aggs, _, areas, w_min, top = placed_polygons(aggregates, params, "Box2D 3")
    n, t = len(aggs), params.film
    dt = time_step(w_min, top, params)
    hertz = contact_hertz(dt, int(substeps))
    push = params.engine.courant * w_min / dt
    world = b2.World(gravity=(0.0, -GRAVITY_MM_S2), maximum_linear_speed=1e6, contact_hertz=hertz,
                     contact_damping_ratio=float(damping_ratio))
    world.set_contact_tuning(hertz, float(damping_ratio), push)
    world.sleeping_enabled = False
    world.continuous_enabled = False
    material = b2.surface_material(friction=float(params.friction), restitution=float(params.restitution))
    walls = world.create_static_body(position=(0.0, 0.0))
    wall_def = b2.shape_def(material=material)
    for hx, hy, cx, cy in wall_boxes(params, top):
        walls.create_polygon_shape(wall_def, b2.box(hx, hy, center=(cx, cy), rotation=0.0))
    rho = float(params.density) * KG_PER_M3_IN_KG_PER_MM3 * float(params.thickness)  # kg/mm^2
    split = min_convex_pieces if params.engine.decomposition == "min" else convex_pieces
    stone_def = b2.shape_def(material=material, density=1.0, update_body_mass=False)
    bodies, locals_, n_poly = [], [], 0
    for v in aggs.vertices:
        v = geo.ccw(geo.as_vertices(v))
        c = geo.centroid(v)
        local = v - c
        body = world.create_dynamic_body(position=(float(c[0]), float(c[1])))
        pieces = [np.asarray(shapely.convex_hull(shapely.MultiPoint(local)).exterior.coords)[:-1]] \
            if params.engine.shape_model == "hull" else split(local)
        for piece in pieces:
            for f in fans(geo.ccw(piece), MAX_VERTICES):
                body.create_polygon_shape(stone_def, b2.polygon(points=np.asarray(f, np.float32), radius=float(t)))
                n_poly += 1
        mass = b2.MassData()
        mass.mass, mass.center = rho * geo.area(v), (0.0, 0.0)
        mass.rotational_inertia = rho * geo.second_moment_about_centroid(v)
        body.mass_data = mass
        bodies.append(body)
        locals_.append(local)
    radius = np.array([np.sqrt((loc ** 2).sum(axis=1)).max() for loc in locals_]) + t
    v_settle = params.settle_threshold(w_min)
    log.info("box2d3: %d stones (%d polygons), dt %.3g s, %d sub-steps, contact %.4g Hz, damping %g, "
             "push %.4g mm/s", n, n_poly, dt, substeps, hertz, damping_ratio, push)

    def state():
        vel = np.array([tuple(b.linear_velocity) for b in bodies], float).reshape(-1, 2)
        om = np.array([b.angular_velocity for b in bodies], float)
        pos = np.array([tuple(b.position) for b in bodies], float).reshape(-1, 2)
        return vel, om, pos, np.array([b.angle for b in bodies], float)

    steps, settled, window = settle_loop(lambda: world.step(dt, int(substeps)), state, params, dt, radius,
                                         v_settle, "Box2D 3")
    return sawn_packing(aggs, locals_, state()[2:], params, dict(
        steps=steps, simulated_time=steps * dt, dt=dt, residual_speed=window.residual, settled=settled,
        iterations=int(substeps), collision_slop=LINEAR_SLOP, overlap_tol=params.tolerance(w_min),
        settle_speed=v_settle, max_shell_penetration=float("nan"), max_shell_penetration_run=float("nan"),
        max_speed_run=window.max_speed_run, n_pieces=n_poly, min_width=w_min), areas, "Box2D 3", (t0, c0))
