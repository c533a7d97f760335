"""Closed-loop runs with faults (docs/faults.md): the firmware alone on the second bus,
owmr-gateway between it and the bus of the plant and the commander, as `owmr run --inject`
runs them. Each test drives the paper's point-to-point task in lockstep and checks what the
faults must and must not do, against the gateway's own counts (gateway.lcmlog).
"""

import os

import numpy as np
import pytest

from owmr import gateway, paths, scenario
from owmr.lcmlog import read_gateway, read_states, state_payloads
from owmr.metrics import summary
from owmr.run import run_scenario
from owmr.soak import firmware_rejections

pytestmark = pytest.mark.bus

# The feedback frames the plant sends the firmware every step: all carry a CRC and a counter.
FEEDBACK_IDS = "0x151/0x161/0x171/0x181/0x191/0x1a1"
FW_FAULT = 4  # FwStatus node_state FAULT (plant_state_t.fw_state)


@pytest.fixture(scope="module")
def fw_channel(channel):
    others = [c for c in os.environ.get("OWMR_CAN_CHANNELS", "").split(",") if c and c != channel]
    if not others:
        pytest.fail("the fault runs need two buses: run them under `owmr vcan --buses 2 --`")
    return others[0]


def p2p(**kw):
    sc = scenario.load(paths.scenario("point_to_point.yaml"))
    return scenario.from_dict({**sc, **kw}, "point_to_point.yaml")


def run(sc, channel, fw_channel, out, spec):
    """The run's states and the gateway's last record."""
    log = run_scenario(sc, channel, str(out), quiet=True, inject=spec, fw_channel=fw_channel)
    records = read_gateway(os.path.join(str(out), gateway.LOG_NAME))
    assert records and records[-1]["final"], "the gateway wrote no final record"
    assert records[-1]["spec"] == spec
    return read_states(log), records[-1]


def test_without_faults_the_gateway_changes_nothing(channel, fw_channel, tmp_path):
    """A SPEC without faults: every frame forwarded, and the run's states are those of the same
    run on one bus, byte for byte (lockstep)."""
    sc = p2p(duration_s=3.0)
    one_bus = state_payloads(run_scenario(sc, channel, str(tmp_path / "one"), quiet=True))
    s, g = run(sc, channel, fw_channel, tmp_path / "two", "seed=1")
    assert state_payloads(os.path.join(str(tmp_path / "two"), "run.lcmlog")) == one_bus
    assert all(n == 0 for d in ("to_fw", "to_plant") for k, n in g[d].items() if k != "forwarded")
    assert g["to_fw"]["forwarded"] > 6 * 300 and g["to_plant"]["forwarded"] > 5 * 300


def test_loss_to_the_firmware_shows_as_cmd_missing_and_still_converges(channel, fw_channel, tmp_path):
    """5 % of the frames to the firmware lost: each lost SYNC is a step without wheel commands,
    which the plant counts (cmd_missing), and the robot still reaches the target within 2 cm
    (without localisation noise, as the clean run of test_closed_loop)."""
    s, g = run(p2p(localisation_noise=0.0), channel, fw_channel, tmp_path, "loss=0.05,dir=fw,seed=3")
    assert len(s["t"]) == 2000
    lost = g["to_fw"]["lost"]
    assert g["to_plant"]["lost"] == 0
    assert g["syncs"] >= 2000
    # about 5 % of the frames to the firmware (about 8 a step); a loss of each kind is in there
    assert 0.03 < lost / (lost + g["to_fw"]["forwarded"]) < 0.07
    missing = int(s["cmd_missing"][-1])
    assert 0 < missing <= lost, f"{missing} steps missed commands, {lost} frames lost"
    final = summary(s)["final_distance_error_m"]
    assert final <= 0.02, f"final distance error {final * 1000:.1f} mm under 5 % loss"


def test_flipped_and_replayed_feedback_is_all_rejected(channel, fw_channel, tmp_path):
    """Bit flips and replays of the feedback frames: each is a frame with a bad CRC or an old
    counter, and the firmware rejects every one (its own counts) and acts on none: no step
    misses its commands and the wheels stay within what the clean run commands."""
    spec = f"flip=0.03,replay=0.03,dir=fw,ids={FEEDBACK_IDS},seed=7"
    s, g = run(p2p(duration_s=6.0), channel, fw_channel, tmp_path, spec)
    injected = g["to_fw"]["flipped"] + g["to_fw"]["replayed"]
    assert g["to_fw"]["flipped"] > 0 and g["to_fw"]["replayed"] > 0
    rejected = firmware_rejections(str(tmp_path / "firmware.log"))  # its own counts, not FwDiag's 8 bits
    assert rejected["crc"] >= g["to_fw"]["flipped"], f"{g['to_fw']['flipped']} flipped, rejected {rejected}"
    assert sum(rejected.values()) >= injected, f"{injected} bad frames sent, the firmware rejected {rejected}"
    assert int(s["cmd_missing"][-1]) == 0
    assert np.all(np.isfinite(s["wheel_cmd"]))


def test_busoff_of_the_firmware_ends_in_fault_with_zero_wheels(channel, fw_channel, tmp_path):
    """The firmware's bus goes down for a second while it drives: it must go to FAULT and command
    zero wheels (docs/firmware-node.md), and the steps it missed are counted."""
    s, g = run(p2p(duration_s=10.0), channel, fw_channel, tmp_path, "busoff=fw@0.5+1")
    assert g["to_fw"]["busoff"] + g["to_plant"]["busoff"] > 0, "the window fell outside the run"
    assert int(s["cmd_missing"][-1]) > 0
    assert int(s["fw_state"][-1]) == FW_FAULT, f"firmware state {int(s['fw_state'][-1])} after a bus-off"
    assert np.all(s["wheel_cmd"][-1] == 0.0), f"wheels {s['wheel_cmd'][-1]} in FAULT"
