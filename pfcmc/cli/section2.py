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
    from dataclasses import replace
    from pathlib import Path

    import yaml

    from ..errors import ConfigError
    from ..section2.experiment import Section2Params, run, write_results

    path = Path(args.study)
    try:
        cfg = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError("study file", str(path), "an existing YAML file") from None
    if not isinstance(cfg, dict) or cfg.get("kind") != "section2":
        raise ConfigError("kind", cfg.get("kind") if isinstance(cfg, dict) else cfg, "'section2'")
    params = Section2Params.from_dict(cfg)
    if args.no_2d:
        params = replace(params, disks=replace(params.disks, enabled=False))
    res = run(params)
    files = write_results(res, args.out, path.stem, path.as_posix())
    print(res["summary"].to_string(index=False))
    print("wrote " + ", ".join(str(f) for f in files))
    return 0
