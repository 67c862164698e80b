"""Random non-overlapping placement of particles in a box (random sequential addition).

Units: mm. The box is ``[0, width] x [0, height]`` (origin at the bottom-left
corner, y up). Particles are placed largest first (by area), each at a random
position drawn uniformly over the positions that keep it inside the box with
the clearance to the walls; a candidate is accepted when its gap to every
placed particle exceeds ``clearance``. Candidates are tested in batches
(1, 2, 4, ... 64 positions; the first free one in draw order is taken, so the
result is a deterministic function of the generator state). Spatial index:
a bounding-box broad phase, vectorised over all placed particles and the
batch (at a few hundred particles one numpy sweep is cheaper than a
Python-level grid or tree walk; shapely's STRtree cannot grow), then an exact
narrow phase with GEOS ``dwithin`` on the prepared placed geometries. Rotation is not changed
(it belongs to the shape recipe).

Assumption: random sequential addition (RSA) is what MG does ("random
placement, without overlap, in a predefined box"). RSA jams: for monodisperse
disks the jamming coverage is 0.547; polydispersity raises it somewhat,
elongation lowers it. :data:`MAX_FILL` (0.6) is the fill above which we refuse
up front; below it a particle that finds no spot in ``max_attempts`` tries
stops placement with a :class:`~pfcmc.errors.ConfigError` stating the fill
needed and the fill reached.
"""
from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from .. import geometry as geo
from ..errors import ConfigError, check
from .shapes import polygon_areas

log = logging.getLogger(__name__)

#: fill (stone area / box area) above which RSA placement is refused up front
MAX_FILL = 0.6


@dataclass(frozen=True)
class PlacementResult:
    """Placed outlines (input order), the translation applied to each, and stats."""

    vertices: tuple
    offsets: np.ndarray  # (n, 2) mm, added to each input shape
    fill: float  # stone area / box area
    attempts: int  # total candidate positions tried


def _fill_needed(areas: np.ndarray, W: float, H: float, max_fill: float) -> float:
    """Stone area / box area; ConfigError (``target_area``) above ``max_fill``."""
    need = float(areas.sum() / (W * H))
    if need > max_fill:
        raise ConfigError(
            "target_area", round(float(areas.sum()), 1),
            f"a stone area the {W:g} x {H:g} mm box takes: needed fill {need:.1%} > achievable "
            f"~{max_fill:.0%} for random non-overlapping placement (at most {max_fill * W * H:.0f} mm^2)",
            hint="raise GeneratorParams.box height or lower target_area / n_particles",
        )
    return need


def _bounds_in_box(shapes, box, clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of each shape's bounding box (mm); ConfigError (``box``) for a shape that
    does not fit the box with its clearance on each side."""
    W, H = float(box[0]), float(box[1])
    lo = np.array([s.min(axis=0) for s in shapes]).reshape(-1, 2)
    hi = np.array([s.max(axis=0) for s in shapes]).reshape(-1, 2)
    ext = hi - lo
    for i in range(len(shapes)):
        if ext[i, 0] + 2 * clearance > W or ext[i, 1] + 2 * clearance > H:
            raise ConfigError("box", box, f"a box larger than particle {i} ({ext[i, 0]:.2f} x {ext[i, 1]:.2f} mm "
                                          f"plus {clearance:g} mm clearance each side)")
    return lo, hi


def _free_spot(shape, lo, hi, W: float, H: float, clearance: float, max_attempts: int, rng, placed_geom,
               placed_bbox):
    """Random positions for one shape, tried in growing batches (1, 2, 4, ... 64) against the placed
    particles (bounding boxes, then GEOS's exact gap test): ``((offset, geometry, bbox), tried)`` for the
    first free one, or ``(None, max_attempts)``."""
    xlo, xhi = clearance - lo[0], W - clearance - hi[0]
    ylo, yhi = clearance - lo[1], H - clearance - hi[1]
    ring = np.vstack([shape, shape[:1]])
    bb0 = np.array([lo[0] - clearance, lo[1] - clearance, hi[0] + clearance, hi[1] + clearance])
    tried = 0
    batch = 1
    while tried < max_attempts:
        # a batch of candidate positions, tested together; the first free one is taken
        k = min(batch, max_attempts - tried)
        batch = min(2 * batch, 64)
        xy = np.column_stack([xlo + (xhi - xlo) * rng.random(k), ylo + (yhi - ylo) * rng.random(k)])
        cb = bb0[None, :] + np.concatenate([xy, xy], axis=1)  # (k, 4) candidate boxes incl. clearance
        free = np.ones(k, dtype=bool)
        geoms = shapely.polygons(ring[None, :, :] + xy[:, None, :])
        if len(placed_bbox):
            # broad phase: bounding boxes (with clearance) of all placed particles
            pb = placed_bbox
            ov = ((pb[:, None, 0] <= cb[None, :, 2]) & (pb[:, None, 2] >= cb[None, :, 0])
                  & (pb[:, None, 1] <= cb[None, :, 3]) & (pb[:, None, 3] >= cb[None, :, 1]))
            a_idx, c_idx = np.nonzero(ov)
            if a_idx.size:  # narrow phase: exact gap test (GEOS, prepared placed geometries)
                if clearance > 0:
                    hit = shapely.dwithin(placed_geom[a_idx], geoms[c_idx], clearance)
                else:
                    hit = shapely.intersects(placed_geom[a_idx], geoms[c_idx])
                free[c_idx[hit]] = False
        ok = np.flatnonzero(free)
        if ok.size == 0:
            tried += k
            continue
        c = int(ok[0])
        tried += c + 1
        g = geoms[c]
        shapely.prepare(g)
        return (xy[c], g, cb[c] + (clearance, clearance, -clearance, -clearance)), tried
    return None, tried


def place(
    shapes: Sequence[np.ndarray],
    box: tuple[float, float],
    rng: np.random.Generator,
    clearance: float = 0.2,
    max_attempts: int = 3000,
    max_fill: float = MAX_FILL,
) -> PlacementResult:
    """Place ``shapes`` (vertex arrays, mm, any position) without overlap in ``box``.

    Parameters
    ----------
    shapes : sequence of (n_i, 2) arrays, mm
    box : (width, height), mm
    rng : numpy Generator (the only source of randomness)
    clearance : float, mm
        Minimum gap between two particles and between a particle and a wall.
    max_attempts : int
        Candidate positions tried per particle before giving up.
    max_fill : float
        Largest allowed stone area / box area.

    Raises
    ------
    ConfigError
        ``box`` when a particle is wider/taller than the box; ``target_area``
        when the fill needed exceeds ``max_fill`` or when placement jams, with
        the fill needed and the fill reached.
    """
    W, H = float(box[0]), float(box[1])
    check(np.isfinite(W) and np.isfinite(H) and W > 0 and H > 0, "box", box, "(width, height) > 0 mm")
    check(np.isfinite(clearance) and clearance >= 0, "clearance", clearance, ">= 0 mm")
    check(int(max_attempts) == max_attempts and max_attempts >= 1, "max_attempts", max_attempts, "an integer >= 1")
    shapes = [geo.vertices(s) for s in shapes]
    n = len(shapes)
    areas = polygon_areas(shapes)
    need = _fill_needed(areas, W, H, max_fill)
    lo, hi = _bounds_in_box(shapes, box, clearance)
    order = np.argsort(-areas, kind="stable")
    # placed particles in placement order: geometry and bounding box
    placed_geom = np.empty(n, dtype=object)
    placed_bbox = np.zeros((n, 4))
    offsets = np.zeros((n, 2))
    attempts = 0
    placed_area = 0.0
    for rank, i in enumerate(order):
        spot, tried = _free_spot(shapes[i], lo[i], hi[i], W, H, clearance, max_attempts, rng,
                                 placed_geom[:rank], placed_bbox[:rank])
        attempts += tried
        if spot is None:
            reached = placed_area / (W * H)
            raise ConfigError(
                "target_area", round(float(areas.sum()), 1),
                f"a stone area the {W:g} x {H:g} mm box takes: needed fill {need:.1%}, placement jammed at "
                f"{reached:.1%} ({rank} of {n} particles placed, largest first; particle {int(i)} found no free "
                f"spot in {max_attempts} tries)",
                hint="raise GeneratorParams.box height or lower target_area / n_particles",
            )
        offsets[i], placed_geom[rank], placed_bbox[rank] = spot
        placed_area += areas[i]
    verts = tuple(s + o for s, o in zip(shapes, offsets))
    log.debug("placed %d particles, fill %.3f, %d attempts", n, need, attempts)
    return PlacementResult(verts, offsets, need, attempts)
