"""The SIL gives the bus's log: `owmr run` over vcan (firmware, world and commander as their
own processes, lockstep) and `owmr run --transport sil` (one process, an in-memory bus) write
the same run.lcmlog, byte for byte, for one scenario and seed (docs/sil.md)."""

import numpy as np
import pytest

from owmr import paths, scenario
from owmr.lcmlog import read_states, state_payloads
from owmr.run import run_scenario
from owmr.run_sil import run_scenario_sil

pytestmark = pytest.mark.bus


def _bytes(path):
    with open(path, "rb") as f:
        return f.read()


@pytest.mark.parametrize("name", ["point_to_point.yaml", "circle.yaml"])
@pytest.mark.parametrize("controller", ["bls", "pid"])
def test_sil_and_vcan_write_the_same_log(name, controller, channel, tmp_path):
    sc = scenario.load(paths.scenario(name), controller=controller, seed=3)
    bus = run_scenario(sc, channel, str(tmp_path / "bus"), quiet=True)
    sil = run_scenario_sil(sc, str(tmp_path / "sil"))
    s = read_states(bus)
    assert len(s["t"]) == scenario.steps(sc) and int(s["cmd_missing"][-1]) == 0
    # A run that drove: 16.3 m straight to the p2p goal, 12.6 m round the circle.
    assert np.sum(np.hypot(np.diff(s["x"]), np.diff(s["y"]))) > 10.0
    # State for state first, to name the first step that differs if they do.
    a, b = state_payloads(bus), state_payloads(sil)
    first = next((k for k, (x, y) in enumerate(zip(a, b)) if x != y), None)
    assert first is None and len(a) == len(b), f"first differing state: step {first} of {len(a)}/{len(b)}"
    assert _bytes(bus) == _bytes(sil)


def test_sil_and_vcan_write_the_same_log_for_the_random_target(channel, tmp_path):
    """The random walk too (its first 8 s: the commander streams a new setpoint and feed-forward
    every step, turning as the walk turns); `make reproduce` compares the whole walk."""
    sc = scenario.load(paths.scenario("random_target.yaml"), controller="pid", seed=5, duration_s=8.0)
    bus = run_scenario(sc, channel, str(tmp_path / "bus"), quiet=True)
    sil = run_scenario_sil(sc, str(tmp_path / "sil"))
    s = read_states(bus)
    assert len(s["t"]) == scenario.steps(sc) == 800
    assert np.ptp(s["target_x"]) > 1.0 or np.ptp(s["target_y"]) > 1.0  # the reference moved
    assert _bytes(bus) == _bytes(sil)
