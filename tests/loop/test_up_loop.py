"""owmr up, send goto, ps and down on a bus, each its own process, as a user types them.

The nodes `owmr up` starts must outlive it; `owmr send goto` must drive the robot
they simulate to the target (checked on the plant's own log of its true pose,
not on what goto prints); `owmr ps` must see the firmware OPERATIONAL; `owmr down`
must end them. A firmware that fails at start must end the bring-up with its
own words and leave nothing running.
"""

import json
import math
import os
import re
import stat
import subprocess

import pytest

from owmr import paths
from owmr.lcmlog import read_states
from owmr.up_state import STATE, State, start_ticks

from .conftest import owmr_cmd

pytestmark = pytest.mark.bus

TARGET = (0.6, -0.3, 0.4)


def run(*args, env=None, timeout=180):
    return subprocess.run(owmr_cmd(*args), capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})})


def test_up_goto_ps_down(channel, tmp_path):
    folder = tmp_path / "up"
    r = run("up", "--noise", "0", "--dir", str(folder))
    try:
        assert r.returncode == 0, r.stderr
        assert f"on {channel}" in r.stdout and "firmware heartbeat: NMT" in r.stdout and "owmr down" in r.stdout
        doc = json.loads((folder / STATE).read_text())
        nodes = {e["name"]: e for e in doc["processes"]}
        assert set(nodes) == {"firmware", "plant"}
        # `owmr up` has returned; the nodes run on, in the supervisor's session.
        for e in nodes.values():
            assert State.alive(e), f"{e['name']} ended after `owmr up` returned"
            assert os.getsid(e["pid"]) == doc["supervisor"]["pid"]
        assert nodes["firmware"]["argv"][0] == paths.firmware_bin()

        r2 = run("up", "--dir", str(folder))
        assert r2.returncode == 1 and "already runs" in r2.stderr

        x, y, th = TARGET
        g = run("send", "goto", str(x), str(y), str(th), "--timeout", "60", "-q")
        assert g.returncode == 0, g.stdout + g.stderr

        ps = run("ps", "--dir", str(folder))
        assert ps.returncode == 0, ps.stderr
        rows = {line.split()[0]: line.split() for line in ps.stdout.splitlines() if line.split()}
        assert rows["firmware"][1:3] == [str(nodes["firmware"]["pid"]), "yes"]
        assert rows["plant"][1:3] == [str(nodes["plant"]["pid"]), "yes"]
        assert f"bus {channel}: NMT OPERATIONAL, node state OPERATIONAL" in ps.stdout
    finally:
        d = run("down", "--dir", str(folder))
    assert d.returncode == 0, d.stderr
    assert "stopped firmware" in d.stdout and "stopped plant" in d.stdout
    assert "exited with status 0" in d.stdout
    for e in nodes.values():
        assert start_ticks(e["pid"]) != e["start_ticks"], f"{e['name']} still runs after `owmr down`"
    assert not (folder / STATE).exists()
    # The robot is where it was sent: the plant's true pose (no noise) at the end of its log.
    s = read_states(str(folder / "plant.lcmlog"))
    dist = math.hypot(s["x"][-1] - TARGET[0], s["y"][-1] - TARGET[1])
    assert dist < 0.05, f"the robot ended {dist:.3f} m from the target"
    assert abs(math.remainder(s["theta"][-1] - TARGET[2], 2 * math.pi)) < math.radians(3)


def test_a_firmware_that_fails_at_start_ends_the_bring_up(channel, tmp_path):
    """A firmware that refuses its options: `owmr up` says so with its log and stops the plant."""
    build = tmp_path / "build"
    (build / "host").mkdir(parents=True)
    (build / "host_sim").mkdir()
    fake = build / "host" / os.path.basename(paths.firmware_bin())
    fake.write_text("#!/bin/sh\necho \"owmr-fw: unknown option '--rate'\" >&2\nexit 2\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    (build / "host_sim" / os.path.basename(paths.world_bin())).symlink_to(paths.world_bin())
    folder = tmp_path / "up"
    r = run("up", "--dir", str(folder), env={"OWMR_BUILD": str(build)})
    assert r.returncode == 1
    assert "error: firmware exited with status 2 before its heartbeat was seen" in r.stderr
    assert "unknown option '--rate'" in r.stderr
    assert not (folder / STATE).exists()
    log = (folder / "up.log").read_text()
    assert "firmware exited with status 2" in log
    assert re.search(r"^plant (exited with status \d+|killed by SIGTERM)$", log, re.M), log
    r = run("ps", "--dir", str(folder))
    assert r.returncode == 0 and r.stdout.startswith("nothing is up")


def test_the_firmware_node_doc_example(channel, tmp_path):
    """docs/firmware-node.md "Trying it by hand": up, a hand-built e-stop with cansend, the next
    heartbeat, ps, down, in one shell line."""
    with open(os.path.join(paths.ROOT, "docs", "firmware-node.md")) as f:
        doc = f.read()
    block = doc[doc.index("## Trying it by hand"):].split("```")[1]
    line = re.search(r"sh -c '(.*?)'\n", block, re.S).group(1)
    assert "owmr up" in line and "owmr down" in line
    owmr_dir = os.path.dirname(owmr_cmd()[0])  # the venv's owmr, as the docs' `owmr`
    r = subprocess.run(["sh", "-c", line], capture_output=True, text=True, timeout=240,
                       env={**os.environ, "OWMR_UP_DIR": str(tmp_path / "up"),
                            "PATH": f"{owmr_dir}{os.pathsep}{os.environ['PATH']}"})
    assert r.returncode == 0, r.stdout + r.stderr
    assert re.search(rf"\) {channel} 701#0405[0-9A-F]{{4}}$", r.stdout, re.M), r.stdout
    assert f"bus {channel}: NMT STOPPED, node state ESTOP" in r.stdout and "faults estop" in r.stdout
    assert "stopped firmware" in r.stdout and "stopped plant" in r.stdout
    assert not (tmp_path / "up" / STATE).exists()
