"""owmr demo's pictures: BLS and PID told apart at a glance (colour, line style, markers every few
points) and an inset zooming on where they settle, on figures drawn from the demo's own code path.

The bus run is replaced by a synthetic LCM log per controller: the robot closes on the demo's
target along a straight line as d0 exp(-t / tau), tau smaller for BLS, so the settling times are
known here (owmr.metrics' 2 % band: t = tau ln 50, on a control step).
"""

import json
import math
import os

import lcm
import numpy as np
import pytest

from owmr import cli, demo, plot
from owmr.lcm_types import STATE_CHANNEL, plant_state_t
from owmr.metrics import SETTLING_BAND
from owmr.protocol import NmtState, NodeState

DT = 0.01
STEPS = 2000
TARGET = (12.0, 11.0, 2 * math.pi / 3)
TAU = {"bls": 1.5, "pid": 2.5}


def settles_at(tau):
    """First step time with d0 exp(-t / tau) <= 2 % of d0."""
    return math.ceil(tau * math.log(1.0 / SETTLING_BAND) / DT - 1e-9) * DT


def fake_run(sc, channel, out_dir, bus_args=None, firmware="posix", **_):
    """Stands in for owmr.run.run_scenario: writes the synthetic run of sc's controller."""
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "run.lcmlog")
    tau = TAU[sc["controller"]]
    lc = lcm.LCM(f"file://{path}?mode=w")
    for k in range(STEPS):
        t = k * DT
        u = 1.0 - math.exp(-t / tau)
        m = plant_state_t()
        m.step, m.t, m.dt = k, t, DT
        m.fw_state, m.fw_nmt_state = int(NodeState.OPERATIONAL), int(NmtState.OPERATIONAL)
        m.setpoint_valid, m.setpoint = True, list(TARGET)
        m.pose = [u * TARGET[0], u * TARGET[1], u * TARGET[2]]
        m.pose_meas = list(m.pose)
        m.wheel_actual = [math.exp(-t / tau) * w for w in (10.0, -10.0, 5.0, -5.0)]
        lc.publish(STATE_CHANNEL, m.encode())
    del lc
    return path


@pytest.fixture
def demo_figures(tmp_path, monkeypatch, capsys):
    """Runs `owmr demo` on the synthetic runs; returns (out folder, [(figure, name)] it drew)."""
    monkeypatch.setattr(demo, "run_scenario", fake_run)
    drawn = []
    real = plot.figures

    def spy(*args, **kw):
        out = real(*args, **kw)
        drawn.extend(out)
        return out

    monkeypatch.setattr(plot, "figures", spy)
    out = tmp_path / "demo"
    with pytest.raises(SystemExit) as exc:
        cli.main(["demo", "--out", str(out), "--channel", "vcan0"])
    assert exc.value.code == 0, capsys.readouterr().err
    return out, drawn


def axes_by_ylabel(fig, label):
    (ax,) = [a for a in fig.axes if a.get_ylabel() == label]
    return ax


def lines_of(ax, *labels):
    found = {ln.get_label(): ln for ln in ax.get_lines()}
    return [found[x] for x in labels]


def test_bls_and_pid_have_distinct_styles_everywhere(demo_figures):
    _, drawn = demo_figures
    assert [name for _, name in drawn] == ["all", "trajectory", "error", "wheels"]
    fig = drawn[0][0]
    traj = axes_by_ylabel(fig, "y [m]")
    dist = axes_by_ylabel(fig, "distance error [m]")
    head = axes_by_ylabel(fig, "heading error [deg]")
    for ax, labels in ((traj, ("BLS true", "PID true")), (dist, ("BLS", "PID")), (head, ("BLS", "PID"))):
        bls, pid = lines_of(ax, *labels)
        assert bls.get_color() != pid.get_color()
        assert (bls.get_linestyle(), pid.get_linestyle()) == ("-", "--")
        assert (bls.get_marker(), pid.get_marker()) == ("o", "s")
        assert bls.get_markevery() == STEPS // plot.MARKS_PER_LINE
    wheels = axes_by_ylabel(fig, "wheel speed [rad/s]")
    legend = [t.get_text() for t in wheels.get_legend().get_texts()]
    assert {"BLS", "PID", "w1", "w4"} <= set(legend)
    ws = {ln.get_gid(): ln for ln in wheels.get_lines() if str(ln.get_gid()).startswith("wheel:")}
    assert ws["wheel:BLS:1"].get_linestyle() == "-" and ws["wheel:PID:1"].get_linestyle() == "--"


def test_inset_zooms_on_the_settling_of_both(demo_figures):
    out, drawn = demo_figures
    summary = json.loads((out / "summary.json").read_text())["results"]
    for fig, name in drawn:
        if name not in ("all", "error"):
            continue
        dist = axes_by_ylabel(fig, "distance error [m]")
        (inset,) = [a for a in dist.child_axes if a.get_gid() == "settling inset"]
        marks = {ln.get_gid(): ln.get_xdata()[0] for ln in inset.get_lines() if str(ln.get_gid()).startswith("settled:")}
        for ctrl in ("bls", "pid"):
            assert marks[f"settled:{ctrl.upper()}"] == pytest.approx(settles_at(TAU[ctrl]), abs=1e-6)
            assert marks[f"settled:{ctrl.upper()}"] == pytest.approx(summary[ctrl]["settling_time_s"])
        d0 = math.hypot(TARGET[0], TARGET[1])
        assert inset.get_ylim() == pytest.approx((0.0, 3 * SETTLING_BAND * d0))
        x0, x1 = inset.get_xlim()
        assert x0 < marks["settled:BLS"] < marks["settled:PID"] < x1
        legend = [t.get_text() for t in inset.get_legend().get_texts()]
        assert legend[0] == f"BLS settled at t = {settles_at(TAU['bls']):.2f} s"
        # the zoom is shown on the main axes: a rectangle of the inset's limits
        (zoom,) = [a for a in dist.get_children() if a.get_gid() == "settling zoom"]
        assert np.allclose(zoom.rectangle.get_bbox().extents, (x0, 0.0, x1, 3 * SETTLING_BAND * d0))
    assert sorted(os.listdir(out)) == sorted(["bls", "pid", "bls.lcmlog", "pid.lcmlog", "summary.json", "demo.png",
                                              "demo_trajectory.png", "demo_error.png", "demo_wheels.png"])
