"""Load the firmware core, built for the host as a shared library, via ctypes.

``load()`` returns the ``ctypes.CDLL`` of build/host/libowmr_core.so. If the
library is missing or older than any source or header of firmware/core, it
is (re)built with ``make build/host/libowmr_core.so`` first. The handle is
cached per process.

The library carries the layout table of the core's structures
(tests/firmware/core/core_layout.c, symbol ``core_layout``); the bindings
check their ctypes mirrors against it with ``check_layout(lib, structs)``.

Small helpers shared by the binding code of every core module:

- ``fx(x)`` / ``unfx(v)``: Q16.16 from and to float (round half away from
  zero, saturated, like the FX() macro);
- ``bind(lib, name, restype, *argtypes)``: set a function's prototype and
  return it;
- ``check_layout(lib, structs)``: owmr.ctypes_layout.check against
  ``core_layout`` ({C type name: ctypes class});
- ``FX_LSB``: 2^-16.
"""

import ctypes
import os
import pathlib
import subprocess

from owmr import ctypes_layout

ROOT = pathlib.Path(__file__).resolve().parents[3]
LIB_REL = "build/host/libowmr_core.so"
LIB = ROOT / LIB_REL
CORE = ROOT / "firmware" / "core"
LAYOUT_SRC = (ROOT / "tests" / "firmware" / "core" / "core_layout.c",
              ROOT / "host_runtime" / "ctypes_layout.h")

FX_LSB = 1.0 / 65536.0
FX_MAX = 2**31 - 1
FX_MIN = -(2**31)

fx_t = ctypes.c_int32

_lib = None


def _stale():
    if not LIB.exists():
        return True
    built = LIB.stat().st_mtime
    for sub in ("src", "include"):
        for p in (CORE / sub).glob("*.[ch]"):
            if p.stat().st_mtime > built:
                return True
    return any(p.stat().st_mtime > built for p in LAYOUT_SRC)


def load():
    """Return the core library, building it first if needed."""
    global _lib
    if _lib is None:
        if _stale():
            subprocess.run(["make", "--no-print-directory", "-s", LIB_REL],
                           cwd=ROOT, check=True,
                           env=dict(os.environ, MAKEFLAGS=""))
        _lib = ctypes.CDLL(str(LIB))
    return _lib


def bind(lib, name, restype, *argtypes):
    """Give lib.name a prototype and return the function."""
    f = getattr(lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


def check_layout(lib, structs):
    """Raise ctypes_layout.LayoutError if a ctypes class disagrees with the C structure."""
    ctypes_layout.check(lib, "core_layout", structs)


def fx(x):
    """Q16.16 raw value of x, rounded half away from zero and saturated."""
    v = abs(x) * 65536.0 + 0.5
    v = int(v) if x >= 0 else -int(v)
    return max(FX_MIN, min(FX_MAX, v))


def unfx(v):
    """Float value of a Q16.16 raw value."""
    return v * FX_LSB
