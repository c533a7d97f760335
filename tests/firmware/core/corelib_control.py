"""ctypes bindings of the core's controllers: bls.h, pid.h, motion.h.

The structures mirror the C headers member by member (Q16.16 values are
int32); `load()` checks the mirror against the layout table the library
exports (`check_layout()`: every structure's size, every field's offset and
size), so a header change that is not reflected here fails loudly instead of
reading garbage. The library comes from corelib.load();
`to_fx`/`from_fx` are corelib's fx/unfx.
"""

import ctypes as C

import corelib

fx_t = C.c_int32
ONE = 65536
FX_MAX = 2**31 - 1
FX_MIN = -(2**31)
KIN_NUM_WHEELS = 4

BLS_CH_TRANS, BLS_CH_ROT = 0, 1
PIDC_CH_TRANS, PIDC_CH_ROT = 0, 1
MOTION_CTRL_BLS, MOTION_CTRL_PID, MOTION_CTRL_COUNT = 0, 1, 2
CTRL_BY_NAME = {"bls": MOTION_CTRL_BLS, "pid": MOTION_CTRL_PID}


to_fx = corelib.fx
from_fx = corelib.unfx


class BlsParams(C.Structure):
    _fields_ = [(n, fx_t) for n in (
        "dt", "err_norm", "alpha", "beta", "g_a_init", "g_ofc_init", "g_a_max", "g_ofc_max",
        "rew_max", "rew_zero", "int_max", "out_gain", "out_max")]


class Bls(C.Structure):
    _fields_ = [("p", BlsParams)] + [(n, fx_t) for n in (
        "inv_norm", "rho_c", "g_a", "g_ofc", "mo_int", "si", "rew", "mo", "u")]


class PidcParams(C.Structure):
    _fields_ = [(n, fx_t) for n in ("dt", "kp", "ki", "kd", "d_tf", "i_max", "out_min", "out_max")]


class Pidc(C.Structure):
    _fields_ = [("p", PidcParams), ("kd_over_dt", fx_t), ("d_alpha", fx_t),
                ("ie", C.c_int64), ("ie_max", C.c_int64),
                ("p_term", fx_t), ("i_term", fx_t), ("d_term", fx_t), ("u", fx_t)]


class KinParams(C.Structure):
    _fields_ = [("alpha", fx_t * KIN_NUM_WHEELS), ("mount_radius_m", fx_t), ("wheel_radius_m", fx_t)]


class Kin(C.Structure):
    _fields_ = [("p", KinParams), ("j", (C.c_int32 * 3) * KIN_NUM_WHEELS),
                ("jp", (C.c_int32 * KIN_NUM_WHEELS) * 3), ("j_frac", C.c_int),
                ("jp_frac", C.c_int), ("det_q30", C.c_int64)]


class MotionParams(C.Structure):
    _fields_ = [("kin", KinParams), ("bls", BlsParams * 2), ("pid", PidcParams * 2),
                ("ctrl", C.c_int)] + [(n, fx_t) for n in (
                    "dt", "v_max", "w_max", "a_max", "alpha_max", "wheel_max")]


class Pose(C.Structure):
    _fields_ = [("x", fx_t), ("y", fx_t), ("theta", fx_t)]


class Twist(C.Structure):
    _fields_ = [("vx", fx_t), ("vy", fx_t), ("wz", fx_t)]


class Telemetry(C.Structure):
    _fields_ = [("ctrl", C.c_int), ("dist_err", fx_t), ("heading_err", fx_t),
                ("si", fx_t * 2), ("rew", fx_t * 2), ("mo", fx_t * 2), ("cmd", fx_t * 2),
                ("body", Twist), ("flags", C.c_uint32)]


class Motion(C.Structure):
    _fields_ = [("p", MotionParams), ("kin", Kin), ("bls", Bls * 2), ("pid", Pidc * 2),
                ("ctrl", C.c_int), ("dv_max", fx_t), ("dw_max", fx_t), ("prev_pose", Pose),
                ("prev_cmd", Twist), ("have_prev", C.c_uint8)]


# The C type of each mirror, for the layout check.
STRUCTS = {
    "bls_params_t": BlsParams, "bls_t": Bls, "pidc_params_t": PidcParams, "pidc_t": Pidc,
    "kin_params_t": KinParams, "kin_t": Kin, "motion_params_t": MotionParams,
    "motion_pose_t": Pose, "motion_twist_t": Twist, "motion_telemetry_t": Telemetry,
    "motion_t": Motion,
}

_lib = None


def load():
    """The core library with the controllers' prototypes set and the mirrors checked."""
    global _lib
    if _lib is not None:
        return _lib
    lib = corelib.load()
    check_layout(lib)
    P = C.POINTER
    protos = {
        "bls_default_params": (None, [P(BlsParams), C.c_int]),
        "bls_init": (C.c_int, [P(Bls), P(BlsParams)]),
        "bls_reset": (None, [P(Bls)]),
        "bls_step": (fx_t, [P(Bls), fx_t]),
        "bls_si": (fx_t, [fx_t, fx_t]),
        "bls_rho_c": (fx_t, []),
        "pidc_default_params": (None, [P(PidcParams), C.c_int]),
        "pidc_init": (C.c_int, [P(Pidc), P(PidcParams)]),
        "pidc_reset": (None, [P(Pidc)]),
        "pidc_step": (fx_t, [P(Pidc), fx_t, fx_t]),
        "motion_default_params": (None, [P(MotionParams)]),
        "motion_init": (C.c_int, [P(Motion), P(MotionParams)]),
        "motion_reset": (None, [P(Motion)]),
        "motion_set_controller": (C.c_int, [P(Motion), C.c_int]),
        "motion_step": (None, [P(Motion), P(Pose), P(Pose), P(Twist), P(fx_t), P(Telemetry)]),
    }
    for name, (res, args) in protos.items():
        f = getattr(lib, name)
        f.restype = res
        f.argtypes = args
    _lib = lib
    return lib


def bls_default_params(channel):
    p = BlsParams()
    load().bls_default_params(C.byref(p), channel)
    return p


def pidc_default_params(channel):
    p = PidcParams()
    load().pidc_default_params(C.byref(p), channel)
    return p


def motion_default_params():
    p = MotionParams()
    load().motion_default_params(C.byref(p))
    return p


class MotionController:
    """A C motion_t with float-friendly stepping."""

    def __init__(self, params=None, ctrl=None):
        self.lib = load()
        self.params = params if params is not None else motion_default_params()
        if ctrl is not None:
            self.params.ctrl = CTRL_BY_NAME.get(ctrl, ctrl)
        self.m = Motion()
        rc = self.lib.motion_init(C.byref(self.m), C.byref(self.params))
        if rc != 0:
            raise ValueError(f"motion_init failed: {rc}")
        self.wheels = (fx_t * KIN_NUM_WHEELS)()
        self.tm = Telemetry()

    def set_controller(self, ctrl):
        return self.lib.motion_set_controller(C.byref(self.m), CTRL_BY_NAME.get(ctrl, ctrl))

    def step_fx(self, pose, target, ff=None):
        """Q16.16 in (tuples of ints), Q16.16 wheels out (list of ints)."""
        ffp = C.byref(Twist(*ff)) if ff is not None else None
        self.lib.motion_step(C.byref(self.m), C.byref(Pose(*pose)), C.byref(Pose(*target)), ffp,
                             self.wheels, C.byref(self.tm))
        return list(self.wheels)

    def step(self, pose, target, ff=None):
        """Floats in, float wheels out (inputs rounded to Q16.16)."""
        q = lambda v: tuple(to_fx(x) for x in v)
        w = self.step_fx(q(pose), q(target), q(ff) if ff is not None else None)
        return [from_fx(x) for x in w]


def check_layout(lib=None):
    """Raises ctypes_layout.LayoutError if a mirrored structure disagrees with C."""
    corelib.check_layout(lib if lib is not None else corelib.load(), STRUCTS)
