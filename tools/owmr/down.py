"""``owmr down``: stops what ``owmr up`` started.

SIGTERM to the firmware, the plant and their supervisor, SIGKILL to any still
running after a grace period; then the state is removed (the logs stay in the
folder) and each process's end is reported. With nothing up it says so and
succeeds, so it can end every script. A state written on another kernel (the
guest of a bus session) names no process here: it is left for that kernel's
``owmr down``.
"""

from .argtypes import finite_float
from .errors import UsageError
from .up_state import GRACE_S, State, add_dir_argument, default_dir, describe_status


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "down", help="stop what `owmr up` started (SIGTERM, then SIGKILL after a grace)",
        description=__doc__.split("\n\n")[1])
    parser.add_argument("--grace", type=finite_float, default=GRACE_S,
                        help=f"seconds between SIGTERM and SIGKILL (default {GRACE_S:g})")
    add_dir_argument(parser)
    parser.set_defaults(func=cmd_down)


def cmd_down(args):
    if not args.grace >= 0:
        raise UsageError(f"--grace must be >= 0 s, got {args.grace}")
    state = State(args.dir or default_dir())
    doc = state.load()
    if doc is None:
        print(f"nothing is up ({state.dir} holds no bring-up)")
        return 0
    if state.foreign(doc):
        print(f"the bring-up in {state.dir} runs on another kernel (a bus session's guest, or before a reboot); "
              "nothing of it runs here. Stop it where it runs: `owmr vcan exec -- owmr down`")
        return 0
    live = {e["name"] for e in state.running(doc)}
    killed = state.stop(doc, grace=args.grace)
    for e in doc["processes"]:
        status, _ = state.exit_status(e["name"])
        how = (f"killed with SIGKILL, still running {args.grace:g} s after SIGTERM" if e["name"] in killed
               else describe_status(status))
        verb = "stopped" if e["name"] in live else "had already ended:"
        print(f"{verb} {e['name']} (pid {e['pid']}), {how}; log {state.log_path(e['name'])}")
    state.remove()
    return 0
