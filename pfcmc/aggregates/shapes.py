"""Aggregate shapes: the MG polygon recipe, disks, and the AI / FI morphology indices.

Units: vertices in mm; unit shapes are dimensionless (min Feret width 1) and
are scaled to the sampled sieve size by the generator; angles in degree in
parameters, radian inside.

MG recipe (the paper, after Castillo et al. 2015, 2018), for one particle:

1. vertex count ``n`` uniform integer in [v_min, v_max];
2. vertex polar angles: ``2 pi (j + phase + jitter (u_j - 1/2)) / n``, j = 0..n-1,
   ``phase`` and ``u_j`` uniform in [0, 1). Assumption: the paper does not say
   how MG spaces the vertices; jittered equal spacing (jitter <= 1) keeps the
   angles strictly increasing, so the outline is a star-shaped *simple*
   polygon (concave vertices allowed, never self-intersecting) for any radii;
3. vertex radius ``r_min + (r_max - r_min) Beta(r_a, r_b)``;
4. elongation: x multiplied by ``f = 1 + elong Beta(f_a, f_b)``;
5. rotation uniform in [rot_min, rot_max] degree (paper: [-45, 45]);
6. centring on the area centroid and scaling so that the minimum Feret width
   equals 1 (the generator then multiplies by the sieve size, see
   :mod:`pfcmc.aggregates.gradation`). Scaling, rotation and the x-stretch are affine maps,
   so simplicity is preserved; nothing is "repaired".

The beta shape parameters are not given in the paper; the defaults here are
the result of :func:`pfcmc.aggregates.fitting.fit_shapes` against the default targets
(:data:`pfcmc.aggregates.fitting.DEFAULT_TARGETS`), with the paper's ranges
(vertices 7-15, radii 0.38-0.6, elong 2.6) kept and the four beta shapes
free (``fit_shapes(n=2000, n_check=2000, max_evaluations=400, seed=2018)``,
268 evaluations), rounded to three figures. Fit on the independent check
sample: FI KS D = 0.022 (p = 0.26), AI KS D = 0.45 (p ~ 0): the recipe
cannot reach the AI target. Its AI mean is 0.059 vs 0.0745 targeted, because
AI rises only with re-entrant corners, which need a wide radius spread, and
that spread already raises FI to the target; for the same reason the fit
switches elongation off (f_b -> 6320: f = 1 + 2.6 Beta(0.00966, 6320) ~ 1).
Known limitation, stated: studies that need elongated or more angular
particles override these fields or their targets.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy import stats

from .. import geometry as geo
from ..errors import check

log = logging.getLogger(__name__)

KINDS = ("polygon", "disk")


@dataclass(frozen=True)
class ShapeParams:
    """Parameters of the shape recipe (dimensionless unless stated).

    Attributes
    ----------
    kind : "polygon" | "disk"
        "disk": circles of diameter = sieve size, drawn as ``disk_vertices``-gons
        with their vertices on the circle (paper's section-2 experiment).
    v_min, v_max : int
        Vertex count range (paper: 7, 15).
    r_min, r_max : float
        Vertex radius range of the unit shape before scaling (paper: 0.38, 0.6).
    r_a, r_b : float
        Beta shape parameters of the vertex radius.
    elong : float
        Maximum extra elongation (paper: 2.6, so f in [1, 3.6]).
    f_a, f_b : float
        Beta shape parameters of the elongation.
    rot_min, rot_max : float
        Rotation range, degree (paper: -45, 45).
    angle_jitter : float
        Vertex angle jitter as a fraction of the equal angular spacing, in [0, 1].
    disk_vertices : int
        Vertex count of the disk approximation.
    """

    kind: str = "polygon"
    v_min: int = 7
    v_max: int = 15
    r_min: float = 0.38
    r_max: float = 0.6
    r_a: float = 1.17
    r_b: float = 0.210
    elong: float = 2.6
    f_a: float = 0.00966
    f_b: float = 6320.0
    rot_min: float = -45.0
    rot_max: float = 45.0
    angle_jitter: float = 1.0
    disk_vertices: int = 64

    def __post_init__(self):
        check(self.kind in KINDS, "shape.kind", self.kind, f"one of {KINDS}")
        check(isinstance(self.v_min, (int, np.integer)) and self.v_min >= 3, "shape.v_min", self.v_min, "an integer >= 3")
        check(isinstance(self.v_max, (int, np.integer)) and self.v_max >= self.v_min, "shape.v_max", self.v_max,
              f"an integer >= v_min ({self.v_min})", hint="v_min must not exceed v_max")
        check(np.isfinite(self.r_min) and self.r_min > 0, "shape.r_min", self.r_min, "> 0")
        check(np.isfinite(self.r_max) and self.r_max >= self.r_min, "shape.r_max", self.r_max, f">= r_min ({self.r_min})")
        for name in ("r_a", "r_b", "f_a", "f_b"):
            v = getattr(self, name)
            check(np.isfinite(v) and v > 0, f"shape.{name}", v, "a beta shape parameter > 0")
        check(np.isfinite(self.elong) and self.elong >= 0, "shape.elong", self.elong, ">= 0")
        check(self.rot_max >= self.rot_min, "shape.rot_max", self.rot_max, f">= rot_min ({self.rot_min})")
        check(0 <= self.angle_jitter <= 1, "shape.angle_jitter", self.angle_jitter, "in [0, 1]")
        check(isinstance(self.disk_vertices, (int, np.integer)) and self.disk_vertices >= 8,
              "shape.disk_vertices", self.disk_vertices, "an integer >= 8")


# ----------------------------------------------------------------------------
# common random numbers
@dataclass(frozen=True)
class ShapeDraws:
    """Uniform draws behind ``m`` shapes (common random numbers).

    Shapes are deterministic functions of these uniforms and the
    :class:`ShapeParams`, so a calibration can vary the parameters on fixed
    draws. ``u_vert`` and ``u_rad`` have ``width`` >= the largest vertex count.
    """

    u_n: np.ndarray      # (m,)
    u_phase: np.ndarray  # (m,)
    u_vert: np.ndarray   # (m, width)
    u_rad: np.ndarray    # (m, width)
    u_f: np.ndarray      # (m,)
    u_rot: np.ndarray    # (m,)

    @property
    def m(self) -> int:
        return len(self.u_n)


def draw_uniforms(rng: np.random.Generator, m: int, width: int) -> ShapeDraws:
    """Draw the uniforms of ``m`` shapes with up to ``width`` vertices each."""
    return ShapeDraws(
        u_n=rng.random(m), u_phase=rng.random(m),
        u_vert=rng.random((m, width)), u_rad=rng.random((m, width)),
        u_f=rng.random(m), u_rot=rng.random(m),
    )


def unit_shapes(draws: ShapeDraws, params: ShapeParams, normalise: bool = True) -> list[np.ndarray]:
    """Unit shapes (centroid at the origin, min Feret width 1, CCW) from draws.

    ``normalise=False`` skips the scaling to unit min Feret width (AI and FI are
    scale invariant, so a calibration loop does not need it).
    """
    m = draws.m
    if params.kind == "disk":
        k = params.disk_vertices
        t = 2 * np.pi * np.arange(k) / k
        circ = 0.5 * np.column_stack([np.cos(t), np.sin(t)])  # diameter 1, vertices on the circle
        return [circ.copy() for _ in range(m)]
    if m == 0:
        return []
    W = params.v_max
    check(draws.u_vert.shape[1] >= W, "draws.width", draws.u_vert.shape[1], f">= v_max ({W})")
    nv = params.v_min + np.floor(draws.u_n * (params.v_max - params.v_min + 1)).astype(int)
    nv = np.minimum(nv, params.v_max)
    j = np.arange(W)[None, :]
    jj = np.minimum(j, nv[:, None] - 1)  # pad: repeat the last vertex (zero-length edges)
    u_vert = np.take_along_axis(draws.u_vert[:, :W], jj, axis=1)
    u_rad = np.take_along_axis(draws.u_rad[:, :W], jj, axis=1)
    rad = params.r_min + (params.r_max - params.r_min) * stats.beta.ppf(u_rad, params.r_a, params.r_b)
    f = 1.0 + params.elong * stats.beta.ppf(draws.u_f, params.f_a, params.f_b)
    rot = np.radians(params.rot_min + (params.rot_max - params.rot_min) * draws.u_rot)
    ang = 2 * np.pi * (jj + draws.u_phase[:, None] + params.angle_jitter * (u_vert - 0.5)) / nv[:, None]
    x = rad * np.cos(ang) * f[:, None]
    y = rad * np.sin(ang)
    c, s = np.cos(rot)[:, None], np.sin(rot)[:, None]
    v = np.stack([c * x - s * y, s * x + c * y], axis=-1)  # (m, W, 2), CCW (det > 0 maps)
    v = v - _centroids(v)[:, None, :]
    if normalise:
        v = v / _min_ferets(v)[:, None, None]
    return [v[i, : nv[i]].copy() for i in range(m)]


def sample_unit_shapes(rng: np.random.Generator, m: int, params: ShapeParams) -> list[np.ndarray]:
    """``m`` random unit shapes (min Feret width 1, centroid at origin)."""
    return unit_shapes(draw_uniforms(rng, m, params.v_max), params)


# ----------------------------------------------------------------------------
# size
def min_feret(vertices):
    """Minimum Feret (caliper) width of a polygon (float) or of a sequence of polygons (array).

    Same length unit as the input. The minimum over directions of the width is
    attained with one caliper flush with a convex-hull edge; every hull edge
    joins two vertices, so the minimum over the normals of all vertex pairs
    (a superset of the hull edges; every direction's width is >= the minimum)
    is exact.
    """
    if _is_single(vertices):
        return float(_min_ferets(geo.as_vertices(vertices)[None])[0])
    return _min_ferets(_pad(vertices))


def _pad(polys) -> np.ndarray:
    """(m, W, 2) array; shorter polygons repeat their last vertex (no area, no extent)."""
    polys = [geo.vertices(p) for p in polys]
    if not polys:
        return np.zeros((0, 3, 2))
    W = max(len(p) for p in polys)
    out = np.empty((len(polys), W, 2))
    for i, p in enumerate(polys):
        out[i, : len(p)] = p
        out[i, len(p):] = p[-1]
    return out


def polygon_areas(polys) -> np.ndarray:
    """Areas of a sequence of polygons (vectorised shoelace), squared input unit."""
    v = _pad(polys)
    x, y = v[..., 0], v[..., 1]
    return 0.5 * np.abs((x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1))


def _centroids(v: np.ndarray) -> np.ndarray:
    """Area centroids of padded polygons (m, W, 2) -> (m, 2)."""
    x, y = v[..., 0], v[..., 1]
    xs, ys = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cr = x * ys - xs * y
    a = 0.5 * cr.sum(axis=1)
    cx = ((x + xs) * cr).sum(axis=1) / (6 * a)
    cy = ((y + ys) * cr).sum(axis=1) / (6 * a)
    return np.column_stack([cx, cy])


def _min_ferets(v: np.ndarray) -> np.ndarray:
    """Min Feret widths of padded polygons (m, W, 2) -> (m,), in chunks of bounded memory.

    Up to 24 vertices: normals of all vertex pairs, vectorised over the set;
    more: normals of the convex-hull edges (scipy's Qhull), polygon by polygon.
    """
    m, W = v.shape[:2]
    if W > 24:
        from scipy.spatial import ConvexHull

        out = np.empty(m)
        for i in range(m):
            h = v[i][ConvexHull(v[i]).vertices]
            e = np.roll(h, -1, axis=0) - h
            nrm = np.column_stack([-e[:, 1], e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
            p = h[:, None, 0] * nrm[None, :, 0] + h[:, None, 1] * nrm[None, :, 1]  # not BLAS (signed_area)
            out[i] = (p.max(axis=0) - p.min(axis=0)).min()
        return out
    step = max(1, int(2_000_000 // (W ** 3)))
    out = np.empty(m)
    for a in range(0, m, step):
        vv = v[a: a + step]
        k = len(vv)
        d = (vv[:, None, :, :] - vv[:, :, None, :]).reshape(k, W * W, 2)  # pair directions
        L = np.hypot(d[..., 0], d[..., 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            nrm = np.stack([-d[..., 1] / L, d[..., 0] / L], axis=-1)
        proj = np.einsum("mwk,mdk->mdw", vv, nrm)  # (k, W*W, W)
        width = proj.max(axis=2) - proj.min(axis=2)
        out[a: a + step] = np.where(L > 0, width, np.inf).min(axis=1)
    return out


# ----------------------------------------------------------------------------
# morphology indices
#: perimeter sample count of the angularity index (see angularity_index)
AI_POINTS = 128
#: sector of the form index, degree (the paper: 4 degree, 90 sectors)
FI_DTHETA = 4.0


def _is_single(vertices) -> bool:
    return isinstance(vertices, np.ndarray) and vertices.ndim == 2


def angularity_index(vertices, n_points: int = AI_POINTS):
    """Angularity index AI (dimensionless) of a polygon or of a sequence of polygons.

    Definition (our reading of the paper's ``AI = 1/(N-1) sum |G_i - G_{i+1}|``):
    the outline is resampled at ``N = n_points`` points equally spaced in arc
    length, starting at the first vertex; ``G_i`` is the orientation of the
    i-th chord between consecutive points; the difference of consecutive
    orientations is the signed turning angle wrapped to (-pi, pi] (computed
    as atan2(cross, dot), so no 2 pi jump at the +-pi branch cut of an
    orientation counts); the sum runs cyclically over all N chords (the
    closing pair included, which makes the index independent of where the
    outline starts up to resampling) and is divided by N (the paper's N-1 is
    the count of differences of an open list of N orientations; on a closed
    outline there are N).

    Reasoning: with a *fixed number* of points the index is invariant to
    translation, rotation and scale (a fixed point *spacing* would make it
    depend on particle size). On any convex outline the turning angles are all
    positive and add up to 2 pi, so AI = 2 pi / N (0.049 for N = 128) for every
    convex particle; each concavity adds twice its inward turning, so AI grows
    with the number and depth of re-entrant corners -- the ruggedness of the
    outline that separates angular crushed stone from smooth particles in
    the paper's examples (AI 0.056 to 0.15 are 1.1 to 3 times the convex
    value). N = 128 is a stated assumption: it resolves the 7-15 vertices of
    an MG polygon with ~10 points per edge, and puts the convex floor just
    below the paper's smallest example value (0.056).
    """
    if _is_single(vertices):
        return float(_angularity(geo.as_vertices(vertices)[None], n_points)[0])
    return _angularity(_pad(vertices), n_points)


def _angularity(v: np.ndarray, n_points: int) -> np.ndarray:
    """AI of padded polygons (m, W, 2) -> (m,)."""
    check(int(n_points) == n_points and n_points >= 8, "n_points", n_points, "an integer >= 8")
    m, W = v.shape[:2]
    if m == 0:
        return np.zeros(0)
    closed = np.concatenate([v, v[:, :1]], axis=1)  # (m, W+1, 2)
    seg = np.diff(closed, axis=1)
    L = np.hypot(seg[..., 0], seg[..., 1])  # (m, W)
    cum = np.concatenate([np.zeros((m, 1)), np.cumsum(L, axis=1)], axis=1)  # (m, W+1)
    total = cum[:, -1]
    s = np.arange(n_points)[None, :] * (total[:, None] / n_points)  # (m, N)
    off = (np.arange(m) * (2.0 * total.max() + 1.0))[:, None]
    idx = np.searchsorted((cum + off).ravel(), (s + off).ravel(), side="right").reshape(m, n_points)
    idx = np.clip(idx - 1 - (W + 1) * np.arange(m)[:, None], 0, W - 1)
    seglen = np.take_along_axis(L, idx, axis=1)
    frac = (s - np.take_along_axis(cum, idx, axis=1)) / np.where(seglen > 0, seglen, 1.0)
    p0 = np.take_along_axis(closed, idx[..., None], axis=1)
    p1 = np.take_along_axis(closed, idx[..., None] + 1, axis=1)
    pts = p0 + frac[..., None] * (p1 - p0)  # (m, N, 2)
    e = np.roll(pts, -1, axis=1) - pts
    e2 = np.roll(e, -1, axis=1)
    turn = np.arctan2(e[..., 0] * e2[..., 1] - e[..., 1] * e2[..., 0], (e * e2).sum(axis=-1))
    return np.abs(turn).sum(axis=1) / n_points


def form_index(vertices, dtheta: float = FI_DTHETA):
    """Form index FI (dimensionless) of a polygon or of a sequence of polygons.

    the paper (Masad 2001): ``FI = sum_theta |R_{theta+dtheta} - R_theta| / R_theta``
    over theta = 0, dtheta, ..., 360 - dtheta (degree), cyclic (the last term
    compares 360 - dtheta with 0). ``R_theta`` is the distance from the area
    centroid to the outline along the ray at angle theta; where a concave
    outline crosses a ray several times the farthest crossing (the outer
    envelope seen from the centre) is used. A circle gives 0, an ellipse of axis
    ratio k tends to 4 ln k as dtheta -> 0.
    """
    if _is_single(vertices):
        return float(_form(geo.as_vertices(vertices)[None], dtheta)[0])
    return _form(_pad(vertices), dtheta)


def _form(v: np.ndarray, dtheta: float) -> np.ndarray:
    R = _radial(v, dtheta)
    return (np.abs(np.roll(R, -1, axis=1) - R) / R).sum(axis=1)


def radial_profile(vertices, dtheta: float = FI_DTHETA) -> np.ndarray:
    """Centroid-to-outline distance R_theta (same unit as vertices) every dtheta degree, (K,)."""
    return _radial(geo.as_vertices(vertices)[None], dtheta)[0]


def _radial(v: np.ndarray, dtheta: float) -> np.ndarray:
    """R_theta of padded polygons (m, W, 2) -> (m, K); farthest crossing of each ray."""
    k = int(round(360.0 / dtheta))
    check(k >= 4 and abs(k * dtheta - 360.0) < 1e-9, "dtheta", dtheta, "a divisor of 360 degree, <= 90")
    p = v - _centroids(v)[:, None, :]  # (m, E, 2)
    e = np.roll(p, -1, axis=1) - p
    t = np.radians(np.arange(k) * dtheta)
    dx, dy = np.cos(t)[None, :, None], np.sin(t)[None, :, None]  # (1, K, 1)
    px, py = p[:, None, :, 0], p[:, None, :, 1]  # (m, 1, E)
    ex, ey = e[:, None, :, 0], e[:, None, :, 1]
    # t*d = p + s*e  ->  t = (p x e) / (d x e),  s = (p x d) / (d x e)
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = (px * ey - py * ex) / den
        ss = (px * dy - py * dx) / den
    # a ray through a vertex hits both adjacent edges at s = 0 and s = 1: keep both (max)
    ok = np.isfinite(tt) & (ss >= -1e-9) & (ss <= 1 + 1e-9) & (tt > 0)
    return np.where(ok, tt, 0.0).max(axis=2)
