"""The ``owmr`` command: one subcommand per module, in the cantools shape.

Each module listed in COMMANDS defines ``add_subparser(subparsers)``, which
registers its parser and sets ``func`` to a callable taking the parsed args
and returning an exit status.

Only the module of the subcommand named on the command line is imported, so
``owmr send estop`` does not pay for the plotting and planning modules'
imports. ``owmr --help``, no subcommand or an unknown one import them all, so
the listing and argparse's messages stay the same; ``owmr --version`` imports
none.
"""

import argparse
import importlib
import sys

from . import __version__
from .errors import OwmrError

# Subcommand modules of this package, in the order `owmr --help` lists them.
COMMANDS = [
    "vcan",
    "up",
    "down",
    "ps",
    "plan",
    "fahp",
    "send",
    "frame",
    "monitor",
    "busload",
    "run",
    "sweep",
    "soak",
    "compare",
    "reproduce",
    "plot",
    "demo",
    "flash",
]

# Options of the top-level parser that come before the subcommand's name.
_GLOBAL_FLAGS = ("--debug",)


def _named_command(argv):
    """The subcommand modules to import for ``argv``: the one named, none for a bare
    ``--version``, or all of them (help, no subcommand, an unknown one)."""
    for arg in argv:
        if arg in _GLOBAL_FLAGS:
            continue
        if arg == "--version":
            return []
        if arg in COMMANDS:
            return [arg]
        break
    return COMMANDS


def build_parser(commands=COMMANDS):
    parser = argparse.ArgumentParser(
        prog="owmr",
        description="Tools for the owmr omni-wheel mobile robot.",
    )
    parser.add_argument("--version", action="version", version=f"owmr {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in commands:
        importlib.import_module(f".{name}", __package__).add_subparser(subparsers)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_named_command(argv))
    args = parser.parse_args(argv)
    try:
        status = args.func(args)
    except KeyboardInterrupt:
        sys.exit(130)
    except OwmrError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    sys.exit(status or 0)


if __name__ == "__main__":
    main()
