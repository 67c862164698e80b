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

Measured on a 30 x 45 mm window of the paper's pile (results/bench_fidelity.md):
P2 converges at an observed order of about 2.8 in h (L0 -> L1 -> L2); P1 is
far stiffer on the 60 um bridges (+80 % at L1, +23 % even at L2), so every
preset is P2. Refining one size alone (bridge, mortar or stone) of L1 does
not move |E*| by more than 2 %: the sizes must shrink together.

The numbers behind the choice (|E*| error against the reference, wall time,
peak memory) are measured by ``pfcmc bench studies/bench_fidelity.yaml`` and
``pfcmc bench studies/bench_fem.yaml`` (results/bench_fidelity.md,
results/bench_fem.md). Element sizes are mm; the film thickness is the
paper's 0.060 mm and is overridden by the study's ``film``.
Assumption: P2 elements are used where thin mortar bridges decide the
stiffness, because a bridge meshed with one or two P1 layers locks in shear
and bending (constant-strain triangles) and over-predicts |E*|; the fidelity
study shows by how much.
"""
from __future__ import annotations

from .errors import ConfigError
from .fem import FemParams
from .mesh import MeshParams

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # coarse P2 (level L0 of the fidelity study): about +20 % on |E*|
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
