"""Fidelity presets of the mesh + solve stages: ``PRESETS[name] -> (MeshParams, FemParams)``.

=========  ==========================================================
preset     meaning
=========  ==========================================================
draft      level L0 sizes, size growth 1: trends, smoke tests
standard   the default of studies: level L1 sizes, size growth 1;
           issue 5 goal: within 2 % of ``reference`` |E*| (and <= 5 s
           per sample for three frequencies on one core, <= 1.5 GB:
           see results/bench_mesh.md for what is reached)
reference  finest affordable P2 (fidelity level L2, growth 0.5)
=========  ==========================================================

Measured on a 30 x 45 mm window of the paper's pile (seed 0, Phi 0.4, DH 0;
``pfcmc bench studies/bench_fidelity.yaml`` -> results/bench_fidelity.md,
2-core shared machine, load 6-12), with bridge segments found from their
whole length (``MeshParams.bridge_gap="segment"``):

* P2 |E*| at 10 Hz: L0 116.89, L1 115.81, L2 115.20 MPa: monotone, observed
  order 0.81, Richardson estimate ~114.3 MPa; ``reference`` (L2) is +0.8 %
  from it (it was +4.8 % with the previous midpoint rule, which left the
  ends of every bridge at the coarse boundary size).
* ``standard``: +1.0 % from ``reference`` (max over 4/10/16 Hz), +1.8 % from
  the Richardson value, 111k DOFs (the previous standard, 0.028/0.18/2.8 mm
  growth 0.5 with the midpoint rule: +1.3 %, 154k DOFs). Half of the 2 % goal
  is left for the sample-to-sample spread of the discretisation error, which
  one window cannot measure; the next coarser candidate (sizes x 1.4) is
  +1.7 % at 85k DOFs.
* ``draft``: +2.2 % at 66k DOFs (previously +8.9 % at 54k).
* What the sizes buy: h_bridge 0.028 -> 0.02 mm changes nothing (the bridges
  converge early); the error sits in the stone boundary layers (h_mortar,
  grading): the mortar's |E*| (2.5-4.4 GPa at 4-16 Hz) is only 2.5-4x below
  the stones' 10 GPa, so stones deform. A coarse free stone face (h_free
  0.5 mm) costs +0.5 % for -18 % DOFs; neck refinement (neck 0.25) buys
  -0.27 % for +23 % DOFs: neither is in a preset.
* P1 is far stiffer than P2: +21 % (L0), +13 % (L1), +7.7 % (L2) against the
  P2 reference, so every preset is P2.
* film_margin 0.5 mm changes P2 |E*| by -2.2 % at L2 (-2.4 % at L1, -2.9 % at
  L0) and, with the whole-segment bridge rule, gives *more* elements, not
  fewer (L2: 106k vs 69k): it is not in ``standard`` (it alone would use
  the whole 2 % budget).
* Spread over samples (``pfcmc bench studies/bench_fidelity_spread.yaml``,
  the 30 x 45 mm window of three piles, each against its own L2, gmsh
  Delaunay without smoothing as below): standard +1.05 / +1.72 / +0.81 %,
  draft +2.59 / +2.46 / +1.84 %. A leaner sizing (+1.5 % on pile 0 at 0.72x
  the DOFs) is +2.25 % on pile 1: the half of the budget kept was needed.
* Cost (results/bench_fem.md, sweep solver, one thread, nearly idle
  machine): on the 30 x 45 window draft 70k DOFs 0.5 s for three
  frequencies, standard 117k DOFs 0.8 s; on the full 100 x 150 window draft
  0.70 M DOFs, mesh 7.2 s + solve 6.2 s, 1.3 GB; standard 1.15 M DOFs, mesh
  11.0 s + solve 9.6 s, 2.0 GB (issue 5's 5 s / 1.5 GB: not met).
* |E*| depends strongly on the mesh stage's closing radius (the meniscus
  filled where two films meet): it is a physical parameter of the
  microstructure, not a fidelity knob (results/closing_radius*).
"""
from __future__ import annotations

from .errors import ConfigError
from .fem import FemParams
from .mesh import MeshParams

#: gmsh 2D algorithm of every preset: Delaunay (5) without Laplacian smoothing
#: passes: 0.73-0.86x the 2D CPU of Frontal-Delaunay (6) with one pass, 5 %
#: more elements, the same smallest angle and |E*| within 0.1 %
#: (results/bench_mesh.md, results/bench_fidelity.md)
_GMSH = dict(algorithm=5, smoothing=0)

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # level L0 sizes, size growth 1 (mm per mm) away from the boundaries
    "draft": (
        MeshParams(h_bridge=0.08, h_mortar=0.5, h_stone=8.0, grading=1.0, **_GMSH),
        FemParams(order=2),
    ),
    # level L1 sizes, size growth 1: half the 2 % budget of issue 5, the other
    # half left for the sample-to-sample spread of the discretisation error
    "standard": (
        MeshParams(h_bridge=0.04, h_mortar=0.25, h_stone=4.0, grading=1.0, **_GMSH),
        FemParams(order=2),
    ),
    # level L2, the fidelity study's reference (finest affordable P2)
    "reference": (
        MeshParams(h_bridge=0.02, h_mortar=0.125, h_stone=2.0, **_GMSH),
        FemParams(order=2),
    ),
}


def preset(name: str) -> tuple[MeshParams, FemParams]:
    """``(MeshParams, FemParams)`` of a named preset (ConfigError if unknown)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError("preset", name, f"one of {sorted(PRESETS)}") from None
