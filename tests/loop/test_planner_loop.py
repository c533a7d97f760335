"""The planner in the loop: `owmr run` on a map scenario drives owmr-planner,
the firmware node and the plant in lockstep with acknowledgements, on vcan.

An obstacle appears on the planned path after the start (seen only through
the planner's simulated LiDAR): the goal is reached, the log's plans hold at
least one replan, the robot's true path keeps more than its radius from every
obstacle, and two runs with the same seed give the same states and plans.
"""

import math

import pytest

from owmr import paths
from owmr.lcmlog import read_plans, read_states, state_payloads
from owmr.run_planner import load_map_scenario, obstacle_distance, run_map_scenario

pytestmark = pytest.mark.bus

SCENARIO = paths.scenario("warehouse_bus.yaml")


def _run(channel, out):
    sc = load_map_scenario(SCENARIO)
    return sc, run_map_scenario(sc, channel, str(out), quiet=True, wall_timeout=600)


def test_planner_replans_reaches_goal_and_is_deterministic(channel, tmp_path):
    sc, a = _run(channel, tmp_path / "a")
    assert a["planner_status"] == 0 and a["reached"], a
    s = read_states(a["log"])
    goal = sc["goal"]
    tol = float(sc["planner"]["goal_tolerance"])
    # The planner stops when the measured (here: noise-free, mm-rounded) pose
    # is within its goal tolerance of the goal.
    assert math.hypot(s["x"][-1] - goal[0], s["y"][-1] - goal[1]) < tol + 0.01
    plans = read_plans(a["log"])
    assert len(plans) >= 2 and all(pl["status"] == 0 for pl in plans), plans
    # The replan is made after the obstacle appeared, from where the robot was.
    obs = sc["obstacles"][0]
    assert plans[1]["t"] >= obs["appear"]
    assert math.dist(plans[1]["start"][:2], sc["start"][:2]) > 0.2
    # The first plan's path runs through the obstacle's body; the robot never
    # comes closer than its radius to it (checked here, independently of the
    # run's own summary).
    first = plans[0]["subgoals"][:, :2]
    assert min(math.dist(p, obs["center"]) for p in first) < obs["radius"] + float(sc["robot_radius"])
    d_obs = obstacle_distance(obs, s["x"], s["y"], s["t"])
    assert d_obs.min() > float(sc["robot_radius"]), d_obs.min()
    assert a["min_clearance_m"] > float(sc["robot_radius"]), a
    # Sub-goals reached the firmware: the plant saw more than one setpoint.
    targets = {(round(x, 3), round(y, 3)) for x, y in zip(s["target_x"], s["target_y"])}
    assert len(targets) >= 3
    assert int(s["cmd_missing"][-1]) == 0

    # Same scenario, same seed: the same states and the same plans, step for step.
    _, b = _run(channel, tmp_path / "b")
    assert b["planner_status"] == 0
    sa, sb = state_payloads(a["log"]), state_payloads(b["log"])
    assert len(sa) == len(sb) and sa == sb
    pa, pb = state_payloads(a["log"], "OWMR_PLAN"), state_payloads(b["log"], "OWMR_PLAN")
    assert len(pa) >= 2 and pa == pb
    with open(a["log"], "rb") as fa, open(b["log"], "rb") as fb:
        assert fa.read() == fb.read(), "the merged logs differ"

