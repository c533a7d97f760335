"""PID baseline, one channel (docs/controller.md).

    P = kp e;  I = ki * integral(e dt), |I| <= i_max, held (conditional
    integration) while P + I_prev + D is past a limit and e pushes further;
    D = first-order low pass (a = dt / (d_tf + dt)) of -kd dy/dt, dy the
    measurement change since the last step;  u = clip(P + I + D).
"""

from dataclasses import dataclass, replace


@dataclass
class PidParams:
    dt: float = 0.01
    kp: float = 1.0
    ki: float = 0.05
    kd: float = 0.1
    d_tf: float = 0.05
    i_max: float = 0.02
    out_min: float = 0.0
    out_max: float = 1.8


def default_params(channel):
    if channel == "rot":
        return PidParams(kp=2.0, ki=1.0, kd=0.2, i_max=0.3, out_min=-1.5, out_max=1.5)
    if channel == "trans":
        return PidParams()
    raise ValueError(channel)


class Pid:
    def __init__(self, params):
        self.p = replace(params)
        if not (self.p.dt > 0 and self.p.out_min <= self.p.out_max):
            raise ValueError("bad PID parameters")
        self.reset()

    def reset(self):
        self.ie = 0.0  # integral of e dt
        self.p_term = self.i_term = self.d_term = self.u = 0.0

    def step(self, e, dy):
        p = self.p
        pt = p.kp * e
        d_raw = -p.kd * dy / p.dt
        a = p.dt / (p.d_tf + p.dt)
        dterm = self.d_term + a * (d_raw - self.d_term)
        pre = pt + self.i_term + dterm
        hold = (pre > p.out_max and e > 0) or (pre < p.out_min and e < 0)
        if not hold and p.ki > 0:
            lim = p.i_max / p.ki
            self.ie = min(max(self.ie + e * p.dt, -lim), lim)
        it = p.ki * self.ie
        u = min(max(pt + it + dterm, p.out_min), p.out_max)
        self.p_term, self.i_term, self.d_term, self.u = pt, it, dterm, u
        return u
