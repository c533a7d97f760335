"""owmr plan --png: the configuration space owmr-plan writes with --cspace, and the figure drawn
from it and the tool's JSON (axes in metres, layers, path, sub-goals, markers, scale bar, legend,
title), also for a plan that fails.

The maps are made here (a wall and a pillar at a known place, an origin away from 0), and every
expected cell and coordinate is computed here from them or read from the tool's JSON.
"""

import os

import numpy as np
import pytest
from matplotlib.offsetbox import AnchoredOffsetbox

from owmr import cli, paths
from owmr import plan_figure as pf
from owmr.errors import OwmrError
from owmr.plan import default_tool, plan
from owmr.plot import pyplot

RES = 0.25
ORIGIN = (-3.0, 1.5)
RADIUS = 0.6
PAPER_MAP = os.path.join(paths.ROOT, "host_sim", "maps", "paper_warehouse.yaml")
PAPER_STATIC = os.path.join(paths.ROOT, "host_sim", "scenarios", "paper_warehouse_static.yaml")
PAPER_DYNAMIC = os.path.join(paths.ROOT, "host_sim", "scenarios", "paper_warehouse_dynamic.yaml")


def blocked_map():
    """40 x 24 cells, row 0 the bottom: a wall along y cell 12 from x 0 to 29, a 2x2 pillar."""
    b = np.zeros((24, 40), dtype=bool)
    b[12, 0:30] = True
    b[4:6, 20:22] = True
    return b


@pytest.fixture
def small_map(tmp_path):
    b = blocked_map()
    h, w = b.shape
    with open(tmp_path / "m.pgm", "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (w, h))
        f.write(np.where(np.flipud(b), 0, 255).astype(np.uint8).tobytes())
    (tmp_path / "m.yaml").write_text(f"image: m.pgm\nresolution: {RES}\norigin: [{ORIGIN[0]}, {ORIGIN[1]}, 0.0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return str(tmp_path / "m.yaml"), b


def centre(cell):
    return ORIGIN[0] + (cell[0] + 0.5) * RES, ORIGIN[1] + (cell[1] + 0.5) * RES


def expected_inflated(b, radius_m):
    """Free cells whose centre is within radius_m of a blocked cell's centre (brute force)."""
    ys, xs = np.nonzero(b)
    gy, gx = np.mgrid[0:b.shape[0], 0:b.shape[1]]
    d2 = ((gx[..., None] - xs) ** 2 + (gy[..., None] - ys) ** 2).min(axis=-1)
    return (d2 * RES * RES <= radius_m * radius_m + 1e-9) & ~b


START, GOAL = centre((3, 3)), centre((5, 20))  # below and above the wall: the path goes round its end


def planned(small_map, tmp_path, **kw):
    yaml_path, _ = small_map
    cs_file = str(tmp_path / "cs.pgm")
    res = plan(yaml_path, START, GOAL, robot_radius=RADIUS, cspace=cs_file, **kw)
    return res, pf.read_cspace(cs_file)


# ---- owmr-plan --cspace ---------------------------------------------------------------------

def test_cspace_holds_the_obstacles_and_the_inflation_apart(small_map, tmp_path):
    _, b = small_map
    res, (cells, resolution, origin) = planned(small_map, tmp_path)
    assert cells.shape == b.shape and resolution == RES and origin == ORIGIN
    assert np.array_equal(cells == pf.CSPACE_OBSTACLE, b)
    inflated = expected_inflated(b, RADIUS)
    assert inflated.sum() > 0
    assert np.array_equal(cells == pf.CSPACE_INFLATED, inflated)
    assert np.array_equal(cells == pf.CSPACE_FREE, ~b & ~inflated)
    # The path never enters a blocked cell of the configuration space.
    for x, y in res["path_cells"]:
        assert cells[y, x] == pf.CSPACE_FREE


def test_cspace_is_written_when_the_plan_fails(small_map, tmp_path):
    yaml_path, b = small_map
    cs_file = tmp_path / "cs.pgm"
    with pytest.raises(OwmrError) as exc:
        plan(yaml_path, START, centre((10, 12)), robot_radius=RADIUS, cspace=str(cs_file))
    assert exc.value.exit_code == 4 and "inside an obstacle" in str(exc.value)
    assert np.array_equal(pf.read_cspace(str(cs_file))[0] == pf.CSPACE_OBSTACLE, b)


def test_cspace_into_an_unwritable_place_is_an_error(small_map, tmp_path):
    import subprocess

    yaml_path, _ = small_map
    p = subprocess.run([default_tool(), yaml_path, "--start=%r,%r" % START, "--goal=%r,%r" % GOAL,
                        "--cspace", str(tmp_path / "no" / "such" / "cs.pgm")], capture_output=True, text=True)
    assert p.returncode == 1 and "owmr-plan: error: cannot write" in p.stderr


@pytest.mark.parametrize("content, why", [
    (b"P6\n# resolution 1 origin 0 0\n2 2\n255\n" + bytes(12), "not the PGM"),
    (b"P5\n2 2\n255\n" + bytes(4), "not the PGM"),
    (b"P5\n# resolution 1 origin 0 0\n3 2\n255\n" + bytes(5), "needs 6 bytes of pixels, it has 5"),
    (b"P5\n# resolution x origin 0 0\n2 2\n255\n" + bytes(4), "not the PGM"),
])
def test_read_cspace_refuses_other_files(tmp_path, content, why):
    path = tmp_path / "bad.pgm"
    path.write_bytes(content)
    with pytest.raises(OwmrError, match=why):
        pf.read_cspace(str(path))


# ---- the figure ----------------------------------------------------------------------------

def figure_of(res, cspace, error=None, obstacles=()):
    fig = pf.plan_figure(res, cspace, error, obstacles)
    return fig, fig.axes[0]


def by_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def test_astar_figure_in_metres_with_layers_path_ends_scale_and_legend(small_map, tmp_path):
    res, cspace = planned(small_map, tmp_path)
    fig, ax = figure_of(res, cspace)
    try:
        cells = cspace[0]
        assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
        h, w = cells.shape
        assert ax.get_xlim() == pytest.approx((ORIGIN[0], ORIGIN[0] + w * RES))
        assert ax.get_ylim() == pytest.approx((ORIGIN[1], ORIGIN[1] + h * RES))
        (image,) = by_gid(ax, "cspace")
        layers = np.asarray(image.get_array())
        assert image.get_extent() == pytest.approx([ORIGIN[0], ORIGIN[0] + w * RES, ORIGIN[1], ORIGIN[1] + h * RES])
        assert np.array_equal(layers == 2, cells == pf.CSPACE_OBSTACLE)
        assert np.array_equal(layers == 1, cells == pf.CSPACE_INFLATED)
        (path,) = by_gid(ax, "path")
        assert np.allclose(np.column_stack(path.get_data()), res["path"])
        (start,) = by_gid(ax, "start")
        (goal,) = by_gid(ax, "goal")
        assert (start.get_xdata()[0], start.get_ydata()[0]) == pytest.approx(START)
        assert (goal.get_xdata()[0], goal.get_ydata()[0]) == pytest.approx(GOAL)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels[:2] == ["obstacle (map)", f"inflated by the robot radius {RADIUS:g} m"]
        assert labels[2] == f"path ({len(res['path'])} cells)"
        assert labels[3].startswith("start (") and labels[4].startswith("goal (")
        (bar,) = [a for a in ax.artists if isinstance(a, AnchoredOffsetbox) and a.get_gid() == "scale bar"]
        length = pf.nice_length(w * RES)
        assert f"{length:g} m" in [t.get_text() for t in bar.findobj(lambda o: hasattr(o, "get_text"))]
        title = ax.get_title()
        assert title.startswith(f"A*: {res['length_m']:.2f} m, cost {res['cost_cells']:.1f} cells")
        assert f"{w}x{h} cells of {RES:g} m" in title and f"robot radius {RADIUS:g} m" in title
        assert not by_gid(ax, "subgoals")
    finally:
        pyplot().close(fig)


def test_hybrid_subgoals_are_joined_in_order_and_numbered(tmp_path):
    cs_file = str(tmp_path / "cs.pgm")
    res = plan(PAPER_MAP, (6.0, 6.0), (73.5, 45.0), method="hybrid", robot_radius=0.3,
               scenario=PAPER_STATIC, cspace=cs_file)
    fig, ax = figure_of(res, pf.read_cspace(cs_file))
    try:
        (line,) = by_gid(ax, "subgoals")
        assert np.allclose(np.column_stack(line.get_data()), res["path"])
        assert line.get_marker() == "o" and line.get_linestyle() == "-"
        numbers = sorted(int(a.get_gid().split(":")[1]) for a in ax.texts if str(a.get_gid()).startswith("subgoal:"))
        n = len(res["path"])
        assert n > pf.MAX_NUMBERS + 1  # enough sub-goals to be numbered every k-th
        assert numbers == pf.numbered(n) and numbers[-1] == n - 1 and len(numbers) <= pf.MAX_NUMBERS + 1
        for a in ax.texts:
            if str(a.get_gid()).startswith("subgoal:"):
                i = int(a.get_gid().split(":")[1])
                assert a.get_text() == str(i) and a.xy == pytest.approx(tuple(res["path"][i]))
        assert f"sub-goals in order ({n - 1})" in [t.get_text() for t in ax.get_legend().get_texts()]
        assert ax.get_title().startswith("A*-FAHP hybrid: ")
        assert not by_gid(ax, "path")
    finally:
        pyplot().close(fig)


def test_scenario_obstacles_are_drawn_where_they_appear(small_map, tmp_path):
    res, cspace = planned(small_map, tmp_path)
    obstacles = [
        {"shape": "rect", "center": [1.0, 4.0], "size": [1.0, 0.5], "appear": 3.0, "vanish": float("inf"),
         "velocity": [0.0, 0.0]},
        {"shape": "circle", "center": [4.0, 3.0], "radius": 0.4, "appear": 2.0, "vanish": float("inf"),
         "velocity": [0.2, -0.1]},
    ]
    fig, ax = figure_of(res, cspace, obstacles=obstacles)
    try:
        (rect,) = by_gid(ax, "obstacle:0")
        assert (rect.get_x(), rect.get_y(), rect.get_width(), rect.get_height()) == pytest.approx((0.5, 3.75, 1.0, 0.5))
        (disc,) = by_gid(ax, "obstacle:1")
        assert disc.center == pytest.approx((4.0, 3.0)) and disc.radius == pytest.approx(0.4)
        times = sorted(t.get_text() for t in ax.texts if t.get_text().endswith(" s"))
        assert times == ["2 s", "3 s"]
        arrows = [t for t in ax.texts if t.get_text() == "" and t.arrow_patch is not None]
        assert len(arrows) == 1 and arrows[0].xy == pytest.approx((4.0 + 0.2 * pf.MOVING_ARROW_S,
                                                                   3.0 - 0.1 * pf.MOVING_ARROW_S))
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert f"scenario obstacle (from the time shown; arrow: its next {pf.MOVING_ARROW_S:g} s)" in labels
    finally:
        pyplot().close(fig)


def test_cli_draws_the_scenarios_obstacles(tmp_path, capsys, monkeypatch):
    drawn = []
    real = pf.plan_figure
    monkeypatch.setattr(pf, "plan_figure", lambda *a, **k: drawn.append(real(*a, **k)) or drawn[-1])
    status, _, err = owmr(capsys, "plan", PAPER_MAP, "--start", "15,16.5", "--goal", "43.5,16.5", "--method", "hybrid",
                          "--scenario", PAPER_DYNAMIC, "--png", str(tmp_path / "p.png"))
    assert status == 0, err
    (fig,) = drawn
    assert len(by_gid(fig.axes[0], "obstacle:0")) == 1 and len(by_gid(fig.axes[0], "obstacle:1")) == 1
    assert "robot radius 0.3 m" in fig.axes[0].get_title()  # the scenario's


def test_failed_plan_figure_has_the_reason_and_no_route(small_map, tmp_path):
    res, cspace = planned(small_map, tmp_path)
    fig, ax = figure_of(res, cspace, error="goal is unreachable")
    try:
        assert ax.get_title().startswith("A*: no plan, goal is unreachable")
        assert not by_gid(ax, "path") and by_gid(ax, "start") and by_gid(ax, "goal")
    finally:
        pyplot().close(fig)


@pytest.mark.parametrize("span, length", [(80.0, 10.0), (10.0, 2.0), (7.0, 1.0), (0.9, 0.1), (260.0, 50.0)])
def test_scale_bar_length_is_round_and_about_a_fifth(span, length):
    assert pf.nice_length(span) == pytest.approx(length)


@pytest.mark.parametrize("n", [1, 2, 10, 26, 27, 59, 500])
def test_numbered_subgoals(n):
    picks = pf.numbered(n)
    assert picks == sorted(set(picks)) and len(picks) <= pf.MAX_NUMBERS + 1
    if n > 1:
        assert picks[-1] == n - 1 and picks[0] >= 1
    if 1 < n <= pf.MAX_NUMBERS + 1:
        assert picks == list(range(1, n))


# ---- the command ---------------------------------------------------------------------------

def owmr(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        cli.main(list(args))
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_cli_png_and_raw_png(small_map, tmp_path, capsys):
    from PIL import Image

    yaml_path, b = small_map
    png, raw = tmp_path / "plan.png", tmp_path / "raw.png"
    status, out, err = owmr(capsys, "plan", yaml_path, f"--start={START[0]},{START[1]}",
                            f"--goal={GOAL[0]},{GOAL[1]}", "--robot-radius", str(RADIUS), "--png", str(png),
                            "--raw-png", str(raw))
    assert status == 0, err
    assert f"picture: {png}" in out and f"picture: {raw}" in out
    assert Image.open(png).size[0] > 4 * b.shape[1]  # a figure, not one pixel per cell
    assert Image.open(raw).size == (b.shape[1], b.shape[0])


def test_cli_failed_plan_is_drawn_and_fails(small_map, tmp_path, capsys):
    yaml_path, _ = small_map
    png = tmp_path / "plan.png"
    goal = centre((10, 12))  # on the wall
    status, out, err = owmr(capsys, "plan", yaml_path, f"--start={START[0]},{START[1]}",
                            f"--goal={goal[0]},{goal[1]}", "--png", str(png))
    assert status == 4 and "error: goal" in err and "inside an obstacle" in err
    assert f"picture: {png}" in err and png.stat().st_size > 0


def test_cli_png_into_a_missing_folder_is_an_error(small_map, tmp_path, capsys):
    yaml_path, _ = small_map
    status, _, err = owmr(capsys, "plan", yaml_path, f"--start={START[0]},{START[1]}", f"--goal={GOAL[0]},{GOAL[1]}",
                          "--png", str(tmp_path / "no" / "plan.png"))
    assert status != 0 and err.startswith("error: cannot write")
