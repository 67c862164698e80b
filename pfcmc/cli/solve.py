"""``pfcmc solve``: dynamic modulus |E*| of one microstructure.

Either a saved mesh (``--mesh FILE.npz`` with arrays points, triangles,
phase, particle, window) or one sample of the pipeline (generate, deposit,
mesh) from ``--seed``, ``--friction``, ``--drop-height``. Prints one row per
frequency (Hz, MPa, degree); ``--plot`` writes the von Mises stress map.
"""
from __future__ import annotations


from . import frequency_arg, seed_arg


def register(sub):
    p = sub.add_parser("solve", help="FEM dynamic-modulus test of one microstructure (|E*|, phase angle)")
    p.add_argument("--mesh", help="mesh .npz (points, triangles, phase, particle, window); else run the pipeline")
    p.add_argument("--seed", type=seed_arg, default=0, help="replicate seed of the pipeline sample (default 0)")
    p.add_argument("--friction", type=float, default=0.4, help="inter-particle friction (default 0.4)")
    p.add_argument("--drop-height", type=float, default=0.0, help="drop height, mm (default 0)")
    p.add_argument("--window", type=float, nargs=2, metavar=("W", "H"),
                   help="solve only a W x H mm sub-window at the bottom-left of the sawn window")
    p.add_argument("--preset", default="standard", help="fidelity preset: draft, standard, fine, reference")
    p.add_argument("--order", type=int, choices=(1, 2), help="override the preset's element order")
    p.add_argument("--plane", choices=("strain", "stress"), default="stress",
                   help="2D idealisation (default stress, as studies)")
    p.add_argument("--thickness", type=float, default=100.0, help="out-of-plane thickness, mm")
    p.add_argument("--frequencies", type=frequency_arg, nargs="+", default=[4.0, 10.0, 16.0], help="Hz, > 0")
    p.add_argument("--plot", help="write the von Mises stress map of the first frequency to this PNG")
    p.add_argument("--csv", help="write the table to this CSV file")
    p.set_defaults(func=_main)


def _read_mesh(path):
    import numpy as np

    from ..meshing.mesher import Mesh

    with np.load(path) as d:
        return Mesh(points=d["points"], triangles=d["triangles"], phase=d["phase"], particle=d["particle"],
                    window=tuple(np.asarray(d["window"], float).tolist()))


def _load_mesh(path):
    from . import load_input

    return load_input(path, "--mesh a mesh .npz (points, triangles, phase, particle, window)", _read_mesh)


def _main(args) -> int:
    import dataclasses

    from ..fem.modulus import solve
    from ..fem.presets import preset

    mp, fp = preset(args.preset)
    fp = dataclasses.replace(fp, plane=args.plane, thickness=args.thickness)
    if args.order:
        fp = dataclasses.replace(fp, order=args.order)
    if args.mesh:
        m = _load_mesh(args.mesh)
    else:
        from ..deposition.engine import DepositParams, make_packing
        from ..aggregates.generator import GeneratorParams
        from ..meshing.mesher import mesh

        pk = make_packing(GeneratorParams(target_area=1.0),
                          DepositParams(friction=args.friction, drop_height=args.drop_height), args.seed)
        if args.window:
            x0, y0, _, _ = pk.window
            pk = dataclasses.replace(pk, window=(x0, y0, x0 + args.window[0], y0 + args.window[1]))
        m = mesh(pk, mp)
    r = solve(m, args.frequencies, fp, fields=bool(args.plot))
    df = r.to_frame()
    print(f"{m.n_elements} elements, {r.info['ndof']} DOFs, P{fp.order}, plane {fp.plane}, "
          f"{r.timings['total_s']:.2f} s")
    print(df.to_string(index=False))
    if args.csv:
        df.to_csv(args.csv, index=False)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.fem import stress_map

        ax = stress_map(m, r, 0)
        ax.figure.savefig(args.plot, dpi=200, bbox_inches="tight")
        print(f"wrote {args.plot}")
    return 0
