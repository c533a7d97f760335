"""The native path of `owmr vcan`, run where it can run: inside the guest,
whose kernel has SocketCAN and where the tests are root.

Run inside the runner (`make suite-vcan` does):
    owmr vcan --buses 3 -- python -m pytest -m bus tests/tools/vcan_guest
"""

import os
import re
import signal
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.bus, pytest.mark.usefixtures("native_possible")]

# `python -m owmr.vcan` is `owmr vcan` without importing the other subcommands.
OWMR = [sys.executable, "-m", "owmr.vcan", "--mode", "native"]
NAME_RE = re.compile(r"owmr[0-9a-f]{8}_\d+")
LIMIT_S = 300


def exists(name):
    return os.path.exists(f"/sys/class/net/{name}")


def test_creates_unique_interfaces_keeps_the_named_one_and_deletes_its_own(channels):
    kept = channels[1]
    script = ('echo "$OWMR_CAN_CHANNELS $OWMR_CAN_CHANNEL"; '
              'for c in $(echo "$OWMR_CAN_CHANNELS" | tr , " "); do cat /sys/class/net/$c/type; done; exit 5')
    proc = subprocess.run(OWMR + ["--keep-channel", kept, "--buses", "3", "--", "sh", "-c", script],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=LIMIT_S)
    assert proc.returncode == 5, proc.stderr
    assert "native SocketCAN" in proc.stderr
    first_line, *types = proc.stdout.splitlines()
    names, first = first_line.split()
    names = names.split(",")
    assert names[0] == kept and first == kept
    fresh = names[1:]
    assert len(fresh) == 2 and all(NAME_RE.fullmatch(n) for n in fresh) and fresh[0] != fresh[1]
    assert types == ["280", "280", "280"]  # ARPHRD_CAN
    assert exists(kept)
    assert not any(exists(n) for n in fresh)


def test_interrupted_runs_delete_their_interfaces(channels):
    # Two runs at once: distinct names; Ctrl-C (SIGINT) ends one, SIGTERM the
    # other; the command's status comes back and the interfaces go.
    script = 'echo "$OWMR_CAN_CHANNELS"; exec sleep 600'
    runs = [subprocess.Popen(OWMR + ["--", "sh", "-c", script], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True) for _ in range(2)]
    try:
        names = [run.stdout.readline().strip() for run in runs]
        assert all(NAME_RE.fullmatch(n) for n in names) and names[0] != names[1], names
        assert all(exists(n) for n in names)
        runs[0].send_signal(signal.SIGINT)
        runs[1].send_signal(signal.SIGTERM)
        statuses = [run.wait(timeout=LIMIT_S) for run in runs]
    finally:
        for run in runs:
            if run.poll() is None:
                run.kill()
    assert statuses == [128 + signal.SIGINT, 128 + signal.SIGTERM]
    assert not any(exists(n) for n in names)
