"""``pfcmc deposit``: drop an aggregate set under gravity, saw the window, draw/save the packing."""
from __future__ import annotations


from . import seed_arg


def register(sub):
    p = sub.add_parser("deposit", help="gravimetric deposition of an aggregate set (pymunk); draw/save the packing",
                       description="Exit code 0 when the pile settled, 1 when the time cap was hit (pile flagged), 2 on error.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--set", metavar="FILE.npz", help="an AggregateSet saved by 'pfcmc generate --out'")
    src.add_argument("--seed", type=seed_arg, default=0,
                     help="generate a set sized for the window with this seed (default 0), retrying when short")
    p.add_argument("--kind", choices=("polygon", "disk"), default="polygon", help="particle shape when generating")
    p.add_argument("--friction", type=float, default=0.4, help="friction coefficient Phi (default 0.4)")
    p.add_argument("--drop-height", type=float, default=0.0, help="drop height DH, mm (default 0)")
    p.add_argument("--restitution", type=float, default=0.3, help="restitution coefficient e (default 0.3)")
    p.add_argument("--density", type=float, default=1000.0, help="aggregate density, kg/m^3 (default 1000)")
    p.add_argument("--film", type=float, default=0.0,
                   help="contact radius of the stones, mm (default 0: bare stones, coated afterwards; "
                   "0.06: the coated-contact route)")
    p.add_argument("--box-width", type=float, default=100.0, help="box width, mm (default 100)")
    p.add_argument("--window", type=float, nargs=2, metavar=("W", "H"), default=(100.0, 150.0),
                   help="sawn window, mm (default 100 150)")
    p.add_argument("--floor-margin", type=float, default=10.0, help="window bottom above the floor, mm (default 10)")
    p.add_argument("--max-time", type=float, default=2.0, help="cap on simulated time, s (default 2)")
    p.add_argument("--shape-model", choices=("pieces", "hull"), default="pieces",
                   help="concave stones as convex pieces (default) or as their hulls (faster, approximate)")
    p.add_argument("--png", metavar="FILE", help="draw the pile and the window")
    p.add_argument("--color-by", choices=("size", "AI", "FI", "window"), default="size")
    p.add_argument("--out", metavar="FILE.npz", help="save the Packing (.npz)")
    p.set_defaults(func=_main)


def _main(args) -> int:
    from ..deposition.engine import DepositParams, deposit, make_packing

    dep = DepositParams(
        friction=args.friction,
        restitution=args.restitution,
        density=args.density,
        drop_height=args.drop_height,
        film=args.film,
        box={"width": args.box_width, "window": tuple(args.window), "floor_margin": args.floor_margin},
        settling={"max_time": args.max_time},
        engine={"shape_model": args.shape_model},
    )
    if args.set:
        from ..aggregates.aggregate_set import AggregateSet

        from . import load_input

        pk = deposit(load_input(args.set, "--set an AggregateSet saved by `pfcmc generate --out`", AggregateSet.load), dep)
    else:
        from ..aggregates.generator import GeneratorParams
        from ..aggregates.shapes import ShapeParams

        gen = GeneratorParams(shape=ShapeParams(kind=args.kind), box=(args.box_width, 300.0))
        pk = make_packing(gen, dep, args.seed)
    d = pk.diagnostics
    print(f"{pk.n} stones, {'settled' if d.settled else 'NOT SETTLED'} after {d.simulated_time:.3f} s simulated "
          f"({d.steps} steps of {d.dt:.3g} s, {d.iterations} iterations), residual mean drift "
          f"{d.residual_speed:.3g} mm/s (threshold {d.settle_speed:.3g})")
    print(f"core overlap max {d.max_overlap:.3g} mm (tolerance {d.overlap_tol:.3g}); shell penetration end "
          f"{d.max_shell_penetration:.3g} mm, run {d.max_shell_penetration_run:.3g} mm; free surface "
          f"{d.surface:.1f} mm; window {tuple(round(x, 2) for x in pk.window)}")
    print(f"wall {d.wall_time:.2f} s, cpu {d.cpu_time:.2f} s, attempts {d.n_attempts}")
    if args.out:
        print(f"wrote {pk.save(args.out)}")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.deposit import save_packing_png

        print(f"wrote {save_packing_png(pk, args.png, color_by=args.color_by)}")
    return 0 if d.settled else 1
