"""Fidelity presets of the mesh + solve stages: ``PRESETS[name] -> (MeshParams, FemParams)``.

=========  ==========================================================
preset     meaning
=========  ==========================================================
draft      coarse P2 (fidelity level L0): trends, smoke tests
standard   the default of studies; issue 5 goal: within 2 % of
           ``reference`` |E*| (and <= 5 s per sample for three
           frequencies on one core, <= 1.5 GB: see bench_fem for what
           is reached)
reference  finest affordable P2 (fidelity level L2, the reference)
=========  ==========================================================

Measured on a 30 x 45 mm window of the paper's pile (seed 0, Phi 0.4, DH 0;
results/bench_fidelity.md, results/bench_fem.md, 2-core machine):

* P1 is far stiffer than P2 on the 60 um bridges: +107 % (L0), +104 % (L1),
  +23 % (L2) against the P2 reference, so every preset is P2.
* P2 |E*| at 10 Hz: L0 19.74, L1 24.14, L2 19.50, standard 19.69 MPa: not
  monotone in h (the mesh stage's geometry depends on the element sizes), so
  no Richardson estimate exists yet; ``standard`` is +1.4 % from
  ``reference`` (max over 4/10/16 Hz), ``draft`` +3.3 %.
* Cost on that window (direct solver, 3 frequencies, one thread): draft
  50k DOFs, 1.6 s solve, 0.28 GB; standard 149k DOFs, 6.6 s, 0.67 GB;
  reference 254k DOFs, 12 s, 1.0 GB.
* The paper's whole 100 x 150 mm window: draft 527k DOFs, 26 s solve,
  1.9 GB, |E*|(10 Hz) 72.2 MPa; standard 1.56M DOFs, 77 s, 5.6 GB,
  61.6 MPa. The issue's goal for ``standard`` (<= 5 s, <= 1.5 GB per
  sample) is not reached, and draft is +17 % from standard there.
"""
from __future__ import annotations

from .errors import ConfigError
from .fem import FemParams
from .mesh import MeshParams

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # coarse P2 (level L0 of the fidelity study)
    "draft": (
        MeshParams(h_bridge=0.08, h_mortar=0.5, h_stone=8.0),
        FemParams(order=2),
    ),
    # between levels L1 and L2 (sizes L1 / sqrt 2): aims at the 2 % goal
    "standard": (
        MeshParams(h_bridge=0.028, h_mortar=0.18, h_stone=2.8),
        FemParams(order=2),
    ),
    # level L2, the fidelity study's reference (finest affordable P2)
    "reference": (
        MeshParams(h_bridge=0.02, h_mortar=0.125, h_stone=2.0),
        FemParams(order=2),
    ),
}


def preset(name: str) -> tuple[MeshParams, FemParams]:
    """``(MeshParams, FemParams)`` of a named preset (ConfigError if unknown)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError("preset", name, f"one of {sorted(PRESETS)}") from None
