"""owmr plot: the firmware state bands, the setpoint changes, no error before the first setpoint,
runs told apart by their styles, and the settling inset of make demo.

The log is synthetic, written as real plant_state_t messages to a file:// LCM log: a robot that
sits still while its firmware goes through a known schedule of states and its setpoint changes at
known times. Every expected extent and time is computed here from that schedule.
"""

import math

import lcm
import numpy as np
import pytest

from owmr import cli, plot
from owmr.lcm_types import STATE_CHANNEL, plant_state_t
from owmr.lcmlog import read_states
from owmr.metrics import SETTLING_BAND
from owmr.protocol import NmtState, NodeState

DT = 0.01
STEPS = 1000  # t = 0 .. 9.99 s
# (from t, fw_state, fw_nmt_state): before 0.5 s nothing known, then only the heartbeat says
# operational, then the node state itself.
SCHEDULE = [(0.0, -1, -1), (0.5, -1, NmtState.OPERATIONAL), (1.0, NodeState.OPERATIONAL, NmtState.OPERATIONAL),
            (5.0, NodeState.ESTOP, NmtState.OPERATIONAL), (6.0, NodeState.STOPPED, NmtState.STOPPED),
            (7.0, NodeState.FAULT, NmtState.PRE_OPERATIONAL), (8.5, NodeState.OPERATIONAL, NmtState.OPERATIONAL)]
# (from t, target): no setpoint before 1.0 s.
SETPOINTS = [(1.0, (2.0, 1.0, 0.5)), (4.0, (3.0, -1.0, 1.0))]
POSE = (0.3, 0.2, 0.1)
LAST_T = (STEPS - 1) * DT
EXPECTED_BANDS = [(0.5, 5.0, "OPERATIONAL"), (5.0, 6.0, "E-STOP"), (6.0, 7.0, "STOPPED"), (7.0, 8.5, "FAULT"),
                  (8.5, LAST_T, "OPERATIONAL")]


def at(table, t):
    row = None
    for entry in table:
        if t >= entry[0] - 1e-9:
            row = entry
    return row


def write_log(path, pose=POSE, approach=None):
    """The synthetic run; with approach=(x0, tau) the robot instead closes on the first target
    from x0 m away with time constant tau (for the settling inset)."""
    lc = lcm.LCM(f"file://{path}?mode=w")
    for k in range(STEPS):
        t = k * DT
        m = plant_state_t()
        m.step, m.t, m.dt = k, t, DT
        _, fw, nmt = at(SCHEDULE, t)
        m.fw_state, m.fw_nmt_state, m.fw_controller = int(fw), int(nmt), 0
        sp = at(SETPOINTS, t)
        m.setpoint_valid = sp is not None
        m.setpoint = list(sp[1]) if sp else [0.0, 0.0, 0.0]
        if approach is not None:
            x0, tau = approach
            target = SETPOINTS[0][1]
            d = x0 * math.exp(-max(t - 1.0, 0.0) / tau)
            m.setpoint = list(target)
            m.setpoint_valid = True
            m.pose = [target[0] - d, target[1], target[2]]
        else:
            m.pose = list(pose)
        m.pose_meas = list(m.pose)
        m.wheel_actual = [0.1 * k, -0.1 * k, 0.05 * k, 0.0]
        lc.publish(STATE_CHANNEL, m.encode())
    del lc
    return str(path)


@pytest.fixture
def states(tmp_path):
    return read_states(write_log(tmp_path / "run.lcmlog"))


def test_state_bands_follow_the_schedule(states):
    bands = plot.state_bands(states)
    assert [name for _, _, name in bands] == [name for _, _, name in EXPECTED_BANDS]
    for (t0, t1, _), (e0, e1, _) in zip(bands, EXPECTED_BANDS):
        assert t0 == pytest.approx(e0) and t1 == pytest.approx(e1)


def test_setpoint_changes_and_errors_before_the_first_setpoint(states):
    k = plot.setpoint_changes(states)
    assert list(states["t"][k]) == pytest.approx([t for t, _ in SETPOINTS])
    dist, head = plot.errors(states)
    before = states["t"] < SETPOINTS[0][0] - 1e-9
    assert before.any() and np.isnan(dist[before]).all() and np.isnan(head[before]).all()
    first = SETPOINTS[0][1]
    assert dist[~before][0] == pytest.approx(math.hypot(first[0] - POSE[0], first[1] - POSE[1]))


@pytest.fixture
def figure():
    plt = plot.pyplot()
    fig, ax = plt.subplots()
    yield fig, ax
    plt.close(fig)


def spans(ax, prefix):
    return sorted((p.get_x(), p.get_x() + p.get_width(), p.get_gid().split(":")[-1], p.get_y(), p.get_height())
                  for p in ax.patches if str(p.get_gid()).startswith(prefix))


def test_distance_axes_have_the_bands_the_marks_and_no_error_before_the_setpoint(states, figure):
    _, ax = figure
    below = plot.draw_errors(ax, [("run", states)])
    for a in (ax, below):
        got = spans(a, "band:run:")
        assert len(got) == len(EXPECTED_BANDS)
        for (x0, x1, name, y, h), (e0, e1, en) in zip(got, EXPECTED_BANDS):
            assert (x0, x1, name) == (pytest.approx(e0), pytest.approx(e1), en)
            assert (y, h) == (0.0, 1.0)  # one run: the whole height
        marks = sorted(line.get_xdata()[0] for line in a.get_lines() if line.get_gid() == "setpoint:run")
        assert marks == pytest.approx([t for t, _ in SETPOINTS])
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "run"]
    t, d = line.get_data()
    assert np.isnan(d[t < SETPOINTS[0][0] - 1e-9]).all() and np.isfinite(d[t >= SETPOINTS[0][0]]).all()
    legend = [x.get_text() for x in ax.get_legend().get_texts()]
    assert legend == ["run", "OPERATIONAL", "STOPPED", "E-STOP", "FAULT", "setpoint change"]
    assert ax.get_ylabel() == "distance error [m]" and below.get_ylabel() == "heading error [deg]"
    assert below.get_xlabel() == "t [s]"


def test_several_runs_get_strips_and_distinct_styles(states, tmp_path, figure):
    _, ax = figure
    other = read_states(write_log(tmp_path / "b.lcmlog", pose=(1.0, 1.0, 0.0)))
    plot.draw_distance(ax, [("BLS", states), ("PID", other)])
    for i, label in enumerate(("BLS", "PID")):
        got = spans(ax, f"band:{label}:")
        assert len(got) == len(EXPECTED_BANDS)
        for *_, y, h in got:
            assert (y, h) == (pytest.approx(i * plot.STRIP), pytest.approx(plot.STRIP))
    lines = {ln.get_label(): ln for ln in ax.get_lines() if ln.get_label() in ("BLS", "PID")}
    a, b = lines["BLS"], lines["PID"]
    assert a.get_color() != b.get_color()
    assert a.get_linestyle() != b.get_linestyle() and a.get_marker() != b.get_marker()
    every = a.get_markevery()
    assert every == STEPS // plot.MARKS_PER_LINE  # markers every few points, not on every step


def test_streamed_setpoint_marks_only_its_first_and_last(tmp_path, figure):
    _, ax = figure
    s = read_states(write_log(tmp_path / "r.lcmlog"))
    moving = s["t"] >= 2.0
    s["target_x"] = np.where(moving, s["target_x"] + s["t"], s["target_x"])  # a new target every step
    plot.draw_distance(ax, [("run", s)])
    marks = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_gid() == "setpoint:run")
    assert marks == pytest.approx([SETPOINTS[0][0], LAST_T])
    assert "streamed setpoint: first and last" in [x.get_text() for x in ax.get_legend().get_texts()]


def test_wheels_coloured_by_wheel_styled_by_run(states, tmp_path, figure):
    _, ax = figure
    other = read_states(write_log(tmp_path / "b.lcmlog"))
    plot.draw_wheels(ax, [("BLS", states), ("PID", other)])
    w = {ln.get_gid(): ln for ln in ax.get_lines() if str(ln.get_gid()).startswith("wheel:")}
    assert len(w) == 8
    assert w["wheel:BLS:1"].get_color() == w["wheel:PID:1"].get_color() != w["wheel:BLS:2"].get_color()
    assert w["wheel:BLS:1"].get_linestyle() != w["wheel:PID:1"].get_linestyle()
    assert [x.get_text() for x in ax.get_legend().get_texts()][:6] == ["w1", "w2", "w3", "w4", "BLS", "PID"]


def test_settling_inset_zooms_on_the_band_and_marks_the_settling_times(tmp_path, figure):
    _, ax = figure
    runs = [("BLS", read_states(write_log(tmp_path / "a.lcmlog", approach=(5.0, 0.8)))),
            ("PID", read_states(write_log(tmp_path / "b.lcmlog", approach=(5.0, 1.4))))]
    plot.draw_distance(ax, runs, inset=True)
    (inset,) = [a for a in ax.child_axes if a.get_gid() == "settling inset"]
    d0 = 5.0
    band = SETTLING_BAND * d0
    # The robot closes as d0 exp(-(t - 1) / tau): it enters the band at 1 + tau ln(1 / 0.02), on a step.
    settled = {}
    for label, tau in (("BLS", 0.8), ("PID", 1.4)):
        (mark,) = [ln for ln in inset.get_lines() if ln.get_gid() == f"settled:{label}"]
        settled[label] = mark.get_xdata()[0]
        assert settled[label] == pytest.approx(1.0 + tau * math.log(1.0 / SETTLING_BAND), abs=DT + 1e-9)
    (line,) = [ln for ln in inset.get_lines() if ln.get_gid() == "settling band"]
    assert line.get_ydata()[0] == pytest.approx(band)
    assert inset.get_ylim() == pytest.approx((0.0, 3.0 * band))
    x0, x1 = inset.get_xlim()
    assert x0 < settled["BLS"] < settled["PID"] < x1 and x1 == pytest.approx(LAST_T)


def test_cli_plots_the_synthetic_log(tmp_path, capsys):
    log = write_log(tmp_path / "run.lcmlog")
    png = tmp_path / "run.png"
    with pytest.raises(SystemExit) as exc:
        cli.main(["plot", log, "-o", str(png)])
    assert exc.value.code == 0 and png.stat().st_size > 0
    with pytest.raises(SystemExit) as exc:
        cli.main(["plot", log, "-o", str(tmp_path / "s.png"), "--split"])
    out = capsys.readouterr().out.split()
    assert exc.value.code == 0 and out[0] == str(png)
    assert out[1:] == [str(tmp_path / f"s_{name}.png") for name in ("trajectory", "error", "wheels")]


def test_settling_inset_skips_a_run_without_setpoint(tmp_path, figure):
    _, ax = figure
    none = read_states(write_log(tmp_path / "n.lcmlog"))
    none["setpoint_valid"][:] = False
    approach = read_states(write_log(tmp_path / "a.lcmlog", approach=(5.0, 0.8)))
    assert plot.draw_settling_inset(ax, [("A", none)]) is None
    inset = plot.draw_settling_inset(ax, [("A", none), ("B", approach)])
    marks = [ln.get_gid() for ln in inset.get_lines() if str(ln.get_gid()).startswith("settled:")]
    assert marks == ["settled:B"]
