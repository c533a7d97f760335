"""owmr-world with one robot (the plant) on a real (virtual) SocketCAN bus, against a scripted peer.

The peer plays the firmware's side of the lockstep protocol only: it answers
each SYNC with four WheelCmd frames carrying that SYNC's counter, and checks
every feedback frame with the Python E2E code (owmr.protocol, independent of
the plant's C). The closed loop with the real firmware is in tests/loop/.
Expected trajectories are computed here with numpy from the wheel commands.

Run inside the vcan runner: ``make suite-plant-bus``.
"""

import os
import subprocess
import threading
import time

import numpy as np
import pytest

pytestmark = pytest.mark.bus

can = pytest.importorskip("can")

from owmr import lcmlog  # noqa: E402
from owmr import protocol as p  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
PLANT = os.path.join(ROOT, "build", "host_sim", "owmr-world")
CHANNEL = os.environ.get("OWMR_CAN_CHANNEL", "vcan0")
R, r = 0.20, 0.05
ALPHA = np.radians([45, 135, 225, 315])
J = np.column_stack([-np.sin(ALPHA), np.cos(ALPHA), np.full(4, R)]) / r
FB_NAMES = ["WheelFb1", "WheelFb2", "WheelFb3", "WheelFb4", "PoseFbPos", "PoseFbHead"]


class Peer(threading.Thread):
    """Answers SYNC with wheel commands ``speeds(step)`` (rad/s, 4 values)."""

    def __init__(self, speeds, answer=lambda step: True, heartbeat=False, ack_every=0, finish_at=None,
                 status=False):
        """ack_every N > 0: also the commander, acknowledging the SYNCs in batches of N
        (CmdAck with finish on the SYNC of step finish_at)."""
        super().__init__(daemon=True)
        self.ack_every, self.finish_at, self.status = ack_every, finish_at, status
        self.unacked = []  # (step, counter) of SYNCs not acknowledged yet
        self.acked = -1
        self.lead = []     # per SYNC: how many steps it is ahead of the last acknowledged one
        self.proto = p.Protocol()
        self.speeds = speeds
        self.answer = answer
        self.heartbeat = heartbeat
        self.tx = {n: p.E2ETx(self.proto, n) for n in ["WheelCmd1", "WheelCmd2", "WheelCmd3", "WheelCmd4", "HbFw",
                                                      "CmdAck", "FwStatus"]}
        self.rx = p.E2EReceiver(self.proto)
        self.bus = can.Bus(interface="socketcan", channel=CHANNEL)
        self.stop = threading.Event()
        self.ready = threading.Event()
        self.syncs = []
        self.feedback = {n: [] for n in FB_NAMES}
        self.rejected = []
        self.heartbeats = 0

    def run(self):
        step = 0
        next_hb = time.monotonic()
        self.ready.set()
        try:
            while not self.stop.is_set():
                if self.heartbeat and time.monotonic() >= next_hb:
                    self.bus.send(self.tx["HbFw"].message({"nmt_state": 5, "node_state": 2}))
                    next_hb += 0.1
                msg = self.bus.recv(timeout=0.05)
                if msg is None or msg.is_error_frame:
                    continue
                if msg.arbitration_id == p.SYNC_ID:
                    counter = msg.data[0]
                    self.syncs.append(counter)
                    if self.answer(step):
                        w = self.speeds(step)
                        for i in range(4):
                            self.bus.send(self.tx[f"WheelCmd{i + 1}"].message(
                                {"speed": float(w[i]), "sync_counter": counter, "node_state": 2}))
                    if self.status and self.answer(step):  # the firmware's FwStatus, after its commands
                        self.bus.send(self.tx["FwStatus"].message(
                            {"node_state": 2, "controller": 1, "enabled": 1, "setpoint_valid": 1,
                             "faults": step % 7, "overruns": 0, "tx_drops": 0, "version_minor": 0,
                             "version_major": 1, "stopping": 0, "lockstep": 1}))
                    if self.ack_every:
                        self.lead.append(step - self.acked)
                        self.unacked.append((step, counter))
                        if len(self.unacked) == self.ack_every:
                            for s, c in self.unacked:
                                self.bus.send(self.tx["CmdAck"].message(
                                    {"sync_counter": c, "finish": int(s == self.finish_at)}))
                            self.acked = self.unacked[-1][0]
                            self.unacked = []
                    step += 1
                    continue
                name, values, status = self.rx.feed(msg.arbitration_id, msg.data)
                if name == "HbPlant":
                    self.heartbeats += 1
                elif name in self.feedback:
                    if values is None:
                        self.rejected.append((name, status))
                    else:
                        self.feedback[name].append(values)
        finally:
            self.bus.shutdown()


def run_plant(tmp_path, *args, peer=None, name="run", timeout=240):
    log = tmp_path / f"{name}.lcmlog"
    cmd = [PLANT, "--channel", CHANNEL, "--lcm-url", "none", "--log", str(log), *args]
    if "--timeout" not in args:
        cmd += ["--timeout", "10000"]  # a slow emulated guest, not a test of speed
    if peer is not None:
        peer.start()
        peer.ready.wait(5)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    finally:
        if peer is not None:
            peer.stop.set()
            peer.join(5)
    return proc, log


def quantised(w):
    return np.round(np.asarray(w) / 0.002) * 0.002


def test_lockstep_straight_drive_matches_numpy(tmp_path):
    v = np.array([0.8, -0.3, 0.0])  # body frame, no rotation
    w = quantised(J @ v)
    v_sent = np.linalg.pinv(J) @ w
    peer = Peer(lambda step: w)
    n, dt, tau, theta0 = 250, 0.01, 0.05, 0.3
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", str(n), "--dt", str(dt), "--tau", str(tau),
                          "--cpr", "0", "--noise", "0", "--start", f"1.0,2.0,{theta0}", peer=peer)
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    assert list(s["step"]) == list(range(n))
    np.testing.assert_allclose(s["t"], np.arange(n) * dt, atol=1e-12)
    # SYNC counters 1, 2, ... as sent, and each record names its SYNC
    assert peer.syncs == [k % 240 + 1 for k in range(n)]  # 1..240, wrapping
    assert list(s["sync_counter"]) == peer.syncs
    np.testing.assert_allclose(s["wheel_cmd"], np.tile(w, (n, 1)), atol=1e-12)
    assert not s["cmd_missing"].any() and not s["rx_rejected"].any()
    # every feedback frame passed the Python E2E check, one of each per step
    assert peer.rejected == []
    assert all(len(peer.feedback[name]) == n for name in FB_NAMES)
    # numpy: the body velocity follows a first-order lag; the pose moves along the
    # rotated body velocity by |v| (t - tau (1 - e^(-t/tau)))
    t = s["t"]
    dist = t - tau * (1 - np.exp(-t / tau))
    c, sn = np.cos(theta0), np.sin(theta0)
    x = 1.0 + (c * v_sent[0] - sn * v_sent[1]) * dist
    y = 2.0 + (sn * v_sent[0] + c * v_sent[1]) * dist
    np.testing.assert_allclose(s["x"], x, atol=1e-9)
    np.testing.assert_allclose(s["y"], y, atol=1e-9)
    np.testing.assert_allclose(s["theta"], theta0 + v_sent[2] * t, atol=1e-9)
    np.testing.assert_allclose(s["wheel_actual"], np.outer(1 - np.exp(-t / tau), w), atol=1e-9)
    # without noise the pose feedback is the true pose, to the frames' 1 mm / 1 mrad
    fx = np.array([f["x"] for f in peer.feedback["PoseFbPos"]])
    fth = np.array([f["theta"] for f in peer.feedback["PoseFbHead"]])
    np.testing.assert_allclose(fx, s["x"], atol=0.0005 + 1e-9)
    np.testing.assert_allclose(fth, s["theta"], atol=0.0005 + 1e-9)
    assert [f["sample_id"] for f in peer.feedback["PoseFbPos"]] == [k % 256 for k in range(n)]


def test_lockstep_rotation_and_encoder(tmp_path):
    v = np.array([0.0, 0.0, 1.5])
    w = quantised(J @ v)
    peer = Peer(lambda step: w)
    n, dt, cpr = 100, 0.01, 1000
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", str(n), "--tau", "0", "--cpr", str(cpr),
                          "--noise", "0", peer=peer)
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    wz = (np.linalg.pinv(J) @ w)[2]
    # the command of record k acts from t_k: theta_k = wz * k * dt
    np.testing.assert_allclose(s["theta"], wz * s["t"], atol=1e-9)
    np.testing.assert_allclose(s["x"], 0.0, atol=1e-9)
    # encoder: floor of the wheel angle in counts; 16 bits on the bus
    angle = np.outer(s["t"], w)
    np.testing.assert_array_equal(s["encoder"], np.floor(angle * cpr / (2 * np.pi) + 1e-9).astype(np.int64))
    enc_bus = np.array([f["encoder"] for f in peer.feedback["WheelFb1"]])
    np.testing.assert_array_equal(enc_bus, s["encoder"][:, 0] % 65536)


def test_same_seed_same_states_other_seed_other_noise(tmp_path):
    def speeds(step):
        return quantised(J @ np.array([0.5 * np.cos(0.01 * step), 0.4, 0.2]))

    runs = []
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "60", "--seed", str(seed),
                              peer=Peer(speeds), name=name)
        assert proc.returncode == 0, proc.stderr
        runs.append(log)
    a, b, c = (lcmlog.state_payloads(str(x)) for x in runs)
    assert len(a) == 60
    assert a == b
    sa, sc = lcmlog.read_states(str(runs[0])), lcmlog.read_states(str(runs[2]))
    np.testing.assert_array_equal(sa["x"], sc["x"])  # noise does not act on the truth
    assert np.any(sa["x_meas"] != sc["x_meas"])


def test_noise_level_on_the_bus(tmp_path):
    """3% localisation noise: the pose feedback error over the true pose has a
    standard deviation of 3% of the displacement from the start, per axis."""
    v = np.array([1.0, 0.0, 0.0])
    w = quantised(J @ v)
    n = 150
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", str(n), "--dt", "0.02", "--noise", "0.03", "--tau", "0",
                          "--seed", "3", peer=Peer(lambda step: w))
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    k = s["x"] > 0.3
    z = (s["x_meas"][k] - s["x"][k]) / (0.03 * s["x"][k])
    assert len(z) > 120
    assert 0.78 < np.std(z) < 1.22  # n > 120: sd of the sd estimate about 6%
    assert abs(np.mean(z)) < 0.2
    np.testing.assert_allclose(s["y_meas"], s["y"], atol=1e-12)  # (almost) no displacement along y: no noise


def test_timeout_is_an_error_not_a_hang(tmp_path):
    w = np.zeros(4)
    peer = Peer(lambda step: w, answer=lambda step: step < 5)
    t0 = time.monotonic()
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "100", "--timeout", "3000", peer=peer)
    assert time.monotonic() - t0 < 60
    assert proc.returncode == 3
    assert "SYNC 6" in proc.stderr and CHANNEL in proc.stderr
    assert len(lcmlog.read_states(str(log))["t"]) == 5  # the answered steps were logged


def test_missing_commands_can_be_held(tmp_path):
    w = quantised(J @ np.array([0.5, 0.0, 0.0]))
    peer = Peer(lambda step: w, answer=lambda step: step % 10 != 9)
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "50", "--timeout", "2000",
                          "--max-missing", "10", peer=peer)
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    assert s["cmd_missing"][-1] == 5
    np.testing.assert_allclose(s["wheel_cmd"][-1], w)  # held


def test_lockstep_wheel_timeout_stops_a_wheel_whose_commands_stopped(tmp_path):
    """The motor driver's watchdog in simulated time: commands stop after step 9; --wheel-timeout
    50 ms at dt 0.01 is 5 steps, so steps 10..13 hold the last command and step 14 on is 0, as a
    real driver stops. Every missing step is counted (cmd_missing), each wheel expired once."""
    w = quantised(J @ np.array([0.5, 0.0, 0.0]))
    peer = Peer(lambda step: w, answer=lambda step: step < 10)
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "20", "--dt", "0.01", "--timeout", "1000",
                          "--max-missing", "20", "--wheel-timeout", "50", peer=peer)
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    assert s["cmd_missing"][-1] == 10
    for k in range(10, 14):
        np.testing.assert_allclose(s["wheel_cmd"][k], w, err_msg=f"step {k}: held within the timeout")
    assert not s["wheel_cmd"][14:].any(), "a wheel kept its command past the timeout"
    assert "wheel commands expired 4" in proc.stderr


def test_ack_window_bounds_the_lead_and_ends_on_a_fixed_step(tmp_path):
    """--ack-window 5: the plant never runs more than 5 SYNCs ahead of the CmdAcks, however
    late they come, and a finish in the ack of step 20 ends the run after step 20 + 5 - 1."""
    w = quantised(J @ np.array([0.2, 0.0, 0.0]))
    peer = Peer(lambda step: w, ack_every=5, finish_at=20)
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "200", "--wait-commander",
                          "--ack-window", "5", "--commander-timeout", "30000", peer=peer)
    assert proc.returncode == 0, proc.stderr
    assert "finished by the commander" in proc.stderr
    assert len(lcmlog.read_states(str(log))["t"]) == 25
    assert max(peer.lead) == 5 and peer.lead.count(5) >= 4


def test_ack_window_of_one_waits_for_every_ack(tmp_path):
    peer = Peer(lambda step: np.zeros(4), ack_every=1, finish_at=7)
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "100", "--wait-commander", peer=peer)
    assert proc.returncode == 0, proc.stderr
    assert len(lcmlog.read_states(str(log))["t"]) == 8
    assert max(peer.lead) == 1


def test_a_missing_ack_ends_the_run_with_an_error_naming_the_step(tmp_path):
    peer = Peer(lambda step: np.zeros(4), ack_every=0)
    proc, _ = run_plant(tmp_path, "--wait", "none", "--steps", "100", "--wait-commander",
                        "--ack-window", "3", "--commander-timeout", "500", peer=peer)
    assert proc.returncode == 3
    assert "step 0: no commander acknowledgement (CmdAck) of SYNC 1 from node 17" in proc.stderr


@pytest.mark.parametrize("bad", ["0", "121", "x"])
def test_ack_window_out_of_range_is_a_usage_error(tmp_path, bad):
    proc, _ = run_plant(tmp_path, "--ack-window", bad)
    assert proc.returncode == 2 and "ack-window" in proc.stderr


def test_wait_status_logs_the_status_of_each_step(tmp_path):
    """--wait-status: the state of step k carries the FwStatus sent after the commands of SYNC k."""
    peer = Peer(lambda step: np.zeros(4), status=True)
    proc, log = run_plant(tmp_path, "--wait", "none", "--steps", "40", "--wait-status", peer=peer)
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    assert (s["fw_controller"] == 1).all()
    assert list(s["fw_faults"]) == [k % 7 for k in range(40)]


def test_wait_status_without_a_status_is_an_error(tmp_path):
    peer = Peer(lambda step: np.zeros(4))
    proc, _ = run_plant(tmp_path, "--wait", "none", "--steps", "40", "--wait-status", "--timeout", "500",
                        peer=peer)
    assert proc.returncode == 3
    assert "step 0: no FwStatus from node 1 after the wheel commands of SYNC 1" in proc.stderr


def test_waits_for_firmware_heartbeat(tmp_path):
    proc, _ = run_plant(tmp_path, "--wait", "fw", "--wait-timeout", "0.5", "--steps", "5")
    assert proc.returncode == 3
    assert "heartbeat" in proc.stderr
    w = np.zeros(4)
    peer = Peer(lambda step: w, heartbeat=True)
    proc, log = run_plant(tmp_path, "--wait", "operational", "--wait-timeout", "5", "--steps", "30",
                          peer=peer, name="hb")
    assert proc.returncode == 0, proc.stderr
    s = lcmlog.read_states(str(log))
    assert (s["fw_nmt_state"] == p.NmtState.OPERATIONAL).all() and (s["fw_state"] == p.NodeState.OPERATIONAL).all()
    assert peer.heartbeats >= 1


def test_setpoint_from_the_bus_is_in_the_state(tmp_path):
    proto = p.Protocol()
    w = np.zeros(4)
    peer = Peer(lambda step: w)
    bus = can.Bus(interface="socketcan", channel=CHANNEL)
    try:
        log = tmp_path / "sp.lcmlog"
        plant = subprocess.Popen([PLANT, "--channel", CHANNEL, "--lcm-url", "none", "--log", str(log),
                                  "--wait", "setpoint", "--wait-timeout", "10", "--steps", "20"],
                                 stderr=subprocess.PIPE, text=True)
        peer.heartbeat = True
        peer.start()
        deadline = time.monotonic() + 20
        while peer.heartbeats < 2 and time.monotonic() < deadline:  # the plant is up and waiting
            time.sleep(0.05)
        assert plant.poll() is None  # still waiting: no setpoint yet
        bus.send(proto.can_message("PoseSpPos", {"x": 12.0, "y": 11.0, "setpoint_id": 4}, counter=0))
        bus.send(proto.can_message("PoseSpHead", {"theta": 2.094, "setpoint_id": 4}, counter=0))
        bus.send(proto.can_message("VelFf", {"vx": 0.1, "vy": -0.2, "omega": 0.0}, counter=0))
        # a corrupted frame is rejected and counted
        bad = bytearray(proto.encode("VelFf", {"vx": 9.0, "vy": 0.0, "omega": 0.0}, counter=1))
        bad[-1] ^= 0x55
        bus.send(can.Message(arbitration_id=proto.frame_id("VelFf"), data=bad, is_extended_id=False))
        # The setpoint alone does not start the steps: the firmware has not said it holds one.
        time.sleep(1.0)
        assert plant.poll() is None
        bus.send(peer.tx["FwStatus"].message(
            {"node_state": 2, "controller": 1, "enabled": 1, "setpoint_valid": 1, "faults": 0, "overruns": 0,
             "tx_drops": 0, "version_minor": 0, "version_major": 1, "stopping": 0, "lockstep": 1}))
        _, err = plant.communicate(timeout=30)
        assert plant.returncode == 0, err
    finally:
        peer.stop.set()
        peer.join(5)
        bus.shutdown()
    s = lcmlog.read_states(str(log))
    assert s["setpoint_valid"].all()
    np.testing.assert_allclose([s["target_x"][-1], s["target_y"][-1], s["target_theta"][-1]], [12.0, 11.0, 2.094])
    np.testing.assert_allclose([s["target_vx"][-1], s["target_vy"][-1]], [0.1, -0.2])
    assert s["rx_rejected"][-1] == 1


def test_missing_interface_is_named(tmp_path):
    proc = subprocess.run([PLANT, "--channel", "nosuchcan0", "--lcm-url", "none"], capture_output=True, text=True,
                          timeout=10)
    assert proc.returncode == 1
    assert "'nosuchcan0' not found" in proc.stderr


def test_live_lcm_publishing(tmp_path):
    import lcm

    from owmr.lcm_types import plant_state_t

    got = []
    lc = lcm.LCM("udpm://239.255.76.67:7667?ttl=0")
    lc.subscribe("OWMR_PLANT_STATE", lambda ch, data: got.append(plant_state_t.decode(data)))
    w = np.zeros(4)
    peer = Peer(lambda step: w)
    peer.start()
    peer.ready.wait(5)
    plant = subprocess.Popen([PLANT, "--channel", CHANNEL, "--wait", "none", "--steps", "50",
                              "--timeout", "10000"], stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 20
        while len(got) < 50 and time.monotonic() < deadline:
            lc.handle_timeout(100)
        plant.communicate(timeout=20)
    finally:
        peer.stop.set()
        peer.join(5)
    assert plant.returncode == 0
    assert [m.step for m in got] == list(range(50))


def test_unwritable_log_is_a_clear_error(tmp_path):
    bad = tmp_path / "no" / "such" / "dir" / "run.lcmlog"
    proc = subprocess.run([PLANT, "--channel", CHANNEL, "--lcm-url", "none", "--log", str(bad), "--wait", "none"],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 1
    assert "cannot write the log" in proc.stderr and str(bad) in proc.stderr
