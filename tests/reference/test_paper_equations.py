"""The reference model against the paper itself, equation by equation.

docs/controller.md, the reference model and the C core were written side by
side, so a misreading of the paper in the document would be shared by all
three and no comparison between them could see it. These tests go back to
Kim, Suh & Han (2020), Eq. 1-12, and check the reference (tests/reference)
against values worked out by hand from the printed equations: small inputs
chosen so that the arithmetic is short, the arithmetic written beside each
check, and every expected value a literal (or plain arithmetic on literals)
that does not come from the code under test.

Wherever the project had to choose something the paper does not say (the
discretisation, the guards, bounds and initial values, the sign handling),
the docstring says so, as "Project choice, paper silent: ...". Where the
project reads the paper in a way it could have read otherwise, it says
"Project reading: ...".

The paper prints no equation for its PID baseline (section 5.1 only names
"the PID controller"); the PID tests check the textbook form
u = kp e + ki integral(e dt) + kd de/dt, and everything beyond it is a
project choice.
"""

import math

import numpy as np
import pytest

from reference import bls, pid
from reference.kinematics import Kinematics

# sin(pi/4) = sqrt(2)/2, written out once.
S45 = 0.7071067811865476


def channel(**kw):
    """One BLS channel with round numbers: err_norm 6, so an error of 2 is
    rho = 1/3 and SI = sin(pi/6) = 0.5; out_gain 1 so that u = MO; no bound
    active unless a test asks for it."""
    p = dict(dt=0.01, err_norm=6.0, alpha=0.05, beta=0.1, g_a_init=0.0, g_ofc_init=0.0,
             g_a_max=100.0, g_ofc_max=100.0, rew_max=10.0, rew_zero=1.0, int_max=1000.0,
             out_gain=1.0, out_max=100.0)
    p.update(kw)
    return bls.Bls(bls.BlsParams(**p))


def with_state(b, g_a, g_ofc, integral):
    """Set the learnt state of a channel, as if earlier steps had left it."""
    b.g_a, b.g_ofc, b.mo_int = g_a, g_ofc, integral
    return b


# ---- Eq. 9 and 10: the sensory input ---------------------------------------

def test_eq9_si_sine_branch():
    """Eq. 9: SI_v = sin(pi/2 rho_v) for 0 <= rho_v <= rho_c.

    rho = 1/3: sin(pi/6) = 0.5; rho = 1/2: sin(pi/4) = sqrt(2)/2;
    rho = 0.6: sin(0.3 pi) = sin 54 deg = (1 + sqrt 5)/4 = 0.8090169944;
    rho = 0: sin 0 = 0."""
    assert bls.si_design(1.0 / 3.0) == pytest.approx(0.5, abs=1e-15)
    assert bls.si_design(0.5) == pytest.approx(S45, abs=1e-15)
    assert bls.si_design(0.6) == pytest.approx((1.0 + math.sqrt(5.0)) / 4.0, abs=1e-15)
    assert bls.si_design(0.0) == 0.0


def test_eq9_si_sigmoid_branch():
    """Eq. 9: SI_v = 1 / (1 + e^(-12 (rho_v - 0.5))) for rho_c < rho_v <= 1.

    rho = 0.7:  exponent -12 * 0.2  = -2.4, e^-2.4 = 0.0907179533,
                1 / 1.0907179533 = 0.9168273035;
    rho = 0.75: exponent -3, e^-3 = 0.0497870684, 1 / 1.0497870684 = 0.9525741268
                (the sine would give sin(3 pi/8) = 0.9238795325: the sigmoid is the
                "highest value function" here, as the paper wants);
    rho = 1:    exponent -6, e^-6 = 0.0024787522, 1 / 1.0024787522 = 0.9975273768."""
    assert bls.si_design(0.7) == pytest.approx(0.9168273035, abs=1e-10)
    assert bls.si_design(0.75) == pytest.approx(0.9525741268, abs=1e-10)
    assert bls.si_design(1.0) == pytest.approx(0.9975273768, abs=1e-10)


def test_eq9_rho_c_is_an_intersection_of_sine_and_sigmoid():
    """Eq. 9: rho_c is "the intersecting between the sine function and sigmoid
    function".

    Project reading: the curves cross three times in [0, 1] (near 0.0016,
    0.6419 and 0.9333; docs/controller.md); the paper's Fig. 4 and its "if
    rho > rho_c the sigmoid is used" fit only the middle one, where the
    sigmoid overtakes the sine. At rho = 0.641932: sin(pi/2 * 0.641932) =
    sin(1.0083444) = 0.84595015, 1 / (1 + e^(-12 * 0.141932)) =
    1 / (1 + e^-1.703184) = 1 / 1.1821028 = 0.84595013, equal to 2.4e-8."""
    assert bls.RHO_C == pytest.approx(0.641932, abs=1e-6)
    # Below rho_c the sine is taken, above it the sigmoid.
    # rho = 0.64: sin(0.32 pi) = 0.8443279255, sigmoid(1.68) = 0.8429045
    assert bls.si_design(0.64) == pytest.approx(0.8443279255, abs=1e-10)
    # rho = 0.65: sigmoid(1.8) = 1 / (1 + 0.1652989) = 0.8581489351 (sine 0.8526401644)
    assert bls.si_design(0.65) == pytest.approx(0.8581489351, abs=1e-10)


def test_eq9_project_choices_outside_the_paper_range():
    """Eq. 9 defines SI for 0 <= rho <= 1 only.

    Project choice, paper silent: rho = min(|err| / err_norm, 1), so rho > 1
    gives SI(1) = 0.9975273768, and a negative rho (never formed, since |err|
    is used) gives 0. Project choice, paper silent: above the third crossing
    (rho > 0.9333) SI stays on the sigmoid although the sine is higher there
    (rho = 0.95: sine 0.9969173337, sigmoid 1 / (1 + e^-5.4) =
    1 / 1.0045165809 = 0.9955037268)."""
    assert bls.si_design(1.7) == pytest.approx(0.9975273768, abs=1e-10)
    assert bls.si_design(-0.3) == 0.0
    assert bls.si_design(0.95) == pytest.approx(0.9955037268, abs=1e-10)


def test_eq9_normalisation_of_the_distance_error():
    """Eq. 9: rho_v is "the normalized distance error".

    Project choice, paper silent: rho = |d| / err_norm with err_norm 5 m for
    translation and pi rad for rotation (docs/controller.md). A 2.5 m
    distance is rho = 0.5, SI = sin(pi/4) = 0.7071067812."""
    b = bls.Bls(bls.default_params("trans"))
    assert b.p.err_norm == 5.0
    b.step(2.5)
    assert b.si == pytest.approx(S45, abs=1e-15)


def test_eq10_si_of_the_heading_error_is_symmetric():
    """Eq. 10: SI_w has the form of Eq. 9, with rho_w the normalised angular error.

    Project choice, paper silent: err_norm = pi and rho_w = |e_theta| / pi, so a
    heading error of +pi/2 and of -pi/2 are both rho = 0.5, SI = sqrt(2)/2; the
    sign of the error is put back on the output only (test_mo_output_...)."""
    for e in (math.pi / 2, -math.pi / 2):
        b = bls.Bls(bls.default_params("rot"))
        b.step(e)
        assert b.si == pytest.approx(S45, abs=1e-15)


# ---- Eq. 4-6: amygdala, OFC and the model output ---------------------------

def test_eq4_to_6_amygdala_ofc_and_mo():
    """Eq. 5: A = G_A SI; Eq. 6: OFC = G_OFC SI; Eq. 4: MO = sum(A - OFC).

    Project choice, paper silent on the streams: one sensing stream per
    channel, so each sum has one term. G_A = 3, G_OFC = 1, SI = 0.5
    (err 2, err_norm 6): A = 1.5, OFC = 0.5, MO = 1.0. With out_gain 1,
    u = MO = 1.0."""
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.4)
    u = b.step(2.0)
    assert b.si == pytest.approx(0.5, abs=1e-15)
    assert b.mo == pytest.approx(1.0, abs=1e-14)
    assert u == pytest.approx(1.0, abs=1e-14)


def test_eq4_mo_is_formed_with_the_gains_before_learning():
    """Eq. 4-8 give no order within a step.

    Project choice, paper silent: MO is formed with the gains learnt up to
    the previous step; Eq. 7 and 8 then update them for the next step. From
    zero gains (project choice, paper silent: g_a_init = g_ofc_init = 0), a
    constant error 2 (SI = 0.5), alpha 0.05, beta 0.1, dt 0.01, rew_max 10:

    step 1: A = OFC = MO = 0; I = 0 so Rew = rew_max = 10 (Eq. 11 guard);
            G_A   = 0 + 0.05 * 0.5 * (10 - 0)     = 0.25
            G_OFC = 0 + 0.1 * 0.5 * (0 - 0 - 10)  = -0.5;   I = 0 + 0 * 0.01 = 0
    step 2: A = 0.25 * 0.5 = 0.125, OFC = -0.5 * 0.5 = -0.25, MO = 0.375;
            I is still 0, so Rew = 10 again;
            G_A   = 0.25 + 0.025 * (10 - 0.125)          = 0.496875
            G_OFC = -0.5 + 0.05 * (0.125 + 0.25 - 10)    = -0.98125
            I = 0.375 * 0.01 = 0.00375
    step 3: A = 0.2484375, OFC = -0.490625, MO = 0.7390625;
            Rew = 0.5 + 1 / (0.5 * 0.00375) = 533.83 > 10, so 10."""
    b = channel()
    assert b.step(2.0) == 0.0
    assert (b.g_a, b.g_ofc, b.mo_int) == pytest.approx((0.25, -0.5, 0.0), abs=1e-15)
    assert b.step(2.0) == pytest.approx(0.375, abs=1e-15)
    assert b.rew == 10.0
    assert (b.g_a, b.g_ofc, b.mo_int) == pytest.approx((0.496875, -0.98125, 0.00375), abs=1e-15)
    assert b.step(2.0) == pytest.approx(0.7390625, abs=1e-15)
    assert b.rew == 10.0


# ---- Eq. 7 and 8: learning -------------------------------------------------

def test_eq7_amygdala_learning():
    """Eq. 7: dG_A = alpha SI max(0, Rew - sum A).

    G_A = 3, G_OFC = 1, I = 0.4, SI = 0.5: A = 1.5;
    Rew = 0.5 + 1 / (0.5 * 0.4) = 5.5 (Eq. 11);
    dG_A = 0.05 * 0.5 * max(0, 5.5 - 1.5) = 0.025 * 4 = 0.1, G_A = 3.1."""
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.4)
    b.step(2.0)
    assert b.rew == pytest.approx(5.5, abs=1e-14)
    assert b.g_a == pytest.approx(3.1, abs=1e-14)


def test_eq7_amygdala_never_unlearns():
    """Eq. 7: the max(0, .) keeps G_A from decreasing ("once learned, it is permanent").

    G_A = 16, SI = 0.5: A = 8 > Rew = 5.5 (I = 0.4), so dG_A = 0.05 * 0.5 *
    max(0, -2.5) = 0 and G_A stays 16."""
    b = with_state(channel(), g_a=16.0, g_ofc=2.0, integral=0.4)
    b.step(2.0)
    assert b.g_a == 16.0


def test_eq8_ofc_learning():
    """Eq. 8: dG_OFC = beta SI (sum A - sum OFC - Rew).

    G_A = 3, G_OFC = 1, I = 0.4, SI = 0.5: A = 1.5, OFC = 0.5, Rew = 5.5;
    dG_OFC = 0.1 * 0.5 * (1.5 - 0.5 - 5.5) = 0.05 * -4.5 = -0.225,
    G_OFC = 0.775."""
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.4)
    b.step(2.0)
    assert b.g_ofc == pytest.approx(0.775, abs=1e-14)


def test_eq8_ofc_learning_is_not_monotonic():
    """Eq. 8: "the OFC learning is not constrained to be monotonic".

    G_A = 16, G_OFC = 2, I = 0.4, SI = 0.5: A = 8, OFC = 1, Rew = 5.5;
    dG_OFC = 0.05 * (8 - 1 - 5.5) = 0.075 > 0, G_OFC = 2.075 (the previous
    test had it fall)."""
    b = with_state(channel(), g_a=16.0, g_ofc=2.0, integral=0.4)
    b.step(2.0)
    assert b.g_ofc == pytest.approx(2.075, abs=1e-14)


def test_eq7_eq8_no_reward():
    """Eq. 7-8 with no reward: "the amygdaloid gains are not affected where no
    reward occurs; however, the OFC gain rapidly increases and inhibits the
    output" (section 3.2).

    Rew never is 0 in this design (Rew >= SI when SI > 0, Rew = c > 0 when
    SI = 0), so the reward is forced to 0 here to check the rules alone:
    G_A = 3, G_OFC = 1, SI = 0.5: A = 1.5, OFC = 0.5;
    dG_A = 0.025 * max(0, 0 - 1.5) = 0; dG_OFC = 0.05 * (1.5 - 0.5 - 0) = 0.05."""
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.4)
    b.reward = lambda si: 0.0
    b.step(2.0)
    assert b.g_a == 3.0
    assert b.g_ofc == pytest.approx(1.05, abs=1e-14)


def test_eq7_eq8_learning_rates_and_gain_bounds():
    """Eq. 7-8: alpha in [0, 1], "the learning rate of the amygdala is set to be
    lower than that of OFC".

    Project choice (from the paper's advice): alpha < beta <= 1 is enforced;
    alpha = 0.05 and beta = 0.1 per step. Project choice, paper silent: the
    gains are bounded, G_A <= g_a_max and |G_OFC| <= g_ofc_max (20 each).
    Inside the bounds, G_A = 19.9, G_OFC = 0, I = 0.1, SI = 0.5: A = 9.95,
    Rew = min(0.5 + 1 / 0.05, 10) = 10, dG_A = 0.025 * (10 - 9.95) = 0.00125,
    G_A = 19.90125. At the bounds, rew_max = 100 and I = 0.01:
    Rew = min(0.5 + 1 / 0.005, 100) = 100; dG_A = 0.025 * (100 - 9.95) =
    2.25125, 22.15 -> 20; and G_A = 0, G_OFC = -19.9: OFC = -9.95,
    dG_OFC = 0.05 * (0 + 9.95 - 100) = -4.5025, -24.4 -> -20."""
    with pytest.raises(ValueError):
        channel(alpha=0.1, beta=0.1)
    with pytest.raises(ValueError):
        channel(alpha=0.5, beta=1.5)
    bounded = dict(g_a_max=20.0, g_ofc_max=20.0)
    b = with_state(channel(**bounded), g_a=19.9, g_ofc=0.0, integral=0.1)
    b.step(2.0)
    assert b.g_a == pytest.approx(19.90125, abs=1e-12)
    b = with_state(channel(rew_max=100.0, **bounded), g_a=19.9, g_ofc=0.0, integral=0.01)
    b.step(2.0)
    assert b.rew == 100.0 and b.g_a == 20.0
    b = with_state(channel(rew_max=100.0, **bounded), g_a=0.0, g_ofc=-19.9, integral=0.01)
    b.step(2.0)
    assert b.g_ofc == -20.0


# ---- Eq. 11 and 12: the reward (emotional signal) --------------------------

def test_eq11_reward():
    """Eq. 11: Rew_v = SI_v + 1 / (SI_v * integral(MO_v dt)) for SI_v > 0.

    SI = 0.5, I = 0.4: 0.5 + 1 / 0.2 = 5.5. SI = sqrt(2)/2 (err 3 of 6),
    I = 2: 0.7071067812 + 1 / 1.4142135624 = 0.7071067812 + 0.7071067812
    = 1.4142135624.

    Project choice, paper silent on the discretisation: the integral is the
    sum of MO dt over the previous steps (this step's MO is added after the
    reward is formed): I = 0.4 before, 0.4 + 1.0 * 0.01 = 0.41 after."""
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.4)
    b.step(2.0)
    assert b.rew == pytest.approx(5.5, abs=1e-14)
    assert b.mo_int == pytest.approx(0.41, abs=1e-15)
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=2.0)
    b.step(3.0)
    assert b.rew == pytest.approx(2 * S45, abs=1e-14)


def test_eq11_reward_at_zero_sensory_input():
    """Eq. 11: Rew_v = c_v for SI_v = 0, "an arbitrary, non-zero, positive constant".

    Project choice: c = rew_zero = 1 by default; with rew_zero = 2.5 and
    err = 0 the reward is 2.5, and since both rules are proportional to SI = 0
    no gain moves (dG_A = 0.05 * 0 * ... = 0) and MO = G SI = 0."""
    b = with_state(channel(rew_zero=2.5), g_a=3.0, g_ofc=1.0, integral=0.4)
    assert b.step(0.0) == 0.0
    assert b.rew == 2.5
    assert (b.g_a, b.g_ofc, b.mo_int) == (3.0, 1.0, 0.4)
    assert bls.default_params("trans").rew_zero == 1.0


def test_eq11_reward_guards():
    """Eq. 11 is unbounded as SI * integral -> 0, and undefined at the first
    step (integral 0).

    Project choice, paper silent: Rew = min(Eq. 11, rew_max), rew_max = 10,
    and Rew = rew_max when SI * I = 0. SI = 0.5, I = 0.1: 0.5 + 1 / 0.05 =
    20.5 -> 10. SI = 0.5, I = 0: -> 10. Project choice, paper silent: the
    integral is kept in [0, int_max]: MO = -1 (G_A 0, G_OFC 2, SI 0.5) with
    I = 0.004 would give 0.004 - 0.01 < 0 -> 0."""
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.1)
    b.step(2.0)
    assert b.rew == 10.0
    b = with_state(channel(), g_a=3.0, g_ofc=1.0, integral=0.0)
    b.step(2.0)
    assert b.rew == 10.0
    b = with_state(channel(), g_a=0.0, g_ofc=2.0, integral=0.004)
    b.step(2.0)
    assert b.mo == pytest.approx(-1.0, abs=1e-15)
    assert b.mo_int == 0.0


def test_eq12_reward_of_the_rotation_channel():
    """Eq. 12: Rew_w = SI_w + 1 / (SI_w * integral(MO_w dt)), c_w at SI_w = 0.

    Rotation defaults (err_norm pi): a heading error of -pi/2 is rho = 0.5,
    SI = sqrt(2)/2; with I = 2: Rew = 0.7071067812 + 1 / 1.4142135624 =
    1.4142135624, the same for +pi/2 (the reward sees |e|, a project choice).

    Project reading: the integral of Eq. 12 is of MO_w, which is formed from
    |e| and is not the signed yaw-rate output (the paper's rho_w in [0, 1]
    has no sign to carry)."""
    for e in (-math.pi / 2, math.pi / 2):
        b = with_state(bls.Bls(bls.default_params("rot")), g_a=3.0, g_ofc=1.0, integral=2.0)
        b.step(e)
        assert b.rew == pytest.approx(2 * S45, abs=1e-14)
        assert b.mo_int == pytest.approx(2.0 + (3.0 - 1.0) * S45 * 0.01, abs=1e-14)


# ---- the controller's output ----------------------------------------------

def test_mo_output_is_the_speed_command():
    """Eq. 4: MO is "the output of the BLS controller", MO_v "the translation
    speed control output" (Eq. 11).

    Project choice, paper silent: the speed is u = sign(e) clip(out_gain MO,
    +-out_max), out_gain 1.8 m/s and out_max 1.8 m/s for translation. So MO
    stays dimensionless and the integral of Eq. 11 is of MO, not of u.
    G_A = 3, G_OFC = 1, SI = 0.5: MO = 1, u = 1.8 * 1 = 1.8; G_A = 2:
    MO = 0.5, u = 0.9; G_A = 5: MO = 2, 3.6 -> clipped to 1.8. For the
    rotation channel (out_gain = out_max = 1.5 rad/s, err_norm pi): e = -pi/2,
    SI = sqrt(2)/2, G_A = 1.5, G_OFC = 0.5: MO = 0.7071067812,
    u = -1.5 * 0.7071067812 = -1.0606601718."""
    for g_a, want in ((3.0, 1.8), (2.0, 0.9), (5.0, 1.8)):
        b = with_state(channel(out_gain=1.8, out_max=1.8), g_a=g_a, g_ofc=1.0, integral=0.4)
        assert b.step(2.0) == pytest.approx(want, abs=1e-14)
    b = with_state(bls.Bls(bls.default_params("rot")), g_a=1.5, g_ofc=0.5, integral=2.0)
    assert b.step(-math.pi / 2) == pytest.approx(-1.0606601718, abs=1e-10)


# ---- PID (the paper's baseline; no equation printed) -----------------------

def pid_channel(**kw):
    p = dict(dt=0.1, kp=0.0, ki=0.0, kd=0.0, d_tf=0.0, i_max=100.0, out_min=-100.0,
             out_max=100.0)
    p.update(kw)
    return pid.Pid(pid.PidParams(**p))


def test_pid_proportional_term():
    """PID, P term kp e (textbook; the paper prints no PID equation).

    kp = 2, e = 0.3: u = 0.6; e = -0.45: u = -0.9."""
    c = pid_channel(kp=2.0)
    assert c.step(0.3, 0.0) == pytest.approx(0.6, abs=1e-15)
    assert c.step(-0.45, 0.0) == pytest.approx(-0.9, abs=1e-15)


def test_pid_integral_term():
    """PID, I term ki integral(e dt) (textbook).

    Project choice, paper silent: the integral is the rectangle sum including
    the current sample, I_k = ki sum_{j<=k} e_j dt. ki = 1, dt = 0.1, e = 2:
    0.2, 0.4, 0.6; then e = -1: 0.6 - 0.1 = 0.5."""
    c = pid_channel(ki=1.0)
    for want in (0.2, 0.4, 0.6):
        assert c.step(2.0, 0.0) == pytest.approx(want, abs=1e-15)
    assert c.step(-1.0, 0.0) == pytest.approx(0.5, abs=1e-15)


def test_pid_derivative_term():
    """PID, D term kd de/dt (textbook).

    Project choice, paper silent: derivative on the measurement, -kd dy/dt,
    which is kd de/dt while the setpoint stands still (e = r - y, de = -dy).
    kd = 0.5, dt = 0.1, dy = -0.2 (the error grows by 0.2): -0.5 * -0.2 / 0.1
    = 1.0. Project choice, paper silent: a first-order low pass,
    D += a (D_raw - D), a = dt / (d_tf + dt); d_tf = 0.1 gives a = 0.5:
    D = 0.5, then 0.5 + 0.5 (1 - 0.5) = 0.75, then 0.875."""
    c = pid_channel(kd=0.5)
    assert c.step(0.0, -0.2) == pytest.approx(1.0, abs=1e-14)
    c = pid_channel(kd=0.5, d_tf=0.1)
    for want in (0.5, 0.75, 0.875):
        assert c.step(0.0, -0.2) == pytest.approx(want, abs=1e-14)


def test_pid_sum_and_saturation():
    """PID, u = P + I + D (textbook), then project choices, paper silent: the
    output is clipped to [out_min, out_max], and the integral holds while the
    unclipped output is past a limit and e pushes further (anti-windup), and
    |I| <= i_max.

    kp 1, ki 1, kd 0.5, dt 0.1, e = 0.3, dy = -0.1: P = 0.3, I = 0.03,
    D = -0.5 * -0.1 / 0.1 = 0.5; u = 0.83.
    Saturation: kp 1, ki 1, out_max 1, e = 5: P + I_prev = 5 > 1 with e > 0,
    so I holds at 0 and u = 1; then e = 0.5: 0.5 < 1, I = 0.05, u = 0.55.
    i_max 0.15, ki 1, e = 1: I = 0.1, then 0.2 -> 0.15, then 0.15."""
    c = pid_channel(kp=1.0, ki=1.0, kd=0.5)
    assert c.step(0.3, -0.1) == pytest.approx(0.83, abs=1e-14)
    c = pid_channel(kp=1.0, ki=1.0, out_max=1.0)
    assert c.step(5.0, 0.0) == 1.0
    assert c.i_term == 0.0
    assert c.step(0.5, 0.0) == pytest.approx(0.55, abs=1e-15)
    c = pid_channel(ki=1.0, i_max=0.15)
    for want in (0.1, 0.15, 0.15):
        assert c.step(1.0, 0.0) == pytest.approx(want, abs=1e-15)


# ---- Eq. 1-3: kinematics ----------------------------------------------------

def default_kin():
    """Project choice, paper silent: wheels at 45, 135, 225 and 315 degrees,
    R = 0.20 m, r = 0.05 m (the paper draws four wheels and gives no numbers)."""
    return Kinematics(np.radians([45.0, 135.0, 225.0, 315.0]), 0.20, 0.05)


def test_eq1_jacobian_entries():
    """Eq. 1: row i of J is (1/r) [-sin a_i, cos a_i, R].

    r = 0.05, R = 0.2: 1/r = 20, R/r = 4; sin 45 = cos 45 = 0.7071067812, so
    20 * 0.7071067812 = 14.1421356237 with the signs of (-sin, cos):
    45: (-, +), 135: (-, -), 225: (+, -), 315: (+, +)."""
    k = default_kin()
    h = 20 * S45  # 14.142135623730951
    want = np.array([[-h, h, 4.0], [-h, -h, 4.0], [h, -h, 4.0], [h, h, 4.0]])
    assert np.max(np.abs(k.J - want)) <= 1e-13


def test_eq1_inverse_kinematics_axis_layout():
    """Eq. 1, V_w = J V, on a layout with exact sines: a = 0, 90, 180, 270 deg,
    rows [0, 1, R], [-1, 0, R], [0, -1, R], [1, 0, R] over r.

    R = 0.2, r = 0.05, V = (1, 2, 3): w1 = (2 + 0.6) / 0.05 = 52,
    w2 = (-1 + 0.6) / 0.05 = -8, w3 = (-2 + 0.6) / 0.05 = -28,
    w4 = (1 + 0.6) / 0.05 = 32."""
    k = Kinematics(np.radians([0.0, 90.0, 180.0, 270.0]), 0.20, 0.05)
    assert np.max(np.abs(k.inverse(1.0, 2.0, 3.0) - [52.0, -8.0, -28.0, 32.0])) <= 1e-12


def test_eq1_inverse_kinematics_default_layout():
    """Eq. 1 on the default layout: V = (1, 2, 0.5) m/s, m/s, rad/s;
    w_i = 20 (-sin a_i + 2 cos a_i) + 4 * 0.5:
    45:  20 * ( -0.70711 + 1.41421) + 2 =  14.14214 + 2 =  16.14214
    135: 20 * ( -0.70711 - 1.41421) + 2 = -42.42641 + 2 = -40.42641
    225: 20 * (  0.70711 - 1.41421) + 2 = -14.14214 + 2 = -12.14214
    315: 20 * (  0.70711 + 1.41421) + 2 =  42.42641 + 2 =  44.42641
    (20 * 0.70711 = 10 sqrt 2 = 14.1421356237, 30 sqrt 2 = 42.4264068712)."""
    k = default_kin()
    s2 = math.sqrt(2.0)
    want = [10 * s2 + 2, -30 * s2 + 2, -10 * s2 + 2, 30 * s2 + 2]
    assert np.max(np.abs(k.inverse(1.0, 2.0, 0.5) - want)) <= 1e-12


def test_eq2_pseudo_inverse_default_layout():
    """Eq. 2: J+ = (J^T J)^-1 J^T.

    Default layout: J^T J = (1/r^2) [[sum sin^2, -sum sin cos, -R sum sin],
    [., sum cos^2, R sum cos], [., ., 4 R^2]] = 400 diag(2, 2, 0.16) =
    diag(800, 800, 64) (sum sin cos = 0.5 - 0.5 + 0.5 - 0.5 = 0, sum sin =
    sum cos = 0). Row 1 of J+: -20 sin a_i / 800 = -sin a_i / 40 =
    -+0.0176776695; row 3: 4 / 64 = 0.0625."""
    k = default_kin()
    assert np.max(np.abs(k.J.T @ k.J - np.diag([800.0, 800.0, 64.0]))) <= 1e-10
    q = S45 / 40  # 0.017677669529663688
    want = np.array([[-q, -q, q, q], [q, -q, -q, q], [0.0625] * 4])
    assert np.max(np.abs(k.J_pinv - want)) <= 1e-15


def test_eq2_pseudo_inverse_of_an_asymmetric_layout():
    """Eq. 2 where Eq. 3's closed form does not hold: a = 0, 90, 180, 90 deg,
    R = r = 1, J rows [0, 1, 1], [-1, 0, 1], [0, -1, 1], [-1, 0, 1].

    J^T J = [[2, 0, -2], [0, 2, 0], [-2, 0, 4]]; its inverse: the (1, 3) block
    [[2, -2], [-2, 4]]^-1 = (1/4) [[4, 2], [2, 2]] = [[1, .5], [.5, .5]], the
    middle 1/2. Times J^T: row 1 = [0, -1, 0, -1] + 0.5 [1, 1, 1, 1] =
    [.5, -.5, .5, -.5]; row 2 = 0.5 [1, 0, -1, 0]; row 3 = 0.5 [0, -1, 0, -1]
    + 0.5 [1, 1, 1, 1] = [.5, 0, .5, 0]. Eq. 3 would give row 1 = (r/2)
    (-sin a_i) = [0, -.5, 0, -.5]: wrong for this layout.

    Project choice: the reference (and the core) use Eq. 2 for any layout
    and Eq. 3 only as a check on the default one."""
    k = Kinematics(np.radians([0.0, 90.0, 180.0, 90.0]), 1.0, 1.0)
    want = np.array([[0.5, -0.5, 0.5, -0.5], [0.5, 0.0, -0.5, 0.0], [0.5, 0.0, 0.5, 0.0]])
    assert np.max(np.abs(k.J_pinv - want)) <= 1e-14
    assert np.max(np.abs(k.J_pinv @ k.J - np.eye(3))) <= 1e-14


def test_eq3_forward_kinematics_default_layout():
    """Eq. 3: V = (r/2) [[-sin a_i], [cos a_i], [1/(2R)]] V_w.

    r/2 = 0.025, 1/(2R) = 2.5. The wheel speeds of test_eq1_... for
    V = (1, 2, 0.5), w = (10s + 2, -30s + 2, -10s + 2, 30s + 2), s = sqrt 2:
    vx = 0.025 * (s/2) (-w1 - w2 + w3 + w4) = 0.025 (s/2) (40 s) = 0.025 * 40 = 1
    vy = 0.025 * (s/2) ( w1 - w2 - w3 + w4) = 0.025 (s/2) (80 s) = 2
    wz = 0.025 * 2.5 * (w1 + w2 + w3 + w4) = 0.0625 * 8 = 0.5."""
    k = default_kin()
    s2 = math.sqrt(2.0)
    w = [10 * s2 + 2, -30 * s2 + 2, -10 * s2 + 2, 30 * s2 + 2]
    assert np.max(np.abs(k.forward(w) - [1.0, 2.0, 0.5])) <= 1e-13
    # The closed form itself, entry by entry: 0.025 * 0.7071067812 = 0.0176776695,
    # 0.025 * 2.5 = 0.0625.
    q = 0.025 * S45
    eq3 = np.array([[-q, -q, q, q], [q, -q, -q, q], [0.0625] * 4])
    assert np.max(np.abs(k.J_pinv - eq3)) <= 1e-15


def test_eq3_least_squares_for_inconsistent_wheels():
    """Eq. 2-3: with four wheels and three degrees of freedom, J+ gives the
    least-squares twist when the wheel speeds disagree (slip).

    Default layout, w = (1, 0, 0, 0): vx = 0.025 * -sin 45 * 1 = -0.0176776695,
    vy = 0.025 * cos 45 = 0.0176776695, wz = 0.0625. Its residual
    w - J V = (1, 0, 0, 0) - (0.75, 0.25, -0.25, 0.25) [J V: wheel 1:
    20 (0.0125 + 0.0125) + 4 * 0.0625 = 0.5 + 0.25 = 0.75; wheel 2:
    20 (0.0125 - 0.0125) + 0.25 = 0.25; wheel 3: 20 (-0.0125 - 0.0125) + 0.25
    = -0.25; wheel 4: 0.25] = (0.25, -0.25, 0.25, -0.25), orthogonal to
    every column of J (the normal equations J^T (w - J V) = 0)."""
    k = default_kin()
    q = 0.025 * S45
    v = k.forward([1.0, 0.0, 0.0, 0.0])
    assert np.max(np.abs(v - [-q, q, 0.0625])) <= 1e-15
    assert np.max(np.abs(k.inverse(*v) - [0.75, 0.25, -0.25, 0.25])) <= 1e-14
