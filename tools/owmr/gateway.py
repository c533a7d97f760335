"""The fault-injecting gateway of ``owmr run ... --inject SPEC`` (docs/faults.md).

With ``--inject`` the firmware sits alone on a second CAN bus, and owmr-gateway
(host_sim/gateway) forwards every frame between it and the bus of the plant and
the commander, injecting the faults SPEC names, seeded. So commander-to-firmware
frames cross the faults as well as the control loop's own. The SPEC grammar is the
gateway's: ``owmr-gateway --check`` reads it, and a bad SPEC is a usage error
before anything starts.

Faults make steps miss their wheel commands, so the plant of a lockstep run with
faults counts them (``cmd_missing``) instead of ending the run at the first
(``--max-missing``), and waits at most STEP_TIMEOUT_MS for a step's commands. It
still waits for each step's FwStatus after them (``--wait-status``), so in
lockstep a FwStatus lost on its way to the plant ends the run (docs/faults.md).
The gateway writes its counts to ``gateway.lcmlog`` beside the run's
``run.lcmlog`` (lcmlog.read_gateway).
"""

import os
import subprocess

from . import paths
from .errors import OwmrError, UsageError
from .procs import require_built

# Lockstep with faults: how long the plant waits for a step's wheel commands before it
# counts them missing (owmr-world --timeout; a lost SYNC costs this much wall clock).
STEP_TIMEOUT_MS = 200
LOG_NAME = "gateway.lcmlog"


def check_spec(spec):
    """The gateway's one-line account of SPEC; UsageError with its reason for a bad one."""
    require_built(paths.gateway_bin(), make="make gateway")
    proc = subprocess.run([paths.gateway_bin(), "--check", "--inject", spec], capture_output=True, text=True)
    if proc.returncode == 2:
        why = proc.stderr.strip().splitlines()[0] if proc.stderr.strip() else "bad SPEC"
        raise UsageError(f"--inject: {why.split('error: --inject: ', 1)[-1]}")
    if proc.returncode != 0:
        raise OwmrError(f"owmr-gateway --check exited with status {proc.returncode}: {proc.stderr.strip()}")
    return proc.stdout.strip().removeprefix("owmr-gateway: ")


def firmware_channel(given, plant_channel):
    """The firmware's bus: GIVEN, else the first of $OWMR_CAN_CHANNELS that is not the plant's."""
    if given:
        channel = given
    else:
        others = [c for c in os.environ.get("OWMR_CAN_CHANNELS", "").replace(" ", ",").split(",")
                  if c and c != plant_channel]
        if not others:
            raise UsageError("--inject needs a second CAN bus for the firmware: give --fw-channel IFACE, "
                             "or run under `owmr vcan --buses 2 --`")
        channel = others[0]
    if channel == plant_channel:
        raise UsageError(f"--fw-channel {channel}: the firmware's bus must not be the plant's")
    return channel


def command(spec, fw_channel, plant_channel, out_dir):
    """owmr-gateway's command line for a run whose folder is out_dir."""
    return [paths.gateway_bin(), "--fw-channel", fw_channel, "--plant-channel", plant_channel,
            "--inject", spec, "--log", os.path.join(out_dir, LOG_NAME)]


def plant_arguments(sc):
    """The plant's extra options in a lockstep run with faults (see the module's text)."""
    from .scenario import steps

    return ["--max-missing", str(steps(sc)), "--timeout", str(STEP_TIMEOUT_MS)]


def summary(record):
    """Lines saying what the gateway did, from its last record (lcmlog.read_gateway)."""
    lines = [f"gateway: {record['syncs']} SYNCs through, SPEC {record['spec']}"]
    for d in ("to_fw", "to_plant"):
        counts = ", ".join(f"{k} {n}" for k, n in record[d].items() if n or k == "forwarded")
        lines.append(f"gateway: frames {d.replace('_', ' ')}: {counts}")
    return lines
