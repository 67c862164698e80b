"""Mortar coating: a film of uniform thickness t around every stone (constructive family).

Geometry only; units mm. The film of a stone is its outward offset by t
(round joins: the Minkowski sum with a disk of radius t), so two stones whose
gap is below 2t share a mortar bridge where their films overlap.

:func:`film_thickness_from_binder` gives t from binder content and gradation
(Hveem / Asphalt Institute surface-area method; formula, source and the
paper's OBC 6.5 % worked example in its docstring).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from ..errors import ConfigError, GeometryError

#: the paper: 60 um film computed from gradation and OBC
DEFAULT_FILM_MM = 0.060
#: segments per quarter circle of the film's round corners
QUAD_SEGS = 4


def check_film(t: float, field: str = "coating.thickness") -> float:
    t = float(t)
    if not (t > 0 and t < 10):
        raise ConfigError(field, t, "a film thickness in mm, 0 < t < 10")
    return t


def offset(geoms, r: float, quad_segs: int = QUAD_SEGS, **kwargs):
    """``shapely.buffer(geoms, r, ...)`` with a valid result (mm).

    GEOS's offset curve can return an invalid polygon ("nested shells") for
    outlines with short, nearly collinear edges, such as snap-rounded arcs of a
    contact layer (seen on one stone of a full window); every later overlay on
    it then fails. Such results are repaired (``make_valid``, polygonal part
    kept); valid ones are returned as GEOS gave them.
    """
    out = shapely.buffer(geoms, r, quad_segs=quad_segs, **kwargs)
    arr = np.atleast_1d(np.asarray(out, dtype=object))
    bad = ~shapely.is_valid(arr)
    if not np.any(bad):
        return out
    fixed = []
    for g in shapely.make_valid(arr[bad]):
        parts = shapely.get_parts(g)
        while np.any(np.isin(shapely.get_type_id(parts), (4, 5, 6, 7))):
            parts = shapely.get_parts(parts)
        parts = parts[np.isin(shapely.get_type_id(parts), (3,))]
        fixed.append(shapely.union_all(parts) if len(parts) else shapely.Polygon())
    arr = arr.copy()
    arr[bad] = fixed
    return arr[0] if np.ndim(out) == 0 else arr


def films(stones: Sequence[shapely.Polygon], t: float) -> list:
    """Each stone's coated outline (stone buffered by t)."""
    t = check_film(t)
    return list(offset(list(stones), t, quad_segs=QUAD_SEGS, join_style="round"))


def coated_union(
    stones: Sequence[shapely.Polygon],
    t: float,
    window: shapely.Polygon | None = None,
    quad_segs: int = QUAD_SEGS,
):
    """Union of all films (stones included), clipped to ``window`` when given.

    Computed as the buffer of the stones' collection (GEOS buffers all offset
    curves at once: the same region as the union of the single films, several
    times faster than ``union_all`` of the films).
    """
    if len(stones) == 0:
        raise GeometryError("no stones to coat")
    t = check_film(t)
    u = offset(shapely.geometrycollections(list(stones)), t, quad_segs=quad_segs, join_style="round")
    return u.intersection(window) if window is not None else u


def mortar(stones: Sequence[shapely.Polygon], t: float, window: shapely.Polygon | None = None):
    """Mortar region = union of films minus the stones (clipped to ``window``)."""
    u = coated_union(stones, t, window)
    return u.difference(shapely.union_all(list(stones)))


# ---------------------------------------------------------------------------
# Contact zones: what lies between two stones that touch
# ---------------------------------------------------------------------------

#: segments per quarter circle of the contact layer's offsets (its dents around stone corners)
CONTACT_QUAD_SEGS = 4

#: Thickness of the mortar layer between two stones that touch, mm: one effective binder film of the
#: reference mixture, 34 um (:func:`film_thickness_from_binder`, FDOT gradation at OBC 6.5 %, binder
#: basis; tests/microstructure/test_contact_layer.py checks the two agree). Assumption: compaction presses coated stones
#: together until the fines of the mortar are squeezed out of the contact, but the binder that wets both
#: surfaces stays; the two films squeezed to half each leave one film between the stones. The paper's
#: deposition leaves the stones touching (zero gap), which no mesh can fill. Measured on six full windows,
#: |E*| changes by -0.7 % from 17 to 68 um (results/contact_gap.md): the layer is stiff next to the
#: stones it joins, so its exact thickness matters little.
DEFAULT_CONTACT_GAP_MM = 0.034


@dataclass(frozen=True)
class ContactLayerReport:
    """What :func:`contact_layer` changed (lengths mm, areas mm^2).

    n_pairs : pairs of stones closer than the layer thickness before trimming
    n_trimmed : stones whose outline was trimmed
    n_removed : stones left with no area (wholly within the layer of a neighbour)
    area_removed : stone area turned into mortar
    max_shift : largest distance by which a trimmed outline moved inwards
        (Hausdorff distance between a stone and its trimmed self); at most the
        offset radius g / cos(pi / 16) = 1.02 g (whose chords keep g where
        the layer wraps a corner) plus the overlap it removed (outlines
        sampled at a tenth of each segment)
    """

    n_pairs: int
    n_trimmed: int
    n_removed: int
    area_removed: float
    max_shift: float

    def as_dict(self) -> dict:
        return {f"contact_{k}": v for k, v in self.__dict__.items()}


def check_contact_gap(g: float, field: str = "coating.contact_gap") -> float:
    try:
        g = float(g)
    except (TypeError, ValueError):
        raise ConfigError(field, g, "a layer thickness in mm, 0 <= g < 1") from None
    if not (np.isfinite(g) and 0 <= g < 1):
        raise ConfigError(field, g, "a layer thickness in mm, 0 <= g < 1")
    return g


def contact_layer(stones: Sequence[shapely.Polygon], g: float, quad_segs: int = CONTACT_QUAD_SEGS):
    """Stones trimmed so that no two of them are closer than ``g`` (mm): the contact-zone model.

    What lies between two stones that touch (or overlap by the rigid-body
    engine's slop) after a bare-stone deposition is a **mortar layer of
    thickness g** (:data:`DEFAULT_CONTACT_GAP_MM` and its argument). For each
    pair (i, j), i < j, closer than g, stone j loses the part of itself that
    lies within g of stone i: ``j' = j - buffer(union of its lower-index
    neighbours, g)``. Then for every pair ``dist(i', j') >= dist(i, j') >= g``
    (i' is a subset of i), so the gap is at least g everywhere; j's outline
    follows i's at exactly g over the contact (a layer of uniform thickness)
    and meets its own outline again where the two stones are g apart, at the
    angle the stones' faces make there (never a zero-thickness wedge).
    Stones already g or more apart are not touched. The lower-index stone
    keeps its shape, as in the overlap removal of the mesh stage.

    ``stones``: interior-disjoint polygons (mm). Returns ``(trimmed, report)``:
    an object array of (Multi)Polygons in the same order (empty where a stone
    vanished) and a :class:`ContactLayerReport`. ``g = 0`` returns the stones
    unchanged.
    """
    g = check_contact_gap(g)
    st = np.asarray(list(stones), dtype=object)
    if g == 0 or len(st) < 2:
        return st.copy(), ContactLayerReport(0, 0, 0, 0.0, 0.0)
    tree = shapely.STRtree(st)
    a, b = tree.query(st, predicate="dwithin", distance=g)
    sel = a < b  # b is trimmed by the lower-index a
    a, b = a[sel], b[sel]
    out = st.copy()
    if len(a) == 0:
        return out, ContactLayerReport(0, 0, 0, 0.0, 0.0)
    order = np.lexsort((a, b))
    a, b = a[order], b[order]
    ub, inv = np.unique(b, return_inverse=True)
    # the buffer of a collection is the union of its members' buffers (one GEOS offset per trimmed stone);
    # its radius is inflated by 1 / cos(pi / (4 q)) so that the chords of the round corners stay g away
    r = g / np.cos(np.pi / (4 * quad_segs))
    cut = offset(shapely.geometrycollections(list(st[a]), indices=inv), r, quad_segs=quad_segs)
    out[ub] = shapely.difference(st[ub], cut)
    area0, area1 = shapely.area(st[ub]), shapely.area(out[ub])
    changed = area1 < area0
    kept = changed & (area1 > 0)
    # outline to outline (a polygon's own Hausdorff would see the dent only through vertices inside it)
    shift = shapely.hausdorff_distance(shapely.boundary(st[ub][kept]), shapely.boundary(out[ub][kept]), densify=0.1)
    return out, ContactLayerReport(
        n_pairs=int(len(a)),
        n_trimmed=int(np.sum(changed)),
        n_removed=int(np.sum(area1 <= 0)),
        area_removed=float(np.sum(area0 - area1)),
        max_shift=float(np.max(shift, initial=0.0)),
    )


# ---------------------------------------------------------------------------
# Film thickness from binder content and gradation (surface-area method)
# ---------------------------------------------------------------------------

#: Hveem surface-area factors, m^2/kg, applied to the fraction passing each sieve
#: (Asphalt Institute, MS-2 "Mix Design Methods", surface area factors table;
#: 2, 4, 8, 14, 30, 60, 160 ft^2/lb). Sieve sizes in mm.
SURFACE_AREA_FACTORS_M2_PER_KG = (
    (4.75, 0.41),
    (2.36, 0.82),
    (1.18, 1.64),
    (0.60, 2.87),
    (0.30, 6.14),
    (0.15, 12.29),
    (0.075, 32.77),
)
#: factor applied to all material passing the maximum sieve (100 %), m^2/kg
MAX_SIZE_FACTOR_M2_PER_KG = 0.41
#: density of water, kg/m^3 (specific gravity -> density)
WATER_KG_M3 = 1000.0


def _passing_at(gradation, size: float) -> float:
    """% passing ``size`` (mm): the table value, or semi-log interpolation
    (passing linear in log sieve size, the usual gradation-chart reading)
    between the neighbouring sieves; 100 above the largest, the finest value
    below the smallest."""
    s = np.asarray(gradation.sieves, float)[::-1]  # ascending
    p = np.asarray(gradation.passing, float)[::-1]
    if size >= s[-1]:
        return 100.0 if size > s[-1] else float(p[-1])
    return float(np.interp(np.log(size), np.log(s), p, left=p[0]))


def surface_area(gradation=None, cutoff: float | None = None) -> float:
    """Specific surface area of an aggregate gradation, m^2 per kg of aggregate.

    Hveem surface-area method (Asphalt Institute MS-2):
    ``SA = F_max + sum_k F_k P_k / 100`` with P_k the % passing sieve k and F_k
    the factors of :data:`SURFACE_AREA_FACTORS_M2_PER_KG` (F_max for all
    material passing the maximum sieve).

    With ``cutoff`` (mm): the surface of the coarse part only (retained on
    ``cutoff``), per kg of the *whole* aggregate: the same sum over the coarse
    mass passing each sieve, ``F_max (1 - P_c / 100) + sum_k F_k max(P_k - P_c, 0) / 100``.
    """
    g = _default_gradation(gradation)
    pc = 0.0 if cutoff is None else _passing_at(g, float(cutoff))
    sa = MAX_SIZE_FACTOR_M2_PER_KG * (1.0 - pc / 100.0)
    for size, f in SURFACE_AREA_FACTORS_M2_PER_KG:
        sa += f * max(_passing_at(g, size) - pc, 0.0) / 100.0
    return float(sa)


def _default_gradation(gradation):
    if gradation is None:
        from ..aggregates.gradation import Gradation

        return Gradation.fdot()
    if not (hasattr(gradation, "sieves") and hasattr(gradation, "passing")):
        raise ConfigError("gradation", type(gradation).__name__, "a Gradation (sieves mm, % passing)")
    return gradation


@dataclass(frozen=True)
class BinderFilmParams:
    """Inputs of :func:`film_thickness_from_binder`.

    binder_content : % of binder by mass of total mix (paper: OBC 6.5)
    binder_sg : binder specific gravity [1] (Assumption: 1.03, typical of a
        60-70 penetration-grade bitumen; the paper gives none)
    absorbed_binder : binder absorbed into the aggregate pores, % by mass of
        aggregate (P_ba; default 0: the paper gives none)
    basis : "binder" | "mortar"
        "binder": the Asphalt Institute film of effective binder over the
        surface of all the aggregate. "mortar": the paper's mortar film
        (mortar = binder + aggregate passing ``cutoff``) over the surface of
        the coarse aggregate retained on ``cutoff``.
    cutoff : mm, coarse/fine cut for basis "mortar" (paper: 1.18)
    aggregate_sg : bulk specific gravity of the fine aggregate in the mortar
        [1], basis "mortar" only (Assumption: 2.65, quartz sandstone)
    """

    binder_content: float = 6.5
    binder_sg: float = 1.03
    absorbed_binder: float = 0.0
    basis: str = "binder"
    cutoff: float = 1.18
    aggregate_sg: float = 2.65

    def __post_init__(self):
        if not (0 < self.binder_content < 100):
            raise ConfigError("binder_content", self.binder_content, "% by mass of mix, 0 < Pb < 100")
        if not (0.5 < self.binder_sg < 2.0):
            raise ConfigError("binder_sg", self.binder_sg, "a specific gravity in (0.5, 2)")
        if not (0 <= self.absorbed_binder < 100):
            raise ConfigError("absorbed_binder", self.absorbed_binder, "% by mass of aggregate, 0 <= Pba < 100")
        if self.basis not in ("binder", "mortar"):
            raise ConfigError("basis", self.basis, "one of {'binder', 'mortar'}")
        if not (self.cutoff > 0):
            raise ConfigError("cutoff", self.cutoff, "a sieve size > 0 mm")
        if not (1.0 < self.aggregate_sg < 5.0):
            raise ConfigError("aggregate_sg", self.aggregate_sg, "a specific gravity in (1, 5)")


def film_thickness_from_binder(gradation=None, params: BinderFilmParams = BinderFilmParams()) -> float:
    """Mortar/binder film thickness from binder content and gradation, mm.

    Surface-area method (Asphalt Institute MS-2; film-thickness formula as in
    Kandhal & Chakraborty 1996, "Effect of asphalt film thickness on short-
    and long-term aging of asphalt paving mixtures", TRR 1535)::

        T = V_be / (SA x W_s)

    per kg of mix: aggregate mass W_s = 1 - Pb/100 [kg]; effective binder
    mass P_be = Pb/100 - (Pba/100) W_s [kg], volume V_be = P_be / (G_b 1000)
    [m^3]; SA the specific surface (:func:`surface_area`, m^2/kg). T in m is
    returned in mm.

    Basis "mortar": the film the paper's FEM sees is mortar (binder + fines
    passing ``cutoff``) around the coarse stones only:
    ``T = (V_be + W_s P_c/100 / (G_agg 1000)) / (SA_coarse W_s)``.

    Worked example (the paper: FDOT gradation, OBC 6.5 %, G_b 1.03, P_ba 0):
    SA = 1.973 m^2/kg, W_s = 0.935 kg, V_be = 6.311e-5 m^3, so
    T = 6.311e-5 / (1.973 x 0.935) = 3.42e-5 m = **34 um** (basis "binder");
    the mortar basis gives SA_coarse = 0.478 m^2/kg and **186 um**. The paper
    states 60 um "computed from gradation and OBC" without its formula; neither
    reading reproduces it, and no constant here is tuned to do so. The
    default film of the pipeline stays the paper's 60 um
    (:data:`DEFAULT_FILM_MM`).
    """
    g = _default_gradation(gradation)
    p = params
    ws = 1.0 - p.binder_content / 100.0
    pbe = p.binder_content / 100.0 - p.absorbed_binder / 100.0 * ws
    if pbe <= 0:
        raise ConfigError("absorbed_binder", p.absorbed_binder, "less than the binder content (no effective binder left)")
    vbe = pbe / (p.binder_sg * WATER_KG_M3)
    if p.basis == "binder":
        t_m = vbe / (surface_area(g) * ws)
    else:
        pc = _passing_at(g, p.cutoff)
        v_fines = ws * pc / 100.0 / (p.aggregate_sg * WATER_KG_M3)
        sa_c = surface_area(g, cutoff=p.cutoff)
        if sa_c <= 0:
            raise ConfigError("cutoff", p.cutoff, "a sieve that retains some coarse aggregate")
        t_m = (vbe + v_fines) / (sa_c * ws)
    return float(t_m * 1e3)
