"""owmr soak's campaigns and invariant checks on states made here (no bus): the SPECs are
fixed by their seeds and valid for the gateway, and each invariant fails when it should."""

import subprocess
import sys

import numpy as np
import pytest

from owmr import paths, soak


def states(n=100, dt=0.01):
    """A robot standing at the goal (1, 0): every invariant holds."""
    s = {"t": np.arange(n) * dt, "dt": np.full(n, dt), "fw_state": np.full(n, soak.FW_OPERATIONAL, np.int8),
         "fw_faults": np.zeros(n, np.int32), "fw_rejected": np.zeros(n, np.int32),
         "cmd_missing": np.zeros(n, np.int32), "wheel_cmd": np.zeros((n, 4)), "sync_counter": np.arange(n) % 240 + 1,
         "setpoint_valid": np.ones(n, bool), "x_meas": np.ones(n), "y_meas": np.zeros(n)}
    for k in ("x", "y", "theta", "target_x", "target_y", "target_theta"):
        s[k] = np.zeros(n)
    s["x"][:] = s["target_x"][:] = 1.0
    return s


REJ = {"crc": 0, "repeat": 0, "jump": 0, "dlc": 0, "invalid": 0}


def counts(**kw):
    kinds = ("forwarded", "lost", "flipped", "replayed")
    return {"to_fw": {k: kw.get(k, 0) for k in kinds}, "to_plant": {k: 0 for k in kinds}}


def test_campaigns_are_fixed_by_their_seeds_and_the_gateway_takes_them():
    first = soak.campaign_spec(1, True)
    assert first.startswith("loss=0.2,dir=fw,ids=") and first.endswith(",seed=1") and first.count("=") == 4
    specs = [soak.campaign_spec(seed, False) for seed in soak.SEEDS]
    assert specs == [soak.campaign_spec(seed, False) for seed in soak.SEEDS]
    assert len(set(specs)) == len(specs)
    for spec in [first] + specs:
        assert "dir=fw" in spec
        loss = float(spec.split("loss=")[1].split(",")[0])
        assert 0.0 <= loss <= soak.MAX_CONVERGING_LOSS
        r = subprocess.run([paths.gateway_bin(), "--check", "--inject", spec], capture_output=True, text=True)
        assert r.returncode == 0, f"{spec}: {r.stderr}"


def test_a_clean_campaign_passes():
    row = soak.check("loss=0.1,seed=1", states(), counts(forwarded=10), [], [(5, 0.0)], (1.0, 0.0), REJ)
    assert row["failed"] == [] and row["stops"] == 0 and row["worst_stop_s"] is None


def test_a_fault_whose_wheels_stop_in_the_same_step_passes_and_a_late_one_fails():
    s = states()
    s["wheel_cmd"][:] = 5.0
    s["fw_state"][50:] = soak.FW_FAULT
    s["wheel_cmd"][50:] = 0.0
    row = soak.check("seed=1", s, counts(), [], [], (1.0, 0.0), REJ)
    assert row["failed"] == [] and row["stops"] == 1 and row["worst_stop_s"] == 0.0
    s["wheel_cmd"][50:53] = 5.0  # three periods late
    row = soak.check("seed=1", s, counts(), [], [], (1.0, 0.0), REJ)
    assert row["worst_stop_s"] == pytest.approx(0.03)
    assert any("FAULT at step 50" in f for f in row["failed"])


def test_a_controlled_stop_may_take_its_ramp():
    s = states()
    s["wheel_cmd"][:50] = 4.0
    s["fw_faults"][50:] = soak.FAULT_TCMD
    ramp = np.maximum(0.0, 4.0 - soak.STOP_DECEL_RADS2 * 0.01 * np.arange(1, 51))
    s["wheel_cmd"][50:] = ramp[:, None]  # 4 rad/s at 40 rad/s^2: 0 after 10 periods
    row = soak.check("seed=1", s, counts(), [], [], (1.0, 0.0), REJ)
    assert row["failed"] == [], row["failed"]
    assert row["worst_stop_s"] == pytest.approx(0.09)


def test_commands_missing_for_the_drivers_timeout_must_leave_the_wheels_at_0():
    s = states()
    s["wheel_cmd"][:] = 2.0
    s["cmd_missing"][40:] = np.arange(1, 61)  # no commands from step 40 on, the wheels held
    row = soak.check("busoff=fw@1+1,seed=1", s, counts(), [], [], (1.0, 0.0), REJ)
    assert row["stop_kinds"] == ["no commands"]
    assert any("no commands at step 40: the wheels never reached 0" in f for f in row["failed"])
    s["wheel_cmd"][64:] = 0.0  # the driver's 250 ms watchdog: 0 from the 25th missing step on
    row = soak.check("busoff=fw@1+1,seed=1", s, counts(), [], [], (1.0, 0.0), REJ)
    assert row["failed"] == [] and row["worst_stop_s"] == pytest.approx(0.24)


def test_a_short_gap_in_the_commands_is_no_stop():
    s = states()
    s["wheel_cmd"][:] = 2.0
    s["cmd_missing"][40:] = np.minimum(np.arange(1, 61), 5)  # five steps missed, then commands again
    assert soak.check("seed=1", s, counts(), [], [], (1.0, 0.0), REJ)["stops"] == 0


def test_the_time_from_a_bus_off_to_zero_wheels_is_reported():
    s = states()
    s["wheel_cmd"][:60] = 2.0
    s["fw_state"][60:] = soak.FW_FAULT
    records = [{"fw_off": False, "plant_off": False, "babbling": False, "syncs": 10},
               {"fw_off": True, "plant_off": False, "babbling": False, "syncs": 56}]
    row = soak.check("busoff=fw@1+1,seed=1", s, counts(), records, [], (1.0, 0.0), REJ)
    assert row["busoff_step"] == 55 and row["busoff_to_zero_s"] == pytest.approx(0.05)
    assert row["failed"] == [] and row["stop_kinds"] == ["FAULT"]
    s["fw_state"][60:] = soak.FW_OPERATIONAL
    s["wheel_cmd"][60:] = 2.0  # the drive went on after it
    row = soak.check("busoff=fw@1+1,seed=1", s, counts(), records, [], (1.0, 0.0), REJ)
    assert row["busoff_to_zero_s"] is None and "held" in soak.table([(1, row)])[1]
    babble = [{**r, "fw_off": False, "babbling": r["fw_off"]} for r in records]
    assert soak.check("babble=fw@1+1,seed=1", s, counts(), babble, [], (1.0, 0.0), REJ)["busoff_step"] is None


def test_a_distance_to_another_target_is_a_setpoint_never_sent():
    s = states()
    telem = [(5, 0.0), (9, 0.01), (20, 3.0)]  # at step 19 the firmware is 3 m from its target
    row = soak.check("seed=1", s, counts(), [], telem, (1.0, 0.0), REJ)
    assert any("a setpoint that was never sent: step 19" in f for f in row["failed"])


def test_no_convergence_under_20_percent_loss_fails_and_above_it_is_not_asked():
    s = states()
    s["x"][:] = 1.05
    assert any("final error 50.0 mm" in f for f in soak.check("loss=0.2,seed=1", s, counts(), [], [],
                                                               (1.0, 0.0), REJ)["failed"])
    assert soak.check("loss=0.3,seed=1", s, counts(), [], [], (1.0, 0.0), REJ)["failed"] == []


def test_fewer_rejections_than_bad_frames_fail():
    rej = {**REJ, "crc": 4, "jump": 3}
    assert soak.check("seed=1", states(), counts(flipped=4, replayed=3), [], [], (1.0, 0.0), rej)["failed"] == []
    row = soak.check("seed=1", states(), counts(flipped=5, replayed=3), [], [], (1.0, 0.0), rej)
    assert row["failed"] == ["5 frames flipped, the firmware rejected 4 for their CRC",
                             "8 frames flipped or replayed, the firmware rejected 7"]


def test_the_firmwares_rejections_come_from_its_last_line(tmp_path):
    log = tmp_path / "firmware.log"
    log.write_text("owmr-fw: node 1 on vcan1\nowmr-fw: exit: 1624 steps, state OPERATIONAL, faults 0x00, "
                   "rejected crc 12 repeat 3346 jump 406 dlc 1 invalid 2, can errors 0\n")
    assert soak.firmware_rejections(str(log)) == {"crc": 12, "repeat": 3346, "jump": 406, "dlc": 1, "invalid": 2}
    log.write_text("owmr-fw: node 1 on vcan1\n")
    with pytest.raises(soak.OwmrError, match="no line of rejected frames"):
        soak.firmware_rejections(str(log))


def test_the_campaigns_act_on_the_frames_the_firmware_receives():
    ids = soak.firmware_ids()
    assert 0x080 in ids and 0x191 in ids and 0x711 in ids  # SYNC, PoseFbPos, HbCmd
    assert 0x1b1 not in ids and 0x111 not in ids and 0x77f not in ids  # CmdAck, WheelCmd1, HbPlant
    assert all(f"ids={'/'.join(f'0x{i:03x}' for i in ids)}" in soak.campaign_spec(seed, seed == 1)
               for seed in soak.SEEDS)


def test_the_table_has_a_row_per_campaign():
    row = soak.check("loss=0.1,seed=1", states(), counts(lost=3), [], [], (1.0, 0.0), REJ)
    lines = soak.table([(1, row), (2, {**row, "faults": None, "stops": None, "final_error_m": None})])
    assert lines[0].split()[:5] == ["campaign", "faults", "stops", "worst", "stop"]
    assert lines[1].split()[:3] == ["1", "3", "0"] and lines[1].endswith("loss=0.1,seed=1")
    assert lines[2].split()[:3] == ["2", "-", "-"]


@pytest.mark.parametrize("args, says", [(["--seeds", "1,x"], "expected whole numbers"),
                                        (["--seeds", "1,1"], "distinct"),
                                        (["--duration", "nan"], "--duration")])
def test_bad_arguments(args, says):
    r = subprocess.run([sys.executable, "-m", "owmr.cli", "soak", *args, "--channel", "vcan0",
                        "--fw-channel", "vcan1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and says in r.stderr, r.stderr


def test_the_picture_has_a_row_per_campaign(tmp_path):
    s = states()
    s["wheel_cmd"][:50] = 3.0
    s["fw_state"][50:] = soak.FW_FAULT
    row = soak.check("seed=1", s, counts(), [], [], (1.0, 0.0), REJ)
    row["stop_steps"] = [50]
    path = soak.plot([(1, row, s), (2, {"failed": ["the run failed"]}, None)], str(tmp_path / "soak.png"))
    from PIL import Image

    with Image.open(path) as im:
        width, height = im.size
    assert width == 990 and height == int(2 * 2.2 * 90)
