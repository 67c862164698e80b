"""Random non-overlapping placement of particles in a box (random sequential addition).

Units: mm. The box is ``[0, width] x [0, height]`` (origin at the bottom-left
corner, y up). Particles are placed largest first (by area), each at a random
position drawn uniformly over the positions that keep it inside the box with
the clearance to the walls; a candidate is accepted when its gap to every
placed particle exceeds ``clearance``, tested exactly with shapely on the
neighbours that a uniform-grid spatial index returns. Rotation is not changed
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
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from . import geometry as geo
from .errors import ConfigError, check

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


class _Grid:
    """Uniform-grid spatial index of bounding boxes (cell size ``h`` mm)."""

    def __init__(self, width: float, height: float, h: float):
        self.h = h
        self.nx = max(1, int(math.ceil(width / h)))
        self.ny = max(1, int(math.ceil(height / h)))
        self.cells: list[list[int]] = [[] for _ in range(self.nx * self.ny)]

    def _range(self, b):
        i0 = min(max(int(b[0] // self.h), 0), self.nx - 1)
        i1 = min(max(int(b[2] // self.h), 0), self.nx - 1)
        j0 = min(max(int(b[1] // self.h), 0), self.ny - 1)
        j1 = min(max(int(b[3] // self.h), 0), self.ny - 1)
        return i0, i1, j0, j1

    def insert(self, k: int, b) -> None:
        i0, i1, j0, j1 = self._range(b)
        for j in range(j0, j1 + 1):
            row = j * self.nx
            for i in range(i0, i1 + 1):
                self.cells[row + i].append(k)

    def query(self, b) -> set[int]:
        i0, i1, j0, j1 = self._range(b)
        out: set[int] = set()
        for j in range(j0, j1 + 1):
            row = j * self.nx
            for i in range(i0, i1 + 1):
                out.update(self.cells[row + i])
        return out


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
    shapes = [geo.as_vertices(s) for s in shapes]
    n = len(shapes)
    areas = np.array([geo.area(s) for s in shapes])
    need = float(areas.sum() / (W * H))
    if need > max_fill:
        raise ConfigError(
            "target_area", round(float(areas.sum()), 1),
            f"a stone area the {W:g} x {H:g} mm box takes: needed fill {need:.1%} > achievable "
            f"~{max_fill:.0%} for random non-overlapping placement (at most {max_fill * W * H:.0f} mm^2)",
            hint="raise GeneratorParams.box height or lower target_area / n_particles",
        )
    lo = np.array([s.min(axis=0) for s in shapes]).reshape(-1, 2)
    hi = np.array([s.max(axis=0) for s in shapes]).reshape(-1, 2)
    ext = hi - lo
    for i in range(n):
        if ext[i, 0] + 2 * clearance > W or ext[i, 1] + 2 * clearance > H:
            raise ConfigError("box", box, f"a box larger than particle {i} ({ext[i, 0]:.2f} x {ext[i, 1]:.2f} mm "
                                          f"plus {clearance:g} mm clearance each side)")
    order = np.argsort(-areas, kind="stable")
    h = max(float(np.median(ext.max(axis=1))) if n else 1.0, 1.0) * 2.0
    grid = _Grid(W, H, h)
    placed_geom: list = [None] * n
    placed_bbox = np.zeros((n, 4))
    offsets = np.zeros((n, 2))
    attempts = 0
    placed_area = 0.0
    batch = 16
    for rank, i in enumerate(order):
        xlo, xhi = clearance - lo[i, 0], W - clearance - hi[i, 0]
        ylo, yhi = clearance - lo[i, 1], H - clearance - hi[i, 1]
        done = False
        tried = 0
        while tried < max_attempts and not done:
            k = min(batch, max_attempts - tried)
            cx = xlo + (xhi - xlo) * rng.random(k)
            cy = ylo + (yhi - ylo) * rng.random(k)
            for x, y in zip(cx, cy):
                tried += 1
                b = (lo[i, 0] + x - clearance, lo[i, 1] + y - clearance,
                     hi[i, 0] + x + clearance, hi[i, 1] + y + clearance)
                cand = [j for j in grid.query(b)
                        if placed_bbox[j, 0] <= b[2] and placed_bbox[j, 2] >= b[0]
                        and placed_bbox[j, 1] <= b[3] and placed_bbox[j, 3] >= b[1]]
                g = shapely.Polygon(shapes[i] + (x, y))
                if cand:
                    others = [placed_geom[j] for j in cand]
                    if clearance > 0:
                        hit = shapely.dwithin(others, g, clearance).any()
                    else:
                        hit = shapely.intersects(others, g).any()
                    if hit:
                        continue
                shapely.prepare(g)
                placed_geom[i] = g
                placed_bbox[i] = (lo[i, 0] + x, lo[i, 1] + y, hi[i, 0] + x, hi[i, 1] + y)
                grid.insert(i, placed_bbox[i])
                offsets[i] = (x, y)
                placed_area += areas[i]
                done = True
                break
        attempts += tried
        if not done:
            reached = placed_area / (W * H)
            raise ConfigError(
                "target_area", round(float(areas.sum()), 1),
                f"a stone area the {W:g} x {H:g} mm box takes: needed fill {need:.1%}, placement jammed at "
                f"{reached:.1%} ({rank} of {n} particles placed, largest first; particle {int(i)} found no free "
                f"spot in {max_attempts} tries)",
                hint="raise GeneratorParams.box height or lower target_area / n_particles",
            )
    verts = tuple(s + o for s, o in zip(shapes, offsets))
    log.debug("placed %d particles, fill %.3f, %d attempts", n, need, attempts)
    return PlacementResult(verts, offsets, need, attempts)
