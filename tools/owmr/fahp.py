"""``owmr fahp``: the FAHP weights of the planner's objectives for given a, b, c, d.

Prints the crisp relative importance matrix, lambda_max, CI, CR, the fuzzy
extents and the weights of O1 (closeness to the reference path), O2 (safety)
and O3 (rotation to the target), so a user can tune the matrix before a run.
The numbers come from the C planner library through its tool ``owmr-fahp``
(built by ``make setup`` into build/host_sim/; the environment variable
OWMR_FAHP overrides the path), so Python and the planner never disagree.

With ``--json`` it prints one object; ``weights`` is a list in objective
order O1, O2, O3.

Exit status: 0 ok, 1 matrix refused (CR above the limit, d too large),
2 bad argument.
"""

import argparse
import json
import os
import subprocess

from .argtypes import finite_float
from .errors import OwmrError, UsageError

METHODS = ("chang", "buckley")


def default_tool():
    here = os.path.dirname(os.path.abspath(__file__))
    return os.environ.get("OWMR_FAHP") or os.path.join(
        here, os.pardir, os.pardir, "build", "host_sim", "owmr-fahp"
    )


def add_subparser(subparsers):
    p = subparsers.add_parser(
        "fahp",
        help="FAHP weights, lambda_max, CI and CR of the planner's objectives",
        description="Prints the crisp matrix (a = O1/O2, b = O1/O3, c = O2/O3), lambda_max, CI, CR "
        "(refused above 0.1), the fuzzy extents and the weights of O1 closeness, O2 safety, "
        "O3 rotation.",
    )
    p.add_argument("--a", type=finite_float, default="2", help="importance of O1 over O2 (default 2)")
    p.add_argument("--b", type=finite_float, default="3", help="importance of O1 over O3 (default 3)")
    p.add_argument("--c", type=finite_float, default="2", help="importance of O2 over O3 (default 2)")
    p.add_argument("--d", type=finite_float, default="1", help="fuzzy spread, 0 <= d < min(a, b, c) (default 1)")
    p.add_argument("--method", default="chang", help="chang (the paper's) or buckley")
    p.add_argument("--cr-max", type=finite_float, default="0.1", help="largest accepted consistency ratio (default 0.1)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--tool", default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def fahp(a=2.0, b=3.0, c=2.0, d=1.0, method="chang", cr_max=0.1, tool=None, json_out=True):
    """Runs owmr-fahp; returns its JSON result as a dict (or its text) or raises OwmrError."""
    if method not in METHODS:
        raise UsageError(f"unknown method {method!r} (chang or buckley)")
    tool = tool or default_tool()
    if not os.access(tool, os.X_OK):
        raise OwmrError(f"the FAHP tool is not built ({tool}): run `make setup`")
    cmd = [tool, "--a", repr(float(a)), "--b", repr(float(b)), "--c", repr(float(c)),
           "--d", repr(float(d)), "--method", method, "--cr-max", repr(float(cr_max))]
    if json_out:
        cmd.append("--json")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines()
        lines = [m for m in lines if m.startswith("owmr-fahp: error: ")] or lines or [f"exit {proc.returncode}"]
        cls = UsageError if proc.returncode == 2 else OwmrError
        err = cls(lines[-1].replace("owmr-fahp: error: ", ""))
        err.exit_code = proc.returncode
        raise err
    if not json_out:
        return proc.stdout
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError:
        raise OwmrError("owmr-fahp printed no valid JSON") from None


def run(args):
    vals = {k: getattr(args, k) for k in ("a", "b", "c", "d", "cr_max")}
    res = fahp(method=args.method, tool=args.tool, json_out=args.json, **vals)
    if args.json:
        print(json.dumps(res))
    else:
        print(res, end="")
    return 0
