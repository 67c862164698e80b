"""Parameters of the mesh stage: the model of the mortar at the top level (film, meniscus, contact
layer, film margin) and three groups of numerics: the element sizes (:class:`SizeParams`), the
geometry cleaning (:class:`CleaningParams`) and the mesher's settings and quality gate
(:class:`MesherParams`).

Lengths in mm. Each group checks its own fields; checks that join a group to the film are made by
:class:`MeshParams`. Errors name the field (``mesh.sizes.h_bridge``), the value and what is allowed.
``p.replaced(sizes={"h_bridge": 0.03})`` and ``MeshParams.from_dict`` come from
:class:`pfcmc.params.Grouped`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..errors import ConfigError
from ..microstructure.coating import DEFAULT_CONTACT_GAP_MM, check_contact_gap
from ..params import Grouped


def _pos(name, v, allow_none=False):
    if v is None and allow_none:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError(name, v, "a number > 0 (mm)") from None
    if not (np.isfinite(f) and f > 0):
        raise ConfigError(name, v, "a finite number > 0 (mm)" + (" or None" if allow_none else ""))
    return f


def _optional_in(name, v, hi, allowed):
    """``v`` as a float in (0, hi], or None; a ConfigError naming ``name`` otherwise."""
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        f = float("nan")
    if not (0 < f <= hi):
        raise ConfigError(name, v, allowed)
    return f


@dataclass(frozen=True)
class SizeParams:
    """Element sizes and how they grade (mm; slopes dh/dx in 1).

    Attributes
    ----------
    h_bridge : float
        Element size in mortar bridges (within 2 t of stones closer than 2 t), mm.
    h_mortar : float
        Element size on the other stone boundaries and in free films, mm.
    h_stone : float
        Largest element size inside stones, mm (paper's aggregate seed: 15 mm).
    h_free : float or None
        Element size on the stone boundaries and film outlines away from any
        bridge (they carry no traction: a free film, or a bare stone face
        with film_margin), mm; None -> h_mortar. The loaded and fixed window
        edges keep h_mortar. Must lie in [h_mortar, h_stone].
    h_min : float or None
        Smallest element size, mm; None -> h_bridge / 4.
    bridge_layers : int
        Elements wanted across a bridge thinner than ``bridge_layers * h_bridge``.
    grading : float
        Growth rate of the element size away from boundaries (dh/dx, 1).
    bridge_grading : float or None
        Growth rate of the element size away from the bridge segments (into
        the stones and along the stone boundaries), dh/dx; None -> grading.
        A bridge loads its stones over a contact about a bridge wide, so the
        stone's stress concentrates there and decays over a few bridge
        widths; slow growth near the bridges and fast ``grading`` elsewhere
        puts the elements where the field varies (results/bench_fidelity.md).
    neck : float or None
        Refinement at the bridge necks (the free-surface vertices within 2 t
        of a bridge: re-entrant corners where the stress is singular):
        element size ``neck * h_bridge`` there, growing with slope
        ``grading``; None: off. In (0, 1].
    bridge_gap : str
        How a stone-boundary segment's bridge gap is measured: "segment" (the
        smallest distance of the whole segment to the other stone: a segment
        reaching into a bridge at one end is refined) or "midpoint" (the
        earlier rule: bridge ends up to half a segment long were left coarse;
        results/bench_fidelity.md measures both).
    short_angle : float or None
        Refinement at short boundary segments, degrees: a segment of length s
        much shorter than the size around it (a few-micron piece where the
        window cut or the cleaning snap leaves one) carries a needle element of
        smallest angle about s / h, h the local size. With ``short_angle`` the
        size near such a segment is at most ``max(h_min, s / tan(short_angle))``
        (rounded down the bridge ladder, growing with slope
        ``bridge_grading``), which keeps that angle near ``short_angle`` where
        h_min allows it. None: off (the sizes alone decide).
    graded_split : bool
        Boundary pieces graded along a geometry segment: after the cut into
        pieces no longer than h_mortar, consecutive non-bridge pieces of one
        segment are merged while no longer than the size they want
        (:func:`merge_pieces`). Off by default: it lies on the same error-DOF
        curve as the other sizings (results/bench_fidelity.md).
    """

    h_bridge: float = 0.06
    h_mortar: float = 0.5
    h_stone: float = 5.0
    h_free: float | None = None
    h_min: float | None = None
    bridge_layers: int = 1
    grading: float = 0.5
    bridge_grading: float | None = None
    neck: float | None = None
    short_angle: float | None = None
    bridge_gap: str = "segment"
    graded_split: bool = False

    def __post_init__(self):
        for name in ("h_bridge", "h_mortar", "h_stone"):
            object.__setattr__(self, name, _pos(f"mesh.sizes.{name}", getattr(self, name)))
        object.__setattr__(self, "h_min", _pos("mesh.sizes.h_min", self.h_min, allow_none=True))
        object.__setattr__(self, "h_free", _pos("mesh.sizes.h_free", self.h_free, allow_none=True))
        if self.h_free is not None and not (self.h_mortar <= self.h_free <= self.h_stone):
            raise ConfigError("mesh.sizes.h_free", self.h_free, f"None or h_mortar <= h_free <= h_stone "
                              f"({self.h_mortar}..{self.h_stone} mm)")
        if not (self.h_bridge <= self.h_mortar <= self.h_stone):
            raise ConfigError("mesh.sizes.h_bridge/h_mortar/h_stone", (self.h_bridge, self.h_mortar, self.h_stone),
                              "h_bridge <= h_mortar <= h_stone")
        if not (isinstance(self.bridge_layers, (int, np.integer)) and 1 <= self.bridge_layers <= 20):
            raise ConfigError("mesh.sizes.bridge_layers", self.bridge_layers, "an integer 1..20")
        g = float(self.grading)
        if not (0 < g <= 2):
            raise ConfigError("mesh.sizes.grading", self.grading, "0 < grading <= 2")
        object.__setattr__(self, "grading", g)
        object.__setattr__(self, "bridge_grading", _optional_in("mesh.sizes.bridge_grading", self.bridge_grading, 2,
                                                                "None or 0 < bridge_grading <= 2"))
        if not isinstance(self.graded_split, (bool, np.bool_)):
            raise ConfigError("mesh.sizes.graded_split", self.graded_split, "true or false")
        if self.bridge_gap not in ("segment", "midpoint"):
            raise ConfigError("mesh.sizes.bridge_gap", self.bridge_gap, "'segment' or 'midpoint'")
        object.__setattr__(self, "short_angle", _optional_in("mesh.sizes.short_angle", self.short_angle, 30,
                                                             "None or 0 < short_angle <= 30 (degrees)"))
        object.__setattr__(self, "neck", _optional_in("mesh.sizes.neck", self.neck, 1, "None or 0 < neck <= 1"))
        if self.h_min_eff > self.h_bridge:
            raise ConfigError("mesh.sizes.h_min", self.h_min, f"<= h_bridge = {self.h_bridge}")

    @property
    def h_free_eff(self) -> float:
        return self.h_mortar if self.h_free is None else self.h_free

    @property
    def bridge_grading_eff(self) -> float:
        return self.grading if self.bridge_grading is None else self.bridge_grading

    @property
    def h_min_eff(self) -> float:
        return 0.25 * self.h_bridge if self.h_min is None else self.h_min


@dataclass(frozen=True)
class CleaningParams:
    """The geometry cleaning before meshing (mm, mm^2).

    Attributes
    ----------
    snap : float
        Coordinate grid of the geometry cleaning, mm (vertices closer merge).
    edge_snap : float or None
        Stone and mortar vertices closer than this to a window edge are moved
        onto it (:func:`pfcmc.meshing.graph.snap_to_window`), mm; None -> t / 2
        (the default meniscus radius: the scale below which the cleaning
        already fills mortar features), 0 disables. A face grazing the
        window edge (a stone resting on the box wall, a film of a stone
        resting t from it) otherwise leaves a wedge as sharp as its tilt
        (0.04 degree in a contact_radius sample, below the min_angle gate).
    min_face_area : float
        Geometry faces smaller than this are dropped as debris, mm^2.
    """

    snap: float = 4e-3
    edge_snap: float | None = None
    min_face_area: float = 1e-6

    def __post_init__(self):
        object.__setattr__(self, "snap", _pos("mesh.cleaning.snap", self.snap))
        if self.edge_snap is not None:
            e = float(self.edge_snap)
            if not (np.isfinite(e) and e >= 0):
                raise ConfigError("mesh.cleaning.edge_snap", self.edge_snap, ">= 0 mm or None")
            object.__setattr__(self, "edge_snap", e)
        if not (float(self.min_face_area) >= 0):
            raise ConfigError("mesh.cleaning.min_face_area", self.min_face_area, ">= 0 mm^2")


@dataclass(frozen=True)
class MesherParams:
    """gmsh's settings and the quality gate of the mesh it returns.

    Attributes
    ----------
    algorithm : int
        gmsh 2D algorithm (5 Delaunay, 6 Frontal-Delaunay, 1 MeshAdapt).
    smoothing : int
        gmsh ``Mesh.Smoothing``: Laplacian smoothing passes after the 2D
        mesh (gmsh's default 1), 0..10. The presets use 0 with the Delaunay
        algorithm 5: 0.73-0.86x the 2D CPU, the same smallest angle, |E*|
        within 0.1 % (results/bench_mesh.md, results/bench_fidelity.md).
    mortar : str
        Who triangulates the mortar faces: ``"gmsh"`` (with the stones, under the size field) or
        ``"cdt"``: the constrained Delaunay triangulation of each mortar face's 1D nodes, no node
        added inside (GEOS, :func:`pfcmc.meshing.mesher.mortar_cdt`), the stones still by gmsh. The
        mortar of a pile is films and bridges one element thick, where gmsh adds few nodes
        (1,200 among 57,700 triangles of a full window's mortar face) and spends most of its 2D time:
        the face is bounded by every stone's outline. A face whose triangulation fails its checks
        (every node used, the face's area) is meshed by gmsh. Needs the imported 1D mesh: with
        ``mesh.sizes.neck`` or a gmsh whose import is not verified, gmsh meshes the mortar.
    min_angle : float
        Quality bound: smallest element angle accepted, degree. A mesh below
        it raises MeshError (0 disables the check). Assumption: the
        microstructure itself has acute corners (sharp stone tips, films meeting
        a stone or the window at a grazing angle) that force small angles in a
        handful of elements whatever the sizes, so the default only catches
        degenerate meshes; ``info["frac_angle_below_20deg"]`` reports quality.
    """

    algorithm: int = 6
    smoothing: int = 1
    mortar: str = "gmsh"
    min_angle: float = 0.1

    def __post_init__(self):
        if self.algorithm not in (1, 5, 6):
            raise ConfigError("mesh.mesher.algorithm", self.algorithm, "one of {1, 5, 6}")
        if not (isinstance(self.smoothing, (int, np.integer)) and not isinstance(self.smoothing, bool)
                and 0 <= self.smoothing <= 10):
            raise ConfigError("mesh.mesher.smoothing", self.smoothing, "an integer 0..10")
        if self.mortar not in ("gmsh", "cdt"):
            raise ConfigError("mesh.mesher.mortar", self.mortar, "'gmsh' or 'cdt'")
        if not (0 <= float(self.min_angle) < 60):
            raise ConfigError("mesh.mesher.min_angle", self.min_angle, "0 <= min_angle < 60 degree")


@dataclass(frozen=True)
class MeshParams(Grouped):
    """Parameters of the mesh stage (lengths in mm).

    Attributes
    ----------
    film : float
        Mortar film thickness t, mm (paper: 0.060).
    closing : float or None
        Radius of the morphological closing of the film union inside the
        bridge zones (the meniscus where two films meet), mm; None -> t / 2.
        A physical parameter: |E*| depends strongly on it (presets docstring).
    contact_gap : float
        Thickness g of the mortar layer left between two stones that touch or
        come closer than g, mm (:func:`pfcmc.meshing.graph.contact_layers`; default
        :data:`pfcmc.microstructure.coating.DEFAULT_CONTACT_GAP_MM`, with its argument); 0
        leaves touching stones touching (a zero-thickness mortar wedge no mesh
        can fill). In [4 snap, 2 film) when set. Stones deposited with the
        film as contact radius rest about 2 t apart and are not touched.
    film_margin : float or None
        Keep mortar only within this distance of the bridge zones (points
        within 2 t + snap of both stones of a pair closer than that) and of
        the loaded edges (None keeps the whole coating), mm. Every bridge zone
        is kept whole, so no load path is cut. A modelling approximation, not
        in a preset: at 1 mm it moves |E*| by at most 0.13 % for 8-10 % fewer
        elements (results/bench_film_margin.md).
    sizes : :class:`SizeParams`
        Element sizes and grading.
    cleaning : :class:`CleaningParams`
        Snap grid, window-edge snap, debris area.
    mesher : :class:`MesherParams`
        gmsh algorithm, smoothing and the smallest-angle gate.
    """

    film: float = 0.060
    closing: float | None = None
    contact_gap: float = DEFAULT_CONTACT_GAP_MM
    film_margin: float | None = None
    sizes: SizeParams = field(default_factory=SizeParams)
    cleaning: CleaningParams = field(default_factory=CleaningParams)
    mesher: MesherParams = field(default_factory=MesherParams)

    PREFIX: ClassVar[str] = "mesh"
    GROUPS: ClassVar[dict] = {"sizes": SizeParams, "cleaning": CleaningParams, "mesher": MesherParams}

    def __post_init__(self):
        object.__setattr__(self, "film", _pos("mesh.film", self.film))
        object.__setattr__(self, "film_margin", _pos("mesh.film_margin", self.film_margin, allow_none=True))
        if self.closing is not None:
            c = float(self.closing)
            if not (np.isfinite(c) and c >= 0):
                raise ConfigError("mesh.closing", self.closing, "a radius >= 0 mm or None")
            object.__setattr__(self, "closing", c)
        self._coerce_groups()
        cl = self.cleaning
        if cl.edge_snap is not None and cl.edge_snap > self.film:
            raise ConfigError("mesh.cleaning.edge_snap", cl.edge_snap,
                              f"0 <= edge_snap <= film = {self.film} mm or None")
        if cl.snap > self.film / 5:
            raise ConfigError("mesh.cleaning.snap", cl.snap, f"<= film / 5 = {self.film / 5} mm")
        cg = check_contact_gap(self.contact_gap, "mesh.contact_gap")
        if cg > 0 and not (4 * cl.snap <= cg < 2 * self.film):
            raise ConfigError("mesh.contact_gap", self.contact_gap,
                              f"0 (off) or 4 snap = {4 * cl.snap:g} <= gap < 2 film = {2 * self.film:g} mm")
        object.__setattr__(self, "contact_gap", cg)

    @property
    def closing_eff(self) -> float:
        return 0.5 * self.film if self.closing is None else self.closing

    @property
    def edge_snap_eff(self) -> float:
        return 0.5 * self.film if self.cleaning.edge_snap is None else self.cleaning.edge_snap
