"""Brain-limbic-system controller, one channel (paper Eq. 4-12).

The interpretation, bounds and guards are those of docs/controller.md:

    rho = min(|e| / err_norm, 1)
    SI  = sin(pi/2 rho) for rho <= rho_c, else 1/(1 + exp(-12 (rho - 0.5)))
    A = G_A SI, OFC = G_OFC SI, MO = A - OFC
    Rew = min(SI + 1/(SI I), rew_max) if SI > 0 (rew_max if SI I = 0),
          rew_zero if SI = 0
    G_A   <- min(G_A + alpha SI max(0, Rew - A), g_a_max)
    G_OFC <- clip(G_OFC + beta SI (MO - Rew), -g_ofc_max, g_ofc_max)
    I     <- clip(I + MO dt, 0, int_max)
    u     = sign(e) clip(out_gain MO, -out_max, out_max)
"""

import math
from dataclasses import dataclass, replace


def sine_curve(rho):
    return math.sin(math.pi / 2.0 * rho)


def sigmoid_curve(rho):
    return 1.0 / (1.0 + math.exp(-12.0 * (rho - 0.5)))


def rho_c(tol=1e-15):
    """The crossing of the sine and sigmoid curves where the sigmoid overtakes
    the sine: the root of sigmoid - sine in [0.5, 0.75], by bisection."""
    lo, hi = 0.5, 0.75
    assert sigmoid_curve(lo) < sine_curve(lo) and sigmoid_curve(hi) > sine_curve(hi)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if sigmoid_curve(mid) <= sine_curve(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


RHO_C = rho_c()


def si_design(rho, rc=RHO_C):
    """SI design function, Eq. 9/10, rho clamped into [0, 1]."""
    if rho <= 0.0:
        return 0.0
    rho = min(rho, 1.0)
    return sine_curve(rho) if rho <= rc else sigmoid_curve(rho)


@dataclass
class BlsParams:
    dt: float = 0.01
    err_norm: float = 5.0
    alpha: float = 0.05
    beta: float = 0.1
    g_a_init: float = 0.0
    g_ofc_init: float = 0.0
    g_a_max: float = 20.0
    g_ofc_max: float = 20.0
    rew_max: float = 10.0
    rew_zero: float = 1.0
    int_max: float = 1000.0
    out_gain: float = 1.8
    out_max: float = 1.8


def default_params(channel):
    """Documented defaults: channel 'trans' or 'rot'."""
    if channel == "rot":
        return BlsParams(err_norm=math.pi, out_gain=1.5, out_max=1.5)
    if channel == "trans":
        return BlsParams()
    raise ValueError(channel)


class Bls:
    def __init__(self, params):
        p = replace(params)
        if not (p.dt > 0 and p.err_norm > 0 and 0 <= p.alpha < p.beta <= 1):
            raise ValueError("bad BLS parameters")
        self.p = p
        self.rho_c = RHO_C
        self.reset()

    def reset(self):
        self.g_a = self.p.g_a_init
        self.g_ofc = self.p.g_ofc_init
        self.mo_int = 0.0
        self.si = self.rew = self.mo = self.u = 0.0

    def reward(self, si):
        p = self.p
        if si <= 0.0:
            return p.rew_zero
        q = si * self.mo_int
        if q <= 0.0:
            return p.rew_max
        return min(si + 1.0 / q, p.rew_max)

    def step(self, err):
        p = self.p
        si = si_design(abs(err) / p.err_norm, self.rho_c)
        a = self.g_a * si
        ofc = self.g_ofc * si
        mo = a - ofc
        rew = self.reward(si)
        self.g_a = min(self.g_a + p.alpha * si * max(0.0, rew - a), p.g_a_max)
        self.g_ofc = min(max(self.g_ofc + p.beta * si * (a - ofc - rew), -p.g_ofc_max), p.g_ofc_max)
        self.mo_int = min(max(self.mo_int + mo * p.dt, 0.0), p.int_max)
        u = min(max(p.out_gain * mo, -p.out_max), p.out_max)
        if err < 0:
            u = -u
        self.si, self.rew, self.mo, self.u = si, rew, mo, u
        return u
