"""``owmr sweep``: many SIL runs (scenario x seed x parameter), one table.

Each job is one ``owmr run SCENARIO --transport sil`` (owmr.run_sil) with a
seed and a set of parameter values, and gives one row of figures (owmr.metrics):
``rms_m`` for every run (the RMS distance error of a point-to-point run, the
RMS tracking error of a moving reference), ``settling_s`` and the final errors
of a point-to-point run, ``max_m``, ``steps``, and the job's wall time. A job
that fails gives a row with ``status`` "error" and the message; the sweep goes
on, and exits 1 at the end.

Parameters name scenario keys, nested ones with dots:
``--set controller=bls,pid --set circle.speed=0.5,1.0`` runs the product of
the values, for every seed of ``--seeds`` (``1-20``, ``1,5,9`` or both). Every
job's scenario is checked before any runs, so a bad key or value is one
``error:`` and exit 2, not a table of failures.

The jobs run on this machine's cores through concurrent.futures (``--workers``,
default the number of cores), or with ``--scheduler ADDRESS`` on a Dask
distributed cluster: every worker needs this tree, built, at the same path.
Rows come out in job order whatever the order of completion, so the same
sweep gives the same table.

The table is CSV (``--out``, default out/sweep/sweep.csv). ``--keep DIR``
keeps each job's folder (LCM log, commander script) under DIR; otherwise each
job runs in a temporary folder that is removed.
"""

import concurrent.futures
import copy
import csv
import itertools
import math
import os
import re
import shutil
import tempfile
import time

import yaml

from . import scenario
from .errors import OwmrError, UsageError
from .progress import Progress

# The first columns of the table; parameter columns follow the scenario and seed.
ID_COLUMNS = ("job", "scenario", "seed")
FIGURE_COLUMNS = ("status", "rms_m", "max_m", "final_m", "settling_s", "final_heading_deg", "steps",
                  "wall_s", "log", "error")


# ---- the jobs ---------------------------------------------------------------------------------

def parse_seeds(text):
    """``1-20``, ``3``, ``1,4,9`` or a mix (``1-5,10``) -> a list of seeds, in order, no repeats."""
    seeds = []
    for part in str(text).split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not m:
            raise UsageError(f"--seeds: expected N, A-B or a comma list of them, got {text!r}")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise UsageError(f"--seeds: range {part} runs backwards")
        for s in range(lo, hi + 1):
            if s not in seeds:
                seeds.append(s)
    return seeds


def _value(text):
    """A --set value as YAML reads it (0.5 a number, bls a string, [1, 2] a list)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_set(text):
    """``KEY=V1,V2`` -> (KEY, [values]); a value in brackets keeps its commas (``start=[0,0,0]``)."""
    key, sep, values = str(text).partition("=")
    key = key.strip()
    if not sep or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*", key) or not values:
        raise UsageError(f"--set: expected KEY=VALUE[,VALUE...], got {text!r}")
    parts, depth, cur = [], 0, ""
    for ch in values:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    if any(not p.strip() for p in parts):
        raise UsageError(f"--set {key}: an empty value in {values!r}")
    return key, [_value(p.strip()) for p in parts]


def grid(sets):
    """The product of [(key, values), ...] as a list of {key: value} (one empty dict for none)."""
    keys = [k for k, _ in sets]
    if len(set(keys)) != len(keys):
        raise UsageError(f"--set: a key given twice: {', '.join(sorted(k for k in keys if keys.count(k) > 1))}")
    return [dict(zip(keys, combo)) for combo in itertools.product(*[v for _, v in sets])]


def make_jobs(scenarios, seeds, params):
    """Every (scenario path, seed, parameter set), numbered in that nesting order."""
    jobs = []
    for path in scenarios:
        for values in params:
            for seed in seeds:
                jobs.append({"job": len(jobs), "scenario": path, "seed": int(seed), "params": dict(values)})
    return jobs


def _apply(data, key, value):
    """Sets the dotted key in the mapping data (a copy made by the caller)."""
    *outer, last = key.split(".")
    node = data
    for i, k in enumerate(outer):
        if k not in node or node[k] is None:
            node[k] = {}
        if not isinstance(node[k], dict):
            raise UsageError(f"--set {key}: {'.'.join(outer[:i + 1])} is not a block of keys")
        node = node[k]
    node[last] = value


def job_scenario(job):
    """The job's scenario, checked: the file with the job's parameters and seed applied."""
    data, lines = scenario._parse(job["scenario"])
    data = copy.deepcopy(data)
    for key, value in job["params"].items():
        _apply(data, key, value)
    data["seed"] = job["seed"]
    # a random target's own seed follows the scenario's unless the file or a parameter fixes it
    sc = scenario.from_dict(data, job["scenario"], lines)
    if scenario.is_map(sc):
        raise UsageError(f"{job['scenario']}: owmr sweep runs one-robot scenarios without a map in the SIL; "
                         "a map scenario runs on the bus (owmr run)")
    from .run_sil import check_scenario

    try:
        check_scenario(sc)
    except UsageError as exc:
        raise UsageError(f"{job['scenario']}: {exc}") from None
    return sc


def job_name(job):
    """A folder name for the job, unique in its sweep: number, scenario stem, parameters and seed."""
    stem = os.path.splitext(os.path.basename(job["scenario"]))[0]
    parts = [f"{job['job']:04d}", stem] + [f"{k}={v}" for k, v in job["params"].items()] + [f"s{job['seed']}"]
    return re.sub(r"[^A-Za-z0-9_.=+-]", "_", "-".join(parts))


# ---- one job ----------------------------------------------------------------------------------

def figures(states, sc):
    """The row's figures of one run's states."""
    from .metrics import summary, tracking_summary

    if scenario.is_reference(sc):
        s = tracking_summary(states)
        return {"rms_m": s["rms_tracking_error_m"], "max_m": s["max_tracking_error_m"],
                "final_m": s["final_tracking_error_m"], "steps": s["steps"]}
    s = summary(states)
    return {"rms_m": s["rms_distance_error_m"], "max_m": s["max_distance_error_m"],
            "final_m": s["final_distance_error_m"], "settling_s": s["settling_time_s"],
            "final_heading_deg": s["final_heading_error_deg"], "steps": s["steps"]}


def run_job(job, keep=None, binary=None):
    """Runs one job in the SIL; returns its row. Never raises for a failed run: the row says it.
    Module-level, so concurrent.futures and Dask can ship it to their workers."""
    from .lcmlog import read_states
    from .run_sil import run_scenario_sil

    row = {"job": job["job"], "scenario": job["scenario"], "seed": job["seed"], **job["params"]}
    t0 = time.monotonic()
    work = os.path.join(keep, job_name(job)) if keep else tempfile.mkdtemp(prefix="owmr-sweep-")
    try:
        sc = job_scenario(job)
        log = run_scenario_sil(sc, work, binary=binary)
        states = read_states(log)
        if len(states["t"]) == 0:
            raise OwmrError(f"{log}: the run logged no state")
        row.update(figures(states, sc))
        row["status"] = "ok"
        if keep:
            row["log"] = log
    except OwmrError as exc:
        row.update(status="error", error=str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__)
    finally:
        if not keep:
            shutil.rmtree(work, ignore_errors=True)
    row["wall_s"] = round(time.monotonic() - t0, 3)
    return row


# ---- running them -----------------------------------------------------------------------------

def _local(jobs, workers, keeps, binary):
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_job, job, keep, binary) for job, keep in zip(jobs, keeps)]
        for fut in concurrent.futures.as_completed(futures):
            yield fut.result()


def _dask(jobs, address, keeps, binary):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise UsageError("--scheduler needs Dask distributed (pip install distributed; make setup "
                         "installs it)") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise OwmrError(f"--scheduler {address}: cannot reach the Dask scheduler: {exc}") from None
    try:
        futures = client.map(run_job, jobs, keeps, binary=binary, pure=False)
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()


def run(jobs, workers=None, scheduler=None, keep=None, binary=None, quiet=False, progress_text=None,
        keep_if=None):
    """Runs the jobs (checked first: a bad one raises UsageError before any runs) locally on
    ``workers`` processes, or on the Dask scheduler at ``scheduler``; returns the rows in job
    order. ``keep``: a folder for the jobs' folders, of every job or of those ``keep_if(job)``
    holds for."""
    for job in jobs:
        job_scenario(job)
    if keep:
        os.makedirs(keep, exist_ok=True)
        keep = os.path.abspath(keep)
    keeps = [keep if keep and (keep_if is None or keep_if(job)) else None for job in jobs]
    workers = workers or os.cpu_count() or 1
    rows = [None] * len(jobs)
    failed = 0
    source = _dask(jobs, scheduler, keeps, binary) if scheduler else _local(jobs, workers, keeps, binary)
    where = f"Dask at {scheduler}" if scheduler else f"{workers} local worker{'s' if workers != 1 else ''}"
    with Progress(total=len(jobs), unit="run", quiet=quiet) as bar:
        bar.update(0, progress_text or where)
        for done, row in enumerate(source, 1):
            rows[row["job"]] = row
            failed += row["status"] != "ok"
            bar.update(done, (progress_text or where) + (f", {failed} failed" if failed else ""))
    return rows


def columns(rows):
    """The table's columns: ids, the parameters in first-seen order, then the figures."""
    params = []
    for row in rows:
        for k in row:
            if k not in ID_COLUMNS and k not in FIGURE_COLUMNS and k not in params:
                params.append(k)
    return [*ID_COLUMNS, *params, *FIGURE_COLUMNS]


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    if isinstance(v, (list, dict)):
        return yaml.safe_dump(v, default_flow_style=True).strip()
    return str(v)


def write_csv(rows, path):
    """The rows as CSV, one column per key (columns()), empty where a row has none."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    cols = columns(rows)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for row in rows:
            w.writerow([_cell(row.get(c)) for c in cols])


def read_csv(path):
    """A table written by write_csv, as rows of typed values (numbers parsed, empty cells None)."""
    with open(path, newline="") as f:
        rows = []
        for rec in csv.DictReader(f):
            rows.append({k: (None if v == "" else _value(v)) for k, v in rec.items()})
    return rows


# ---- the command ------------------------------------------------------------------------------

def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "sweep", help="many SIL runs, scenario x seed x parameter, into one table",
        description=__doc__.split("\n\n")[1])
    parser.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario YAML files")
    parser.add_argument("--seeds", default="1", help="seeds: N, A-B or a comma list (default 1)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=V1[,V2...]",
                        help="a scenario key (dots for nested keys) and its values; repeat for a grid")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: the cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on the Dask distributed scheduler at ADDRESS (tcp://HOST:PORT)")
    parser.add_argument("--out", default=os.path.join("out", "sweep", "sweep.csv"), help="the table (CSV)")
    parser.add_argument("--keep", default=None, metavar="DIR", help="keep each job's folder under DIR")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.set_defaults(func=cmd_sweep)


def cmd_sweep(args):
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.scheduler and args.workers is not None:
        raise UsageError("--workers is for local runs; a Dask cluster has its own workers")
    if not args.out.endswith(".csv"):
        raise UsageError(f"--out: the table is CSV, its name ends in .csv, got {args.out!r}")
    for path in args.scenarios:
        if not os.path.isfile(path):
            raise UsageError(f"{path}: no such scenario file")
    jobs = make_jobs(args.scenarios, parse_seeds(args.seeds), grid([parse_set(s) for s in args.set]))
    t0 = time.monotonic()
    rows = run(jobs, workers=args.workers, scheduler=args.scheduler, keep=args.keep, quiet=args.quiet)
    write_csv(rows, args.out)
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"{args.out}: {len(rows)} runs, {len(failed)} failed, {time.monotonic() - t0:.1f} s")
    for r in failed[:5]:
        print(f"  job {r['job']} ({job_name(next(j for j in jobs if j['job'] == r['job']))}): {r['error']}")
    return 1 if failed else 0
