"""Fidelity presets of the mesh + solve stages: ``PRESETS[name] -> (MeshParams, FemParams)``.

=========  ==========================================================
preset     meaning
=========  ==========================================================
draft      P3, level L0 sizes, growth 2, 1 mm free stone faces: trends,
           smoke tests
standard   the default of studies: P3, level L0 sizes with 0.35 mm pieces
           near stones, growth 2 in the stones and 1 near bridges; its
           goal: within 2 % of ``reference`` |E*| (and <= 5 s per sample
           for three frequencies on one core, <= 1.5 GB: see README for
           what is reached)
reference  finest affordable: P3 on level L2 sizes (growth 0.5)
=========  ==========================================================

Measured on the 30 x 45 mm window of nine deposited piles (seeds 0-8;
Phi 0.4, DH 0; ``pfcmc bench studies/bench_fidelity_spread.yaml`` ->
results/bench_fidelity_spread.md; max over 4/10/16 Hz), each against its own
``reference``:

* The reference: the P3 levels L0 / L1 / L2 converge at observed orders
  0.6-3.4 and their Richardson limit is within 0.3 % of L2 (0.003-0.18 %
  but for pile 6, 12 MPa, a marginal load path: 0.3 %). P2 L2 is +0.28..
  +0.85 % above the P3 reference although the P2 sequence's own Richardson
  estimate put it within 0.1 %: the P2 sequence is pre-asymptotic, so the
  earlier P2 reference (finest P2 + Richardson) was itself up to 0.85 %
  stiff. P3 contains P2 on the same mesh (the bubble is condensed exactly),
  so P3 is never stiffer there (elastic energy bound).
* ``standard``: +0.63..+1.27 % (median +0.70 %), 104-138k DOFs. The P2
  standard used until P3 (0.04 / 0.25 / 4 mm, growth 1) is +0.95..+3.25 %
  at the same DOFs (above 2 % on three piles); the first P3 standard
  (h_mortar 0.5) +0.54..+2.28 % (0.7-0.9 % on the three piles it was chosen
  on): h_mortar also sets how far the bridge refinement reaches past each
  bridge end (results/bench_fidelity_p3.md, 44 P3 sizings), and 0.35 mm
  keeps that reach while refining near the bridges.
* ``draft``: +1.16..+3.12 % at 68-91k DOFs (the P2 draft used until P3:
  +3.3..+4.3 % on piles 0-2).
* P1 is far stiffer than P2 and P3 on the 60 um bridges
  (results/bench_fidelity.md): no preset uses it.
* Cost on the full 100 x 150 mm window: README ("Per sample, the FEM stages")
  and results/bench_fem.md.
* Earlier P2 sizing studies (results/bench_fidelity.md, ~45 P2 sizings): the
  error sits in the stone boundary layers near bridges (the mortar's |E*|,
  2.5-4.4 GPa at 4-16 Hz, is only 2.5-4x below the stones' 10 GPa, so stones
  deform); neck refinement, coarse free faces and graded boundaries all lie
  on one error-vs-DOF curve.
* The film margin (mortar only near bridges) changes |E*| by -0.2..-0.3 %
  at 0.5 mm for ~10 % fewer DOFs (results/bench_film_margin.md): a modelling
  approximation the reference does not make, not in a preset.
* |E*| depends strongly on the mesh stage's closing radius (the meniscus
  filled where two films meet): it is a physical parameter of the
  microstructure, not a fidelity knob (results/closing_radius*).
"""
from __future__ import annotations

from ..errors import ConfigError
from .modulus import FemParams
from ..meshing.mesher import MeshParams

#: gmsh 2D algorithm of every preset: Delaunay (5) without Laplacian smoothing
#: passes: 0.73-0.86x the 2D CPU of Frontal-Delaunay (6) with one pass, 5 %
#: more elements, the same smallest angle and |E*| within 0.1 %
#: (results/bench_mesh.md, results/bench_fidelity.md)
_GMSH = dict(algorithm=5, smoothing=0)

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # P3 on level L0 sizes, size growth 2 away from every boundary, 1 mm free stone faces.
    # draft and standard: no element below h_bridge (h_min = h_bridge): a mortar layer thinner than
    # h_bridge (the contact layer between touching stones) is spanned by one P3 element instead of being
    # refined to its thickness (results/bench_fidelity_bare.md: the refinement buys nothing there)
    "draft": (
        MeshParams(h_bridge=0.08, h_mortar=0.5, h_stone=8.0, grading=2.0, h_free=1.0, h_min=0.08, **_GMSH),
        FemParams(order=3),
    ),
    # P3, level L0 sizes but 0.35 mm boundary pieces near stones (free stone
    # faces 0.5 mm), growth 2 inside the stones and 1 near bridges: the worst
    # of nine piles within 2 % of the reference (results/bench_fidelity_spread.md)
    "standard": (
        MeshParams(h_bridge=0.08, h_mortar=0.35, h_free=0.5, h_stone=8.0, grading=2.0, bridge_grading=1.0,
                   h_min=0.08, **_GMSH),
        FemParams(order=3),
    ),
    # P3 on level L2 sizes: within 0.04 % of the Richardson limit of the P3 levels
    "reference": (
        MeshParams(h_bridge=0.02, h_mortar=0.125, h_stone=2.0, **_GMSH),
        FemParams(order=3),
    ),
}


def preset(name: str) -> tuple[MeshParams, FemParams]:
    """``(MeshParams, FemParams)`` of a named preset (ConfigError if unknown)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError("preset", name, f"one of {sorted(PRESETS)}") from None
