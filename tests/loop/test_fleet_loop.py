"""Two robots on one bus: two firmware nodes (node ids 1 and 2), one plant
holding both robots, and two commanders, all real processes on vcan.

A frame for node 2 is ignored by node 1: each robot gets its own goal, and
robot 2 alone is then e-stopped; robot 1 drives to its goal regardless, and
each robot's logged setpoint is only ever its own.
"""

import math

import numpy as np
import pytest

from owmr import paths
from owmr import protocol as p
from owmr.commander import Commander
from owmr.lcmlog import read_states

from .conftest import firmware_cmd

pytestmark = pytest.mark.bus

DT = 0.01
STEPS = 1200
ACK_WINDOW = 10
START = {"R1": (0.0, 0.0, 0.0), "R2": (0.0, 6.0, 0.0)}
GOAL = {"R1": (3.0, 1.0, 0.5), "R2": (-2.0, 8.0, -0.5)}
ESTOP_STEP = 150  # robot 2 is e-stopped here, well before it could arrive


def test_two_robots_one_bus_each_node_hears_only_its_own(channel, bus, procs, tmp_path):
    log = str(tmp_path / "fleet.lcmlog")
    nodes = {"R1": 1, "R2": 2}
    for name, node in nodes.items():
        procs.start(f"firmware-{name}", firmware_cmd(channel, "--node-id", str(node), "--mode", "lockstep",
                                                     "--rate", "100"))
    robots = [f"--robot={n}:" + ",".join(f"{v:g}" for v in START[n]) for n in nodes]
    procs.start("plant", [paths.world_bin(), "--channel", channel, "--lcm-url", "none", "-q", "--dt", f"{DT:g}",
                          "--steps", str(STEPS), "--noise", "0", "--wait", "setpoint", "--wait-timeout", "60",
                          "--wait-status", "--wait-commander", "--ack-window", str(ACK_WINDOW),
                          "--commander-timeout", "30000", "--log", log, *robots])
    proto = p.Protocol()
    cmds = {n: Commander(bus, proto, fw_node=k) for n, k in nodes.items()}
    hb_steps = round(p.GEN_CYCLE_MS[p.HB_CMD] * 1e-3 / DT)
    syncs = 0
    estopped = False
    # The plant's heartbeat says its socket is open: a setpoint sent before it would be
    # heard by the firmware only, and the plant would wait for one in vain.
    hb_plant, plant_heard = proto.frame_id(p.HB_PLANT), False

    def pump(timeout):
        """Reads the bus; every Sync gets each commander's heartbeat (simulated time) and ack."""
        nonlocal syncs, estopped, plant_heard
        msg = bus.recv(timeout=timeout)
        if msg is None or msg.is_error_frame:
            return
        plant_heard = plant_heard or msg.arbitration_id == hb_plant
        if msg.arbitration_id == p.SYNC_ID and len(msg.data) == 1:
            if syncs == ESTOP_STEP and not estopped:
                cmds["R2"].estop()
                estopped = True
            for c in cmds.values():
                if syncs % hb_steps == 0:
                    c.send_heartbeat()
                c.ack(msg.data[0])
            syncs += 1
        for c in cmds.values():
            c._feed(msg)

    import time

    deadline = time.monotonic() + 60.0
    while not (plant_heard and all(c.hb_fw is not None for c in cmds.values())):
        assert time.monotonic() < deadline, "no heartbeat from both firmware nodes and the plant"
        procs.check_alive("plant")
        for c in cmds.values():
            c.send_heartbeat()
        pump(0.1)
    for name, c in cmds.items():
        c.start_node()
        c.mode(controller=p.CONTROLLER_BLS)
        c.goto(*GOAL[name])
    deadline = time.monotonic() + 600.0
    while procs.wait("plant", 0.0) is None:
        assert time.monotonic() < deadline, f"the fleet run did not end ({syncs} Syncs)"
        if syncs == 0:
            for c in cmds.values():
                c.send_heartbeat()
        pump(0.05)
    assert procs.wait("plant", 0.0) == 0, procs.tail("plant", 20)
    assert estopped

    s = {n: read_states(log, f"OWMR_PLANT_STATE_{n}") for n in nodes}
    for n in nodes:
        assert len(s[n]["t"]) == STEPS, n
        # Each robot's plant side saw only its own setpoint, from the first step on.
        assert s[n]["setpoint_valid"].all(), n
        np.testing.assert_allclose(s[n]["target_x"], GOAL[n][0], atol=1e-3)
        np.testing.assert_allclose(s[n]["target_y"], GOAL[n][1], atol=1e-3)
        np.testing.assert_allclose(s[n]["x"][0], START[n][0], atol=1e-9)
        np.testing.assert_allclose(s[n]["y"][0], START[n][1], atol=1e-9)
    r1, r2 = s["R1"], s["R2"]
    # Robot 1 was not stopped by robot 2's e-stop: it reaches its goal.
    d1 = math.hypot(r1["x"][-1] - GOAL["R1"][0], r1["y"][-1] - GOAL["R1"][1])
    assert d1 < 0.05, f"robot 1 ended {d1:.3f} m from its goal"
    # Robot 2 was: its wheel commands are zero a few steps after the e-stop
    # (the commander sends it on Sync ESTOP_STEP; the window lets the plant be
    # up to ACK_WINDOW steps ahead), and it stays short of its goal.
    after = ESTOP_STEP + ACK_WINDOW + 5
    assert np.max(np.abs(r2["wheel_cmd"][after:])) == 0.0
    assert np.max(np.abs(r2["wheel_cmd"][:ESTOP_STEP])) > 1.0, "robot 2 never drove before the e-stop"
    d2 = math.hypot(r2["x"][-1] - GOAL["R2"][0], r2["y"][-1] - GOAL["R2"][1])
    assert d2 > 0.5, "robot 2 arrived although it was e-stopped"
    # The firmware state each robot's plant side logged: robot 2 left OPERATIONAL, robot 1 did not.
    assert (r1["fw_state"][after:] == p.NodeState.OPERATIONAL).all()
    assert (r2["fw_state"][after:] != p.NodeState.OPERATIONAL).all()
