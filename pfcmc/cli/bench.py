"""``pfcmc bench studies/bench_X.yaml``: run a benchmark study, write results/."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("bench", help="run a benchmark study (studies/bench_*.yaml) and write its table to results/")
    p.add_argument("study", nargs="+", help="benchmark study file(s)")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.set_defaults(func=_main)


def _main(args) -> int:
    from ..bench import run_file

    for f in args.study:
        df = run_file(f, args.out)
        print(df.to_string(index=False))
    return 0
