"""``pfcmc generate``: generate, place and draw a random aggregate set (embedded defaults)."""
from __future__ import annotations

from . import seed_arg


def register(sub):
    p = sub.add_parser("generate", help="generate and place a random aggregate set; draw it and/or save it")
    p.add_argument("--seed", type=seed_arg, default=0, help="random seed, an integer >= 0 (default 0)")
    p.add_argument("--png", metavar="FILE", help="write a picture of the placed set")
    p.add_argument("--out", metavar="FILE.npz", help="save the AggregateSet (.npz)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--target-area", type=float, metavar="A", help="total stone area, mm^2 (default 9750)")
    g.add_argument("--n-particles", type=int, metavar="N", help="number of particles")
    p.add_argument("--kind", choices=("polygon", "disk"), default="polygon", help="particle shape (default polygon)")
    p.add_argument("--box", type=float, nargs=2, metavar=("W", "H"), default=(100.0, 300.0),
                   help="placement box, mm (default 100 300)")
    p.add_argument("--cutoff", type=float, default=1.18, help="coarse cut-off sieve, mm (default 1.18)")
    p.add_argument("--color-by", choices=("size_class", "AI", "FI"), default="size_class")
    p.set_defaults(func=_main)


def _main(args) -> int:
    from ..aggregates.generator import DEFAULT_TARGET_AREA, GeneratorParams, generate
    from ..aggregates.shapes import ShapeParams

    params = GeneratorParams(
        cutoff=args.cutoff,
        target_area=args.target_area if args.target_area is not None else DEFAULT_TARGET_AREA,
        n_particles=args.n_particles,
        shape=ShapeParams(kind=args.kind),
        box=tuple(args.box),
    )
    import time

    t0 = time.perf_counter()
    aggs = generate(params, args.seed)
    dt = time.perf_counter() - t0
    m = aggs.meta
    s = aggs.summary()
    print(f"{s['n']} {s['kind']} particles, stone area {s['area_mm2']:.0f} mm^2, fill {m['fill']:.1%} of the "
          f"{aggs.box[0]:g} x {aggs.box[1]:g} mm box, sizes {s['size_min_mm']:.2f}-{s['size_max_mm']:.2f} mm")
    print(f"AI mean {s['AI_mean']:.4f} (sd {s['AI_std']:.4f}), FI mean {s['FI_mean']:.3f} (sd {s['FI_std']:.3f})")
    print(f"generated and placed in {dt:.3f} s")
    cl = params.gradation.classes(params.cutoff)
    print("class        target share  achieved")
    for c, t, a in zip(cl, m["class_shares_target"], m["class_shares_achieved"]):
        print(f"{c.upper:6.2f}-{c.lower:<6.2f} {100 * t:10.2f} %  {100 * a:7.2f} %")
    if args.out:
        path = aggs.save(args.out)
        print(f"wrote {path}")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.aggregates import save_set_png

        print(f"wrote {save_set_png(aggs, args.png, color_by=args.color_by)}")
    return 0
