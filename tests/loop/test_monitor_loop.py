"""owmr monitor on a real bus: it receives every frame that candump receives.

Firmware and plant run the point-to-point task in lockstep at a 10 ms step
(100 Hz of simulated time, as fast as the nodes answer) while `candump -L` and
`owmr monitor --frames` record the bus. Over the window both recorded, the two
logs hold the same frames (both take the kernel's receive time, so the lines
are equal byte for byte), and the monitor reports nothing not seen, rejected
or dropped. canplayer then replays the monitor's log and candump records
the same frames again.
"""

import collections
import re
import subprocess
import time

import pytest

from owmr.run import DEFAULTS, run_scenario

from .conftest import owmr_cmd

pytestmark = pytest.mark.bus

CANDUMP_RCVBUF = 16 << 20
LINE = re.compile(r"^\((\d{10}\.\d{6})\) (\S+) ([0-9A-F]{3}|[0-9A-F]{8})#([0-9A-F]*|R)$")


def read_log(path):
    """[(timestamp text, whole line)] of a candump -L log; every line must be one."""
    out = []
    for line in path.read_text().splitlines():
        m = LINE.match(line)
        assert m, f"{path.name}: not a candump -L line: {line!r}"
        out.append((m.group(1), line))
    return out


def in_window(lines, start, end):
    return [line for t, line in lines if start <= t <= end]


def per_id(lines):
    return collections.Counter(line.split()[2].split("#")[0] for line in lines)


def frames_of(lines):
    return [line.split()[2] for line in lines]


def test_monitor_receives_every_frame_candump_receives(channel, tmp_path):
    dump, frames = tmp_path / "candump.log", tmp_path / "monitor.log"
    with open(dump, "w") as d, open(frames, "w") as f:
        cd = subprocess.Popen(["candump", "-L", "-r", str(CANDUMP_RCVBUF), channel], stdout=d)
        mon = subprocess.Popen(owmr_cmd("monitor", "--frames", "-c", channel), stdout=f,
                               stderr=subprocess.PIPE, text=True)
        try:
            header = mon.stderr.readline()  # printed once the socket is bound
            assert header.startswith("monitor: ") and "kernel drops counted" in header, header
            time.sleep(0.2)
            run_scenario({**DEFAULTS, "goal": [1.0, 0.5, 0.3], "duration_s": 3.0}, channel,
                         str(tmp_path / "run"), quiet=True)
            time.sleep(0.5)
        finally:
            mon.terminate()
            cd.terminate()
            summary = mon.communicate(timeout=60)[1]
            cd.wait(timeout=10)
    assert mon.returncode == 0, summary
    theirs, ours = read_log(dump), read_log(frames)
    assert theirs and ours, "no frames recorded"
    start, end = max(theirs[0][0], ours[0][0]), min(theirs[-1][0], ours[-1][0])
    theirs, ours = in_window(theirs, start, end), in_window(ours, start, end)
    counts = per_id(theirs)
    # 300 lockstep steps of 10 ms (the window may miss a few at its ends): a Sync each,
    # and the frames that answer it.
    assert counts["080"] >= 250, counts
    assert counts["141"] >= 250 and counts["201"] >= 250, counts
    assert per_id(ours) == counts
    # The same frames with the same kernel receive times. The order may differ between two
    # sockets: with two CPUs, two senders' frames can reach the sockets in either order.
    assert sorted(ours) == sorted(theirs)
    print(summary)
    assert re.search(r"not seen 0, rejected 0, kernel drops 0\b", summary), summary

    # The monitor's log replays with canplayer (back to back) and candump records it again.
    replayed = tmp_path / "replayed.log"
    with open(replayed, "w") as d:
        cd = subprocess.Popen(["candump", "-L", "-r", str(CANDUMP_RCVBUF), channel], stdout=d)
        try:
            time.sleep(0.5)
            subprocess.run(["canplayer", "-t", "-g", "0", "-I", str(frames)], check=True, timeout=120)
            time.sleep(0.5)
        finally:
            cd.terminate()
            cd.wait(timeout=10)
    assert frames_of(t for _, t in read_log(replayed)) == frames_of(t for _, t in read_log(frames))
