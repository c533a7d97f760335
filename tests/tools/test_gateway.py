"""owmr-gateway and `owmr run --inject` without a bus (docs/faults.md): the SPEC's account
and its refusals through both, the command line's refusals, and the counts' log read back.
The runs with faults on a bus are tests/loop/test_faults_loop.py."""

import os
import subprocess
import sys

import pytest

from owmr import gateway, paths
from owmr.lcmlog import GATEWAY_CHANNEL, read_gateway

P2P = paths.scenario("point_to_point.yaml")


def gw(*args):
    return subprocess.run([paths.gateway_bin(), *args], capture_output=True, text=True, timeout=30)


def owmr(*args, env=None):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True,
                          env=env, timeout=60)


def test_check_gives_an_account_of_each_fault():
    r = gw("--check", "--inject", "loss=0.2,dup=0.01,delay=0.1:3,busoff=fw@2+1,babble=plant@1+0.5,"
           "ids=0x191/0x1a1,dir=fw,seed=3")
    assert r.returncode == 0, r.stderr
    text = r.stdout
    for part in ("seed 3", "loss 0.2", "dup 0.01", "delay 0.1 for 3 SYNCs", "to fw with ids 0x191/0x1A1",
                 "bus-off on the fw bus from 2.000 s for 1.000 s", "babbler on the plant bus from 1.000 s",
                 "id 0x001, 9009 frames/s at 1000000 bit/s"):
        assert part in text, f"{part!r} not in {text!r}"


def test_check_names_no_fault_for_a_seed_alone():
    r = gw("--check", "--inject", "seed=5")
    assert r.returncode == 0 and "no fault" in r.stdout


def test_the_babblers_rate_follows_the_bit_rate():
    r = gw("--check", "--bitrate", "500000", "--inject", "babble=fw@0+1")
    assert r.returncode == 0 and f"{500000 // 111} frames/s at 500000 bit/s" in r.stdout


@pytest.mark.parametrize("spec, says", [
    ("loss=1.5", "loss=1.5: expected a probability"),
    ("lose=0.1", "unknown fault 'lose'"),
    ("busoff=fw@1", "expected SIDE@START+LENGTH"),
    ("delay=0.1", "expected P:N"),
    ("loss=0.1,loss=0.2", "given twice"),
    ("", "empty SPEC"),
])
def test_a_bad_spec_is_a_usage_error_in_the_gateway_and_in_owmr_run(spec, says):
    r = gw("--check", "--inject", spec)
    assert r.returncode == 2 and "owmr-gateway: error: --inject: " in r.stderr and says in r.stderr, r.stderr
    r = owmr("run", P2P, "--inject", spec, "--channel", "vcan0", "--fw-channel", "vcan1")
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("error: --inject: ") and says in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("args, says", [
    ([], "--inject SPEC is required"),
    (["--inject", "seed=1"], "--fw-channel and --plant-channel are required"),
    (["--inject", "seed=1", "--fw-channel", "vcan0", "--plant-channel", "vcan0"], "must differ"),
    (["--inject", "seed=1", "--fw-channel", "x" * 16, "--plant-channel", "vcan0"], "1..15 characters"),
    (["--check", "--inject", "seed=1", "--bitrate", "2000000"], "--bitrate must be"),
    (["--check", "--inject", "seed=1", "stray"], "unexpected argument 'stray'"),
])
def test_the_gateways_bad_command_lines(args, says):
    r = gw(*args)
    assert r.returncode == 2 and says in r.stderr, r.stderr
    assert "Usage: owmr-gateway" in r.stderr


def test_owmr_run_refuses_inject_where_it_has_no_meaning():
    r = owmr("run", P2P, "--inject", "loss=0.1", "--transport", "sil")
    assert r.returncode == 2 and "--inject runs a one-robot scenario" in r.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("OWMR_CAN_CHANNELS", "OWMR_CAN_CHANNEL")}
    r = owmr("run", P2P, "--inject", "loss=0.1", "--channel", "vcan0", env=env)
    assert r.returncode == 2 and "--inject needs a second CAN bus" in r.stderr
    r = owmr("run", P2P, "--inject", "loss=0.1", "--channel", "vcan0", "--fw-channel", "vcan0")
    assert r.returncode == 2 and "must not be the plant's" in r.stderr


def test_the_firmwares_bus_is_the_first_other_channel(monkeypatch):
    monkeypatch.setenv("OWMR_CAN_CHANNELS", "vcan0,vcan1,vcan2")
    assert gateway.firmware_channel(None, "vcan0") == "vcan1"
    assert gateway.firmware_channel(None, "vcan1") == "vcan0"
    assert gateway.firmware_channel("vcan2", "vcan0") == "vcan2"


def test_the_gateway_on_a_missing_interface_fails_clearly():
    r = gw("--fw-channel", "owmrnosuch0", "--plant-channel", "owmrnosuch1", "--inject", "seed=1")
    assert r.returncode == 1
    assert "owmr-gateway: error:" in r.stderr and "owmrnosuch0" in r.stderr


def _write_records(path, records):
    import lcm
    from owmr_lcmtypes.owmr import gateway_stats_t

    log = lcm.EventLog(str(path), "w", overwrite=True)
    for i, (to_fw, to_plant, final) in enumerate(records):
        m = gateway_stats_t()
        m.t_us, m.spec, m.seed, m.syncs, m.final = 1000 * i, "loss=0.2,seed=3", 3, 10 * i, final
        m.kinds = ["forwarded", "lost"]
        m.n_kinds = 2
        m.to_fw, m.to_plant = to_fw, to_plant
        log.write_event(m.t_us, GATEWAY_CHANNEL, m.encode())
    log.close()


def test_read_gateway_gives_the_counts_by_kind_and_direction(tmp_path):
    path = tmp_path / "gateway.lcmlog"
    _write_records(path, [([5, 1], [4, 0], False), ([50, 12], [40, 3], True)])
    records = read_gateway(str(path))
    assert [r["final"] for r in records] == [False, True]
    last = records[-1]
    assert last["to_fw"] == {"forwarded": 50, "lost": 12} and last["to_plant"] == {"forwarded": 40, "lost": 3}
    assert last["syncs"] == 10 and last["seed"] == 3 and last["t_us"] == 1000
    lines = gateway.summary(last)
    assert lines[0] == "gateway: 10 SYNCs through, SPEC loss=0.2,seed=3"
    assert lines[1] == "gateway: frames to fw: forwarded 50, lost 12"
    # a kind with no frame is left out, but forwarded is always said
    _write_records(path, [([7, 0], [0, 0], True)])
    assert gateway.summary(read_gateway(str(path))[-1])[2] == "gateway: frames to plant: forwarded 0"
