"""``owmr vcan -- COMMAND``: runs COMMAND with real SocketCAN buses up.

(vcan_guest is imported only where the guest is used: inside the emulated
guest every module a command imports costs noticeable time.)

Natively where the kernel has SocketCAN and the runner may create interfaces
(vcan_native), otherwise inside a throwaway QEMU guest running Debian's
kernel (vcan_guest). Either way COMMAND finds the interface names in
OWMR_CAN_CHANNELS (comma-separated) and OWMR_CAN_CHANNEL (the first), and
the runner exits with COMMAND's status (128+n after signal n). See docs/vcan.md.
"""

import argparse
import os
import re
import sys

from . import vcan_native
from .argtypes import positive_float
from .errors import OwmrError, UsageError

# Buses one run may have: the world simulator drives at most 8 (8 x 15 robots by node ids).
MAX_BUSES = 8
# `owmr vcan VERB`: the bus session's commands (owmr.vcan_session); any
# other first word is the command of a throwaway run.
SESSION_VERBS = ("up", "exec", "shell", "down", "status")
# Folders the guest covers with tmpfs; a working directory there is only
# visible inside when it is in a writable folder.
GUEST_TMPFS = ("/tmp", "/var/tmp", "/run", "/dev/shm")

EPILOG = """\
a bus session that stays (see `owmr vcan VERB --help`):
  owmr vcan up [--buses N] [--name NAME] [--writable DIR]   start it and return
  owmr vcan exec [--name NAME] -- COMMAND [ARGS...]           run a command on it, from any terminal
  owmr vcan shell [--name NAME]                               an interactive shell on it
  owmr vcan status                                            list the sessions
  owmr vcan down [--name NAME | --all]                        stop it

examples:
  owmr vcan -- candump -n 1 vcan0
  owmr vcan -- sh -c 'candump -n 1 $OWMR_CAN_CHANNEL & sleep 1; cansend $OWMR_CAN_CHANNEL 123#DEADBEEF; wait'
  owmr vcan --buses 2 --timeout 600 -- python -m pytest -m bus tests/tools/vcan_guest
"""


def log(message):
    print(message, file=sys.stderr, flush=True)


def _bus_count(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of buses, 1..{MAX_BUSES}, not {text!r}")
    if not 1 <= value <= MAX_BUSES:
        raise argparse.ArgumentTypeError(f"must be 1..{MAX_BUSES} buses, not {text!r}")
    return value


def guest_channels(keep, create):
    """The guest's interfaces: the --keep-channel names, then `create` of vcan0, vcan1, ...
    (skipping kept names)."""
    fresh = (n for n in (f"vcan{i}" for i in range(MAX_BUSES + len(keep))) if n not in keep)
    return list(keep) + [n for _, n in zip(range(create), fresh)]


def _channel_name(text):
    if not re.fullmatch(r"[A-Za-z0-9_.-]{1,15}", text) or text in (".", "..", "lo"):
        raise argparse.ArgumentTypeError(f"not a usable interface name: {text!r}")
    return text


DESCRIPTION = ("Run COMMAND with N virtual SocketCAN interfaces up: natively where the "
                    "kernel has SocketCAN and we may create interfaces, otherwise in a throwaway "
                    "QEMU guest running Debian's kernel. COMMAND finds the interface names in "
                    "$OWMR_CAN_CHANNELS (comma-separated) and $OWMR_CAN_CHANNEL (the first).")


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "vcan",
        help="run a command with virtual SocketCAN buses (natively or in a QEMU guest)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_arguments(parser)


def _add_arguments(parser):
    parser.add_argument("--buses", type=_bus_count, metavar="N",
                        help=f"number of CAN interfaces, 1..{MAX_BUSES} (default 1, or the number of --keep-channel)")
    parser.add_argument("--keep-channel", action="append", default=[], type=_channel_name, metavar="NAME",
                        help="use the interface NAME as is (natively: an existing one, left in place); repeatable")
    parser.add_argument("--timeout", type=positive_float, metavar="S",
                        help="kill the command (and the guest) S seconds after it started; exit 124")
    parser.add_argument("--writable", action="append", default=[], metavar="DIR",
                        help="guest only: another folder mounted read-write at its own path, besides "
                             "the project folder around the working directory; repeatable")
    add_mode_argument(parser)
    parser.add_argument("--prepare", action="store_true",
                        help="only build the guest's cached kernel and initramfs, then exit")
    parser.add_argument("command", nargs=argparse.REMAINDER, metavar="-- COMMAND [ARGS...]",
                        help="the command to run")
    parser.set_defaults(func=main)


def add_mode_argument(parser):
    """--mode: the native path, the guest, or the first that works here."""
    parser.add_argument("--mode", choices=("auto", "native", "guest"),
                        default=os.environ.get("OWMR_VCAN_MODE", "auto"),
                        help="force a path (default auto, or $OWMR_VCAN_MODE)")


def project_folder(cwd):
    """The enclosing git work tree of CWD, else CWD itself."""
    d = cwd
    while True:
        if os.path.exists(os.path.join(d, ".git")):
            return d
        parent = os.path.dirname(d)
        if parent == d:
            return cwd
        d = parent


def _inside(path, folder):
    return path == folder or path.startswith(folder.rstrip("/") + "/")


def choose_path(mode, keep, create):
    """Returns ("native"|"guest", reason), or raises OwmrError when neither works."""
    from . import vcan_guest
    native_no = vcan_native.unavailable_reason(keep, create) if mode in ("auto", "native") else None
    if mode == "native":
        if native_no:
            raise OwmrError(f"the native path is not possible: {native_no}")
        return "native", "forced by --mode native"
    if mode == "auto" and native_no is None:
        return "native", "this kernel has SocketCAN and we may create interfaces"
    guest_no = vcan_guest.unavailable_reason()
    if guest_no:
        why = f"{native_no}, and " if native_no else ""
        raise OwmrError(f"no usable CAN path: {why}{guest_no}. Install the guest's packages as root "
                        f"with: {vcan_guest.install_hint(vcan_guest.GUEST_PACKAGES)}  (or run `make setup`)")
    if mode == "guest":
        return "guest", "forced by --mode guest"
    return "guest", native_no


def merge_writable(dirs):
    """The folders to mount read-write: real paths, each once, none inside another."""
    merged = []
    for d in sorted({os.path.realpath(d) for d in dirs}, key=lambda d: (len(d), d)):
        if not any(_inside(d, m) for m in merged):
            merged.append(d)
    return merged


def main(args):
    if args.command and args.command[0] in SESSION_VERBS:
        given = [o for o, v in (("--buses", args.buses), ("--keep-channel", args.keep_channel),
                                ("--timeout", args.timeout), ("--writable", args.writable),
                                ("--prepare", args.prepare)) if v]
        if given:
            raise UsageError(f"{given[0]} goes after the verb: owmr vcan {args.command[0]} [OPTIONS]")
        from . import vcan_session
        return vcan_session.main(args.command[0], args.command[1:])
    if args.prepare:
        if args.mode == "auto" and vcan_native.unavailable_reason([], 1) is None:
            log("owmr vcan: the native path works here; the guest needs no cache")
            return 0
        from . import vcan_guest
        vmlinuz, image = vcan_guest.prepare(log)
        print(os.path.dirname(os.path.dirname(vmlinuz)))
        return 0
    command = list(args.command)
    if command and command[0] == "--":
        command = command[1:]
    if not command:
        raise UsageError("missing COMMAND: owmr vcan [OPTIONS] -- COMMAND [ARGS...]")
    if command[0].startswith("-") and args.command[0] != "--":
        raise UsageError(f"unknown option {command[0]!r} (put the command after `--`)")
    keep = list(dict.fromkeys(args.keep_channel))
    buses = args.buses if args.buses is not None else max(1, len(keep))
    if buses < len(keep):
        raise UsageError(f"--buses {buses} is fewer than the {len(keep)} --keep-channel interfaces")
    create = buses - len(keep)
    cwd = os.getcwd()
    path, reason = choose_path(args.mode, keep, create)
    env = dict(os.environ)
    env["OWMR_VCAN"] = path
    if path == "native":
        log(f"owmr vcan: native SocketCAN ({reason})")
        return vcan_native.run(command, keep, create, env, cwd, args.timeout, log)

    channels = guest_channels(keep, create)
    for d in args.writable:
        if not os.path.isdir(d):
            raise UsageError(f"--writable {d}: no such directory")
    writable = merge_writable([project_folder(cwd)] + args.writable)
    if any(_inside(cwd, t) for t in GUEST_TMPFS) and not any(_inside(cwd, w) for w in writable):
        raise UsageError(f"the working directory {cwd} is under a folder the guest covers with tmpfs; "
                         f"add --writable {cwd}")
    env = vcan_native.channel_env(env, channels)
    log(f"owmr vcan: QEMU guest ({reason}); channels {','.join(channels)}")
    from . import vcan_guest
    return vcan_guest.run(command, channels, writable, cwd, env, args.timeout, log)


def standalone(argv=None):
    """``python -m owmr.vcan``: the same command without importing the other
    subcommands (which matters inside the emulated guest)."""
    parser = argparse.ArgumentParser(prog="owmr vcan", description=DESCRIPTION, epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    _add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        return 130
    except OwmrError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(standalone())
