"""The A*-FAHP hybrid, FAHP alone and the A* follower on scenarios run by
owmr-hybrid: replanning around obstacles that appear on the path, the
planner seeing them only through its LiDAR, stopping when boxed in, and
every bad input with its error and exit code."""

import json
import math
import os
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir))
TOOL = os.path.join(ROOT, "build", "host_sim", "owmr-hybrid")
SANTOOL = os.path.join(ROOT, "build", "host_sim", "planner", "asan", "owmr-hybrid")
PLAN = os.path.join(ROOT, "build", "host_sim", "owmr-plan")
SANPLAN = os.path.join(ROOT, "build", "host_sim", "planner", "asan", "owmr-plan")
WAREHOUSE = os.path.join(ROOT, "host_sim", "maps", "warehouse.yaml")
SCENARIOS = os.path.join(ROOT, "host_sim", "scenarios")

EXIT_USAGE, EXIT_INPUT, EXIT_ENDPOINT, EXIT_NOPATH, EXIT_BLOCKED = 2, 3, 4, 5, 7


def run(*args, tool=TOOL):
    if not os.access(tool, os.X_OK):
        pytest.fail(f"{tool} is not built: run `make fahp`")
    return subprocess.run([tool, *map(str, args)], capture_output=True, text=True, timeout=300)


def report(*args, tool=TOOL, code=0):
    p = run(*args, "--json", tool=tool)
    assert p.returncode == code, p.stderr
    assert "runtime error" not in p.stderr and "Sanitizer" not in p.stderr
    return json.loads(p.stdout)


BASE = """map: {map}
start: [{sx}, {sy}, 0.0]
goal: [{gx}, {gy}, 0.0]
robot_radius: 0.3
sensor: {{range: 1.5, resolution_deg: 5, lidar_rays: 720}}
fahp: {{a: 2, b: 3, c: 2, d: 1, method: chang}}
planner: {{method: {method}, scale: {scale}, search: jps}}
speed: 1.0
max_time: {max_time}
"""


def scenario(tmp_path, name="s.yaml", obstacles=(), map_path=WAREHOUSE, sx=12.0, sy=22.0,
             gx=72.0, gy=43.0, method="hybrid", scale=5, max_time=1000, extra=""):
    text = BASE.format(map=map_path, sx=sx, sy=sy, gx=gx, gy=gy, method=method, scale=scale,
                       max_time=max_time) + extra
    if obstacles:
        text += "obstacles:\n" + "".join(f"  - {o}\n" for o in obstacles)
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def check_route(r, radius=0.3):
    """Consecutive sub-goals at most r_s apart, the last one on the goal."""
    pts = [r["start"]] + [s[:2] for s in r["subgoals"]]
    for a, b in zip(pts, pts[1:]):
        assert math.dist(a, b) <= r["r_s"] + 1e-9
    assert math.dist(pts[-1], r["goal"]) <= 0.1 + 1e-9
    travelled = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
    assert travelled == pytest.approx(r["travel_m"], abs=1e-6)
    assert r["min_clearance_m"] > radius


def astar_path(sx, sy, gx, gy, scale, radius=0.3):
    p = subprocess.run([PLAN, WAREHOUSE, f"--start={sx},{sy}", f"--goal={gx},{gy}", "--method", "jps",
                        "--scale", str(scale), "--robot-radius", str(radius), "--json"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def point_along(path, dist):
    """The path point about `dist` metres along the path."""
    along = 0.0
    for a, b in zip(path, path[1:]):
        along += math.dist(a, b)
        if along >= dist:
            return b
    return path[-1]


# ---- the shipped scenarios ---------------------------------------------------------------

def test_shipped_dynamic_scenario_replans_and_arrives():
    r = report(os.path.join(SCENARIOS, "warehouse_dynamic.yaml"))
    assert r["outcome"] == "reached" and r["method"] == "hybrid"
    replans = [p for p in r["plans"][1:] if p["why"] == "blocked"]
    assert len(replans) >= 2  # two pallets on the way
    assert all(p["status"] == "ok" and p["expanded"] > 0 and p["time_ms"] >= 0 for p in r["plans"])
    check_route(r)


def test_shipped_dynamic_scenario_under_sanitizers():
    r = report(os.path.join(SCENARIOS, "warehouse_dynamic.yaml"), tool=SANTOOL)
    assert r["outcome"] == "reached" and r["n_replans"] >= 2


@pytest.mark.parametrize("method", ["hybrid", "fahp", "astar"])
def test_shipped_static_scenario_every_method(method):
    r = report(os.path.join(SCENARIOS, "warehouse_static.yaml"), "--method", method, "--scale", "1")
    assert r["outcome"] == "reached"
    assert r["n_replans"] == 0  # nothing appears
    opt = astar_path(4, 4, 76, 56, 1)["length_m"]
    straight = math.dist(r["start"], r["goal"])
    assert r["travel_m"] > straight
    if method == "astar":
        # The follower drives the optimal grid path of its larger inflation
        # (radius 0.3 + margin 0.05 + half the 0.1 m cell's diagonal), then
        # on to the exact goal, and so keeps radius + margin from the shelves.
        path_r = 0.3 + 0.05 + 0.05 * math.sqrt(2.0)
        assert r["travel_m"] == pytest.approx(astar_path(4, 4, 76, 56, 1, path_r)["length_m"], abs=0.2)
        assert r["travel_m"] > opt + 0.2
        assert r["min_clearance_m"] >= 0.35 - 1e-9
    if method == "hybrid":
        # FAHP moves off the grid's 8 directions, but stays close to the reference.
        assert 0.95 * opt < r["travel_m"] < 1.05 * opt
    if method != "astar":
        check_route(r)


# ---- an obstacle appears on the initial path ----------------------------------------------

def test_obstacle_on_initial_path_is_seen_and_avoided(tmp_path):
    ref = astar_path(12, 22, 72, 43, 5)
    ox, oy = point_along(ref["path"], 25.0)
    box = f"{{shape: circle, center: [{ox}, {oy}], radius: 0.6, appear: 0}}"
    plain = report(scenario(tmp_path, "plain.yaml"))
    r = report(scenario(tmp_path, obstacles=[box]))
    # The first plan is made before any scan shows the obstacle: it is the
    # plan without it, although the obstacle exists from t = 0.
    assert r["plans"][0]["length_m"] == pytest.approx(plain["plans"][0]["length_m"], abs=1e-9)
    assert r["plans"][0]["cells"] == plain["plans"][0]["cells"]
    assert plain["n_replans"] == 0
    assert r["n_replans"] >= 1 and r["plans"][1]["why"] == "blocked"
    assert r["plans"][1]["t"] > 0  # replanned on the way, when the LiDAR saw it
    assert r["outcome"] == "reached"
    check_route(r)
    # The robot never came near the obstacle's body.
    for x, y, _ in r["subgoals"]:
        assert math.dist((x, y), (ox, oy)) > 0.6 + 0.3


def test_obstacle_far_from_the_route_changes_nothing(tmp_path):
    far = "{shape: rect, center: [70.0, 5.0], size: [2.0, 2.0], appear: 0}"
    a = report(scenario(tmp_path, "a.yaml"))
    b = report(scenario(tmp_path, "b.yaml", obstacles=[far]))
    assert a["subgoals"] == b["subgoals"] and a["travel_m"] == b["travel_m"]


def test_obstacle_appearing_after_the_robot_passed_changes_nothing(tmp_path):
    ref = astar_path(12, 22, 72, 43, 5)
    ox, oy = point_along(ref["path"], 5.0)
    late = f"{{shape: circle, center: [{ox}, {oy}], radius: 0.5, appear: 40}}"
    a = report(scenario(tmp_path, "a.yaml"))
    b = report(scenario(tmp_path, "b.yaml", obstacles=[late]))
    assert a["subgoals"] == b["subgoals"]


def test_astar_follower_replans_too(tmp_path):
    ref = astar_path(12, 22, 72, 43, 1)
    ox, oy = point_along(ref["path"], 25.0)
    box = f"{{shape: circle, center: [{ox}, {oy}], radius: 0.6, appear: 0}}"
    r = report(scenario(tmp_path, obstacles=[box], method="astar", scale=1))
    assert r["outcome"] == "reached" and r["n_replans"] >= 1


def test_runs_are_deterministic():
    sc = os.path.join(SCENARIOS, "warehouse_dynamic.yaml")
    a, b = report(sc), report(sc)
    for k in ("subgoals", "travel_m", "min_clearance_m", "outcome"):
        assert a[k] == b[k]
    assert [(p["t"], p["why"], p["expanded"], p["cells"]) for p in a["plans"]] == \
           [(p["t"], p["why"], p["expanded"], p["cells"]) for p in b["plans"]]


def test_fahp_alone_has_no_plans(tmp_path):
    r = report(scenario(tmp_path, method="fahp"))
    assert r["outcome"] == "reached" and r["plans"] == []
    check_route(r)


# ---- boxed in: stop and report ----------------------------------------------------------------

def ring(cx, cy, n=12, r=0.55, size=0.2):
    out = []
    for i in range(n):
        a = 2 * math.pi * i / n
        out.append(f"{{shape: circle, center: [{cx + r * math.cos(a)}, {cy + r * math.sin(a)}], "
                   f"radius: {size}, appear: 0}}")
    return out


def test_all_candidates_blocked_stops_fahp(tmp_path):
    r = report(scenario(tmp_path, obstacles=ring(12.0, 22.0), method="fahp"), tool=SANTOOL,
               code=EXIT_BLOCKED)
    assert r["outcome"] == "blocked" and r["travel_m"] == 0 and r["subgoals"] == []
    assert r["final"] == [12.0, 22.0]


def test_boxed_in_hybrid_reports_no_path(tmp_path):
    p = run(scenario(tmp_path, obstacles=ring(12.0, 22.0)), "--json", tool=SANTOOL)
    assert p.returncode == EXIT_NOPATH
    assert "unreachable" in p.stderr
    assert json.loads(p.stdout)["outcome"] == "no_path"


def test_timeout_is_reported(tmp_path):
    p = run(scenario(tmp_path, max_time=5), "--json", tool=SANTOOL)
    assert p.returncode == 8 and "max_time" in p.stderr
    r = json.loads(p.stdout)
    assert r["outcome"] == "timeout" and 5 <= r["sim_time_s"] <= 7


# ---- owmr-plan --method fahp|hybrid ------------------------------------------------------------

@pytest.mark.parametrize("method", ["fahp", "hybrid"])
def test_owmr_plan_methods(method, tmp_path):
    p = subprocess.run([PLAN, WAREHOUSE, "--start=12,22", "--goal=72,43", "--method", method,
                        "--scale", "5", "--robot-radius", "0.3", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["method"] == method
    assert r["path"][0] == [12, 22] and math.dist(r["path"][-1], (72, 43)) <= 0.1 + 1e-9
    length = sum(math.dist(a, b) for a, b in zip(r["path"], r["path"][1:]))
    assert r["length_m"] == pytest.approx(length, abs=1e-6)
    assert (r["expanded"] > 0) == (method == "hybrid")


def test_owmr_plan_hybrid_with_a_scenario(tmp_path):
    ref = astar_path(12, 22, 72, 43, 5)
    ox, oy = point_along(ref["path"], 25.0)
    sc = scenario(tmp_path, obstacles=[f"{{shape: circle, center: [{ox}, {oy}], radius: 0.6, appear: 0}}"])
    p = subprocess.run([PLAN, WAREHOUSE, "--start=12,22", "--goal=72,43", "--method", "hybrid",
                        "--scale", "5", "--robot-radius", "0.3", "--scenario", sc, "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert all(math.dist(q, (ox, oy)) > 0.9 for q in r["path"])


# ---- bad input ------------------------------------------------------------------------------------

def closed_room_map(tmp_path):
    """A 40 x 40 map of 0.1 m with a closed room around (3.0, 3.0)."""
    w = h = 40
    px = bytearray([254] * (w * h))
    for i in range(25, 36):
        for j in (25, 35):
            px[(h - 1 - j) * w + i] = 0   # rows y = 25 and y = 35
            px[(h - 1 - i) * w + j] = 0   # columns x = 25 and x = 35
    (tmp_path / "room.pgm").write_bytes(b"P5\n40 40\n255\n" + bytes(px))
    (tmp_path / "room.yaml").write_text("image: room.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return str(tmp_path / "room.yaml")


def bad(tmp_path, text, name="bad.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def good_text(**kw):
    d = dict(map=WAREHOUSE, sx=12.0, sy=22.0, gx=72.0, gy=43.0, method="hybrid", scale=5, max_time=100)
    d.update(kw)
    return BASE.format(**d)


@pytest.mark.parametrize("text,needle", [
    ("", "the file is empty"),
    ("map: [unclosed\n", "YAML error"),
    ("- 1\n- 2\n", "must be a mapping"),
    ("start: [1, 2]\ngoal: [3, 4]\n", "needs 'map', 'start' and 'goal'"),
    (good_text() + "speeed: 2\n", "unknown key 'speeed'"),
    (good_text() + "speed: fast\n", "'speed' must be a finite number"),
    (good_text() + "speed: -1\n", "'speed' = -1 is out of range"),
    (good_text().replace("robot_radius: 0.3", "robot_radius: -0.3"), "'robot_radius' = -0.3"),
    (good_text().replace("start: [12.0, 22.0, 0.0]", "start: [12.0]"), "'start' must be a list of 2 to 3"),
    (good_text().replace("range: 1.5", "range: 0"), "'sensor.range' = 0 is out of range"),
    (good_text().replace("resolution_deg: 5", "resolution_deg: 0.1"), "'sensor.resolution_deg'"),
    (good_text().replace("lidar_rays: 720", "lidar_rays: 7.5"), "'sensor.lidar_rays'"),
    (good_text().replace("method: chang", "method: saaty"), "unknown fahp.method 'saaty'"),
    (good_text().replace("a: 2, b: 3, c: 2", "a: 9, b: 1, c: 9"), "CR = 2.2051 > 0.10"),
    (good_text().replace("d: 1", "d: 2"), "fuzzy spread d=2"),
    (good_text().replace("method: hybrid", "method: dijkstra"), "unknown planner.method 'dijkstra'"),
    (good_text().replace("scale: 5", "scale: 2.5"), "'planner.scale' must be an integer"),
    (good_text().replace("search: jps", "search: bfs"), "unknown planner.search 'bfs'"),
    (good_text() + "sensor: {range: 2, lidar_range: 1}\n", "must be at least 'sensor.range'"),
    (good_text() + "obstacles:\n  - {shape: star, center: [1, 1]}\n", "unknown obstacle shape 'star'"),
    (good_text() + "obstacles:\n  - {shape: circle, center: [1, 1]}\n", "needs 'radius'"),
    (good_text() + "obstacles:\n  - {shape: rect, center: [1, 1], radius: 1}\n", "needs 'size"),
    (good_text() + "obstacles:\n  - {shape: circle, radius: 1}\n", "needs 'shape' and 'center'"),
    (good_text() + "obstacles:\n  - {shape: circle, center: [1, 1], radius: 1, appear: 5, vanish: 2}\n",
     "'vanish' (2) must be later"),
    (good_text() + "obstacles: 3\n", "'obstacles' must be a list"),
])
def test_bad_scenarios(tmp_path, text, needle):
    p = run(bad(tmp_path, text), tool=SANTOOL)
    assert p.returncode == EXIT_INPUT, p.stderr
    assert needle in p.stderr and "bad.yaml" in p.stderr
    assert "Sanitizer" not in p.stderr and "runtime error" not in p.stderr


def test_sensor_range_below_map_resolution(tmp_path):
    p = run(bad(tmp_path, good_text().replace("range: 1.5", "range: 0.05")), tool=SANTOOL)
    assert p.returncode == EXIT_INPUT
    assert "sensor.range 0.05 m is smaller than the map resolution 0.1 m" in p.stderr


def test_missing_scenario_and_map(tmp_path):
    p = run(tmp_path / "nope.yaml", tool=SANTOOL)
    assert p.returncode == EXIT_INPUT and "cannot open scenario" in p.stderr
    p = run(bad(tmp_path, good_text(map="missing.yaml")), tool=SANTOOL)
    assert p.returncode == EXIT_INPUT and "map" in p.stderr and "missing.yaml" in p.stderr


@pytest.mark.parametrize("kw,needle", [
    (dict(sx=-5.0), "start (-5, 22) is outside the map"),
    (dict(sx=20.0, sy=5.5), "start (20, 5.5) is in an obstacle"),   # on a shelf row
    (dict(gx=100.0), "goal (100, 43) is outside the map"),
    (dict(gx=20.0, gy=5.5), "goal (20, 5.5) is in an obstacle"),
    (dict(gx=15.2, gy=5.5), "goal (15.2, 5.5) is in an obstacle"),  # within the robot radius
])
def test_bad_start_goal(tmp_path, kw, needle):
    p = run(bad(tmp_path, good_text(**kw)), tool=SANTOOL)
    assert p.returncode == EXIT_ENDPOINT, p.stderr
    assert needle in p.stderr


# ---- owmr-plan --method fahp|hybrid: the library returns the detail, the tool prints it once ----

def plan_with(scenario_path, *args, map_yaml=WAREHOUSE, start="12,22", goal="72,43"):
    p = subprocess.run([SANPLAN, map_yaml, f"--start={start}", f"--goal={goal}", *args,
                        "--scenario", scenario_path], capture_output=True, text=True, timeout=300)
    assert "Sanitizer" not in p.stderr and "runtime error" not in p.stderr, p.stderr
    return p


@pytest.mark.parametrize("method", ["fahp", "hybrid"])
def test_owmr_plan_bad_scenario_is_a_bad_input(tmp_path, method):
    text = good_text() + "speeed: 2\n"
    line = text.count("\n")  # the last line of the file
    p = plan_with(bad(tmp_path, text), "--method", method)
    assert p.returncode == EXIT_INPUT, p.stderr
    assert p.stderr == f"owmr-plan: error: {tmp_path / 'bad.yaml'}:{line}: unknown key 'speeed' " \
                       "(map, start, goal, robots, robot_radius, sensor, fahp, planner, speed, " \
                       "time_step, max_time, obstacles, interaction, buses)\n"
    p = plan_with(str(tmp_path / "nope.yaml"), "--method", method)
    assert p.returncode == EXIT_INPUT and p.stderr.count("\n") == 1
    assert "nope.yaml: cannot open scenario" in p.stderr


def test_owmr_plan_run_errors_carry_their_detail(tmp_path):
    p = plan_with(bad(tmp_path, good_text().replace("range: 1.5", "range: 0.05")), "--method", "fahp")
    assert p.returncode == 1
    assert p.stderr == "owmr-plan: error: planning failed: sensor.range 0.05 m is smaller than " \
                       "the map resolution 0.1 m\n"
    # Boxed in: the hybrid's A* finds no path; the run's outcome comes with the error.
    room = closed_room_map(tmp_path)
    p = plan_with(bad(tmp_path, good_text(map=room, scale=1)), "--method", "hybrid", map_yaml=room,
                  start="1,1", goal="3,3")
    assert p.returncode == EXIT_NOPATH, p.stderr
    assert p.stderr == "owmr-plan: error: goal 3,3 is unreachable from start 1,1: " \
                       "no path from (1, 1) on the map as known\n"


@pytest.mark.parametrize("method", ["hybrid", "astar"])
def test_unreachable_goal(tmp_path, method):
    room = closed_room_map(tmp_path)
    p = run(bad(tmp_path, good_text(map=room, sx=1.0, sy=1.0, gx=3.0, gy=3.0, method=method, scale=1)),
            tool=SANTOOL)
    assert p.returncode == EXIT_NOPATH, p.stderr
    assert "goal (3, 3) is unreachable" in p.stderr


@pytest.mark.parametrize("args,needle", [
    ([], "no scenario given"),
    (["a.yaml", "b.yaml"], "more than one scenario"),
    (["--bogus", "a.yaml"], "unknown or incomplete option"),
    (["--scale", "0", "a.yaml"], "--scale must be an integer"),
    (["--scale"], "unknown or incomplete option"),
])
def test_bad_command_line(args, needle):
    p = run(*args, tool=SANTOOL)
    assert p.returncode == EXIT_USAGE and needle in p.stderr


def test_map_cell_budget(tmp_path):
    """--max-cells: the 800 x 600 warehouse is refused under 480000 cells, runs at it."""
    scenario = os.path.join(SCENARIOS, "warehouse_static.yaml")
    p = run(scenario, "--max-cells", "479999", tool=SANTOOL)
    assert p.returncode == EXIT_INPUT, p.stderr
    assert "800x600 has 480000 cells, more than the budget of 479999" in p.stderr, p.stderr
    assert report(scenario, "--max-cells", "480000")["outcome"] == "reached"
    for bad_value in ("0", "268435457", "many"):
        p = run("--max-cells", bad_value, scenario, tool=SANTOOL)
        assert p.returncode == EXIT_USAGE and "--max-cells must be an integer" in p.stderr, p.stderr


def test_bad_method_override():
    p = run(os.path.join(SCENARIOS, "warehouse_static.yaml"), "--method", "bug2", tool=SANTOOL)
    assert p.returncode == EXIT_USAGE and "unknown --method 'bug2'" in p.stderr


# ---- owmr-planner: bad input before any bus is touched ----------------------------------------

PLANNER = os.path.join(ROOT, "build", "host_sim", "owmr-planner")


@pytest.mark.parametrize("args,code,needle", [
    ([], EXIT_USAGE, "no --scenario given"),
    (["--scenario", "x.yaml", "extra"], EXIT_USAGE, "unexpected argument"),
    (["--rate", "0", "--scenario", "x.yaml"], EXIT_USAGE, "--rate must be a number > 0"),
    (["--controller", "lqr", "--scenario", "x.yaml"], EXIT_USAGE, "--controller must be bls or pid"),
    (["--bogus"], EXIT_USAGE, "unknown or incomplete option"),
    (["--scenario", "/nonexistent/x.yaml"], EXIT_INPUT, "cannot open scenario"),
])
def test_planner_process_bad_arguments(args, code, needle):
    p = run(*args, tool=PLANNER)
    assert p.returncode == code, p.stderr
    assert needle in p.stderr


def test_planner_process_bad_scenario_and_bus(tmp_path):
    p = run("--scenario", bad(tmp_path, good_text(gx=20.0, gy=5.5)), tool=PLANNER)
    assert p.returncode == EXIT_ENDPOINT and "goal (20, 5.5)" in p.stderr
    # A bus that does not exist (or a kernel without SocketCAN): a clear error, exit 1.
    p = run("--scenario", bad(tmp_path, good_text()), "--channel", "nocan7", "--lcm-url", "none",
            tool=PLANNER)
    assert p.returncode == 1 and "nocan7" in p.stderr
    assert "Sanitizer" not in p.stderr
