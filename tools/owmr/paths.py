"""Where owmr's built programs and shipped data live in the source tree.

The package is installed editable from tools/, so the project root is two
levels above this file. ``OWMR_BUILD`` overrides the build directory.

The firmware, world and planner processes are the sanitized builds (ASan and
UBSan), which the tests run. ``OWMR_BINARIES=release`` picks their -O2 builds
without sanitizers instead (``make reproduce`` builds and runs them for its
headline bus runs): the same results, faster.
"""

import os

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def build_dir():
    return os.environ.get("OWMR_BUILD") or os.path.join(ROOT, "build")


BINARIES = ("sanitized", "release")


def _variant(path):
    """path, or its -release build when OWMR_BINARIES=release."""
    which = os.environ.get("OWMR_BINARIES") or "sanitized"
    if which not in BINARIES:
        from .errors import UsageError

        raise UsageError(f"OWMR_BINARIES must be one of {', '.join(BINARIES)}, got {which!r}")
    return path + "-release" if which == "release" else path


def firmware_bin():
    """The firmware node as a Linux process (firmware/port/posix)."""
    return _variant(os.path.join(build_dir(), "host", "owmr-fw"))


def firmware_elf():
    """The firmware image for a board: the node on bxCAN (firmware/port/cortex-m)."""
    return os.path.join(build_dir(), "target", "owmr-fw.elf")


def firmware_slcan_elf():
    """The same image with the serial-line CAN transport: processor-in-the-loop (owmr.pil)."""
    return os.path.join(build_dir(), "target", "owmr-fw-slcan.elf")


def world_bin():
    """The world simulator: every robot's motor channels and localisation, the map, obstacles and scans."""
    return _variant(os.path.join(build_dir(), "host_sim", "owmr-world"))


def sil_bin():
    """One robot's lockstep run in one process (host_sim/sil), the -O2 build."""
    return os.path.join(build_dir(), "host_sim", "owmr-sil-release")


def sil_asan_bin():
    """The same with ASan and UBSan, for the tests."""
    return os.path.join(build_dir(), "host_sim", "owmr-sil")


def gateway_bin():
    """The fault-injecting gateway between two CAN buses (host_sim/gateway, docs/faults.md)."""
    return os.path.join(build_dir(), "host_sim", "owmr-gateway")


def planner_bin():
    """The planner as the commander node on a CAN bus."""
    return _variant(os.path.join(build_dir(), "host_sim", "owmr-planner"))


def scenario(name):
    return os.path.join(ROOT, "host_sim", "scenarios", name)
