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
results/bench_fidelity.md, 2-core shared machine), after the mesh stage's
geometry was made independent of the element sizes (issue 5):

* P2 |E*| at 10 Hz: L0 125.1, L1 119.0, L2 115.5, standard 116.6 MPa:
  monotone in h, observed order 0.8 (re-entrant corners at the bridge necks),
  Richardson estimate ~110.7 MPa. ``standard`` is +1.0 % from ``reference``
  (max over 4/10/16 Hz) and +5.8 % from the Richardson value; ``draft``
  +8.9 % / +13 %; ``reference`` itself +4.8 % from the Richardson value.
* P1 is far stiffer than P2 on the 60 um bridges: +54 % (L0), +27 % (L1),
  +10 % (L2) against the P2 reference, so every preset is P2.
* film_margin 0.5 mm changes P2 |E*| by -1.6 % at L2 (-1.9 % at L1), no
  stone dropped (before the fix: -95 %).
* Cost on that window (direct solver, 3 frequencies, one thread, loaded
  machine): draft 54k DOFs, 2.4-4 s solve, 0.30 GB; standard 152k DOFs,
  11-20 s, 0.75 GB; reference 242k DOFs, 33 s, 1.1 GB.
* The paper's whole 100 x 150 mm window, measured before the geometry fix
  (results/bench_fem.md, to be rerun): draft 527k DOFs, 26 s solve, 1.9 GB;
  standard 1.56M DOFs, 77 s, 5.6 GB. The issue's goal for ``standard``
  (<= 5 s, <= 1.5 GB per sample) is not reached.
* |E*| depends strongly on the mesh stage's closing radius (the meniscus
  filled where two films meet): on that window at L0 P2, 10 Hz, closing 0:
  6.4 MPa, 0.01 mm: 80.5 MPa, 0.03 mm (default t / 2): 125 MPa. It is a
  physical parameter of the microstructure, not a fidelity knob.
"""
from __future__ import annotations

from .errors import ConfigError
from .fem import FemParams
from .mesh import MeshParams

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # level L0 sizes, size growth 1 (mm per mm) away from the boundaries
    "draft": (
        MeshParams(h_bridge=0.08, h_mortar=0.5, h_stone=8.0, grading=1.0),
        FemParams(order=2),
    ),
    # level L1 sizes, size growth 1: half the 2 % budget of issue 5, the other
    # half left for the sample-to-sample spread of the discretisation error
    "standard": (
        MeshParams(h_bridge=0.04, h_mortar=0.25, h_stone=4.0, grading=1.0),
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
