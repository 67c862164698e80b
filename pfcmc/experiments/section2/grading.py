"""Sphere diameters that follow the paper's gradation (section-2 experiment).

Units: mm. The sieve table and the size law inside a class are those of the
2D generator (:mod:`pfcmc.aggregates.gradation`), so the 3D spheres and the 2D disks of
the experiment follow the same gradation in the same way.

Assumption (size of a sphere): a sphere of diameter d passes a square sieve
opening s exactly when d <= s, so a sphere's sieve size is its diameter.

Assumption (sizes inside a class): log-uniform by number between the two
sieves, as in :meth:`pfcmc.aggregates.gradation.Gradation.sample_in_class`.

Assumption (class counts): sphere mass share per class = volume share = the
class's retained mass share of the coarse fraction
(:meth:`~pfcmc.aggregates.gradation.Gradation.class_shares`). With the number of spheres
fixed (406 in the paper) the expected count of class k is
``n * (w_k / m_k) / sum_j (w_j / m_j)`` with ``m_k = E[d^3 | class k]``;
counts are rounded by largest remainder (stratified, not multinomial: with
about five spheres in the coarsest class a multinomial draw would miss that
class's mass share badly).
"""
from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ...aggregates.gradation import Gradation


def mean_cube(lower, upper) -> np.ndarray:
    """E[d^3] [mm^3] of the log-uniform (by number) law on [lower, upper]:
    (u^3 - l^3) / (3 ln(u / l))."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    return (hi ** 3 - lo ** 3) / (3.0 * np.log(hi / lo))


def class_counts(n: int, shares, lower, upper) -> np.ndarray:
    """Number of spheres per class so that volume shares follow ``shares`` (largest remainder)."""
    w = np.asarray(shares, float)
    m = mean_cube(lower, upper)
    expected = n * (w / m) / np.sum(w / m)
    counts = np.floor(expected).astype(np.int64)
    rest = int(n - counts.sum())
    order = np.argsort(-(expected - counts), kind="stable")
    counts[order[:rest]] += 1
    return counts


def sample_diameters(n: int, rng: np.random.Generator, cutoff: float = 1.18, gradation: Gradation | None = None):
    """Draw ``n`` sphere diameters [mm] following the coarse gradation.

    Returns ``(d, size_class)`` sorted coarsest first.
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ConfigError("n_spheres", n, "an integer >= 1")
    g = Gradation.fdot() if gradation is None else gradation
    cl = g.classes(cutoff)
    lo = np.array([c.lower for c in cl])
    hi = np.array([c.upper for c in cl])
    counts = class_counts(int(n), g.class_shares(cutoff), lo, hi)
    d = np.concatenate([g.sample_in_class(k, rng.random(int(c)), cutoff) for k, c in enumerate(counts)])
    cls = np.repeat(np.arange(len(cl)), counts)
    order = np.argsort(-d, kind="stable")
    return d[order], cls[order]
