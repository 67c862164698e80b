"""``pfcmc paper``: the paper's calibration / validation tables.

* ``pfcmc paper band RESULT --out results/paper_calibration``: |E*| mean and
  std per (Phi, DH), the pairs inside the laboratory band at each frequency
  (or the closest), the AV / CN / ACL of their microstructures, and the
  regressions of |E*| on the metrics -> ``<out>.md`` and ``<out>.csv``.
* ``pfcmc paper sets RESULT --out results/closing_radius``: |E*| mean, std,
  n and the metrics per parameter set of any study (no laboratory test), and
  the wall time per sample of each stage.
* ``pfcmc paper windows RESULT --out results/window_size``: the between-window
  scatter of |E*| against the window size (a study varying
  ``deposition.window``), and the convergence of the mean with the number of
  windows (:mod:`pfcmc.analysis.windows`).

RESULT is a results folder (its ``*.nc``), a ``.nc`` file, or, with
``--partial``, a study folder still running (tables from the samples done).
"""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("paper", help="the paper's calibration/validation tables (lab band, metrics, regressions)")
    s = p.add_subparsers(dest="paper_command", metavar="TABLE")
    for name, hlp in (("band", "|E*| per parameter set against the laboratory band, matching sets, metrics, fits"),
                      ("sets", "|E*| mean/std/n and metrics per parameter set (no laboratory comparison)"),
                      ("windows", "between-window CoV of |E*| against the window size, convergence of the mean")):
        q = s.add_parser(name, help=hlp)
        q.add_argument("result", help="results folder, .nc file, or (with --partial) a running study folder")
        q.add_argument("--out", required=True, help="output stem: writes <out>.md and <out>.csv")
        q.add_argument("--title", default="", help="title of the Markdown table")
        q.add_argument("--notes", default="", help="a paragraph placed under the title (Markdown)")
        q.add_argument("--notes-file", default=None, help="a Markdown file placed under the title (after --notes)")
        q.add_argument("--partial", action="store_true",
                       help="assemble the Dataset from the sample records of a study folder (running or stopped)")
        q.add_argument("--study", default=None, help="with --partial: plan with this study file instead of "
                       "<result>/study.yaml (e.g. its full replicate count)")
        if name in ("sets", "windows"):
            q.add_argument("--plot", default=None, metavar="PNG", help="also draw the table")
        if name == "windows":
            q.add_argument("--frequency", type=float, default=10.0, help="frequency of the Markdown table, Hz")
        if name == "sets":
            q.add_argument("--mesh-areas", action="store_true",
                           help="add the meshed mortar area (%% of window) from <result>/cache/mesh (a study folder)")
            q.add_argument("--reference", default=None, metavar="PARAM=VALUE[,PARAM=VALUE]",
                           help="add |E*| ratios to this set, replicate by replicate (same aggregate sets)")
            q.add_argument("--frequency", type=float, default=10.0, help="frequency of the ratios, Hz (default 10)")
        if name == "band":
            q.add_argument("--lab", default=None, help="YAML {frequency, mean, std} in Hz / MPa "
                           "(default: the paper's laboratory table)")
            q.add_argument("--conf", type=float, default=0.95, help="confidence level of the fits (default 0.95)")
        q.set_defaults(func=_main, table=name)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _main(args) -> int:

    from ..experiments import paper
    from ..analysis.lab import lab_from_file, paper_lab
    from ..errors import ConfigError

    ds = paper.partial_dataset(args.result, args.study) if args.partial else paper.open_result(args.result)
    notes = args.notes
    if args.notes_file:
        from pathlib import Path

        try:
            notes = (notes + "\n\n" + Path(args.notes_file).read_text()).strip()
        except FileNotFoundError:
            raise ConfigError("--notes-file", args.notes_file, "an existing Markdown file") from None
    if args.partial:
        n_done = int(paper.data.done_mask(ds).values.sum())
        notes = (f"Partial: tables from the {n_done} of {ds.sizes['set'] * ds.sizes['replicate']} samples "
                 "done when they were built. " + notes).strip()
    if args.table == "band":
        paper.require_modulus(ds)
        lab = paper_lab()
        if args.lab:
            lab = lab_from_file(args.lab)
        md, csv = paper.write_band_tables(ds, args.out, args.title, lab, args.conf, notes)
    elif args.table == "windows":
        from ..analysis import windows

        paper.require_modulus(ds)
        md, csv = windows.write_window_tables(ds, args.out, args.title, notes, args.frequency)
        if args.plot:
            from ..analysis import data
            from ..plots.paper import windows_figure

            f = data.nearest_frequency(ds, args.frequency)
            fig = windows_figure(windows.window_table(ds), windows.running_means(ds, f), f)
            _save(fig, args.plot)
    else:
        mesh = paper.mesh_areas(args.result) if args.mesh_areas else None
        ratios = None
        if args.reference:
            try:
                ref = {k.strip(): _value(v.strip()) for k, v in (kv.split("=") for kv in args.reference.split(","))}
            except ValueError:
                raise ConfigError("--reference", args.reference, "PARAM=VALUE pairs separated by commas") from None
            ratios = paper.paired_ratios(ds, ref, args.frequency)
        md, csv = paper.write_set_tables(ds, args.out, args.title, notes=notes, mesh=mesh, ratios=ratios)
        if args.plot:
            from ..plots.paper import sets_figure

            summary = paper.set_summary(ds, paper.METRICS + ("theta_N",))
            labels = [", ".join(f"{p.split('_', 1)[-1]} {_text(summary[p].iloc[i])}"
                                for p in paper.data.varied_parameters(ds)) for i in range(len(summary))]
            _save(sets_figure(ds, summary, labels, args.frequency), args.plot)
    print(f"wrote {md} and {csv}" + (f" and {args.plot}" if getattr(args, "plot", None) else ""))
    return 0


def _text(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def _value(text: str):
    """A --reference value: a number, or the text of a categorical parameter (fem_top=platen)."""
    try:
        return float(text)
    except ValueError:
        return text


def _save(fig, path) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
