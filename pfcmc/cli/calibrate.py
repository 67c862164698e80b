"""``pfcmc calibrate``: fit the MG shape parameters to target AI / FI pdfs, report KS, draw the pdfs."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("calibrate", help="fit shape parameters to target AI (normal) / FI (log-normal) pdfs")
    p.add_argument("--ai-mean", type=float, help="target AI mean [1] (default: calibration.DEFAULT_TARGETS)")
    p.add_argument("--ai-std", type=float, help="target AI standard deviation [1]")
    p.add_argument("--fi-median", type=float, help="target FI median [1] (log-normal)")
    p.add_argument("--fi-sigma", type=float, help="target FI log-standard deviation [1]")
    p.add_argument("--targets-csv", metavar="FILE",
                   help="empirical targets: CSV with columns AI and FI (overrides the parametric targets)")
    p.add_argument("--free", nargs="+", default=["r_a", "r_b", "f_a", "f_b"],
                   help="parameters to fit (default: r_a r_b f_a f_b)")
    p.add_argument("--v-range", type=int, nargs=2, action="append", metavar=("VMIN", "VMAX"),
                   help="vertex-count range to try (repeat for an outer search; default: 7 15)")
    p.add_argument("--n", type=int, default=1000, help="shapes in the common-random-number sample (default 1000)")
    p.add_argument("--n-check", type=int, default=2000, help="shapes in the independent KS check sample")
    p.add_argument("--max-evaluations", type=int, default=300)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--png", metavar="FILE", help="draw the fitted AI/FI pdfs over the targets")
    p.set_defaults(func=_main)


def _main(args) -> int:
    from dataclasses import replace

    from ..aggregates.fitting import DEFAULT_TARGETS, EmpiricalTargets, fit_shapes

    if args.targets_csv:
        import pandas as pd

        df = pd.read_csv(args.targets_csv)
        targets = EmpiricalTargets(df["AI"].to_numpy(), df["FI"].to_numpy())
    else:
        kw = {k: v for k, v in dict(ai_mean=args.ai_mean, ai_std=args.ai_std, fi_median=args.fi_median,
                                    fi_sigma=args.fi_sigma).items() if v is not None}
        targets = replace(DEFAULT_TARGETS, **kw)
    print(f"targets: {targets}")
    res = fit_shapes(targets, free=tuple(args.free), n=args.n, n_check=args.n_check, seed=args.seed,
                    max_evaluations=args.max_evaluations, v_ranges=args.v_range)
    print(f"fitted in {res.n_evaluations} evaluations (converged: {res.converged}), objective {res.objective:.4f}")
    for k in res.free:
        print(f"  {k:13s} = {getattr(res.params, k):.5g}")
    print(f"  vertices      = {res.params.v_min}-{res.params.v_max}")
    print(f"KS AI: D = {res.ks_ai.statistic:.4f}, p = {res.ks_ai.pvalue:.3g}")
    print(f"KS FI: D = {res.ks_fi.statistic:.4f}, p = {res.ks_fi.pvalue:.3g}")
    print(f"check sample ({len(res.AI)}): AI mean {res.AI.mean():.4f} sd {res.AI.std():.4f}; "
          f"FI median {float(__import__('numpy').median(res.FI)):.3f}")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.aggregates import save_shape_pdfs

        path = save_shape_pdfs(res.AI, res.FI, args.png, targets=targets,
                               title=f"KS AI D={res.ks_ai.statistic:.3f} (p={res.ks_ai.pvalue:.2g}), "
                                     f"FI D={res.ks_fi.statistic:.3f} (p={res.ks_fi.pvalue:.2g})")
        print(f"wrote {path}")
    return 0
