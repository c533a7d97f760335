"""owmr-planner on a real (virtual) CAN bus with the firmware node and the
plant in lockstep: it starts the firmware, sends sub-goals as pose
setpoints with correct E2E fields, replans around an obstacle its simulated
LiDAR sees, reaches the goal and logs its plans and sub-goals on LCM.

Marked ``bus``: runs under ``owmr vcan`` (make suite-planner-bus)."""

import math
import os
import subprocess
import time

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir))
PLANNER = os.path.join(ROOT, "build", "host_sim", "owmr-planner")
PLANT = os.path.join(ROOT, "build", "host_sim", "owmr-plant")
FW = os.path.join(ROOT, "build", "host", "owmr-fw")
WAREHOUSE = os.path.join(ROOT, "host_sim", "maps", "warehouse.yaml")

pytestmark = pytest.mark.bus

SCENARIO = """map: {map}
start: [12.0, 22.0, 0.0]
goal: [16.0, 27.0, 0.0]
robot_radius: 0.3
sensor: {{range: 1.5, resolution_deg: 5}}
planner: {{method: hybrid, scale: 1, search: jps, goal_tolerance: 0.15}}
obstacles:
  - {{shape: circle, center: [{ox}, {oy}], radius: 0.4, appear: 0}}
"""


@pytest.fixture
def channel():
    ch = os.environ.get("OWMR_CAN_CHANNEL")
    if not ch:
        pytest.fail("OWMR_CAN_CHANNEL is not set: run under `owmr vcan --`")
    return ch


def read_log(path):
    import lcm

    out = {}
    for ev in lcm.EventLog(path, "r"):
        out.setdefault(ev.channel, []).append(ev.data)
    return out


def test_planner_drives_the_loop_to_the_goal(tmp_path, channel):
    for b in (PLANNER, PLANT, FW):
        assert os.access(b, os.X_OK), f"{b} is not built"
    # An obstacle on the straight line from start to goal, there from t = 0.
    sc = tmp_path / "bus.yaml"
    sc.write_text(SCENARIO.format(map=WAREHOUSE, ox=14.0, oy=24.5))
    log = tmp_path / "planner.lcmlog"
    fw = subprocess.Popen([FW, "--channel", channel, "--mode", "lockstep", "--controller", "bls",
                           "--rate", "100"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    plant = subprocess.Popen([PLANT, "--channel", channel, "--mode", "lockstep", "--dt", "0.01",
                              "--duration", "60", "--noise", "0", "--start", "12,22,0", "--wait", "setpoint",
                              "--wait-timeout", "60", "--lcm-url", "none", "-q"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        p = subprocess.run([PLANNER, "--channel", channel, "--scenario", str(sc), "--lockstep", "--dt", "0.01",
                            "--timeout", "240", "--lcm-url", f"file://{log}?mode=w"],
                           capture_output=True, text=True, timeout=300)
    finally:
        for proc in (plant, fw):
            proc.terminate()
        for proc in (plant, fw):
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
    assert p.returncode == 0, p.stderr
    assert "goal reached" in p.stderr
    # Frames may be lost while the planner thinks (lockstep does not wait for
    # it), which shows as counter jumps; never as a bad CRC or DLC.
    assert "(crc 0, dlc 0," in p.stderr, p.stderr
    ev = read_log(str(log))
    from owmr.lcm_types import plan_t, subgoal_t

    plans = [plan_t.decode(d) for d in ev.get("OWMR_PLAN", [])]
    subgoals = [subgoal_t.decode(d) for d in ev.get("OWMR_SUBGOAL", [])]
    assert len(plans) >= 1 and plans[0].status == 0 and plans[0].n > 0
    assert len(subgoals) >= 2
    last = subgoals[-1]
    assert (last.x, last.y) == (16.0, 27.0)
    # No sub-goal inside the obstacle's body plus the robot radius.
    for s in subgoals:
        assert math.dist((s.x, s.y), (14.0, 24.5)) > 0.4 + 0.3
