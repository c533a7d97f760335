"""``owmr run SCENARIO --transport sil``: the run in one process, software in the loop.

For sweeps: the world's step, the firmware node and the commander in one
process (build/host_sim/owmr-sil-release, host_sim/sil/), their frames on an
in-memory bus in the bus's order, and the same LCM log, byte for byte, as the
lockstep run on a CAN bus with the same scenario and seed (docs/sil.md).

The commander's frames come from here, made by the bus run's own code
(owmr.commander and run.py's ``send_start``/``answer_sync``) on a bus that
only records them: the frames before the first SYNC, then the answer to each
SYNC k. They go to ``commander.script`` in the run's folder (one frame a line,
``STEP ID#DATA``), which the SIL replays; so the commander, and the reference
of every step, have one implementation.

One-robot lockstep scenarios only: a map scenario has the planner as its
commander and runs on the bus.
"""

import os
import subprocess

from . import paths
from . import protocol as p
from . import scenario
from .commander import Commander
from .errors import OwmrError, UsageError
from .procs import TELEMETRY_EVERY, plant_model_args, require_built
from .run import ack_window, answer_sync, heartbeat_steps, references, send_start

SCRIPT_MAGIC = "owmr-sil-script 1"  # host_sim/sil/commander.h
START = -1                          # the step of the frames before the first SYNC
SCRIPT_NAME = "commander.script"


class _Recorder:
    """A bus that keeps what is sent, each frame with the step it is sent on."""

    def __init__(self):
        self.step = START
        self.frames = []

    def send(self, msg):
        self.frames.append((self.step, msg.arbitration_id, bytes(msg.data)))


def sync_counters(n):
    """The counters of the first n SYNCs the world sends: 1, 2, ..., 240, 1, ..."""
    counters, c = [], 0
    for _ in range(n):
        c = p.next_sync_counter(c)
        counters.append(c)
    return counters


def commander_frames(sc):
    """What owmr run's commander sends in a lockstep run of sc: a list of (step, id, data),
    step START for the frames before the first SYNC."""
    ref_pose, ref_vel = references(sc)
    rec = _Recorder()
    cmd = Commander(rec, p.Protocol())
    cmd.send_heartbeat()  # the heartbeat thread's first beat, before the start
    send_start(cmd, sc, ref_pose, ref_vel)
    hb_steps = heartbeat_steps(sc)
    for k, counter in enumerate(sync_counters(scenario.steps(sc))):
        rec.step = k
        answer_sync(cmd, k, counter, hb_steps, ref_pose, ref_vel)
    return rec.frames


def write_script(frames, path):
    with open(path, "w") as f:
        f.write(SCRIPT_MAGIC + "\n")
        f.write("# step (-1: before the first SYNC; k: on SYNC k) and frame ID#DATA\n")
        for step, fid, data in frames:
            f.write(f"{step} {fid:03X}#{data.hex().upper()}\n")


def sil_command(sc, script, log, binary=None):
    """owmr-sil's command line for a lockstep run of sc."""
    return [binary or paths.sil_bin(), "--script", script, *plant_model_args(sc),
            "--controller", sc["controller"], "--ack-window", str(ack_window(sc)),
            "--telemetry-every", str(TELEMETRY_EVERY), "--log", log]


def check_scenario(sc):
    """UsageError unless sc can run in the SIL."""
    if scenario.is_map(sc):
        raise UsageError("--transport sil runs one-robot scenarios without a map; a map scenario "
                         "(the planner as the commander) runs on the bus")
    if sc["mode"] != "lockstep":
        raise UsageError("--transport sil runs in lockstep only (real time is timed by the wall clock)")
    extra = [k for k in ("plant_args", "firmware_args") if sc[k]]
    if extra:
        raise UsageError(f"--transport sil takes none of the scenario's {' and '.join(extra)} "
                         "(the SIL has only the run's own options)")


def run_scenario_sil(sc, out_dir, binary=None):
    """Runs one scenario in the SIL; returns the LCM log's path (out_dir/run.lcmlog). The
    SIL's own output goes to out_dir/sil.log."""
    sc = scenario.from_dict(sc, "scenario")
    check_scenario(sc)
    binary = binary or paths.sil_bin()
    require_built(binary, make="make sil")
    os.makedirs(out_dir, exist_ok=True)
    log = os.path.join(out_dir, "run.lcmlog")
    if os.path.exists(log):
        os.remove(log)
    script = os.path.join(out_dir, SCRIPT_NAME)
    write_script(commander_frames(sc), script)
    with open(os.path.join(out_dir, "sil.log"), "w") as out:
        status = subprocess.run(sil_command(sc, script, log, binary), stdin=subprocess.DEVNULL, stdout=out,
                                stderr=subprocess.STDOUT).returncode
    if status != 0:
        with open(os.path.join(out_dir, "sil.log")) as f:
            tail = "".join(f.readlines()[-15:])
        raise OwmrError(f"owmr-sil exited with status {status}:\n{tail}")
    return log
