"""owmr up, ps and down without a bus: argument errors, the state folder, the supervisor's
detached processes, their exit statuses, and a down that is safe to repeat.

The supervisor is exercised with stand-in programs (sleep, sh) instead of the
firmware and the plant: what is under test is how they are started, watched
and stopped, which does not depend on the bus. tests/loop/test_up_loop.py runs
the real nodes on a bus.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from owmr import up
from owmr.errors import OwmrError
from owmr.up_state import STATE, State, boot_id, start_ticks

HOST_SIM = os.path.join(os.path.dirname(__file__), "..", "..", "host_sim", "scenarios")


def owmr(*args, env=None):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=120)


def bring_up(folder, commands):
    """What owmr up does before it listens to the bus: the state claimed, the supervisor forked,
    the processes recorded."""
    state = State(str(folder))
    doc = {"boot_id": boot_id(), "started": time.time(), "scenario": "test", "name": "test", "mode": "realtime",
           "controller": "bls", "channel": "vcan9", "lcm_log": "plant.lcmlog", "up_pid": os.getpid(),
           "processes": []}
    up.claim(state, doc)
    doc["supervisor"], doc["processes"] = up.start_supervisor(state, commands)
    state.save(doc)
    return state, doc


def wait_until(predicate, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


@pytest.fixture
def folder(tmp_path):
    d = tmp_path / "up"
    yield d
    state = State(str(d))
    doc = state.load() if d.exists() else None
    if doc is not None:
        state.stop(doc, grace=0.5)  # never leave a test's processes behind


# ---- argument errors: clear messages, non-zero, nothing left behind --------------------------


def test_an_interface_that_is_not_socketcan_is_refused(folder):
    r = owmr("up", "-i", "pcan", "-c", "PCAN_USBBUS1", "--dir", str(folder))
    assert r.returncode == 2
    assert r.stderr.startswith("error: --interface pcan:") and "SocketCAN" in r.stderr and "-c can0" in r.stderr
    assert not (folder / STATE).exists()


def test_a_map_scenario_is_refused(folder):
    r = owmr("up", os.path.join(HOST_SIM, "warehouse_static.yaml"), "-c", "vcan0", "--dir", str(folder))
    assert r.returncode == 2
    assert "error:" in r.stderr and "point-to-point" in r.stderr and "Traceback" not in r.stderr


def test_a_missing_scenario_and_a_bad_mode_are_refused(folder, tmp_path):
    r = owmr("up", str(tmp_path / "none.yaml"), "-c", "vcan0", "--dir", str(folder))
    assert r.returncode == 2 and "error:" in r.stderr and "none.yaml" in r.stderr
    r = owmr("up", "--mode", "fast", "-c", "vcan0", "--dir", str(folder))
    assert r.returncode == 2 and "invalid choice: 'fast'" in r.stderr


def test_no_channel_is_a_usage_error(folder):
    env = {k: v for k, v in os.environ.items() if k != "OWMR_CAN_CHANNEL"}
    r = subprocess.run([sys.executable, "-m", "owmr.cli", "up", "--dir", str(folder)], capture_output=True,
                       text=True, env=env, timeout=60)
    assert r.returncode == 2 and "no CAN channel" in r.stderr


def test_a_firmware_that_is_not_built_is_named_and_nothing_stays(folder, tmp_path):
    r = owmr("up", "-c", "vcan0", "--dir", str(folder), env={"OWMR_BUILD": str(tmp_path / "nobuild")})
    assert r.returncode == 1
    assert "owmr-fw is not built" in r.stderr and "make" in r.stderr
    assert not (folder / STATE).exists()


def test_down_refuses_a_negative_grace(folder):
    r = owmr("down", "--grace", "-1", "--dir", str(folder))
    assert r.returncode == 2 and "--grace" in r.stderr


# ---- nothing up: ps and down say so and succeed, every time ----------------------------------


def test_down_and_ps_with_nothing_up(folder):
    for _ in range(2):
        r = owmr("down", "--dir", str(folder))
        assert r.returncode == 0 and r.stdout.startswith("nothing is up")
    r = owmr("ps", "--dir", str(folder))
    assert r.returncode == 0 and r.stdout.startswith("nothing is up")


# ---- the supervisor: detached processes, their ends, down --------------------------------------


def test_the_supervisor_detaches_records_and_down_stops(folder):
    state, doc = bring_up(folder, [("firmware", ["/bin/sh", "-c", "echo cannot open vcan9; exit 3"]),
                                   ("plant", ["/bin/sleep", "60"])])
    sup, (fw, plant) = doc["supervisor"], doc["processes"]
    # A session of its own: not this process's group or session, so killing the caller's
    # group (an `owmr vcan exec` ending) does not reach the nodes.
    assert os.getsid(sup["pid"]) == sup["pid"] != os.getsid(0)
    assert os.getpgid(plant["pid"]) == sup["pid"]
    recorded = json.loads((folder / STATE).read_text())
    assert [e["pid"] for e in recorded["processes"]] == [fw["pid"], plant["pid"]]
    assert recorded["boot_id"] == boot_id() and recorded["supervisor"]["pid"] == sup["pid"]
    # The firmware's end is written down by the supervisor, its log kept.
    wait_until(lambda: state.exit_status("firmware")[0] is not None)
    assert state.exit_status("firmware")[0] == 3
    assert state.alive(plant) and state.alive(sup)

    r = owmr("ps", "--dir", str(folder))
    assert r.returncode == 0, r.stderr
    rows = {line.split()[0]: line.split() for line in r.stdout.splitlines() if line.split()[:1] in (["firmware"],
                                                                                                     ["plant"])}
    assert rows["plant"][1:3] == [str(plant["pid"]), "yes"] and rows["plant"][-1] == "sleep"
    assert rows["firmware"][1:4] == [str(fw["pid"]), "no", "-"]
    assert "exited with status 3" in r.stdout and "| cannot open vcan9" in r.stdout
    assert "bus vcan9" not in r.stdout  # no firmware alive: nothing to listen to

    r = owmr("up", "-c", "vcan9", "--dir", str(folder))
    assert r.returncode == 1 and "already runs" in r.stderr and str(plant["pid"]) in r.stderr

    r = owmr("down", "--dir", str(folder))
    assert r.returncode == 0, r.stderr
    assert f"stopped plant (pid {plant['pid']}), killed by SIGTERM" in r.stdout
    assert f"had already ended: firmware (pid {fw['pid']}), exited with status 3" in r.stdout
    assert not state.alive(plant) and not state.alive(sup)
    assert not (folder / STATE).exists() and not (folder / "plant.exit").exists()
    assert (folder / "firmware.log").exists()  # the logs stay
    r = owmr("down", "--dir", str(folder))
    assert r.returncode == 0 and r.stdout.startswith("nothing is up")


def test_down_kills_what_ignores_sigterm(folder):
    state, doc = bring_up(folder, [("plant", ["/bin/sh", "-c", "trap '' TERM; sleep 60"])])
    plant = doc["processes"][0]
    r = owmr("down", "--grace", "0.5", "--dir", str(folder))
    assert r.returncode == 0, r.stderr
    assert "killed with SIGKILL, still running 0.5 s after SIGTERM" in r.stdout
    assert not state.alive(plant) and not state.alive(doc["supervisor"])


def test_a_program_that_cannot_start_ends_the_bring_up(folder):
    state = State(str(folder))
    os.makedirs(folder)
    pidfile = folder / "plant.pid"
    with pytest.raises(OwmrError, match="/nonexistent/owmr-fw does not exist"):
        up.start_supervisor(state, [("plant", ["/bin/sh", "-c", f"echo $$ > {pidfile}; exec sleep 60"]),
                                    ("firmware", ["/nonexistent/owmr-fw"])])
    # The plant, started first, was stopped again with the supervisor, which has ended.
    assert "started" not in state.tail("up")
    if pidfile.exists() and pidfile.read_text().strip():
        wait_until(lambda: start_ticks(int(pidfile.read_text())) is None, 10)


# ---- whose processes a state names ---------------------------------------------------------------


def test_a_reused_pid_is_not_taken_for_the_recorded_process():
    me = {"pid": os.getpid(), "start_ticks": start_ticks(os.getpid())}
    assert State.alive(me)
    assert not State.alive({**me, "start_ticks": me["start_ticks"] + 1})
    assert not State.alive({"pid": 2 ** 22 + 7, "start_ticks": 0})


def test_a_state_from_another_kernel_is_stale(folder, capsys):
    os.makedirs(folder)
    doc = {"boot_id": "another-kernel", "started": time.time(), "name": "p2p", "mode": "realtime",
           "controller": "bls", "channel": "vcan0", "processes": [
               {"name": "firmware", "pid": os.getpid(), "start_ticks": start_ticks(os.getpid()),
                "argv": ["owmr-fw"], "started": time.time()}]}
    (folder / STATE).write_text(json.dumps(doc))
    r = owmr("ps", "--dir", str(folder))
    assert r.returncode == 0 and "another kernel" in r.stdout and "owmr vcan exec -- owmr ps" in r.stdout
    assert " ? " in r.stdout  # not "yes", though the pid and start time match one of this kernel
    r = owmr("down", "--dir", str(folder))
    assert r.returncode == 0 and "another kernel" in r.stdout
    assert (folder / STATE).exists()  # left for the kernel it runs on; this test process lives on
    state = State(str(folder))
    capsys.readouterr()
    up.claim(state, {"boot_id": boot_id(), "processes": [], "up_pid": os.getpid()})
    assert "ran on another kernel" in capsys.readouterr().err  # `owmr up` replaces it, and says so
    assert state.load()["boot_id"] == boot_id()


def test_a_live_bring_up_blocks_a_second_claim(folder):
    os.makedirs(folder)
    sleeper = subprocess.Popen(["sleep", "30"])
    try:
        doc = {"boot_id": boot_id(), "channel": "vcan0", "processes": [
            {"name": "firmware", "pid": sleeper.pid, "start_ticks": start_ticks(sleeper.pid)}]}
        (folder / STATE).write_text(json.dumps(doc))
        with pytest.raises(OwmrError, match=f"already runs on vcan0 \\(firmware pid {sleeper.pid}"):
            up.claim(State(str(folder)), {"boot_id": boot_id(), "processes": []})
    finally:
        sleeper.send_signal(signal.SIGKILL)
        sleeper.wait()
    # its process gone, the same state is stale and replaced
    up.claim(State(str(folder)), {"boot_id": boot_id(), "processes": [], "mark": 1})
    assert State(str(folder)).load()["mark"] == 1
