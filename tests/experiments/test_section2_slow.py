"""Full-size section-2 3D packing (406 spheres, 60 x 60 mm box): slow."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from pfcmc.experiments.section2.experiment import DiskParams, Section2Params, measure_3d, measure_cuts
from pfcmc.experiments.section2.spheres import SphereParams, deposit_spheres


@pytest.fixture(scope="module")
def paper_packing():
    p = SphereParams(n_spheres=406, box=(60.0, 60.0), cutoff=4.75, timestep=2e-4)
    return deposit_spheres(p, 2021), p


@pytest.mark.slow
def test_solid_fraction_in_random_packing_range(paper_packing):
    """Solid fraction of the pile (floor to top less one largest diameter) in [0.55, 0.66].

    Bounds: a frictionless gravity pile can only rest jammed, near random
    close packing (0.64 for equal spheres; a size mix packs a little denser),
    and the floor and the four walls of a 60 mm box (about 3 largest
    diameters) leave looser layers at the faces; 0.55 is the random loose
    packing of frictional spheres, below which no random pile is stable.
    Above 0.66 would signal overlaps or crystallisation (FCC: 0.74).
    """
    pk, _ = paper_packing
    phi = pk.solid_fraction()
    assert 0.55 <= phi <= 0.66
    assert pk.diagnostics.settled


@pytest.mark.slow
def test_no_pair_overlaps_beyond_tolerance(paper_packing):
    pk, p = paper_packing
    _, gap = pk.gaps()
    assert gap.min() >= 2 * p.film - 0.01  # shells penetrate < 0.01 mm (t / 6)
    assert pk.wall_overlap() < 0.01
    lo = pk.centres - pk.radii[:, None]
    assert lo.min() > 0


@pytest.mark.slow
def test_cuts_lose_the_network(paper_packing):
    pk, p = paper_packing
    params = Section2Params(spheres=p, contact_tol=(0.0,), disks=DiskParams(enabled=False))
    t3, zw = measure_3d(pk, params)
    tc = measure_cuts(pk, params, zw)
    assert len(tc) == 6
    assert float(t3.CN.iloc[0]) > 3.0 and float(t3.FA_pct.iloc[0]) < 50.0
    assert (tc.CN_all < 0.5 * float(t3.CN_all.iloc[0])).all()
    assert np.allclose(tc.FA_pct, tc.FA_exact_pct)
