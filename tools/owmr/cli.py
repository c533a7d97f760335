"""The ``owmr`` command: one subcommand per module, in the cantools shape.

Each module listed in COMMANDS defines ``add_subparser(subparsers)``, which
registers its parser and sets ``func`` to a callable taking the parsed args
and returning an exit status.
"""

import argparse
import importlib
import sys

from . import __version__
from .errors import OwmrError

# Subcommand modules of this package, in the order `owmr --help` lists them.
COMMANDS = [
    "vcan",
    "plan",
    "fahp",
    "send",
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


def build_parser():
    parser = argparse.ArgumentParser(
        prog="owmr",
        description="Tools for the owmr omni-wheel mobile robot.",
    )
    parser.add_argument("--version", action="version", version=f"owmr {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMANDS:
        importlib.import_module(f".{name}", __package__).add_subparser(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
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
