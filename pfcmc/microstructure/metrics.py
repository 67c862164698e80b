"""Microstructure metrics of a coated 2D window: AV, CN, FA, ACL, theta_N, fabric.

Units: mm, mm^2, %, degree. Definitions (the paper's "Microstructure metrics",
docs/method.md):

* **AV** [%]: area of the window that is neither stone nor mortar, where the
  mortar is the union of every stone's film of thickness t (stones just
  outside the window contribute their film inside it), clipped to the window.
* **contacts**: stones whose films merge, gap <= 2 t + contact_tol
  (:mod:`pfcmc.microstructure.contacts`: bridge length along the tangent, normal from the
  shortest line); contacts with the window's bottom/top edges are kept apart.
* **FA** [%] topological floating aggregates (:mod:`pfcmc.microstructure.network`): fewer
  than two contacts, pruned repeatedly, plus those outside the cluster linking
  the bottom edge to the top edge; % of the aggregates in the window.
  **FA_mech** [%] (:func:`mechanical_floating`): stones carrying almost no
  stress in the FEM solution; nan until computed.
* **CN** [1] = 2 x contacts / aggregates, both among non-floating aggregates.
* **ACL** [mm] = total length of the contacts between non-floating aggregates
  / number of non-floating aggregates (the paper excludes FA from ACL; the
  count in the denominator is the same as CN's).
* **theta_N** [degree, on [0, 180)]: axial mean of the contact normals of the
  non-floating contacts (doubled-angle method: half the direction of the mean
  of the unit vectors at 2 theta); by construction it equals the principal
  direction of the fabric tensor. ``theta_N_arith`` is the plain arithmetic
  mean of the angles on [0, 180) as the paper literally "averages them"
  (not rotation covariant: kept for comparison with the paper only).
* **fabric tensor** F = mean(n n^T) over the same contacts (trace 1);
  ``fabric_direction`` = major eigenvector's angle, ``fabric_anisotropy``
  a = 2 (lambda_1 - lambda_2) (the a of the Rothenburg-Bathurst contact-normal
  density E(theta) = [1 + a cos 2(theta - theta_a)] / (2 pi)); 0 isotropic,
  2 all normals parallel.

Aggregates are the stone pieces inside the window: a stone cut by the window
edge into several parts yields several aggregates (as in a sawn slice); each
keeps the id of its stone (``particle``).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from .. import geometry as geo
from .coating import DEFAULT_FILM_MM, QUAD_SEGS, check_film, coated_union
from .contacts import EDGE_BOTTOM, EDGE_TOP, Contacts, find_contacts
from ..errors import ConfigError, GeometryError
from .network import network_metrics, unique_pairs
from ..units import ANGLE, DIMENSIONLESS, LENGTH, PERCENT

log = logging.getLogger(__name__)

__all__ = [
    "MetricsParams",
    "Metrics",
    "measure",
    "measure_polygons",
    "network_metrics",
    "mechanical_floating",
    "contact_tolerance_sensitivity",
    "axial_mean",
    "fabric_tensor",
]


@dataclass(frozen=True)
class MetricsParams:
    """Parameters of the metrics stage.

    Attributes
    ----------
    film : float, mm
        Mortar film thickness t (paper: 60 um). See
        :func:`pfcmc.microstructure.coating.film_thickness_from_binder` for t from binder
        content and gradation.
    contact_tol : float, mm, >= 0
        Contact tolerance: two stones are in contact when their gap is at most
        2 t + contact_tol. Default 0: contact exactly where the films meet, the
        paper's definition ("where films of neighbours meet, mortar bridges the
        contact"); study its influence with
        :func:`contact_tolerance_sensitivity`.
    count_boundary : bool
        Whether a contact with the bottom/top window edge counts in the
        "fewer than two contacts" rule of FA (see :mod:`pfcmc.microstructure.network`).
    min_area : float, mm^2, >= 0
        Stone pieces inside the window smaller than this are not aggregates
        (they still carry mortar for AV). Default 0: every piece counts.
    quad_segs : int >= 1
        Segments per quarter circle of the films' round joins. Default
        :data:`pfcmc.microstructure.coating.QUAD_SEGS` (4), the film geometry the mesh stage
        uses; the arcs are inscribed, so a film corner lacks
        1 - sin(x)/x (x = pi / (2 quad_segs); 2.6 % at 4) of its pi t^2 area
        and bridge ends fall short by up to t (1 - cos(x / 2)) (1.9 % of t).
    """

    film: float = DEFAULT_FILM_MM
    contact_tol: float = 0.0
    count_boundary: bool = True
    min_area: float = 0.0
    quad_segs: int = QUAD_SEGS

    @classmethod
    def for_packing(cls, packing, **kw) -> "MetricsParams":
        """The parameters that measure ``packing`` with the film it was deposited with: its contact radius
        for the coated-contact route (film > 0), the default film (:data:`DEFAULT_FILM_MM`) for bare
        stones coated afterwards; ``kw`` sets the other fields."""
        film = float(packing.film)
        return cls(film=film if film > 0 else DEFAULT_FILM_MM, **kw)

    def __post_init__(self):
        check_film(self.film, "metrics.film")
        tol = self.contact_tol
        if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol >= 0):
            raise ConfigError("metrics.contact_tol", tol, "a finite tolerance in mm, >= 0")
        if not isinstance(self.count_boundary, (bool, np.bool_)):
            raise ConfigError("metrics.count_boundary", self.count_boundary, "True or False")
        if not (isinstance(self.min_area, (int, float)) and np.isfinite(self.min_area) and self.min_area >= 0):
            raise ConfigError("metrics.min_area", self.min_area, "a finite area in mm^2, >= 0")
        if not (isinstance(self.quad_segs, (int, np.integer)) and not isinstance(self.quad_segs, bool)
                and 1 <= self.quad_segs <= 256):
            raise ConfigError("metrics.quad_segs", self.quad_segs, "an integer in [1, 256]")


#: name -> (units, long_name) of every scalar of :meth:`Metrics.scalars`
SCALARS = {
    "AV": (PERCENT, "air voids: window area neither stone nor mortar"),
    "stone_fraction": (PERCENT, "stone area fraction of the window"),
    "mortar_fraction": (PERCENT, "mortar area fraction of the window"),
    "CN": (DIMENSIONLESS, "coordination number of non-floating aggregates"),
    "CN_all": (DIMENSIONLESS, "2 x all contacts / all aggregates"),
    "FA": (PERCENT, "topological floating aggregates"),
    "FA_mech": (PERCENT, "mechanical floating aggregates (FEM stress)"),
    "ACL": (LENGTH, "average contact length: backbone contact length / non-floating aggregates"),
    "theta_N": (ANGLE, "axial mean orientation of backbone contact normals, [0, 180)"),
    "theta_N_arith": (ANGLE, "arithmetic mean of backbone contact normal angles on [0, 180)"),
    "fabric_anisotropy": (DIMENSIONLESS, "contact-normal fabric anisotropy a = 2 (l1 - l2)"),
    "fabric_direction": (ANGLE, "principal direction of the contact-normal fabric tensor, [0, 180)"),
    "n_aggregates": (DIMENSIONLESS, "aggregates (stone pieces) in the window"),
    "n_contacts": (DIMENSIONLESS, "aggregate-aggregate contacts in the window"),
    "n_backbone_contacts": (DIMENSIONLESS, "contacts between non-floating aggregates"),
    "n_floating": (DIMENSIONLESS, "topological floating aggregates"),
    "n_edge_contacts": (DIMENSIONLESS, "aggregate contacts with the bottom and top window edges"),
    "percolates": (DIMENSIONLESS, "1 if a contact cluster links bottom to top edge"),
}


def axial_mean(angles_deg) -> tuple[float, float]:
    """Axial (doubled-angle) mean of angles on [0, 180) and its resultant length.

    Returns ``(mean [degree, on [0, 180)], R [1, in [0, 1]])``; mean is nan for
    no data or R == 0.
    """
    a = np.radians(np.asarray(angles_deg, float)) * 2.0
    if a.size == 0:
        return float("nan"), float("nan")
    c, s = np.cos(a).mean(), np.sin(a).mean()
    r = float(np.hypot(c, s))
    if r < 1e-12:
        return float("nan"), r
    return float(np.degrees(0.5 * np.arctan2(s, c)) % 180.0), r


def fabric_tensor(angles_deg, weights=None) -> np.ndarray:
    """Fabric tensor F = sum w n n^T / sum w of unit normals at the given angles (2x2, trace 1)."""
    a = np.radians(np.asarray(angles_deg, float))
    if a.size == 0:
        return np.full((2, 2), np.nan)
    w = np.ones_like(a) if weights is None else np.asarray(weights, float)
    n = np.column_stack([np.cos(a), np.sin(a)])
    return np.einsum("k,ki,kj->ij", w, n, n) / w.sum()


def _fabric_summary(F: np.ndarray) -> tuple[float, float]:
    if not np.all(np.isfinite(F)):
        return float("nan"), float("nan")
    lam, vec = np.linalg.eigh(F)
    aniso = 2.0 * float(lam[1] - lam[0])
    if aniso < 1e-12:
        return float("nan"), aniso
    v = vec[:, 1]
    return float(np.degrees(np.arctan2(v[1], v[0])) % 180.0), aniso


@dataclass(frozen=True, eq=False)
class Metrics:
    """Metrics of one window (see module docstring for every definition).

    Per-aggregate arrays have one row per stone piece in the window; contact
    indices refer to those rows.

    Attributes
    ----------
    window : (xmin, ymin, xmax, ymax), mm
    params : MetricsParams
    stones : (n,) shapely Polygons, the stone pieces in the window, mm
    particle : (n,) int, id of each piece's stone (index in Packing.polygons,
        or in the list given to :func:`measure_polygons`)
    area : (n,) mm^2
    contacts : Contacts
    touches_bottom, touches_top : (n,) bool
    degree : (n,) int, stone-stone contacts of each aggregate
    floating : (n,) bool, topological FA; pruned : (n,) bool (fewer-than-two rule)
    backbone_contacts : (m,) bool, contact between two non-floating aggregates
    floating_mech : (n,) bool or None, mechanical FA (after :func:`mechanical_floating`)
    values : dict name -> float of the scalars in :data:`SCALARS`
    """

    window: tuple
    params: MetricsParams
    stones: np.ndarray
    particle: np.ndarray
    area: np.ndarray
    contacts: Contacts
    touches_bottom: np.ndarray
    touches_top: np.ndarray
    degree: np.ndarray
    floating: np.ndarray
    pruned: np.ndarray
    backbone_contacts: np.ndarray
    fabric: np.ndarray
    values: dict = field(default_factory=dict)
    floating_mech: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.stones)

    def __getattr__(self, name):
        # scalar access as attributes: m.CN, m.AV, ...
        values = self.__dict__.get("values")
        if values is not None and name in values:
            return values[name]
        raise AttributeError(name)

    def scalars(self) -> dict[str, tuple[float, str, str]]:
        """name -> (value, units, long_name) for every scalar in :data:`SCALARS`."""
        return {k: (self.values[k], u, ln) for k, (u, ln) in SCALARS.items()}

    def aggregate_table(self):
        """pandas DataFrame, one row per aggregate (units in column names)."""
        import pandas as pd

        cen = shapely.get_coordinates(shapely.centroid(self.stones))
        return pd.DataFrame(
            {
                "particle": self.particle,
                "area_mm2": self.area,
                "x_mm": cen[:, 0],
                "y_mm": cen[:, 1],
                "degree": self.degree,
                "touches_bottom": self.touches_bottom,
                "touches_top": self.touches_top,
                "floating": self.floating,
                "floating_mech": self.floating_mech if self.floating_mech is not None else np.nan,
            }
        )

    def contact_table(self):
        """pandas DataFrame of the aggregate-aggregate contacts (units in column names)."""
        import pandas as pd

        c = self.contacts
        return pd.DataFrame(
            {
                "i": c.i,
                "j": c.j,
                "gap_mm": c.gap,
                "length_mm": c.length,
                "normal_degree": c.normal,
                "x_mm": c.point[:, 0],
                "y_mm": c.point[:, 1],
                "backbone": self.backbone_contacts,
            }
        )


def _check_window(window) -> tuple[float, float, float, float]:
    try:
        w = tuple(float(x) for x in window)
    except (TypeError, ValueError):
        raise GeometryError(f"window must be (xmin, ymin, xmax, ymax) in mm, got {window!r}") from None
    if len(w) != 4 or not all(np.isfinite(w)) or not (w[2] > w[0] and w[3] > w[1]):
        raise GeometryError(f"window must be (xmin, ymin, xmax, ymax) with positive size, got {window!r}")
    return w


def _check_polygons(polygons) -> np.ndarray:
    arr = np.empty(len(polygons), dtype=object)
    arr[:] = list(polygons)
    if len(arr) == 0:
        raise GeometryError("no stones given: cannot measure an empty microstructure")
    is_geom = np.array([isinstance(g, shapely.Geometry) for g in arr])
    if not is_geom.all():
        k = int(np.flatnonzero(~is_geom)[0])
        raise GeometryError(f"polygons[{k}] is not a shapely geometry: {type(arr[k]).__name__}")
    tid = shapely.get_type_id(arr)
    bad = np.flatnonzero((tid != 3) | shapely.is_empty(arr))
    if len(bad):
        k = int(bad[0])
        raise GeometryError(f"polygons[{k}] is not a non-empty Polygon ({arr[k].geom_type})")
    invalid = np.flatnonzero(~shapely.is_valid(arr))
    if len(invalid):
        k = int(invalid[0])
        raise GeometryError(f"polygons[{k}] is invalid: {shapely.is_valid_reason(arr[k])}")
    return arr


def _union_area(stones: np.ndarray, pairs: np.ndarray, gap: np.ndarray) -> float:
    """Area of the union of the stones, mm^2: the sum of their areas, with an
    exact union only over the stones of touching/overlapping contact pairs
    (gap 0: few, deposition penetrations)."""
    touch = pairs[gap <= 0.0]
    if len(touch) == 0:
        return float(shapely.area(stones).sum())
    inter = np.unique(touch.ravel())
    rest = np.ones(len(stones), bool)
    rest[inter] = False
    return float(shapely.area(stones[rest]).sum() + shapely.union_all(stones[inter]).area)


def measure_polygons(polygons, window, params: MetricsParams = MetricsParams(), particle_ids=None) -> Metrics:
    """Metrics of stones given as shapely Polygons (mm) in a window.

    The polygons are clipped to ``window = (xmin, ymin, xmax, ymax)`` (mm);
    pieces inside are the aggregates. Used by :func:`measure` and directly for
    circles of sphere sections (section-2 experiment).

    Raises GeometryError for no polygons, invalid or non-polygon input, a bad
    window or no stone inside the window.
    """
    if not isinstance(params, MetricsParams):
        raise ConfigError("params", type(params).__name__, "a MetricsParams")
    w = _check_window(window)
    polys = _check_polygons(polygons)
    pid = np.arange(len(polys)) if particle_ids is None else np.asarray(particle_ids, np.int64)
    if pid.shape != (len(polys),):
        raise ConfigError("particle_ids", f"shape {pid.shape}", f"shape ({len(polys)},)")
    t = params.film
    win = shapely.box(*w)
    # stones whose film reaches into the window carry mortar there
    near = np.flatnonzero(shapely.dwithin(polys, win, t))
    inside = near[shapely.intersects(polys[near], win)]
    whole = shapely.within(polys[inside], win)
    clipped = polys[inside].copy()
    clipped[~whole] = shapely.intersection(clipped[~whole], win)
    parts, pidx = shapely.get_parts(clipped, return_index=True)
    is_poly = shapely.get_type_id(parts) == 3
    part_area = shapely.area(parts)
    ok = is_poly & (part_area > params.min_area) & (part_area > 0)
    stones, owner = parts[ok], inside[pidx[ok]]
    n = len(stones)
    if n == 0:
        raise GeometryError(f"no stone inside the window {w}: cannot measure an empty window")
    # --- areas: AV, stone and mortar fractions
    win_area = (w[2] - w[0]) * (w[3] - w[1])
    coated_a = float(coated_union(polys[near], t, win, quad_segs=params.quad_segs).area)
    # --- contacts and network
    c = find_contacts(stones, w, t, params.contact_tol, params.quad_segs)
    tb, tt = c.touches(n, EDGE_BOTTOM), c.touches(n, EDGE_TOP)
    # pieces below min_area are not aggregates but are stone (overlaps of such slivers ignored)
    stone_a = _union_area(stones, c.pairs, c.gap) + float(part_area[is_poly & ~ok].sum())
    net = network_metrics(n, c.pairs, tb, tt, count_boundary=params.count_boundary)
    _, row = unique_pairs(c.pairs)  # contact k is row[k] of the network's unique pairs
    bb = net["backbone_pairs"][row] if c.m else np.zeros(0, bool)
    nb = n - net["n_floating"]
    acl = float(c.length[bb].sum() / nb) if nb else float("nan")
    theta, _ = axial_mean(c.normal[bb])
    F = fabric_tensor(c.normal[bb])
    fdir, aniso = _fabric_summary(F)
    values = {
        "AV": 100.0 * (1.0 - coated_a / win_area),
        "stone_fraction": 100.0 * stone_a / win_area,
        "mortar_fraction": 100.0 * (coated_a - stone_a) / win_area,
        "CN": net["CN"],
        "CN_all": net["CN_all"],
        "FA": net["FA"],
        "FA_mech": float("nan"),
        "ACL": acl,
        "theta_N": theta,
        "theta_N_arith": float(c.normal[bb].mean()) if bb.any() else float("nan"),
        "fabric_anisotropy": aniso,
        "fabric_direction": fdir,
        "n_aggregates": n,
        "n_contacts": c.m,
        "n_backbone_contacts": net["n_backbone_contacts"],
        "n_floating": net["n_floating"],
        "n_edge_contacts": len(c.edge_stone),
        "percolates": int(net["percolates"]),
    }
    log.debug("measured %d aggregates, %d contacts, FA %.1f %%", n, c.m, values["FA"])
    return Metrics(
        window=w,
        params=params,
        stones=stones,
        particle=pid[owner],
        area=shapely.area(stones),
        contacts=c,
        touches_bottom=tb,
        touches_top=tt,
        degree=net["degree"],
        floating=net["floating"],
        pruned=net["pruned"],
        backbone_contacts=bb,
        fabric=F,
        values=values,
    )


def measure(packing, params: MetricsParams = MetricsParams()) -> Metrics:
    """Metrics of a :class:`pfcmc.deposition.packing.Packing` window (``particle`` = index in packing.polygons)."""
    if packing.film > 0 and not np.isclose(packing.film, params.film):
        log.warning(
            "packing was deposited with film %.4g mm, metrics use film %.4g mm", packing.film, params.film
        )
    polys = geo.to_shapely(packing.polygons)
    return measure_polygons(list(polys), packing.window, params)


def mechanical_floating(
    metrics: Metrics,
    particle_stress,
    threshold: float = 0.1,
    frequency_index: int = 0,
) -> Metrics:
    """Add the mechanical FA layer: aggregates that carry almost no stress.

    Parameters
    ----------
    metrics : Metrics
    particle_stress : array, dict or :class:`pfcmc.fem.modulus.Modulus`
        Mean (e.g. von Mises) stress of each stone in the FEM solution, MPa:
        an array indexed by particle id, a dict {particle id: stress}, or a
        Modulus solved with ``fields=True`` (its ``particle_von_mises`` at
        ``frequency_index``). Particles missing, beyond the array, or nan
        (absent from the mesh, e.g. dropped by its connectivity filter) carry
        no stress: 0.
    threshold : float in (0, 1)
        An aggregate is mechanically floating when its stress is below
        ``threshold`` x the area-weighted mean stress of all aggregates of the
        window. Assumption: 0.1 is a convention ("an order of magnitude below
        the average stone"), not a calibrated value; the stress field decays
        smoothly away from load paths, so any such cut is a definition to be
        studied, which this parameter allows.

    Returns a new Metrics with ``floating_mech`` and ``values["FA_mech"]`` [%].
    """
    if not (isinstance(threshold, (int, float)) and 0 < threshold < 1):
        raise ConfigError("threshold", threshold, "a fraction of the mean stress in (0, 1)")
    pid = metrics.particle
    if hasattr(particle_stress, "particle_von_mises"):
        pvm = particle_stress.particle_von_mises
        if pvm is None:
            raise ConfigError("particle_stress", "a Modulus without fields", "a Modulus solved with fields=True")
        particle_stress = dict(zip(np.asarray(particle_stress.particle_ids).tolist(),
                                   np.asarray(pvm)[frequency_index].tolist()))
    if isinstance(particle_stress, dict):
        s = np.array([float(particle_stress.get(int(p), 0.0)) for p in pid])
    else:
        arr = np.asarray(particle_stress, float).ravel()
        s = np.zeros(len(pid))
        inside = pid < len(arr)
        s[inside] = arr[pid[inside]]
    s = np.where(np.isfinite(s), s, 0.0)
    if np.any(s < 0):
        raise ConfigError("particle_stress", "negative values", "stress magnitudes >= 0 (MPa)")
    ref = float(np.average(s, weights=metrics.area))
    fm = s < threshold * ref if ref > 0 else np.ones(metrics.n, bool)
    values = dict(metrics.values)
    values["FA_mech"] = 100.0 * float(fm.sum()) / metrics.n
    return replace(metrics, floating_mech=fm, values=values)


def contact_tolerance_sensitivity(packing, tolerances, params: MetricsParams = MetricsParams()):
    """CN and FA (and the other contact metrics) as functions of the contact tolerance.

    ``packing`` is a Packing or a ``(polygons, window)`` tuple. Returns a pandas
    DataFrame, one row per tolerance: contact_tol_mm, CN, CN_all, FA_pct,
    ACL_mm, theta_N_degree, n_contacts, n_floating.
    """
    import pandas as pd

    tols = np.asarray(list(tolerances), float)
    if tols.size == 0 or not np.all(np.isfinite(tols)) or np.any(tols < 0):
        raise ConfigError("tolerances", tolerances, "a non-empty sequence of tolerances in mm, >= 0")
    rows = []
    for tol in tols:
        p = replace(params, contact_tol=float(tol))
        m = measure(packing, p) if not isinstance(packing, tuple) else measure_polygons(*packing, p)
        v = m.values
        rows.append(
            {
                "contact_tol_mm": float(tol),
                "CN": v["CN"],
                "CN_all": v["CN_all"],
                "FA_pct": v["FA"],
                "ACL_mm": v["ACL"],
                "theta_N_degree": v["theta_N"],
                "n_contacts": v["n_contacts"],
                "n_floating": v["n_floating"],
            }
        )
    return pd.DataFrame(rows)
