"""Shared check of the deposition tests: two settings of one DepositParams field
deposit the same small concave sets (3 seeds) to the same packing fraction
within seed noise, every pile settled and every core overlap within tolerance."""
from __future__ import annotations

import numpy as np
import shapely

from pfcmc import geometry as geo
from pfcmc.deposition.engine import DepositParams, core_overlaps, deposit
from deposit_sets import random_set


def band_fraction(pk, lo, hi):
    """Stone area fraction of the horizontal band lo < y < hi of a packing."""
    band = shapely.box(0.0, lo, pk.box_width, hi)
    return shapely.union_all(geo.to_shapely(pk.polygons)).intersection(band).area / band.area


def assert_same_packing(group: str, field: str, values: tuple, width: float = 30.0, seeds=range(3)):
    res = {v: [] for v in values}
    for seed in seeds:
        aggs = random_set(60, 200 + seed, box_width=width, concave=True)
        for v in values:
            p = DepositParams(friction=0.4, box={"width": width, "window": (width, 4.0), "floor_margin": 2.0},
                              settling={"max_time": 0.8}).replaced(**{group: {field: v}})
            pk = deposit(aggs, p)
            tol = p.tolerance(pk.diagnostics.min_width)
            _, depth = core_overlaps(pk.polygons)
            assert (depth.max() if len(depth) else 0.0) <= tol, (field, v, seed)
            assert pk.diagnostics.settled, (field, v, seed)
            res[v].append(band_fraction(pk, 3.0, pk.diagnostics.surface - 3.0))
    a, b = (np.array(res[v]) for v in values)
    noise = np.hypot(a.std(ddof=1), b.std(ddof=1)) / np.sqrt(len(a))
    assert abs(a.mean() - b.mean()) < max(3 * noise, 0.01), res
