"""``pfcmc report results/<study>``: figures and a Markdown summary of a study."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("report", help="write figures and a Markdown summary of a finished study (results/<study>)")
    p.add_argument("result", help="results folder of the study (results/<name>) or its .nc file")
    p.add_argument("--out", default=None, help="output folder (default: <result>/report)")
    p.add_argument("--e-required", type=float, default=None,
                   help="required |E*| in MPa for P_f (default: laboratory mean - std at each frequency)")
    p.add_argument("--frequency", type=float, default=10.0, help="frequency [Hz] of the single-frequency sections (default 10)")
    p.add_argument("--conf", type=float, default=0.95, help="confidence level of the intervals (default 0.95)")
    p.add_argument("--target-cov", type=float, default=0.1, help="target CoV of P_f for the samples-needed column")
    p.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples of the calibration (default 200)")
    p.add_argument("--n-boot-gof", type=int, default=0, help="parametric-bootstrap resamples for KS/AD p-values (default 0)")
    p.add_argument("--no-figures", action="store_true", help="tables only (no PNG figures)")
    p.add_argument("--no-delta", action="store_true", help="skip SALib's delta method (slow on large studies)")
    p.add_argument("--lab", default=None, help="YAML file {frequency: [...], mean: [...], std: [...]} in Hz / MPa "
                   "(default: the paper's laboratory table)")
    p.add_argument("--lab-points", default=None, metavar="FILE",
                   help="YAML file {temperature: [...], frequency: [...], mean: [...], std: [...]} in degree C / Hz / "
                   "MPa: laboratory |E*| at several temperatures, drawn on a master-curve study's curves")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstraps")
    p.set_defaults(func=_main)


def _main(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from ..analysis.lab import lab_from_file, lab_points_from_file, paper_lab
    from ..report import ReportParams, build_report

    lab = paper_lab()
    if args.lab:
        lab = lab_from_file(args.lab)
    params = ReportParams(lab=lab, e_required=args.e_required, frequency=args.frequency, conf=args.conf,
                          target_cov=args.target_cov, n_boot=args.n_boot, n_boot_gof=args.n_boot_gof,
                          delta=not args.no_delta, seed=args.seed, figures=not args.no_figures,
                          lab_points=lab_points_from_file(args.lab_points) if args.lab_points else None)
    md = build_report(args.result, args.out, params)
    print(f"wrote {md}")
    return 0
