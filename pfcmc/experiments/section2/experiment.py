"""The paper's section-2 experiment, end to end (``kind: section2`` study files).

Three contact networks of the same gradation, side by side (the paper, "The
motivating experiment"):

1. **3D**: frictionless spheres deposited under gravity in a box
   (:mod:`.spheres`); CN and FA of the sphere packing.
2. **2D cuts**: planar cuts of that packing, normal to X and to Y at
   ``offsets`` from the box centre; circles are exact sphere sections
   (:mod:`.sections`), measured with :func:`pfcmc.microstructure.metrics.measure_polygons`
   (same code as every 2D microstructure of pfcmc); an exact circle-gap
   network is reported beside it as an independent check.
3. **2D gravimetric**: frictionless disk packings from the generator's disk
   mode and the deposition stage (:func:`pfcmc.deposition.engine.make_packing`),
   measured with :func:`pfcmc.microstructure.metrics.measure`.

Contact rule, identical in the three: core gap <= 2 t + tol (t: film
thickness, the contact radius of both rigid-body stages; tol: contact
tolerance, swept over ``contact_tol``). CN and FA always come from
:func:`pfcmc.microstructure.metrics.network_metrics` (platens: bottom and top of the window).

Window (Assumption): the 3D packing and its cuts are measured from the floor
(z = 0, the bottom platen) to ``top - surface_margin`` where ``top`` is the
highest sphere point and ``surface_margin`` defaults to the largest sphere
diameter (the rough free surface is left out, as the 2D stage saws its window
below the free surface). The 2D packings use the deposition stage's window
with the same floor margin (``floor_margin``, default 0: measured from the
floor like the 3D packing).
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pandas as pd

from ...errors import ConfigError
from .spheres import SphereParams

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DiskParams:
    """2D gravimetric part. n_packings [1]; box (w, h) generation box [mm];
    window_height [mm]; floor_margin [mm]; friction [1]; restitution [1];
    max_time [s] deposition cap; enabled: False skips the part."""

    n_packings: int = 10
    box: tuple[float, float] = (60.0, 100.0)
    window_height: float = 40.0
    floor_margin: float = 0.0
    friction: float = 0.0
    restitution: float = 0.3
    max_time: float = 2.0
    enabled: bool = True

    def __post_init__(self):
        if not (isinstance(self.n_packings, (int, np.integer)) and self.n_packings >= 1):
            raise ConfigError("disks.n_packings", self.n_packings, "an integer >= 1")
        b = tuple(float(x) for x in self.box)
        if len(b) != 2 or min(b) <= 0:
            raise ConfigError("disks.box", self.box, "(width, height) in mm, > 0")
        object.__setattr__(self, "box", b)
        if not self.window_height > 0:
            raise ConfigError("disks.window_height", self.window_height, "> 0 mm")
        if not self.floor_margin >= 0:
            raise ConfigError("disks.floor_margin", self.floor_margin, ">= 0 mm")
        if not self.friction >= 0:
            raise ConfigError("disks.friction", self.friction, ">= 0")
        if not self.max_time > 0:
            raise ConfigError("disks.max_time", self.max_time, "> 0 s")


@dataclass(frozen=True)
class Section2Params:
    """The whole experiment.

    seed : master seed (3D packing and each disk packing get their own child
        of ``np.random.SeedSequence(seed)``)
    spheres : SphereParams (cutoff and film shared with the 2D part)
    offsets : cut positions relative to the box centre [mm], each used for a
        cut normal to X and one normal to Y
    min_section_diameter : sections smaller than this are not aggregates
        [mm] (Assumption: default 0, every section counts)
    surface_margin : window top below the pile top [mm]; None = largest diameter
    contact_tol : contact tolerances swept [mm] (added to 2 t)
    replicates_3d : number of 3D packings (paper: 1), each cut six times
    disks : DiskParams
    """

    seed: int = 2021
    spheres: SphereParams = field(default_factory=SphereParams)
    offsets: tuple = (-10.0, 0.0, 10.0)
    min_section_diameter: float = 0.0
    surface_margin: float | None = None
    contact_tol: tuple = (0.0, 0.01, 0.12, 0.5, 1.0)
    replicates_3d: int = 1
    disks: DiskParams = field(default_factory=DiskParams)

    def __post_init__(self):
        if not (isinstance(self.seed, (int, np.integer)) and self.seed >= 0):
            raise ConfigError("seed", self.seed, "an integer >= 0")
        offs = tuple(float(x) for x in self.offsets)
        half = 0.5 * min(self.spheres.box)
        if not offs or any(abs(o) >= half for o in offs):
            raise ConfigError("offsets", self.offsets, f"a non-empty list of offsets with |offset| < {half} mm")
        object.__setattr__(self, "offsets", offs)
        tols = tuple(float(x) for x in self.contact_tol)
        if not tols or any(not (t >= 0 and np.isfinite(t)) for t in tols):
            raise ConfigError("contact_tol", self.contact_tol, "a non-empty list of tolerances >= 0 mm")
        object.__setattr__(self, "contact_tol", tols)
        if not (isinstance(self.replicates_3d, (int, np.integer)) and self.replicates_3d >= 1):
            raise ConfigError("replicates_3d", self.replicates_3d, "an integer >= 1")
        if not self.min_section_diameter >= 0:
            raise ConfigError("min_section_diameter", self.min_section_diameter, ">= 0 mm")
        if self.surface_margin is not None and not self.surface_margin >= 0:
            raise ConfigError("surface_margin", self.surface_margin, ">= 0 mm or null")

    @classmethod
    def from_dict(cls, cfg: dict) -> "Section2Params":
        """From the mapping of a ``kind: section2`` study file (unknown keys are errors)."""
        cfg = dict(cfg)
        cfg.pop("kind", None)
        cfg.pop("description", None)
        allowed = {f.name for f in fields(cls)}
        bad = set(cfg) - allowed
        if bad:
            raise ConfigError("section2", sorted(bad), f"keys among {sorted(allowed)}")
        sp = _sub(SphereParams, cfg.pop("spheres", {}) or {}, "spheres")
        dk = _sub(DiskParams, cfg.pop("disks", {}) or {}, "disks")
        for k in ("offsets", "contact_tol"):
            if k in cfg:
                cfg[k] = tuple(cfg[k])
        return cls(spheres=sp, disks=dk, **cfg)


def _sub(klass, d: dict, name: str):
    if not isinstance(d, dict):
        raise ConfigError(name, d, "a mapping")
    allowed = {f.name for f in fields(klass)}
    bad = set(d) - allowed
    if bad:
        raise ConfigError(name, sorted(bad), f"keys among {sorted(allowed)}")
    d = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}
    return klass(**d)


def _metric_params(film: float, tol: float):
    from ...microstructure.metrics import MetricsParams

    # MetricsParams needs t > 0; a bare packing (film 0) is measured with a
    # vanishing film, which leaves the rule gap <= 2 t + tol unchanged.
    return MetricsParams(film=max(film, 1e-9), contact_tol=tol)


def measure_3d(packing, params: Section2Params) -> tuple[pd.DataFrame, tuple[float, float]]:
    """CN/FA of the 3D packing per tolerance; returns (table, (z_lo, z_hi))."""
    from .sections import ball_metrics

    margin = 2.0 * float(packing.radii.max()) if params.surface_margin is None else params.surface_margin
    z_lo, z_hi = 0.0, packing.top() - margin
    rows = []
    for tol in params.contact_tol:
        m = ball_metrics(packing.centres, packing.radii, packing.film, tol, z_lo, z_hi)
        rows.append({"part": "3D spheres", "sample": "3D", "contact_tol_mm": tol,
                     "CN": m["CN"], "FA_pct": m["FA"], "CN_all": m["CN_all"],
                     "n_aggregates": m["n"], "n_contacts": m["n_contacts"]})
    return pd.DataFrame(rows), (z_lo, z_hi)


def measure_cuts(packing, params: Section2Params, z_window) -> pd.DataFrame:
    """CN/FA of the six (or more) planar cuts per tolerance."""
    from ...microstructure.metrics import measure_polygons
    from .sections import ball_metrics, circle_polygons, cut

    z_lo, z_hi = z_window
    rows = []
    for axis in ("x", "y"):
        k = 0 if axis == "x" else 1
        centre = 0.5 * packing.box[k]
        for off in params.offsets:
            sec = cut(packing.centres, packing.radii, axis, centre + off, packing.box, params.min_section_diameter)
            polys = circle_polygons(sec.centres, sec.radii)
            window = (0.0, z_lo, sec.width, z_hi)
            for tol in params.contact_tol:
                m = measure_polygons(polys, window, _metric_params(packing.film, tol), particle_ids=sec.ids)
                ex = ball_metrics(sec.centres, sec.radii, packing.film, tol, z_lo, z_hi)
                rows.append({"part": "2D cuts", "sample": f"{axis.upper()} = {centre + off:g} mm",
                             "contact_tol_mm": tol, "CN": m.values["CN"], "FA_pct": m.values["FA"],
                             "CN_all": m.values["CN_all"], "n_aggregates": m.values["n_aggregates"],
                             "n_contacts": m.values["n_contacts"],
                             "CN_exact": ex["CN"], "FA_exact_pct": ex["FA"]})
    return pd.DataFrame(rows)


def disk_packing(params: Section2Params, seed):
    """One frictionless 2D disk packing (generator disk mode + deposition stage)."""
    from ...deposition.engine import DepositParams, make_packing
    from ...aggregates.generator import GeneratorParams
    from ...aggregates.shapes import ShapeParams

    dk, sp = params.disks, params.spheres
    gen = GeneratorParams(cutoff=sp.cutoff, shape=ShapeParams(kind="disk"), box=dk.box)
    dep = DepositParams(friction=dk.friction, restitution=dk.restitution, density=sp.density, film=sp.film,
                        box={"width": dk.box[0], "window": (dk.box[0], dk.window_height),
                             "floor_margin": dk.floor_margin},
                        settling={"max_time": dk.max_time})
    return make_packing(gen, dep, seed)


def measure_disks(params: Section2Params, seeds) -> tuple[pd.DataFrame, float]:
    """CN/FA of the 2D gravimetric disk packings per tolerance; returns (table, seconds)."""
    from ...microstructure.metrics import measure

    rows = []
    t0 = time.perf_counter()
    for i, s in enumerate(seeds):
        pk = disk_packing(params, s)
        for tol in params.contact_tol:
            m = measure(pk, _metric_params(params.spheres.film, tol))
            rows.append({"part": "2D gravimetric", "sample": f"packing {i}", "contact_tol_mm": tol,
                         "CN": m.values["CN"], "FA_pct": m.values["FA"], "CN_all": m.values["CN_all"],
                         "n_aggregates": m.values["n_aggregates"], "n_contacts": m.values["n_contacts"],
                         "settled": bool(pk.diagnostics.settled)})
        log.info("disk packing %d/%d done", i + 1, len(seeds))
    return pd.DataFrame(rows), time.perf_counter() - t0


def summarise(table: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard deviation of CN and FA per (part, tolerance): the side-by-side table."""
    g = table.groupby(["contact_tol_mm", "part"], sort=False)
    out = g.agg(samples=("CN", "size"), CN_mean=("CN", "mean"), CN_std=("CN", "std"),
                FA_mean_pct=("FA_pct", "mean"), FA_std_pct=("FA_pct", "std"),
                CN_all_mean=("CN_all", "mean"), n_aggregates_mean=("n_aggregates", "mean")).reset_index()
    return out


def run(params: Section2Params) -> dict:
    """Run the experiment. Returns a dict: ``table`` (every sample and
    tolerance), ``summary`` (side by side), ``info`` (run times [s] and, in
    ``packings_3d``, the facts of each 3D packing), ``packings`` (the 3D
    SpherePackings).

    Seeds: ``SeedSequence(seed).spawn(2)`` gives one stream for the 3D
    packings and one for the 2D packings, each spawned per packing, so adding
    packings of one kind leaves every other packing unchanged.
    """
    from .spheres import deposit_spheres

    s3, s2 = np.random.SeedSequence(params.seed).spawn(2)
    info = {"time_3d_deposit_s": 0.0, "time_3d_measure_s": 0.0, "time_cuts_s": 0.0, "packings_3d": []}
    t0 = time.perf_counter()
    parts, packings = [], []
    for k, child in enumerate(s3.spawn(params.replicates_3d)):
        t1 = time.perf_counter()
        pk = deposit_spheres(params.spheres, np.random.default_rng(child))
        info["time_3d_deposit_s"] += time.perf_counter() - t1
        t1 = time.perf_counter()
        t3d, zw = measure_3d(pk, params)
        info["time_3d_measure_s"] += time.perf_counter() - t1
        t1 = time.perf_counter()
        tcut = measure_cuts(pk, params, zw)
        info["time_cuts_s"] += time.perf_counter() - t1
        t3d.insert(2, "packing_3d", k)
        tcut.insert(2, "packing_3d", k)
        t3d["sample"] = f"3D #{k}"
        parts += [t3d, tcut]
        packings.append(pk)
        info["packings_3d"].append({
            "packing": k, "n_spheres": pk.n, "pile_top_mm": pk.top(), "window_z_mm": zw,
            "solid_fraction": pk.solid_fraction(0.0, zw[1]), "interior_fraction": pk.interior_fraction(),
            "max_overlap_mm": pk.diagnostics.max_overlap, "settled": pk.diagnostics.settled,
            "simulated_time_s": pk.diagnostics.simulated_time, "wall_time_s": pk.diagnostics.wall_time,
        })
        info["engine"] = pk.meta.get("engine", "")
        log.info("3D packing %d/%d done", k + 1, params.replicates_3d)
    if params.disks.enabled:
        tdisk, dt = measure_disks(params, [np.random.default_rng(c) for c in s2.spawn(params.disks.n_packings)])
        info["time_2d_s"] = dt
        parts.append(tdisk)
    info["time_total_s"] = time.perf_counter() - t0
    table = pd.concat(parts, ignore_index=True)
    return {"table": table, "summary": summarise(table), "info": info, "packings": packings}


def write_results(res: dict, out_dir, stem: str = "section2", study_path: str | None = None) -> list[Path]:
    """Write ``<stem>.csv`` (every sample) and ``<stem>.md`` (tables, run times)."""
    from ...bench import commit_label, machine

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv = out / f"{stem}.csv"
    res["table"].to_csv(csv, index=False)
    info = res["info"]
    fmt = lambda df: df.to_markdown(index=False, floatfmt=".3g")  # noqa: E731
    cmd = f"pfcmc section2 {study_path}" if study_path else "pfcmc section2"
    md = [
        f"# {stem}: 3D spheres vs 2D cuts vs 2D gravimetric disks",
        "",
        f"Built with `{cmd}` on {machine()}; total run time {info['time_total_s']:.0f} s "
        f"(3D deposition {info['time_3d_deposit_s']:.0f} s, cuts {info['time_cuts_s']:.0f} s"
        + (f", 2D packings {info['time_2d_s']:.0f} s" if "time_2d_s" in info else ", 2D packings skipped") + "); "
        f"code: commit {commit_label()}.",
        "",
        f"3D packings: {len(info['packings_3d'])} x {info['packings_3d'][0]['n_spheres']} frictionless spheres "
        f"({info['engine']}); window from the floor to the pile top less surface_margin (default: the largest diameter); solid fraction "
        "in the window (walls and floor included) and in the interior (one largest radius from walls and floor):",
        "",
        fmt(pd.DataFrame([{**{k: v for k, v in d.items() if k != "window_z_mm"},
                           "window_top_mm": d["window_z_mm"][1]} for d in info["packings_3d"]])),
        "",
        *_disk_note(res["table"]),
        "Contact: core gap <= 2 t + tol (t = film, contact radius of both rigid-body stages).",
        "CN, FA: pfcmc.microstructure.metrics.network_metrics (floating aggregates excluded from CN). CN is nan in a sample "
        "where no contact cluster links bottom to top (every aggregate floating); CN means skip those samples, "
        "CN_all (2 x all contacts / all aggregates) does not.",
        "",
        "## Side by side (mean and standard deviation over the samples of each part)",
        "",
        fmt(res["summary"]),
        "",
        "## Every sample",
        "",
        fmt(res["table"]),
        "",
    ]
    mdp = out / f"{stem}.md"
    mdp.write_text("\n".join(md))
    return [csv, mdp]


def _disk_note(table: pd.DataFrame) -> list[str]:
    d = table[table.part == "2D gravimetric"]
    if d.empty:
        return []
    per = d.drop_duplicates("sample")
    k = int(per.settled.astype(bool).sum())
    rest = "" if k == len(per) else f"; the other {len(per) - k} stopped at the cap unsettled"
    return [f"2D packings: {len(per)} frictionless disk packings; {k} met the deposition stage's settling "
            f"criterion before its time cap{rest}.", ""]


def run_file(path, out_dir="results", disks: bool = True) -> dict:
    """Run a ``kind: section2`` study file and write results/<stem>.csv/.md
    (``disks=False`` skips the 2D gravimetric part)."""
    from dataclasses import replace

    import yaml

    path = Path(path)
    try:
        cfg = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError("study file", str(path), "an existing YAML file") from None
    if not isinstance(cfg, dict) or cfg.get("kind") != "section2":
        raise ConfigError("kind", cfg.get("kind") if isinstance(cfg, dict) else cfg, "'section2'")
    params = Section2Params.from_dict(cfg)
    if not disks:
        params = replace(params, disks=replace(params.disks, enabled=False))
    res = run(params)
    res["files"] = write_results(res, out_dir, path.stem, path.as_posix())
    return res
