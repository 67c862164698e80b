"""Aggregate gradation: sieve table, coarse size classes and size sampling.

Units: sieve sizes in mm, passing in % (cumulative, by mass).

Definition of the size of a 2D particle
---------------------------------------
A 2D particle *passes* sieve ``d`` when its **minimum Feret width** (the
smallest distance between two parallel lines enclosing it) is at most ``d``.
Its sieve size is therefore its minimum Feret width, and a particle of size
class ``k`` has ``lower_k < min Feret <= upper_k``. Assumption: a square mesh
opening lets a stone through along its thinnest direction, so the thinnest
caliper governs (the usual 2D image-analysis convention).

Size within a class
-------------------
Assumption: within a class the size is **log-uniform** between the two sieves
(by number). Sieve series are geometric, so log-uniform is the neutral choice
that does not favour either end of a class; it is stated, not fitted.

Mass and area
-------------
2D area stands for mass at constant density: each coarse class's share of the
total stone area equals its mass share among the coarse classes
(:meth:`Gradation.class_shares`).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, check

log = logging.getLogger(__name__)

#: FDOT 2018 PFC gradation of the paper (sieve mm, cumulative % passing)
FDOT_SIEVES = (19.0, 12.5, 9.5, 4.75, 2.36, 1.18, 0.60, 0.30, 0.15, 0.075)
FDOT_PASSING = (100.0, 92.7, 69.4, 22.0, 8.7, 5.7, 4.7, 3.7, 2.1, 2.1)
#: spec limits (low, high) in %, None where the spec sets none
FDOT_SPEC = (
    (100.0, 100.0), (85.0, 100.0), (55.0, 75.0), (15.0, 25.0), (5.0, 10.0),
    None, None, None, None, (2.0, 4.0),
)


@dataclass(frozen=True)
class SizeClass:
    """One coarse size class between two consecutive sieves.

    ``upper``/``lower``: sieve sizes, mm. ``retained``: mass % of the whole
    aggregate retained between them. ``share``: fraction (0-1) of the coarse
    aggregate mass (= target stone-area fraction in 2D).
    """

    index: int
    upper: float
    lower: float
    retained: float
    share: float

    def mean_size_sq(self) -> float:
        """E[d^2] of the log-uniform size law of the class, mm^2.

        E[d^2] = (u^2 - l^2) / (2 ln(u/l)).
        """
        u, l = self.upper, self.lower
        return (u * u - l * l) / (2.0 * np.log(u / l))


@dataclass(frozen=True)
class Gradation:
    """A sieve table: sizes (mm, strictly descending) and cumulative % passing.

    Parameters
    ----------
    sieves : tuple of float
        Sieve openings, mm, strictly descending, > 0.
    passing : tuple of float
        Cumulative % passing each sieve, within [0, 100], non-increasing as the
        sieve gets smaller.
    spec : tuple of (low, high) or None, optional
        Specification limits per sieve, % (None = no limit at that sieve).
    name : str
    """

    sieves: tuple
    passing: tuple
    spec: tuple | None = None
    name: str = ""

    def __post_init__(self):
        s = tuple(float(x) for x in self.sieves)
        p = tuple(float(x) for x in self.passing)
        object.__setattr__(self, "sieves", s)
        object.__setattr__(self, "passing", p)
        check(len(s) >= 2, "gradation.sieves", s, "at least two sieves")
        check(len(p) == len(s), "gradation.passing", p, f"one value per sieve ({len(s)})")
        check(all(np.isfinite(s)) and min(s) > 0, "gradation.sieves", s, "sizes > 0 mm")
        check(all(a > b for a, b in zip(s, s[1:])), "gradation.sieves", s, "strictly descending sizes (mm)")
        check(all(np.isfinite(p)) and min(p) >= 0 and max(p) <= 100, "gradation.passing", p, "values in [0, 100] %")
        check(all(a >= b for a, b in zip(p, p[1:])), "gradation.passing", p,
              "cumulative % passing non-increasing as the sieve size decreases")
        if self.spec is not None:
            spec = tuple(None if x is None else (float(x[0]), float(x[1])) for x in self.spec)
            check(len(spec) == len(s), "gradation.spec", self.spec, f"one (low, high) or None per sieve ({len(s)})")
            check(all(x is None or x[0] <= x[1] for x in spec), "gradation.spec", self.spec, "low <= high")
            object.__setattr__(self, "spec", spec)

    @classmethod
    def fdot(cls) -> "Gradation":
        """The FDOT 2018 PFC gradation of the paper (Table 1), with spec limits."""
        return cls(FDOT_SIEVES, FDOT_PASSING, FDOT_SPEC, name="FDOT 2018 PFC")

    # ---- classes -------------------------------------------------------
    def classes(self, cutoff: float = 1.18) -> list[SizeClass]:
        """Coarse size classes (coarsest first) between consecutive sieves >= cutoff.

        ``cutoff`` (mm) must be one of the sieves; classes with nothing
        retained are kept (share 0) so that class indices are stable.
        """
        s = np.array(self.sieves)
        hit = np.flatnonzero(np.isclose(s, cutoff))
        check(hit.size == 1, "cutoff", cutoff, f"one of the sieve sizes {self.sieves} mm")
        j = int(hit[0])
        check(j >= 1, "cutoff", cutoff, f"a sieve smaller than the largest ({self.sieves[0]} mm)")
        p = np.array(self.passing)
        retained = p[:j] - p[1: j + 1]
        total = float(retained.sum())
        check(total > 0, "gradation.passing", self.passing, f"some mass retained on the coarse sieves >= {cutoff} mm")
        return [
            SizeClass(i, float(s[i]), float(s[i + 1]), float(retained[i]), float(retained[i] / total))
            for i in range(j)
        ]

    def class_shares(self, cutoff: float = 1.18) -> np.ndarray:
        """Target area (mass) fraction of each coarse class, sums to 1."""
        return np.array([c.share for c in self.classes(cutoff)])

    def number_fractions(self, cutoff: float = 1.18) -> np.ndarray:
        """Expected fraction by number of each coarse class.

        A particle of size d has area a * d^2 with a shape factor ``a`` whose
        law does not depend on the class (shapes are drawn independently of
        size), so the number fraction is proportional to share / E[d^2].
        """
        cl = self.classes(cutoff)
        w = np.array([c.share / c.mean_size_sq() for c in cl])
        return w / w.sum()

    def sample_in_class(self, k: int, u: np.ndarray, cutoff: float = 1.18) -> np.ndarray:
        """Map uniforms ``u`` in [0, 1) to log-uniform sizes (mm) in class ``k``."""
        cl = self.classes(cutoff)
        check(0 <= k < len(cl), "size_class", k, f"0..{len(cl) - 1}")
        c = cl[k]
        u = np.asarray(u, float)
        return c.lower * np.exp(u * np.log(c.upper / c.lower))

    # ---- reporting -----------------------------------------------------
    def conformance(self) -> list[dict]:
        """Spec-limit conformance per sieve: dicts sieve_mm, passing_pct, low, high, ok."""
        out = []
        for i, (s, p) in enumerate(zip(self.sieves, self.passing)):
            lim = self.spec[i] if self.spec is not None else None
            ok = None if lim is None else bool(lim[0] <= p <= lim[1])
            out.append({"sieve_mm": s, "passing_pct": p,
                        "low": None if lim is None else lim[0],
                        "high": None if lim is None else lim[1], "ok": ok})
        return out

    def conforms(self) -> bool:
        """True when every sieve with a spec limit is within it."""
        return all(r["ok"] is not False for r in self.conformance())


def achieved_shares(size_class: np.ndarray, areas: np.ndarray, n_classes: int) -> np.ndarray:
    """Fraction of the total stone area in each class (0..n_classes-1)."""
    size_class = np.asarray(size_class, np.int64)
    areas = np.asarray(areas, float)
    tot = areas.sum()
    if tot <= 0:
        raise ConfigError("areas", tot, "a positive total area")
    return np.bincount(size_class, weights=areas, minlength=n_classes)[:n_classes] / tot
