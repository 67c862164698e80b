"""Mesh stage: `Mesh` dataclass (geometry -> triangles) and ``mesh()``.

Units: mm. Phases: 0 = aggregate (stone), 1 = mortar. Air voids are not meshed.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PHASE_AGGREGATE = 0
PHASE_MORTAR = 1


@dataclass(frozen=True, eq=False)
class Mesh:
    """A conforming linear-triangle mesh of the load-carrying microstructure.

    Attributes
    ----------
    points : (n_nodes, 2) float array, mm
    triangles : (n_elements, 3) int array, counter-clockwise
    phase : (n_elements,) int8 array, PHASE_AGGREGATE or PHASE_MORTAR
    particle : (n_elements,) int array, id of the stone (index in Packing.polygons)
        an aggregate element belongs to, -1 for mortar
    window : (xmin, ymin, xmax, ymax), mm; bottom edge y = ymin is fixed,
        top edge y = ymax is loaded
    dropped_particles : ids of stones removed because they do not link bottom to top
    dropped_area : area removed by the connectivity filter, mm^2
    info : free-form diagnostics (mesh sizes, timings, quality)
    """

    points: np.ndarray
    triangles: np.ndarray
    phase: np.ndarray
    particle: np.ndarray
    window: tuple[float, float, float, float]
    dropped_particles: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    dropped_area: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.triangles)

    def element_areas(self) -> np.ndarray:
        p = self.points[self.triangles]
        return 0.5 * (
            (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
            - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
        )

    def phase_areas(self) -> dict[int, float]:
        a = self.element_areas()
        return {int(k): float(a[self.phase == k].sum()) for k in np.unique(self.phase)}
