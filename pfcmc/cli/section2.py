"""``pfcmc section2 studies/section2.yaml``: the paper's 3D-vs-2D contact-network experiment."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser(
        "section2",
        help="3D frictionless spheres vs their 2D cuts vs 2D gravimetric disks (paper section 2); "
        "writes results/<stem>.csv/.md",
    )
    p.add_argument("study", help="a kind: section2 study file (e.g. studies/section2.yaml)")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--no-2d", action="store_true", help="skip the 2D gravimetric disk packings")
    p.set_defaults(func=_main)


def _main(args) -> int:
    from ..experiments.section2.experiment import run_file

    res = run_file(args.study, args.out, disks=not args.no_2d)
    print(res["summary"].to_string(index=False))
    print("wrote " + ", ".join(str(f) for f in res["files"]))
    return 0
