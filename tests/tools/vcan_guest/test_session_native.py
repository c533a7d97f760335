"""A native bus session (`owmr vcan up --mode native`), run where it can run: inside
the guest, whose kernel has SocketCAN and where the tests are root.

Run inside the runner (`make suite-vcan` does):
    owmr vcan --buses 3 -- python -m pytest -m bus tests/tools/vcan_guest
"""

import os
import re
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.bus, pytest.mark.usefixtures("native_possible")]

OWMR = [sys.executable, "-m", "owmr.vcan"]
NAME_RE = re.compile(r"owmr[0-9a-f]{8}_\d+")
LIMIT_S = 120


def vcan(*args, env, timeout=LIMIT_S):
    return subprocess.run(OWMR + list(args), env=env, capture_output=True, text=True, timeout=timeout)


def test_up_exec_status_down_on_vcan_interfaces(tmp_path):
    env = dict(os.environ, OWMR_VCAN_SESSIONS=str(tmp_path))
    for key in ("OWMR_CAN_CHANNELS", "OWMR_CAN_CHANNEL"):
        env.pop(key)
    up = vcan("up", "--mode", "native", "--buses", "2", "--name", "nat", env=env)
    try:
        assert up.returncode == 0, up.stderr
        shown = re.search(r"channels (\S+)", up.stdout).group(1).split(",")
        assert len(shown) == 2 and all(NAME_RE.fullmatch(c) for c in shown)
        assert all(os.path.exists(f"/sys/class/net/{c}") for c in shown)
        assert vcan("up", "--mode", "native", "--name", "nat", env=env).returncode == 1

        r = vcan("exec", "--name", "nat", "--", "sh", "-c", 'echo "$OWMR_CAN_CHANNELS $OWMR_VCAN"; exit 4', env=env)
        assert r.returncode == 4 and r.stdout == f"{','.join(shown)} native\n"

        dump = subprocess.Popen(OWMR + ["exec", "--name", "nat", "--", "candump", "-L", "-n", "1", shown[1]],
                                env=env, stdout=subprocess.PIPE, text=True)
        try:
            for _ in range(30):
                assert vcan("exec", "--name", "nat", "--", "cansend", shown[1], "7FF#01", env=env).returncode == 0
                try:
                    out, _ = dump.communicate(timeout=1)
                    break
                except subprocess.TimeoutExpired:
                    continue
        finally:
            dump.kill()
        assert out.split()[1:] == [shown[1], "7FF#01"]

        st = vcan("status", env=env)
        row = [l.split() for l in st.stdout.splitlines() if l.startswith("nat ")][0]
        assert row[1:3] == ["native", ",".join(shown)] and row[-1] == "ready"
    finally:
        down = vcan("down", "--name", "nat", env=env)
    assert down.returncode == 0 and "stopped" in down.stdout
    assert not any(os.path.exists(f"/sys/class/net/{c}") for c in shown)
    assert "nat" not in vcan("status", env=env).stdout
