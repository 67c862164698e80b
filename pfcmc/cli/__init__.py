"""Command-line interface ``pfcmc``.

Each subcommand lives in its own module ``pfcmc/cli/<name>.py`` exposing
``register(subparsers)``, which adds a parser and sets ``func`` to a callable
taking the parsed ``argparse.Namespace`` and returning an exit code.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import logging
import sys

from .. import __version__
from ..errors import PfcmcError

log = logging.getLogger(__name__)

#: subcommand modules, in help order; a module not present is skipped
COMMANDS = (
    "generate",
    "calibrate",
    "deposit",
    "measure",
    "solve",
    "run",
    "status",
    "schema",
    "report",
    "section2",
    "bench",
    "paper",
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pfcmc",
        description="Monte Carlo studies of porous asphalt (PFC) 2D microstructures.",
    )
    p.add_argument("--version", action="version", version=f"pfcmc {__version__}")
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        modname = f"{__name__}.{name}"
        if importlib.util.find_spec(modname) is None:
            continue
        importlib.import_module(modname).register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except PfcmcError as exc:
        print(f"pfcmc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
