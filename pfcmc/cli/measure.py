"""``pfcmc measure``: microstructure metrics of one window (AV, CN, FA, ACL, theta_N, fabric).

Input, one of:

* ``PACKING.npz``: a saved packing (``Packing.save``, ``pfcmc deposit``), or
  a minimal ``.npz`` with ``coords`` (N, 2) and ``offsets`` (n + 1,) ragged
  stone outlines in mm, ``window`` (4,) mm and optionally ``film`` mm;
* ``--seed N``: generate and deposit a microstructure with the default
  parameters (pfcmc.aggregates.generator, pfcmc.deposition.engine; can take minutes);
* ``--demo N``: a synthetic window of about N Voronoi stones (no deposition,
  for a quick look at the metrics and the picture).
"""
from __future__ import annotations

import json
import sys


def register(sub):
    p = sub.add_parser("measure", help="measure AV, CN, FA, ACL, theta_N and fabric of a window")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("packing", nargs="?", help="saved packing (.npz)")
    src.add_argument("--seed", type=int, help="generate and deposit a window with default parameters")
    src.add_argument("--demo", type=int, metavar="N", help="synthetic window of about N Voronoi stones")
    film = p.add_mutually_exclusive_group()
    film.add_argument("--film", type=float, default=None, help="mortar film thickness t, mm (default 0.06)")
    film.add_argument("--binder", type=float, metavar="PB",
                      help="film from binder content PB (%% of mix) and the FDOT gradation (surface-area method)")
    p.add_argument("--basis", choices=("binder", "mortar"), default="binder",
                   help="with --binder: binder film over all aggregate, or mortar film over the coarse stones")
    p.add_argument("--tol", type=float, default=0.0, help="contact tolerance, mm (gap <= 2 t + tol; default 0)")
    p.add_argument("--no-boundary", action="store_true",
                   help="platen contacts do not count in the fewer-than-two-contacts rule")
    p.add_argument("--tolerances", type=float, nargs="+", metavar="TOL",
                   help="also print CN and FA for these contact tolerances, mm")
    p.add_argument("--png", metavar="FILE", help="write the contact-network picture")
    p.add_argument("--contacts", metavar="FILE.csv", help="write the contact table")
    p.add_argument("--json", action="store_true", help="print the scalars as JSON")
    p.set_defaults(func=_main)


def _load_packing(path):
    """A Packing from an .npz: ``Packing.save`` output, or the minimal
    coords / offsets / window (+ film) arrays."""
    import numpy as np

    from .. import geometry as geo
    from ..errors import ConfigError
    from ..deposition.packing import DepositionDiagnostics, Packing

    try:
        d = np.load(path, allow_pickle=False)
    except (FileNotFoundError, OSError, ValueError) as e:
        raise ConfigError("packing", str(path), "a readable .npz packing file", hint=str(e)) from None
    with d:
        keys = set(d.files)
        missing = sorted({"coords", "offsets", "window"} - keys)
        if missing:
            raise ConfigError("packing", str(path), f"an .npz with arrays coords, offsets, window (missing {missing})")
        full = {"particle_ids", "film", "box_width", "size", "AI", "FI"} <= keys
        if full and hasattr(Packing, "from_arrays"):
            return Packing.from_arrays(d)
        polys = geo.from_ragged(d["coords"], d["offsets"])
        return Packing(
            polygons=polys,
            particle_ids=d["particle_ids"] if "particle_ids" in keys else np.arange(len(polys)),
            window=tuple(np.asarray(d["window"], float)),
            film=float(d["film"]) if "film" in keys else 0.0,
            box_width=float(d["box_width"]) if "box_width" in keys else float(np.ptp(d["coords"][:, 0])),
            diagnostics=DepositionDiagnostics(0, 0.0, 0.0, 0.0, 0.0, True),
        )


def _main(args) -> int:
    from dataclasses import replace

    from ..microstructure.metrics import MetricsParams, contact_tolerance_sensitivity, measure, measure_polygons

    kw = {"contact_tol": args.tol, "count_boundary": not args.no_boundary}
    if args.binder is not None:
        from ..microstructure.coating import BinderFilmParams, film_thickness_from_binder

        args.film = film_thickness_from_binder(None, BinderFilmParams(binder_content=args.binder, basis=args.basis))
        print(f"film from binder content {args.binder:g} % ({args.basis} basis, FDOT gradation): {args.film:.4f} mm",
              file=sys.stderr if args.json else sys.stdout)
    if args.film is not None:
        kw["film"] = args.film
    params = MetricsParams(**kw)
    if args.demo is not None:
        import numpy as np

        from ..bench.metrics import voronoi_stones

        window = (0.0, 0.0, 100.0, 150.0)
        stones = voronoi_stones(int(args.demo / 0.8), window, params.film, np.random.default_rng(0), void=0.2)
        source = (stones, window)
        m = measure_polygons(stones, window, params)
    else:
        if args.seed is not None:
            from ..deposition.engine import DepositParams, make_packing
            from ..aggregates.generator import GeneratorParams

            pk = make_packing(GeneratorParams(), DepositParams(), args.seed)
        else:
            pk = _load_packing(args.packing)
        if args.film is None:
            params = replace(params, film=MetricsParams.for_packing(pk).film)
        source = pk
        m = measure(pk, params)
    sc = m.scalars()
    if args.json:
        print(json.dumps({k: {"value": v, "units": u} for k, (v, u, _) in sc.items()}, indent=1))
    else:
        print(f"film {params.film:g} mm, contact tolerance {params.contact_tol:g} mm")
        for k, (v, u, ln) in sc.items():
            print(f"{k:>20} = {v:12.4f} {u:<7} {ln}")
    if args.tolerances:
        df = contact_tolerance_sensitivity(source, args.tolerances, params)
        print(df.to_string(index=False), file=sys.stdout)
    if args.contacts:
        m.contact_table().to_csv(args.contacts, index=False)
        print(f"wrote {args.contacts}")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.metrics import save_network_png

        print(f"wrote {save_network_png(m, args.png)}")
    return 0
