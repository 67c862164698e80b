"""`Packing`: the output of the deposition stage (plain frozen dataclass).

Units: mm, s. ``polygons`` are the settled stone outlines (cores, without the
mortar film) of the whole pile; ``window`` is the sawn microstructure window.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import shapely

from .. import geometry as geo
from ..errors import GeometryError


@dataclass(frozen=True)
class DepositionDiagnostics:
    """What the rigid-body run did. ``settled`` is False when the time cap was hit."""

    steps: int
    simulated_time: float  # s
    dt: float  # s
    max_overlap: float  # mm, largest core-core penetration at the end
    residual_speed: float  # mm/s, windowed mean drift speed at the end (pfcmc.deposition.engine.SettleWindow)
    settled: bool
    wall_time: float = float("nan")  # s
    n_attempts: int = 1
    iterations: int = 0  # solver iterations per step
    collision_slop: float = float("nan")  # mm, allowed shell overlap in the engine
    overlap_tol: float = float("nan")  # mm, core-overlap tolerance of the run
    settle_speed: float = float("nan")  # mm/s, settling threshold on the windowed mean drift speed
    max_shell_penetration: float = float("nan")  # mm, deepest engine contact at the end
    max_shell_penetration_run: float = float("nan")  # mm, deepest sampled engine contact during the run
    max_speed_run: float = float("nan")  # mm/s, fastest sampled point speed during the run
    kinetic_energy: float = float("nan")  # J, at the end
    surface: float = float("nan")  # mm, free surface (lowest column top) of the pile
    n_pieces: int = 0  # convex pieces in the engine (concave stones count several)
    min_width: float = float("nan")  # mm, smallest stone width of the set
    cpu_time: float = float("nan")  # s, process CPU time of the run (one thread)
    max_wall_penetration: float = float("nan")  # mm, deepest stone core past a wall or the floor at the end

    def as_dict(self) -> dict:
        """Field name -> value (for tables and stores)."""
        return {f: getattr(self, f) for f in self.__dataclass_fields__}


@dataclass(frozen=True, eq=False)
class Packing:
    """A settled pile and the window sawn from it.

    Attributes
    ----------
    polygons : tuple of (n_i, 2) arrays
        Final stone outlines of every particle of the pile, mm, CCW.
    particle_ids : (n,) int array
        Index of each polygon in the generating AggregateSet.
    window : (xmin, ymin, xmax, ymax)
        Sawn microstructure window, mm.
    film : float
        Mortar film thickness t used as contact radius in the engine, mm
        (0 when the stones were deposited bare).
    box_width : float
        Width of the deposition box, mm.
    diagnostics : DepositionDiagnostics
    size, AI, FI : (n,) arrays
        Carried over from the AggregateSet (per polygon).
    """

    polygons: tuple
    particle_ids: np.ndarray
    window: tuple[float, float, float, float]
    film: float
    box_width: float
    diagnostics: DepositionDiagnostics
    size: np.ndarray = field(default_factory=lambda: np.zeros(0))
    AI: np.ndarray = field(default_factory=lambda: np.zeros(0))
    FI: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self):
        object.__setattr__(self, "polygons", tuple(geo.as_vertices(p) for p in self.polygons))
        object.__setattr__(self, "particle_ids", np.asarray(self.particle_ids, dtype=np.int64))
        w = tuple(float(x) for x in self.window)
        if len(w) != 4 or not (w[2] > w[0] and w[3] > w[1]):
            raise GeometryError(f"window must be (xmin, ymin, xmax, ymax) with positive size, got {w}")
        object.__setattr__(self, "window", w)

    @property
    def n(self) -> int:
        return len(self.polygons)

    def stones_digest(self) -> str:
        """SHA-1 (hex) of the stone outlines' coordinates, bit for bit: one pile, one digest."""
        import hashlib

        h = hashlib.sha1()
        for q in self.polygons:
            h.update(np.ascontiguousarray(np.asarray(q, float)).tobytes())
        return h.hexdigest()

    def window_polygon(self) -> shapely.Polygon:
        return shapely.box(*self.window)

    def window_polygons(self) -> tuple[np.ndarray, list]:
        """Stones clipped to the window.

        Returns ``(ids, polys)``: for each piece inside the window, the index of
        its particle in ``polygons`` and a shapely Polygon. A concave stone cut
        by the window edge into several parts yields several pieces (as in a
        sawn slice, where the parts are separate).
        """
        win = self.window_polygon()
        polys = geo.to_shapely(self.polygons)
        hit = shapely.intersects(polys, win)
        ids, out = [], []
        for i in np.flatnonzero(hit):
            g = shapely.intersection(polys[i], win)
            for part in getattr(g, "geoms", [g]):
                if isinstance(part, shapely.Polygon) and part.area > 0:
                    ids.append(int(i))
                    out.append(part)
        return np.array(ids, dtype=np.int64), out

    def translated(self, dx: float, dy: float) -> "Packing":
        d = np.array([dx, dy], float)
        w = self.window
        return replace(
            self,
            polygons=tuple(p + d for p in self.polygons),
            window=(w[0] + dx, w[1] + dy, w[2] + dx, w[3] + dy),
        )

    # ---- persistence -------------------------------------------------
    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays (ragged polygons as coords/offsets; diagnostics as ``diag_<field>``)."""
        coords, offsets = geo.to_ragged(self.polygons)
        d = {
            "coords": coords,
            "offsets": offsets,
            "particle_ids": self.particle_ids,
            "window": np.array(self.window),
            "film": np.array(self.film),
            "box_width": np.array(self.box_width),
            "size": np.asarray(self.size),
            "AI": np.asarray(self.AI),
            "FI": np.asarray(self.FI),
        }
        for f in fields(DepositionDiagnostics):
            d[f"diag_{f.name}"] = np.array(getattr(self.diagnostics, f.name))
        return d

    @classmethod
    def from_arrays(cls, d) -> "Packing":
        kw = {}
        for f in fields(DepositionDiagnostics):
            key = f"diag_{f.name}"
            if key in d:
                kw[f.name] = np.asarray(d[key]).item()
        return cls(
            polygons=geo.from_ragged(d["coords"], d["offsets"]),
            particle_ids=np.asarray(d["particle_ids"]),
            window=tuple(np.asarray(d["window"]).tolist()),
            film=float(np.asarray(d["film"])),
            box_width=float(np.asarray(d["box_width"])),
            diagnostics=DepositionDiagnostics(**kw),
            size=np.asarray(d["size"]),
            AI=np.asarray(d["AI"]),
            FI=np.asarray(d["FI"]),
        )

    def save(self, path) -> Path:
        """Write to a ``.npz`` file (round trip with :meth:`load`)."""
        path = Path(path)
        np.savez(path, **self.to_arrays())
        return path

    @classmethod
    def load(cls, path) -> "Packing":
        with np.load(Path(path)) as d:
            return cls.from_arrays(d)
