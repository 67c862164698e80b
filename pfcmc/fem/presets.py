"""Fidelity presets of the mesh + solve stages: ``PRESETS[name] -> (MeshParams, FemParams)``.

=========  ==========================================================
preset     meaning
=========  ==========================================================
draft      P3, level L0 sizes, growth 2, 1 mm free stone faces: trends,
           smoke tests
standard   the default of studies: P3, level L0 sizes with 0.35 mm pieces
           near stones, growth 2 in the stones and 1 near bridges; within
           2 % of ``reference``
reference  finest affordable: P3 on level L2 sizes (growth 0.5)
=========  ==========================================================

What each costs and how far it is from the converged |E*|: docs/performance.md
(results/bench_fidelity_bare.md for bare-stone piles, results/bench_fidelity_spread.md for the
coated-contact route).
"""
from __future__ import annotations

from ..errors import ConfigError
from .modulus import FemParams
from ..meshing.mesher import MeshParams

#: gmsh 2D algorithm of every preset: Delaunay (5) without Laplacian smoothing
#: passes: 0.73-0.86x the 2D CPU of Frontal-Delaunay (6) with one pass, 5 %
#: more elements, the same smallest angle and |E*| within 0.1 %
#: (results/bench_mesh.md, results/bench_fidelity.md)
_GMSH = dict(algorithm=5, smoothing=0)  # MeshParams.mesher

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # P3 on level L0 sizes, size growth 2 away from every boundary, 1 mm free stone faces.
    # draft and standard: no element below h_bridge (h_min = h_bridge): a mortar layer thinner than
    # h_bridge (the contact layer between touching stones) is spanned by one P3 element instead of being
    # refined to its thickness (results/bench_fidelity_bare.md: the refinement buys nothing there)
    "draft": (
        MeshParams(sizes=dict(h_bridge=0.08, h_mortar=0.5, h_stone=8.0, grading=2.0, h_free=1.0, h_min=0.08),
                   mesher=_GMSH),
        FemParams(order=3),
    ),
    # P3, level L0 sizes but 0.35 mm boundary pieces near stones (free stone
    # faces 0.5 mm), growth 2 inside the stones and 1 near bridges: the worst
    # of nine piles within 2 % of the reference (results/bench_fidelity_spread.md)
    "standard": (
        MeshParams(sizes=dict(h_bridge=0.08, h_mortar=0.35, h_free=0.5, h_stone=8.0, grading=2.0, bridge_grading=1.0,
                              h_min=0.08), mesher=_GMSH),
        FemParams(order=3),
    ),
    # P3 on level L2 sizes: within 0.04 % of the Richardson limit of the P3 levels
    "reference": (
        MeshParams(sizes=dict(h_bridge=0.02, h_mortar=0.125, h_stone=2.0), mesher=_GMSH),
        FemParams(order=3),
    ),
}


def preset(name: str) -> tuple[MeshParams, FemParams]:
    """``(MeshParams, FemParams)`` of a named preset (ConfigError if unknown)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError("preset", name, f"one of {sorted(PRESETS)}") from None
