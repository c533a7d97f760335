"""owmr-fw's command line: bad arguments, help, a missing interface."""

import os
import socket
import subprocess

import pytest

from owmr import paths

FW = paths.firmware_bin()

pytestmark = pytest.mark.skipif(not os.access(FW, os.X_OK), reason=f"{FW} is not built (make owmr-fw-posix)")


def run(*args, timeout=20):
    return subprocess.run([FW, *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize(
    "args",
    [
        ["--rate", "0"],
        ["--rate", "1001"],
        ["--rate", "100x"],
        ["--mode", "fast"],
        ["--controller", "lqr"],
        ["--node-id", "0"],
        ["--node-id", "128"],
        ["--node-id", "2", "--commander-id", "2"],
        ["--cmd-timeout", "-5"],
        ["--fb-timeout", ""],
        ["--stop-decel", "0"],
        ["--stop-decel", "abc"],
        ["--channel", "a-very-long-interface-name"],
        ["--no-such-option"],
        ["stray"],
    ],
)
def test_bad_argument_prints_usage_and_exits_2(args):
    r = run(*args)
    assert r.returncode == 2, r
    assert "Usage: owmr-fw" in r.stderr
    assert r.stdout == ""


def test_help_exits_0_on_stdout():
    r = run("--help")
    assert r.returncode == 0
    assert "Usage: owmr-fw" in r.stdout and "--mode MODE" in r.stdout and "Examples:" in r.stdout


def kernel_has_can():
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        return True
    except OSError:
        return False


def test_missing_interface_is_named_and_exits_1():
    r = run("--channel", "nosuchcan7")
    assert r.returncode == 1, r
    if kernel_has_can():
        assert "CAN interface 'nosuchcan7' not found" in r.stderr
    else:
        assert "no SocketCAN" in r.stderr and "owmr vcan" in r.stderr


@pytest.mark.bus
def test_missing_interface_is_named_on_a_socketcan_kernel():
    if not kernel_has_can():
        pytest.skip("needs a kernel with SocketCAN (run under owmr vcan)")
    r = run("--channel", "nosuchcan7")
    assert r.returncode == 1
    assert "CAN interface 'nosuchcan7' not found" in r.stderr
