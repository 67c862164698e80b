"""``pfcmc status DIR``: done / failed / pending samples of a study folder."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("status", help="count done, failed and pending samples of a study results folder")
    p.add_argument("dir", help="results folder of a study (holds study.yaml)")
    p.set_defaults(func=_main)


def _main(args) -> int:
    from ..study.runner import status

    s = status(args.dir)
    print(f"{s['study']}: {s['done']} done, {s['failed']} failed, {s['pending']} pending of {s['total']} samples")
    for reason, n in sorted(s["reasons"].items(), key=lambda kv: -kv[1]):
        print(f"  {n} x {reason}")
    if s["unsettled"]:
        print(f"{len(s['unsettled'])} done samples with a pile that hit the time cap unsettled: "
              + ", ".join(s["unsettled"][:10]) + (" ..." if len(s["unsettled"]) > 10 else ""))
    print(f"dataset: {s['dataset'] or '(not assembled yet)'}")
    return 0
