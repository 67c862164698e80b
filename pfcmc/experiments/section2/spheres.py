"""3D gravity deposition of frictionless spheres (section-2 experiment), MuJoCo.

Units: mm, s; inside the engine mass is in kg (density 1000 kg/m^3 =
1e-6 kg/mm^3, gravity 9810 mm/s^2), as in the 2D deposition stage; only
geometry leaves this module.

Engine: MuJoCo (``pip install mujoco``, Apache-2.0, maintained by Google
DeepMind). Why MuJoCo rather than PyBullet:

* frictionless contact is a first-class model: ``condim="1"`` makes every
  contact a pure normal constraint (no tangential impulse at all), instead of
  a friction coefficient set to zero in a friction solver;
* sphere-sphere, sphere-box contacts are analytic; the constraint solver
  (projected Gauss-Seidel here, as in the contact-dynamics codes such as
  LMGC90 the paper used; CG and Newton selectable) is stable with the
  more than a thousand simultaneous contacts of a 406-sphere pile;
* runs are bit-for-bit deterministic for the same model and initial state
  (single thread, no hidden random state), which the study's seeds need;
* released often on PyPI with wheels for every platform (PyBullet's last
  release, 3.2.7, is from January 2025, and its Python API is frozen).

Each sphere has three translational degrees of freedom (slide joints) and no
rotation: without friction no torque acts on a sphere, so its spin never
matters; this halves the system size. Each sphere collides as its core
grown by the film t (``film``), as the 2D deposition stage grows its stones.

Contacts in MuJoCo are slightly soft: a resting contact penetrates by an
amount set by ``solref``/``solimp``. We use a stiff, critically damped
contact (time constant two steps, the smallest MuJoCo recommends) with
impedance 0.99, and check the largest overlap after settling
(:attr:`SphereDiagnostics.max_overlap`; about 1e-3 mm in the 406-sphere pile,
t / 60).

Procedure (Assumption, "deposited under gravity as densely as possible"):
spheres are placed at random, without overlap, in a tall column above the
box (random sequential addition, largest first, initial solid fraction
``initial_fraction``), then fall and settle under gravity with walls and
floor frictionless. Frictionless spheres cannot hold an open (loose)
structure: every stable state of a frictionless gravity pile is jammed, the
random close packing of the size mix (about 0.64 for equal spheres; higher
for a size mix), reduced near walls. A viscous drag on absolute velocity
(time constant ``drag_time``) removes kinetic energy; it does not change which
states are in equilibrium, only how fast they are reached.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ...errors import ConfigError, DepositionError
from ...aggregates.gradation import Gradation
from ...units import GRAVITY_MM_S2, KG_PER_M3_IN_KG_PER_MM3
from . import grading

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SphereParams:
    """Parameters of the 3D sphere deposition.

    n_spheres : number of spheres [1] (paper: 406)
    box : (Lx, Ly) inner box size [mm] (paper: 60 x 60)
    cutoff : smallest sieve of the coarse fraction [mm]. Assumption: default
        4.75 mm, the paper's "typical" coarse aggregates. 406 spheres of the
        whole coarse fraction (1.18 mm cut-off) make a layer about 10 mm
        thick, one largest stone, not the paper's 60 x 60 x 70 mm packing;
        retained on 4.75 mm they pile about 60 mm high.
    density : sphere density [kg/m^3] (paper: 1000)
    timestep : engine step [s]
    initial_fraction : solid fraction of the random initial column [1]
    drag_time : time constant of the viscous drag m/c [s]
    settle_speed : the pile is settled when every sphere moves slower [mm/s]
    max_time : simulated-time cap [s]
    check_every : steps between settle checks
    solimp_d : MuJoCo contact impedance (0..1, closer to 1 = harder) [1]
    solver, iterations : MuJoCo constraint solver and its iteration cap
    film : mortar film thickness t used as contact radius [mm]: each sphere
        collides as its core grown by t, exactly as the 2D deposition stage
        grows its stones, so settled cores sit about 2 t apart and "contact"
        (core gap <= 2 t + tol) means the same thing in 2D and 3D. 0 = bare.
    """

    n_spheres: int = 406
    box: tuple[float, float] = (60.0, 60.0)
    cutoff: float = 4.75
    density: float = 1000.0
    timestep: float = 1e-4
    initial_fraction: float = 0.25
    drag_time: float = 0.05
    settle_speed: float = 1.0
    max_time: float = 4.0
    check_every: int = 200
    solimp_d: float = 0.99
    solver: str = "PGS"
    iterations: int = 100
    film: float = 0.06

    def __post_init__(self):
        if not (isinstance(self.n_spheres, (int, np.integer)) and self.n_spheres >= 2):
            raise ConfigError("n_spheres", self.n_spheres, "an integer >= 2")
        b = tuple(float(x) for x in self.box)
        if len(b) != 2 or min(b) <= 0:
            raise ConfigError("box", self.box, "(Lx, Ly) in mm, both > 0")
        object.__setattr__(self, "box", b)
        if not self.density > 0:
            raise ConfigError("density", self.density, "> 0 kg/m^3")
        if not (0 < self.timestep <= 1e-2):
            raise ConfigError("timestep", self.timestep, "0 < dt <= 0.01 s")
        if not (0 < self.initial_fraction < 0.35):
            raise ConfigError("initial_fraction", self.initial_fraction, "0 < f < 0.35 (random sequential addition must succeed)")
        if not self.drag_time > 0:
            raise ConfigError("drag_time", self.drag_time, "> 0 s")
        if not self.settle_speed > 0:
            raise ConfigError("settle_speed", self.settle_speed, "> 0 mm/s")
        if not self.max_time > 0:
            raise ConfigError("max_time", self.max_time, "> 0 s")
        if not (isinstance(self.check_every, (int, np.integer)) and self.check_every >= 1):
            raise ConfigError("check_every", self.check_every, "an integer >= 1")
        if not (0.5 <= self.solimp_d < 1):
            raise ConfigError("solimp_d", self.solimp_d, "0.5 <= d < 1")
        if not (0 <= self.film < 1):
            raise ConfigError("film", self.film, "0 <= t < 1 mm")
        if self.solver not in ("PGS", "CG", "Newton"):
            raise ConfigError("solver", self.solver, "one of {'PGS', 'CG', 'Newton'}")
        if not (isinstance(self.iterations, (int, np.integer)) and self.iterations >= 1):
            raise ConfigError("iterations", self.iterations, "an integer >= 1")
        Gradation.fdot().classes(self.cutoff)  # validates the cutoff


@dataclass(frozen=True)
class SphereDiagnostics:
    steps: int
    simulated_time: float  # s
    max_overlap: float  # mm, largest penetration of the contact shells (core + film), sphere-sphere or sphere-wall
    max_speed: float  # mm/s at the end
    settled: bool
    wall_time: float  # s


@dataclass(frozen=True, eq=False)
class SpherePacking:
    """A settled pile of spheres in a box [0, Lx] x [0, Ly], floor z = 0.

    centres : (n, 3) [mm]; radii : (n,) core radii [mm]; size_class : (n,)
    (0 = coarsest); film : contact-shell thickness used in the engine [mm].
    """

    centres: np.ndarray
    radii: np.ndarray
    size_class: np.ndarray
    box: tuple[float, float]
    diagnostics: SphereDiagnostics
    film: float = 0.0
    meta: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.radii)

    def top(self) -> float:
        """Highest point of the pile [mm]."""
        return float(np.max(self.centres[:, 2] + self.radii))

    def gaps(self):
        """All sphere pairs: ``(pairs (m, 2), gap (m,))``, gap = |ci - cj| - ri - rj [mm]."""
        i, j = np.triu_indices(self.n, 1)
        dist = np.linalg.norm(self.centres[i] - self.centres[j], axis=1)
        return np.column_stack([i, j]), dist - self.radii[i] - self.radii[j]

    def contacts(self, tol: float):
        """Pairs whose gap is below ``tol`` [mm] (penetrating pairs included)."""
        if not tol >= 0:
            raise ConfigError("contact_tol", tol, ">= 0 mm")
        pairs, gap = self.gaps()
        return pairs[gap <= tol]

    def wall_overlap(self) -> float:
        """Largest penetration of a sphere's shell (core + film) into the floor or a wall [mm] (0 if none)."""
        c, r = self.centres, self.radii + self.film
        lx, ly = self.box
        pen = np.concatenate([r - c[:, 0], c[:, 0] + r - lx, r - c[:, 1], c[:, 1] + r - ly, r - c[:, 2]])
        return float(max(0.0, pen.max()))

    def interior_fraction(self, margin: float | None = None, h: float = 0.25) -> float:
        """Solid fraction [1] away from the walls, floor and free surface.

        Region: ``margin`` [mm] (default the largest radius) from each side
        wall and from the floor, up to the top of the pile less the largest
        diameter; grid midpoint rule of spacing ``h`` (:func:`grid_solid_fraction`).
        nan when the pile is too small to have such an interior.
        """
        m = float(self.radii.max()) if margin is None else float(margin)
        top = self.top() - 2.0 * float(self.radii.max())
        lx, ly = self.box
        if not (top > m and lx > 2 * m and ly > 2 * m):
            return float("nan")  # pile too small to have an interior
        return grid_solid_fraction(self.centres, self.radii, (m, m, m), (lx - m, ly - m, top), h)

    def solid_fraction(self, z_lo: float = 0.0, z_hi: float | None = None) -> float:
        """Exact sphere volume in the slab z_lo <= z <= z_hi over the slab volume [1].

        Each sphere contributes the analytic volume of its part between the
        two planes (difference of spherical caps). Default ``z_hi``: the
        top of the pile less the largest diameter, leaving out the rough
        free surface.
        """
        if z_hi is None:
            z_hi = self.top() - 2.0 * float(self.radii.max())
        if not z_hi > z_lo:
            raise ConfigError("z_hi", z_hi, f"> z_lo = {z_lo} mm (pile too low for the slab)")
        vol = sphere_slab_volume(self.centres[:, 2], self.radii, z_lo, z_hi).sum()
        return float(vol / (self.box[0] * self.box[1] * (z_hi - z_lo)))


def grid_solid_fraction(centres, radii, lower, upper, h: float = 0.25) -> float:
    """Solid fraction [1] of spheres in the box ``lower``..``upper`` (3-vectors, mm).

    Midpoint rule on a regular grid of spacing about ``h`` [mm] (a cell is
    solid when its centre lies in a sphere); error O(h / R) on the sphere
    surfaces. Used for the interior of a packing, away from the walls, where
    the analytic slab volume cannot separate the wall layers.
    """
    from scipy.spatial import cKDTree

    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
        raise ConfigError("region", (tuple(lo), tuple(hi)), "lower < upper, 3 coordinates each (mm)")
    if not h > 0:
        raise ConfigError("h", h, "> 0 mm")
    n = np.maximum(np.ceil((hi - lo) / h).astype(int), 1)
    axes = [lo[k] + (np.arange(n[k]) + 0.5) * (hi[k] - lo[k]) / n[k] for k in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    tree = cKDTree(pts)
    solid = np.zeros(len(pts), bool)
    c, r = np.asarray(centres, float), np.asarray(radii, float)
    near = np.all((c + r[:, None] > lo) & (c - r[:, None] < hi), axis=1)
    for idx in tree.query_ball_point(c[near], r[near]):
        solid[idx] = True
    return float(solid.mean())


def _below(h, r):
    """Volume of a sphere of radius r below a plane at height h above its centre (h in [-r, r])."""
    h = np.clip(h, -r, r)
    # volume of the part with z - zc <= h: pi (r^2 (h + r) - ((h^3 + r^3) / 3))
    return np.pi * (r * r * (h + r) - (h ** 3 + r ** 3) / 3.0)


def sphere_slab_volume(zc, r, z_lo: float, z_hi: float) -> np.ndarray:
    """Volume [mm^3] of each sphere (centre height zc, radius r) between z_lo and z_hi."""
    zc, r = np.asarray(zc, float), np.asarray(r, float)
    return _below(z_hi - zc, r) - _below(z_lo - zc, r)


def initial_column(radii, box, fraction: float, rng: np.random.Generator, max_tries: int = 20000) -> np.ndarray:
    """Random non-overlapping centres [mm] in a column over the box (largest first).

    The column height is set so the spheres' volume fills ``fraction`` of it;
    the column is made 10 % taller and the placement restarted if a sphere
    finds no room in ``max_tries`` draws.
    """
    r = np.asarray(radii, float)
    lx, ly = box
    if 2 * r.max() >= min(lx, ly):
        raise ConfigError("box", box, f"wider than the largest sphere diameter {2 * r.max():.3g} mm")
    vol = (4.0 / 3.0) * np.pi * np.sum(r ** 3)
    height = max(vol / (fraction * lx * ly), 2.2 * r.max())
    gap = 1e-3 * r.min()
    for _attempt in range(20):
        c = np.empty((len(r), 3))
        ok = True
        for k, rk in enumerate(r):
            lo = np.array([rk + gap, rk + gap, rk + gap])
            hi = np.array([lx - rk - gap, ly - rk - gap, height - rk - gap])
            placed = False
            for _ in range(max(1, max_tries // 200)):
                cand = lo + rng.random((200, 3)) * (hi - lo)
                if k:
                    d = np.linalg.norm(cand[:, None, :] - c[None, :k, :], axis=2)
                    free = np.all(d >= r[None, :k] + rk + gap, axis=1)
                else:
                    free = np.ones(len(cand), bool)
                if free.any():
                    c[k] = cand[np.argmax(free)]
                    placed = True
                    break
            if not placed:
                ok = False
                break
        if ok:
            return c
        height *= 1.1
    raise DepositionError(f"could not place {len(r)} spheres without overlap in the initial column")


def _model_xml(r, c, box, p: SphereParams, mass) -> str:
    lx, ly = box
    tc = 2.0 * p.timestep
    wall_h = max(float(c[:, 2].max() + r.max()), 10.0) + 10.0
    t = 10.0  # wall half-thickness, mm
    walls = [
        (lx / 2, ly / 2, -t, lx / 2 + 2 * t, ly / 2 + 2 * t, t),  # floor, top face z = 0
        (-t, ly / 2, wall_h / 2, t, ly / 2 + 2 * t, wall_h / 2 + t),
        (lx + t, ly / 2, wall_h / 2, t, ly / 2 + 2 * t, wall_h / 2 + t),
        (lx / 2, -t, wall_h / 2, lx / 2 + 2 * t, t, wall_h / 2 + t),
        (lx / 2, ly + t, wall_h / 2, lx / 2 + 2 * t, t, wall_h / 2 + t),
    ]
    g = GRAVITY_MM_S2
    out = [
        "<mujoco>",
        f'<option timestep="{p.timestep:.17g}" gravity="0 0 {-g:.17g}" integrator="implicitfast" '
        f'solver="{p.solver}" iterations="{p.iterations}" tolerance="1e-10" cone="pyramidal"/>',
        f'<default><geom condim="1" solref="{tc:.17g} 1" solimp="{p.solimp_d:.17g} {p.solimp_d:.17g} 0.001 0.5 2" margin="0"/></default>',
        "<worldbody>",
    ]
    for x, y, z, hx, hy, hz in walls:
        out.append(f'<geom type="box" pos="{x:.17g} {y:.17g} {z:.17g}" size="{hx:.17g} {hy:.17g} {hz:.17g}"/>')
    for k in range(len(r)):
        damp = mass[k] / p.drag_time
        out.append(
            f'<body pos="{c[k, 0]:.17g} {c[k, 1]:.17g} {c[k, 2]:.17g}">'
            f'<joint type="slide" axis="1 0 0" damping="{damp:.17g}"/>'
            f'<joint type="slide" axis="0 1 0" damping="{damp:.17g}"/>'
            f'<joint type="slide" axis="0 0 1" damping="{damp:.17g}"/>'
            f'<geom type="sphere" size="{r[k]:.17g}" mass="{mass[k]:.17g}"/></body>'
        )
    out += ["</worldbody>", "</mujoco>"]
    return "\n".join(out)


def deposit_spheres(params: SphereParams, seed) -> SpherePacking:
    """Draw sphere sizes from the gradation and settle them under gravity in the box.

    ``seed``: int, ``np.random.SeedSequence`` or ``np.random.Generator``.
    Deterministic for a given seed (same build of MuJoCo).
    """
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    d, cls = grading.sample_diameters(params.n_spheres, rng, params.cutoff)
    return settle_spheres(d / 2.0, params, rng, size_class=cls)


def settle_spheres(radii, params: SphereParams, rng: np.random.Generator, size_class=None) -> SpherePacking:
    """Settle spheres of the given radii [mm] (random initial column from ``rng``)."""
    import mujoco

    r = np.asarray(radii, float)
    if r.ndim != 1 or r.size < 2 or np.any(r <= 0):
        raise ConfigError("radii", r.shape, "a 1D array of >= 2 positive radii (mm)")
    cls = np.zeros(len(r), np.int64) if size_class is None else np.asarray(size_class, np.int64)
    t0 = time.perf_counter()
    c0 = initial_column(r + params.film, params.box, params.initial_fraction, rng)
    rho = params.density * KG_PER_M3_IN_KG_PER_MM3
    mass = rho * (4.0 / 3.0) * np.pi * r ** 3
    model = mujoco.MjModel.from_xml_string(_model_xml(r + params.film, c0, params.box, params, mass))
    data = mujoco.MjData(model)
    n = len(r)
    max_steps = int(np.ceil(params.max_time / params.timestep))
    steps, settled, vmax = 0, False, np.inf
    while steps < max_steps:
        mujoco.mj_step(model, data, nstep=params.check_every)
        steps += params.check_every
        v = data.qvel.reshape(n, 3)
        vmax = float(np.sqrt((v * v).sum(axis=1)).max())
        if vmax < params.settle_speed and steps * params.timestep > 0.05:
            settled = True
            break
    centres = c0 + data.qpos.reshape(n, 3)
    diag = SphereDiagnostics(steps, steps * params.timestep, 0.0, vmax, settled, 0.0)
    pk = SpherePacking(centres, r, cls, params.box, diag, film=params.film)
    _, gap = pk.gaps()
    overlap = max(float(max(0.0, 2.0 * params.film - gap.min())), pk.wall_overlap())
    diag = SphereDiagnostics(steps, steps * params.timestep, overlap, vmax, settled, time.perf_counter() - t0)
    if not settled:
        log.warning("sphere pile not settled after %.3g s simulated (max speed %.3g mm/s)", diag.simulated_time, vmax)
    return SpherePacking(centres, r, cls, params.box, diag, film=params.film,
                         meta={"engine": f"mujoco {mujoco.__version__}"})
