"""Closed-loop runs in lockstep: firmware, plant and `owmr send goto` on vcan."""

import math

import numpy as np
import pytest

from owmr import protocol as p
from owmr.lcmlog import read_states, state_payloads
from owmr.metrics import distance_error, heading_error
from owmr.run import DEFAULTS, run_scenario

pytestmark = pytest.mark.bus

GOAL = [12.0, 11.0, 2.0 * math.pi / 3.0]


def scenario(**kw):
    return {**DEFAULTS, "goal": GOAL, **kw}


@pytest.mark.parametrize("controller", ["bls", "pid"])
def test_goto_reaches_and_holds(controller, channel, tmp_path):
    """The paper's target is reached within 2 cm and 1 degree, and held."""
    log = run_scenario(scenario(controller=controller, duration_s=25.0, localisation_noise=0.0),
                       channel, str(tmp_path), quiet=True)
    s = read_states(log)
    assert len(s["t"]) == 2500
    # The firmware ran the controller asked for: every FwStatus the plant logged says so.
    reported = s["fw_controller"][s["fw_controller"] >= 0]
    assert len(reported) > 0.9 * len(s["t"]), "the firmware's FwStatus is missing from the log"
    assert (reported == p.CONTROLLERS[controller]).all(), f"{controller}: firmware reports {set(reported)}"
    d = distance_error(s)
    h = np.abs(heading_error(s))
    assert d[0] == pytest.approx(math.hypot(12.0, 11.0), abs=1e-6)
    # Hold: over the last 5 simulated seconds every step is inside the tolerance.
    tail = s["t"] >= s["t"][-1] - 5.0
    assert np.max(d[tail]) < 0.02, f"{controller}: distance error {np.max(d[tail]):.4f} m while holding"
    assert np.degrees(np.max(h[tail])) < 1.0, f"{controller}: heading error {np.degrees(np.max(h[tail])):.3f} deg"
    # Once near the target, the wheels come to rest.
    assert np.max(np.abs(s["wheel_cmd"][-10:])) < 0.5
    assert int(s["cmd_missing"][-1]) == 0


def test_lockstep_runs_are_deterministic(channel, tmp_path):
    """Same seed and inputs: identical state sequences over the whole point-to-point task
    (2000 steps), byte for byte; another seed differs."""
    sc = scenario(duration_s=20.0, localisation_noise=0.03, seed=7)
    a = state_payloads(run_scenario(sc, channel, str(tmp_path / "a"), quiet=True))
    b = state_payloads(run_scenario(sc, channel, str(tmp_path / "b"), quiet=True))
    c = state_payloads(run_scenario({**sc, "seed": 8, "duration_s": 4.0}, channel, str(tmp_path / "c"),
                                    quiet=True))
    assert len(a) == 2000 and len(c) == 400
    assert a == b
    assert a[:400] != c
