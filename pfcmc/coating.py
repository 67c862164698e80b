"""Mortar coating: a film of uniform thickness t around every stone (constructive family).

Geometry only; units mm. The film of a stone is its outward offset by t
(round joins: the Minkowski sum with a disk of radius t), so two stones whose
gap is below 2t share a mortar bridge where their films overlap.
"""
from __future__ import annotations

from collections.abc import Sequence

import shapely

from .errors import ConfigError, GeometryError

#: paper.md: 60 um film computed from gradation and OBC
DEFAULT_FILM_MM = 0.060
#: segments per quarter circle of the film's round corners
QUAD_SEGS = 4


def check_film(t: float, field: str = "coating.thickness") -> float:
    t = float(t)
    if not (t > 0 and t < 10):
        raise ConfigError(field, t, "a film thickness in mm, 0 < t < 10")
    return t


def films(stones: Sequence[shapely.Polygon], t: float) -> list:
    """Each stone's coated outline (stone buffered by t)."""
    t = check_film(t)
    return list(shapely.buffer(list(stones), t, quad_segs=QUAD_SEGS, join_style="round"))


def coated_union(
    stones: Sequence[shapely.Polygon],
    t: float,
    window: shapely.Polygon | None = None,
    quad_segs: int = QUAD_SEGS,
):
    """Union of all films (stones included), clipped to ``window`` when given.

    Computed as the buffer of the stones' collection (GEOS buffers all offset
    curves at once: the same region as the union of the single films, several
    times faster than ``union_all`` of the films).
    """
    if len(stones) == 0:
        raise GeometryError("no stones to coat")
    t = check_film(t)
    u = shapely.buffer(shapely.geometrycollections(list(stones)), t, quad_segs=quad_segs, join_style="round")
    return u.intersection(window) if window is not None else u


def mortar(stones: Sequence[shapely.Polygon], t: float, window: shapely.Polygon | None = None):
    """Mortar region = union of films minus the stones (clipped to ``window``)."""
    u = coated_union(stones, t, window)
    return u.difference(shapely.union_all(list(stones)))
