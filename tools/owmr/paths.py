"""Where owmr's built programs and shipped data live in the source tree.

The package is installed editable from tools/, so the project root is two
levels above this file. ``OWMR_BUILD`` overrides the build directory.
"""

import os

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def build_dir():
    return os.environ.get("OWMR_BUILD") or os.path.join(ROOT, "build")


def firmware_bin():
    """The firmware node as a Linux process (firmware/port/posix)."""
    return os.path.join(build_dir(), "host", "owmr-fw")


def world_bin():
    """The world simulator: every robot's motor channels and localisation, the map, obstacles and scans."""
    return os.path.join(build_dir(), "host_sim", "owmr-world")


def sil_bin():
    """One robot's lockstep run in one process (host_sim/sil), the -O2 build."""
    return os.path.join(build_dir(), "host_sim", "owmr-sil-release")


def sil_asan_bin():
    """The same with ASan and UBSan, for the tests."""
    return os.path.join(build_dir(), "host_sim", "owmr-sil")


def planner_bin():
    return os.path.join(build_dir(), "host_sim", "owmr-planner")


def scenario(name):
    return os.path.join(ROOT, "host_sim", "scenarios", name)
