"""Fidelity presets of the mesh + solve stages: ``PRESETS[name] -> (MeshParams, FemParams)``.

=========  ==========================================================  =========
preset     meaning                                                      use
=========  ==========================================================  =========
draft      coarse P1: trend studies, smoke tests                        seconds
standard   the default of studies (issue 5 goal: within 2 % of          <= 5 s
           ``reference`` |E*|, <= 5 s per sample for three
           frequencies on one core, <= 1.5 GB)
reference  finest affordable P2 (the fidelity study's reference)        minutes
=========  ==========================================================  =========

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
    "draft": (
        MeshParams(h_bridge=0.06, h_mortar=0.4, h_stone=6.0),
        FemParams(order=1),
    ),
    "standard": (
        MeshParams(h_bridge=0.06, h_mortar=0.4, h_stone=6.0),
        FemParams(order=2),
    ),
    "reference": (
        MeshParams(h_bridge=0.03, h_mortar=0.2, h_stone=3.0),
        FemParams(order=2),
    ),
}


def preset(name: str) -> tuple[MeshParams, FemParams]:
    """``(MeshParams, FemParams)`` of a named preset (ConfigError if unknown)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError("preset", name, f"one of {sorted(PRESETS)}") from None
