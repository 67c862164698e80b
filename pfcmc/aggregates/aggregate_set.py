"""`AggregateSet`: the output of the generator stage (plain frozen dataclass).

Units: mm. Vertices are counter-clockwise, in box coordinates (origin at the
bottom-left corner of the generation box, y up). Transforms return new objects.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import geometry as geo
from ..errors import GeometryError


@dataclass(frozen=True, eq=False)
class AggregateSet:
    """A set of 2D polygonal aggregates.

    Attributes
    ----------
    vertices : tuple of (n_i, 2) arrays
        Particle outlines, mm, counter-clockwise, not closed.
    size : (n,) array
        Sieve size of each particle, mm (see :mod:`pfcmc.aggregates.gradation` for the
        definition: minimum Feret width).
    size_class : (n,) int array
        Index of the gradation size class of each particle (0 = coarsest).
    box : (width, height)
        Generation box, mm.
    AI, FI : (n,) arrays
        Angularity and form index of each particle (the paper's definitions, see
        :func:`pfcmc.aggregates.shapes.angularity_index`, :func:`pfcmc.aggregates.shapes.form_index`).
    meta : dict
        JSON-serialisable provenance written by the generator: ``kind``
        ("polygon" or "disk"; for disks ``size`` is the diameter, mm), class
        shares target/achieved, fill, seed, timings. Saved with the set.
    """

    vertices: tuple
    size: np.ndarray
    size_class: np.ndarray
    box: tuple[float, float]
    AI: np.ndarray
    FI: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.vertices)
        verts = tuple(geo.vertices(v, f"vertices[{i}]") for i, v in enumerate(self.vertices))
        object.__setattr__(self, "vertices", verts)
        for name in ("size", "size_class", "AI", "FI"):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (n,):
                raise GeometryError(f"AggregateSet.{name} must have shape ({n},), got {arr.shape}")
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "box", (float(self.box[0]), float(self.box[1])))

    # ---- measurement -------------------------------------------------
    def __len__(self) -> int:
        return len(self.vertices)

    @property
    def n(self) -> int:
        return len(self.vertices)

    def areas(self) -> np.ndarray:
        """Particle areas, mm^2."""
        return np.array([geo.area(v) for v in self.vertices])

    def centroids(self) -> np.ndarray:
        """Particle area centroids, (n, 2) mm."""
        return np.array([geo.centroid(v) for v in self.vertices]).reshape(-1, 2)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of all vertices, mm."""
        allv = np.concatenate(self.vertices)
        return (*allv.min(axis=0), *allv.max(axis=0))

    def polygons(self) -> np.ndarray:
        """Shapely polygons of the particles."""
        return geo.to_shapely(self.vertices)

    @property
    def kind(self) -> str:
        """"polygon" or "disk" (``meta["kind"]``; "polygon" when absent)."""
        return str(self.meta.get("kind", "polygon"))

    def total_area(self) -> float:
        """Total stone area, mm^2."""
        return float(self.areas().sum())

    def class_area_shares(self, n_classes: int | None = None) -> np.ndarray:
        """Fraction of the stone area in each size class (index 0 = coarsest)."""
        k = int(self.size_class.max()) + 1 if n_classes is None else int(n_classes)
        a = self.areas()
        return np.bincount(self.size_class.astype(np.int64), weights=a, minlength=k)[:k] / a.sum()

    def summary(self) -> dict:
        """Scalars of the set: n, total area [mm^2], AI/FI mean and std [1], size range [mm]."""
        return {
            "n": self.n,
            "area_mm2": self.total_area(),
            "AI_mean": float(np.mean(self.AI)), "AI_std": float(np.std(self.AI)),
            "FI_mean": float(np.mean(self.FI)), "FI_std": float(np.std(self.FI)),
            "size_min_mm": float(np.min(self.size)), "size_max_mm": float(np.max(self.size)),
            "kind": self.kind,
        }

    # ---- transforms (return new objects) -----------------------------
    def translated(self, dx: float, dy: float) -> "AggregateSet":
        d = np.array([dx, dy], float)
        return replace(self, vertices=tuple(v + d for v in self.vertices))

    def with_box(self, box: tuple[float, float]) -> "AggregateSet":
        """Same particles, another nominal box (mm); no geometry changes."""
        return replace(self, box=box)

    def subset(self, idx) -> "AggregateSet":
        idx = np.asarray(idx, dtype=np.int64)
        return replace(
            self,
            vertices=tuple(self.vertices[i] for i in idx),
            size=self.size[idx],
            size_class=self.size_class[idx],
            AI=self.AI[idx],
            FI=self.FI[idx],
        )

    # ---- persistence -------------------------------------------------
    def to_arrays(self) -> dict[str, np.ndarray]:
        coords, offsets = geo.to_ragged(self.vertices)
        return {
            "coords": coords,
            "offsets": offsets,
            "size": self.size,
            "size_class": self.size_class,
            "box": np.array(self.box),
            "AI": self.AI,
            "FI": self.FI,
            "meta_json": np.array(json.dumps(self.meta, sort_keys=True, default=_json_default)),
        }

    @classmethod
    def from_arrays(cls, d) -> "AggregateSet":
        return cls(
            vertices=geo.from_ragged(d["coords"], d["offsets"]),
            size=np.asarray(d["size"]),
            size_class=np.asarray(d["size_class"]),
            box=tuple(np.asarray(d["box"]).tolist()),
            AI=np.asarray(d["AI"]),
            FI=np.asarray(d["FI"]),
            meta=json.loads(str(d["meta_json"])) if "meta_json" in d else {},
        )

    def save(self, path) -> Path:
        """Write to a ``.npz`` file (round trip with :meth:`load`)."""
        path = Path(path)
        np.savez(path, **self.to_arrays())
        return path

    @classmethod
    def load(cls, path) -> "AggregateSet":
        with np.load(Path(path)) as d:
            return cls.from_arrays(d)

    def equals(self, other: "AggregateSet") -> bool:
        """Exact equality of every data array (bit for bit); ``meta`` (provenance) is not compared."""
        a, b = self.to_arrays(), other.to_arrays()
        a.pop("meta_json"), b.pop("meta_json")
        return a.keys() == b.keys() and all(
            a[k].shape == b[k].shape and np.array_equal(a[k], b[k]) for k in a
        )


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"meta value {x!r} is not JSON-serialisable")
