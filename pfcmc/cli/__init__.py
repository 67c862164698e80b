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
    p.add_argument("-q", "--quiet", action="count", default=0, help="less log output (errors only)")
    # the same two options after the subcommand (pfcmc run -v STUDY); unset there, they keep the main ones
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help="more log output")
    common.add_argument("-q", "--quiet", action="count", default=argparse.SUPPRESS, help="less log output")
    sub = _WithCommon(p.add_subparsers(dest="command", metavar="COMMAND"), common)
    for name in COMMANDS:
        modname = f"{__name__}.{name}"
        if importlib.util.find_spec(modname) is None:
            continue
        importlib.import_module(modname).register(sub)
    return p


class _WithCommon:
    """The subparsers action, adding the common options to every subcommand's parser."""

    def __init__(self, sub, common):
        self._sub, self._common = sub, common

    def add_parser(self, *args, **kwargs):
        kwargs["parents"] = [*kwargs.get("parents", []), self._common]
        return self._sub.add_parser(*args, **kwargs)


def seed_arg(text: str) -> int:
    """argparse type of a random seed: an integer >= 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{v} is negative: a seed is an integer >= 0")
    return v


def frequency_arg(text: str) -> float:
    """argparse type of a loading frequency: a number > 0 (Hz)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"{v:g} Hz: a frequency is a finite number > 0")
    return v


def load_input(path, what: str, loader):
    """``loader(path)``, or a ConfigError naming the option and the file when it is missing or not what
    ``what`` describes (a user's file, never a traceback)."""
    from pathlib import Path

    from ..errors import ConfigError

    if not Path(path).is_file():
        raise ConfigError(what.split()[0], str(path), "an existing file")
    try:
        return loader(path)
    except PfcmcError:
        raise
    except Exception as exc:  # noqa: BLE001 - any unreadable input is the user's file, named as such
        raise ConfigError(what.split()[0], str(path), f"{what.split(maxsplit=1)[1]} ({type(exc).__name__}: {exc})") from None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2) + 10 * min(args.quiet, 1)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except PfcmcError as exc:
        print(f"pfcmc {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pfcmc {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug: one line, the traceback with -v
        log.debug("traceback", exc_info=True)
        print(f"pfcmc {args.command}: internal error: {type(exc).__name__}: {exc} (rerun with -v for the "
              "traceback; please report it)", file=sys.stderr)
        if args.verbose:
            import traceback

            traceback.print_exc()
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
