"""Fidelity presets of the mesh + solve stages: ``PRESETS[name] -> (MeshParams, FemParams)``.

=========  ==========================================================
preset     meaning
=========  ==========================================================
draft      P3, the standard's layout at coarser sizes (0.32 mm bridges,
           1 mm pieces, 2 mm free faces): trends and smoke tests
standard   the default of studies: P3 with one element across every
           bridge (0.24 mm, no element below it), 0.7 mm pieces near
           stones, 1.5 mm free faces, growth 2, refined at pieces too
           short for that size, the mortar triangulated on its 1D nodes
           (draft too); within 0.5 % of ``reference`` on bare-stone
           piles, 1.5 % on the coated-contact route
fine       the earlier standard: P3, level L0 sizes with 0.35 mm pieces
           near stones, growth 2 in the stones and 1 near bridges;
           within 0.2 % of ``reference`` on bare-stone piles, 0.7 %
           on the coated-contact route
reference  finest affordable: P3 on level L2 sizes (growth 0.5)
=========  ==========================================================

What each costs and how far it is from the converged |E*|: docs/performance.md
(results/bench_fidelity_bare_lean.md and results/bench_fidelity_bare.md for bare-stone piles,
results/bench_fidelity_coated_lean.md and results/bench_fidelity_spread.md for the coated-contact route).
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
#: draft and standard: the mortar faces as the constrained Delaunay triangulation of their 1D nodes
#: (mesh.mesher.mortar "cdt"), the stones by gmsh: on a full window the mesh's CPU falls from 7.1 to
#: 4.7 s, and on the nine bare-stone fidelity piles the standard's worst error from the reference moves
#: from 0.43 to 0.47 % (coated-contact piles 1.32 to 1.43 %) (results/bench_mesh_mortar.md,
#: results/bench_fidelity_mortar_bare.md, results/bench_fidelity_mortar_coated.md)
_GMSH_CDT = dict(_GMSH, mortar="cdt")

PRESETS: dict[str, tuple[MeshParams, FemParams]] = {
    # draft and standard: no element below h_bridge (h_min = h_bridge): a mortar layer thinner than
    # h_bridge (the contact layer between touching stones, every bridge of a bare-stone pile) is spanned
    # by one P3 element instead of being refined to its thickness (results/bench_fidelity_bare.md: the
    # refinement buys nothing there).
    # draft: the standard's layout at 0.32 mm bridges, 1 mm pieces near stones and 2 mm free faces: on
    # the nine bare-stone piles the worst is +0.81 % at 0.86x the dofs of standard
    # (results/bench_fidelity_bare_lean.md)
    "draft": (
        MeshParams(sizes=dict(h_bridge=0.32, h_mortar=1.0, h_free=2.0, h_stone=8.0, grading=2.0, h_min=0.32,
                                short_angle=0.5),
                   mesher=_GMSH_CDT),
        FemParams(order=3),
    ),
    # P3 with bridges one element across: every bridge of a bare-stone pile is at most 2 t = 0.12 mm
    # thick and the contact layer 0.034 mm, so at h_bridge = h_min = 0.24 mm each is spanned by one P3
    # element (aspect up to 7, a cubic field across the layer); 0.7 mm pieces near stones, 1.5 mm
    # free faces, growth 2. On the nine bare-stone piles the worst is +0.43 % against the reference at
    # 0.37x the dofs of `fine` (results/bench_fidelity_bare_lean.md); the finer bridges of `fine` buy
    # 0.3 % of |E*|, a twentieth or less of the between-window scatter of 100-150 mm windows.
    # short_angle 0.5: at these sizes a piece a few microns long (where the window cut, the cleaning
    # snap or the contact layer's rounded corners leave one) carries a needle or flat element; without
    # the rule the smallest angle fell to 0.09-0.14 deg on the fidelity piles and 0.08 deg on a full
    # window, under the 0.1 deg gate; with it 0.32 and 0.37-0.39 deg, for 8 % more elements
    # (results/bench_fidelity_bare_lean.md, results/bench_mesh_presets.md)
    "standard": (
        MeshParams(sizes=dict(h_bridge=0.24, h_mortar=0.7, h_free=1.5, h_stone=8.0, grading=2.0, h_min=0.24,
                                short_angle=0.5),
                   mesher=_GMSH_CDT),
        FemParams(order=3),
    ),
    # P3, level L0 sizes but 0.35 mm boundary pieces near stones (free stone
    # faces 0.5 mm), growth 2 inside the stones and 1 near bridges: the worst
    # of nine coated-contact piles within 2 % of the reference (results/bench_fidelity_spread.md),
    # of nine bare-stone piles within 0.11 % (results/bench_fidelity_bare.md)
    "fine": (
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


#: worst |E*| error (%, against each pile's own reference) of the presets whose sizes are chosen on
#: bare-stone piles, measured on nine coated-contact piles (results/bench_fidelity_mortar_coated.md)
COATED_ROUTE_ERROR_PCT = {"draft": 1.74, "standard": 1.43}


def route_warning(name: str, film: float) -> str | None:
    """The caveat of preset ``name`` on a pile dropped with a film of ``film`` mm, or None.

    ``draft`` and ``standard`` span every bridge with one element, chosen on bare stones (``film`` 0,
    the model of record: worst 0.81 and 0.47 %); stones dropped with their film (the coated-contact
    route) load the mortar through film-thick necks that these sizes resolve less well (worst 1.74 and
    1.43 %: inside the 2 % budget, but past the half of it that the presets keep for the spread of other
    piles), and ``fine`` is the preset measured within 1 % there."""
    if not film or name not in COATED_ROUTE_ERROR_PCT:
        return None
    return (f"fem.preset = {name!r} with deposition.film = {film:g} mm: its sizes are chosen on bare-stone "
            f"piles; on the coated-contact route its |E*| error reaches {COATED_ROUTE_ERROR_PCT[name]:g} % "
            "(results/bench_fidelity_mortar_coated.md); preset 'fine' stays within 1 % there "
            "(results/bench_fidelity_coated_lean.md)")
