"""Motion controller: world-frame pose error -> four wheel speeds.

The pipeline of docs/controller.md: errors, controller (BLS or PID per
channel), speed along the direction to the target, feed-forward, velocity
limits, acceleration limits, rotation into the body frame by -theta, inverse
kinematics, and scaling of all four wheels together.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from . import bls as bls_mod
from . import pid as pid_mod
from .kinematics import DEFAULT_ALPHAS_DEG, Kinematics

BLS, PID = "bls", "pid"


def wrap(a):
    """Angle into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class MotionParams:
    alphas: tuple = tuple(math.radians(a) for a in DEFAULT_ALPHAS_DEG)
    mount_radius: float = 0.20
    wheel_radius: float = 0.05
    bls: dict = field(default_factory=lambda: {c: bls_mod.default_params(c) for c in ("trans", "rot")})
    pid: dict = field(default_factory=lambda: {c: pid_mod.default_params(c) for c in ("trans", "rot")})
    ctrl: str = BLS
    dt: float = 0.01
    v_max: float = 2.0
    w_max: float = 1.5
    a_max: float = 2.0
    alpha_max: float = 4.0
    wheel_max: float = 50.0


class Motion:
    def __init__(self, params):
        self.p = params
        self.kin = Kinematics(params.alphas, params.mount_radius, params.wheel_radius)
        for c in ("trans", "rot"):
            params.bls[c].dt = params.dt
            params.pid[c].dt = params.dt
        self.bls = {c: bls_mod.Bls(params.bls[c]) for c in ("trans", "rot")}
        self.pid = {c: pid_mod.Pid(params.pid[c]) for c in ("trans", "rot")}
        self.ctrl = params.ctrl
        self.reset()

    def reset(self):
        for c in ("trans", "rot"):
            self.bls[c].reset()
            self.pid[c].reset()
        self.prev_pose = None
        self.prev_cmd = np.zeros(3)

    def set_controller(self, ctrl):
        if ctrl not in (BLS, PID):
            raise ValueError(ctrl)
        if ctrl != self.ctrl:
            for c in ("trans", "rot"):
                (self.bls if ctrl == BLS else self.pid)[c].reset()
            self.ctrl = ctrl

    def step(self, pose, target, ff=None):
        """pose, target: (x, y, theta); ff: world twist or None.
        Returns (wheels[4], telemetry dict)."""
        p = self.p
        x, y, th = pose
        dx, dy = target[0] - x, target[1] - y
        d = math.hypot(dx, dy)
        eth = wrap(target[2] - th)
        dy_trans = dy_rot = 0.0
        if self.prev_pose is not None:
            mx, my = x - self.prev_pose[0], y - self.prev_pose[1]
            if d > 0:
                dy_trans = (mx * dx + my * dy) / d
            dy_rot = wrap(th - self.prev_pose[2])
        tm = {"dist_err": d, "heading_err": eth}
        if self.ctrl == BLS:
            s = self.bls["trans"].step(d)
            w = self.bls["rot"].step(eth)
            tm["si"] = (self.bls["trans"].si, self.bls["rot"].si)
            tm["rew"] = (self.bls["trans"].rew, self.bls["rot"].rew)
            tm["mo"] = (self.bls["trans"].mo, self.bls["rot"].mo)
        else:
            s = self.pid["trans"].step(d, dy_trans)
            w = self.pid["rot"].step(eth, dy_rot)
            tm["si"] = tm["rew"] = (0.0, 0.0)
            tm["mo"] = (s, w)
        tm["cmd"] = (max(s, 0.0), w)
        s = max(s, 0.0)
        v = np.array([s * dx / d, s * dy / d]) if d > 0 else np.zeros(2)
        if ff is not None:
            v = v + np.asarray(ff[:2], dtype=float)
            w = w + ff[2]
        flags = set()
        n = math.hypot(*v)
        if n > p.v_max:
            v = v * (p.v_max / n)
            flags.add("vel")
        if abs(w) > p.w_max:
            w = math.copysign(p.w_max, w)
            flags.add("vel")
        dv = v - self.prev_cmd[:2]
        n = math.hypot(*dv)
        lim = p.a_max * p.dt
        if n > lim:
            v = self.prev_cmd[:2] + dv * (lim / n)
            flags.add("acc")
        wl = p.alpha_max * p.dt
        if abs(w - self.prev_cmd[2]) > wl:
            w = self.prev_cmd[2] + math.copysign(wl, w - self.prev_cmd[2])
            flags.add("acc")
        c, sn = math.cos(th), math.sin(th)
        body = np.array([c * v[0] + sn * v[1], -sn * v[0] + c * v[1], w])
        wheels = self.kin.inverse(*body)
        m = np.max(np.abs(wheels))
        if m > p.wheel_max:
            k = p.wheel_max / m
            wheels = wheels * k
            v = v * k
            w = w * k
            body = body * k
            flags.add("wheel")
        self.prev_cmd = np.array([v[0], v[1], w])
        self.prev_pose = (x, y, th)
        tm["body"] = tuple(body)
        tm["flags"] = flags
        return wheels, tm
