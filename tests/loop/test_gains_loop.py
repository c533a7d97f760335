"""A scenario's gains: and plant: reach the bus run as they reach the SIL: over vcan (the gains
as ConfigCmd frames of the commander, the plant keys as owmr-world's options) and in the SIL
(the same frames in the commander's script, the same options of owmr-sil) the run.lcmlog is the
same, byte for byte, and not the log of the shipped gains and plant (docs/controller.md "Fair
comparison")."""

import pytest

from owmr import scenario
from owmr.run import run_scenario
from owmr.run_sil import run_scenario_sil

pytestmark = pytest.mark.bus

TEXT = """goal: [8.0, -10.0, -0.8]
controller: pid
seed: 101
duration_s: 12
gains:
  pid_trans_kp: 1.5
  pid_trans_ki: 0.4
plant:
  wheel_radius: 0.0475
  tau: 0.04
"""


def _bytes(path):
    with open(path, "rb") as f:
        return f.read()


def test_gains_and_plant_give_the_same_log_on_the_bus_and_in_the_sil(channel, tmp_path):
    path = tmp_path / "tuned.yaml"
    path.write_text(TEXT)
    sc = scenario.load(str(path))
    bus = run_scenario(sc, channel, str(tmp_path / "bus"), quiet=True)
    sil = run_scenario_sil(sc, str(tmp_path / "sil"))
    assert _bytes(bus) == _bytes(sil)
    shipped = {k: v for k, v in sc.items() if k not in ("gains", "plant")}
    assert _bytes(run_scenario_sil(shipped, str(tmp_path / "shipped"))) != _bytes(sil)
