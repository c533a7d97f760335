"""``owmr reproduce``: the paper's section 5, regenerated into one report.

``make reproduce`` runs it: out/reproduce/ gets report.md (each of the paper's
numbers beside ours), the figures after the paper's Figs. 8-15 (PNG, in
figures/) and summary.json (every entry with ``"paper"`` beside ours, and the
headline runs' LCM logs under ``runs``, relative to the project's root).

Its stages, in this order, each writing its part under out/reproduce/parts/
as it goes, so that a stage that fails leaves the others' results and the
report says why:

- ``planning``: Table 2, the static and dynamic warehouse, on the paper's
  warehouse and on our harder one (owmr.reproduce.planning); first, so that
  its timings are taken on a quiet machine;
- ``bus``: every headline run over a CAN bus, under ``owmr vcan`` (a QEMU
  guest where the kernel has no SocketCAN): the tracking tasks of seed 1, the
  valet lot, closed-loop planning (owmr.reproduce.bus). It goes on in the
  background beside the next two: lockstep runs do not depend on the load;
- ``sweep``: the tracking tasks, BLS and PID, over ``--seeds`` seeds in the
  SIL (owmr.sweep, local cores or ``--scheduler``): mean, sd and confidence
  intervals (owmr.reproduce.tracking);
- ``compare``: the fair controller comparison, both tuned by one rule
  (``owmr compare``);
- ``report``: once the bus stage is done, summary.json, report.md and the
  figures, from the parts (owmr.reproduce.report).

``--stages`` runs some of them: ``--stages report`` rewrites the report from
the parts already there.
"""

import json
import os
import shutil
import subprocess
import sys
import time

from ..errors import OwmrError, UsageError
from ..paths import ROOT

# In this order: the planners' timings first, on a quiet machine; then the bus runs, which go
# on beside the SIL stages (neither's results depend on the load), and the report last.
STAGES = ("planning", "bus", "sweep", "compare", "report")
DEFAULT_SEEDS = 20
MIN_SEEDS = 20          # the fewest seeds the statistics take
BUS_TIMEOUT_S = 3600


def add_subparser(subparsers):
    parser = subparsers.add_parser("reproduce", help="the paper's section 5 into one report (make reproduce)",
                                   description=__doc__.split("\n\n")[1])
    parser.add_argument("--out", default=os.path.join("out", "reproduce"), help="output folder")
    parser.add_argument("--seeds", type=int, default=DEFAULT_SEEDS,
                        help=f"seeds 1..N of each tracking task in the SIL (default {DEFAULT_SEEDS})")
    parser.add_argument("--stages", default=",".join(STAGES),
                        help=f"comma list of stages to run (default all: {','.join(STAGES)})")
    parser.add_argument("--workers", type=int, default=None, help="local SIL processes (default: the cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run the SIL sweep on Dask")
    parser.add_argument("--compare-args", default="", metavar="ARGS",
                        help="extra arguments of the compare stage's `owmr compare` (e.g. '--budget 20')")
    parser.set_defaults(func=cmd_reproduce)


def parse_stages(text):
    stages = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in stages if s not in STAGES]
    if bad or not stages:
        raise UsageError(f"--stages: unknown stage {', '.join(bad) or '(none given)'}; the stages are "
                         f"{', '.join(STAGES)}")
    return [s for s in STAGES if s in stages]


def write_json(path, doc):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=2, allow_nan=False, default=str)
        f.write("\n")
    os.replace(tmp, path)


def read_json(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def _say(text):
    print(f"reproduce: {text}", flush=True)


def stage_sweep(out, parts, args):
    from .. import sweep
    from . import tracking

    shutil.rmtree(os.path.join(parts, "sil_headline"), ignore_errors=True)
    jobs = tracking.jobs(list(range(1, args.seeds + 1)))
    _say(f"sweep: {len(jobs)} SIL runs (3 tasks x BLS, PID x {args.seeds} seeds)")
    rows = sweep.run(jobs, workers=args.workers, scheduler=args.scheduler, progress_text="tracking sweep",
                     keep=os.path.join(parts, "sil_headline"), keep_if=tracking.is_headline)
    for r in rows:
        r["scenario"] = os.path.relpath(r["scenario"], ROOT)
        if r.get("log"):
            r["log"] = os.path.relpath(r["log"], ROOT)
    sweep.write_csv(rows, os.path.join(parts, "sweep.csv"))
    failed = sum(r["status"] != "ok" for r in rows)
    if failed:
        raise OwmrError(f"{failed} of {len(rows)} SIL runs failed (parts/sweep.csv)")


def stage_planning(out, parts, args):
    from ..progress import Progress
    from . import planning

    with Progress(total=planning.STEPS, unit="step") as bar:
        doc = planning.run(os.path.join(out, "figures"), progress=bar)
    write_json(os.path.join(parts, "planning.json"), doc)


def _run(cmd, what):
    _say(f"{what}: {' '.join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd)}")
    status = subprocess.run(cmd, cwd=ROOT, stdin=subprocess.DEVNULL).returncode
    if status != 0:
        raise OwmrError(f"{what} exited with status {status}")


def stage_compare(out, parts, args):
    import shlex

    _run([sys.executable, "-m", "owmr.cli", "compare", "--out", os.path.join(parts, "compare"),
          *shlex.split(args.compare_args)], "compare")


class Background:
    """A stage's command running beside the others: its output lines go to its log file and,
    prefixed with the stage's name, to the terminal (above any progress bar)."""

    def __init__(self, cmd, what, log_path):
        import threading

        _say(f"{what}: {' '.join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd)} "
             f"(beside the next stages; its output also in {os.path.relpath(log_path, ROOT)})")
        self.what, self.log = what, open(log_path, "w")
        self.proc = subprocess.Popen(cmd, cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, bufsize=1)
        self.thread = threading.Thread(target=self._echo, daemon=True)
        self.thread.start()

    def _echo(self):
        from tqdm import tqdm

        for line in self.proc.stdout:
            self.log.write(line)
            self.log.flush()
            tqdm.write(f"{self.what}: {line.rstrip()}", file=sys.stdout)

    def wait(self):
        """Waits for the command; OwmrError if it failed."""
        status = self.proc.wait()
        self.thread.join()
        self.log.close()
        if status != 0:
            raise OwmrError(f"{self.what} exited with status {status}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def stage_bus(out, parts, args):
    """Starts the headline bus runs; they run beside the SIL stages (their results do not
    depend on the load) and are waited for before the report."""
    return Background([sys.executable, "-m", "owmr.cli", "vcan", "--timeout", str(BUS_TIMEOUT_S), "--",
                       sys.executable, "-m", "owmr.reproduce.bus", "--out", out], "bus",
                      os.path.join(parts, "bus.log"))


def stage_report(out, parts, args):
    from . import report

    paths = report.write(out, seeds_wanted=args.seeds)
    for p in paths:
        _say(f"wrote {os.path.relpath(p, ROOT)}")


RUNNERS = {"sweep": stage_sweep, "planning": stage_planning, "compare": stage_compare, "bus": stage_bus,
           "report": stage_report}


def cmd_reproduce(args):
    stages = parse_stages(args.stages)
    if args.seeds < 1:
        raise UsageError(f"--seeds must be at least 1, got {args.seeds}")
    if args.seeds < MIN_SEEDS:
        _say(f"note: {args.seeds} seeds, fewer than the {MIN_SEEDS} the report's statistics are meant for")
    if args.scheduler and args.workers is not None:
        raise UsageError("--workers is for local runs; a Dask cluster has its own workers")
    out = os.path.abspath(args.out)
    parts = os.path.join(out, "parts")
    os.makedirs(parts, exist_ok=True)
    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    log_path = os.path.join(parts, "stages.json")
    log = read_json(log_path) or {}
    t_all = time.monotonic()
    failed = []
    background = {}  # stage -> (Background, start time)

    def finish(stage, t0, error=None):
        log[stage] = {"status": "ok"} if error is None else {"status": "error", "error": error}
        log[stage]["wall_s"] = round(time.monotonic() - t0, 1)
        write_json(log_path, log)
        if error is not None:
            failed.append(stage)
            _say(f"stage {stage} failed: {error}")
        _say(f"stage {stage}: {log[stage]['status']} in {log[stage]['wall_s']:.0f} s")

    def join():
        for stage, (job, t0) in list(background.items()):
            _say(f"waiting for the {stage} stage")
            try:
                job.wait()
                finish(stage, t0)
            except OwmrError as exc:
                finish(stage, t0, str(exc))
            del background[stage]

    try:
        for i, stage in enumerate(stages, 1):
            if stage == "report":
                join()
            _say(f"stage {i}/{len(stages)}: {stage}")
            t0 = time.monotonic()
            try:
                job = RUNNERS[stage](out, parts, args)
            except OwmrError as exc:
                if stage == "report":
                    raise
                finish(stage, t0, str(exc))
                continue
            if isinstance(job, Background):
                background[stage] = (job, t0)
                log[stage] = {"status": "running"}
                write_json(log_path, log)
            else:
                finish(stage, t0)
        join()
    finally:
        for job, _ in background.values():
            job.stop()
    _say(f"done in {time.monotonic() - t_all:.0f} s" + (f"; failed: {', '.join(failed)}" if failed else ""))
    if "report" in stages:
        _say(f"report: {os.path.relpath(os.path.join(out, 'report.md'), os.getcwd())}")
    return 1 if failed else 0

