"""`owmr vcan` seen from outside: exit codes, output streams, files, timeout, errors.

Every test that boots a runner is marked `bus`, so the quick `not bus` suite
leaves them out and `make suite-vcan` runs them; the argument errors, which
boot nothing, stay in the quick suite. The runs start together from one
fixture, so their boots overlap, and they share a fresh cache folder that holds
only the kernel: the concurrent runners race to build the same initramfs, and
the cache must come out whole.
"""

import os
import shutil
import signal
import subprocess
import sys
import time
import uuid

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# `python -m owmr.vcan` is `owmr vcan` without importing the other subcommands.
OWMR = [sys.executable, "-m", "owmr.vcan"]
OWMR_CLI = [sys.executable, "-m", "owmr.cli", "vcan"]
# Generous: boots on a loaded machine are slow, and nothing here asserts a time.
RUN_LIMIT_S = 900


def owmr_vcan(*args, env=None, cwd=ROOT, timeout=RUN_LIMIT_S):
    return subprocess.run(OWMR + list(args), cwd=cwd, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, timeout=timeout)


def processes_mentioning(text):
    """PIDs whose command line contains TEXT."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if text.encode() in f.read():
                    found.append(int(pid))
        except OSError:
            pass
    return found


# ---- argument errors: no guest boots -------------------------------------------


def test_missing_command_is_a_usage_error():
    for argv in (OWMR, OWMR + ["--"], OWMR_CLI, OWMR_CLI + ["--timeout", "5", "--"]):
        proc = subprocess.run(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert proc.returncode == 2, argv
        assert "missing COMMAND" in proc.stderr


@pytest.mark.parametrize("args", [
    ["--no-such-option", "--", "true"],
    ["--buses", "0", "--", "true"],
    ["--buses", "many", "--", "true"],
    ["--timeout", "-1", "--", "true"],
    ["--keep-channel", "bad name!", "--", "true"],
    ["--mode", "teleport", "--", "true"],
])
def test_bad_option_is_a_usage_error(args):
    proc = owmr_vcan(*args)
    assert proc.returncode == 2, proc.stderr
    assert "error:" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("count", ["0", "9", "-1", "2.5", "", "three"])
def test_bad_bus_count_is_a_clear_usage_error(count):
    proc = owmr_vcan("--buses", count, "--", "true")
    assert proc.returncode == 2, proc.stderr
    assert "error: argument --buses" in proc.stderr and "1..8" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_eight_buses_are_accepted(tmp_path):
    # Past the argument check, the forced guest path then finds no QEMU on this PATH.
    proc = owmr_vcan("--buses", "8", "--mode", "guest", "--", "true", env=dict(os.environ, PATH=str(tmp_path)))
    assert proc.returncode == 1
    assert "no usable CAN path" in proc.stderr


def test_guest_channels_and_their_environment():
    from owmr import vcan, vcan_native
    assert vcan.guest_channels([], 1) == ["vcan0"]
    assert vcan.guest_channels([], 3) == ["vcan0", "vcan1", "vcan2"]
    assert vcan.guest_channels(["vcan1"], 2) == ["vcan1", "vcan0", "vcan2"]
    assert vcan.guest_channels(["can7"], 0) == ["can7"]
    assert len(vcan.guest_channels([], vcan.MAX_BUSES)) == 8
    env = vcan_native.channel_env({"HOME": "/h"}, ["vcan0", "vcan1", "vcan2"])
    assert env == {"HOME": "/h", "OWMR_CAN_CHANNELS": "vcan0,vcan1,vcan2", "OWMR_CAN_CHANNEL": "vcan0"}
    assert vcan_native.channel_env({}, ["vcan0"])["OWMR_CAN_CHANNELS"] == "vcan0"


def test_fewer_buses_than_kept_channels_is_a_usage_error():
    proc = owmr_vcan("--buses", "1", "--keep-channel", "can7", "--keep-channel", "can8", "--", "true")
    assert proc.returncode == 2
    assert "--keep-channel" in proc.stderr


def test_no_usable_path_names_the_install_command(tmp_path):
    # A PATH without qemu, and the guest path forced (a host with SocketCAN
    # would otherwise take the native path).
    env = dict(os.environ, PATH=str(tmp_path))
    proc = owmr_vcan("--mode", "guest", "--", "true", env=env)
    assert proc.returncode == 1
    assert "no usable CAN path" in proc.stderr
    assert "apt-get install" in proc.stderr and "qemu-system-x86" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_native_path_refused_where_the_kernel_lacks_socketcan():
    from owmr import vcan_native
    if vcan_native.unavailable_reason([], 1) is None:
        pytest.skip("this kernel can make vcan interfaces; the native path is tested inside the guest")
    proc = owmr_vcan("--mode", "native", "--", "true")
    assert proc.returncode == 1
    assert "native path is not possible" in proc.stderr


def test_writable_folder_must_exist(tmp_path):
    proc = owmr_vcan("--mode", "guest", "--writable", str(tmp_path / "absent"), "--", "true", cwd=tmp_path)
    assert proc.returncode != 0
    assert "absent" in proc.stderr


# ---- runs in guests, started together --------------------------------------------


class Run:
    def __init__(self, name, args, cwd=ROOT, env=None):
        self.name = name
        self.args = args
        self.started = time.monotonic()
        self.proc = subprocess.Popen(OWMR + args, cwd=cwd, env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.stdout = self.stderr = None
        self.returncode = None
        self.elapsed = None

    def finish(self):
        self.stdout, self.stderr = self.proc.communicate(timeout=RUN_LIMIT_S)
        self.returncode = self.proc.returncode
        self.elapsed = time.monotonic() - self.started


EXIT0_SCRIPT = r"""
for i in 1 2 3; do echo "out $i"; echo "err $i" >&2; done
{
  echo "channels=$OWMR_CAN_CHANNELS first=$OWMR_CAN_CHANNEL token=$OWMR_TEST_TOKEN"
  echo "cwd=$(pwd)"
  echo "urandom=$(head -c 16 /dev/urandom | wc -c)"
  echo "null=$(cat /dev/null | wc -c)"
  echo "tmp=$(stat -f -c %T /tmp) shm=$(stat -f -c %T /dev/shm)"
  echo "route=$(ip route show 224.0.0.0/4 dev lo | wc -l)"
  echo "lo=$(ip link show lo | grep -c MULTICAST)"
  for ch in $(echo "$OWMR_CAN_CHANNELS" | tr , ' '); do echo "link $ch $(cat /sys/class/net/$ch/type)"; done
} > "$MARK.tmp"
echo added > "$SCRATCH/added.txt"
mv "$MARK.tmp" "$MARK"
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Starts every guest run at once; returns them by name, finished."""
    if os.environ.get("OWMR_VCAN"):
        pytest.skip("already inside `owmr vcan`; these runs start their own guests")
    from owmr import vcan_native
    guest = vcan_native.unavailable_reason([], 2) is not None
    cache = tmp_path_factory.mktemp("vcan-cache")
    main_cache = subprocess.run(OWMR + ["--prepare"], cwd=ROOT, stdout=subprocess.PIPE, text=True, check=True,
                                timeout=RUN_LIMIT_S).stdout.strip().splitlines()[-1] if guest else str(cache)
    for name in os.listdir(main_cache):
        src = os.path.join(main_cache, name)
        if name.startswith("kernel") and os.path.isdir(src):
            shutil.copytree(src, cache / name, copy_function=os.link if _same_fs(src, cache) else shutil.copy2)
    memo = os.path.join(main_cache, "kernel-current")
    if os.path.exists(memo):
        shutil.copy2(memo, cache / "kernel-current")

    token = uuid.uuid4().hex
    mark_dir = os.path.join(ROOT, "build", "test-vcan", token)
    os.makedirs(mark_dir)
    scratch = tmp_path_factory.mktemp(f"vcan-{token}")
    env = dict(os.environ, OWMR_VCAN_CACHE=str(cache), OWMR_TEST_TOKEN=token,
               MARK=os.path.join(mark_dir, "mark.txt"), SCRATCH=str(scratch))
    env.pop("OWMR_CAN_CHANNELS", None)
    started = [
        Run("exit0", ["--buses", "2", "--writable", str(scratch), "--", "sh", "-c", EXIT0_SCRIPT], env=env),
        Run("exit3", ["--", "sh", "-c",
                      "head -c 1000000 /dev/zero | tr '\\0' x; echo; echo bye >&2; exit 3"], env=env),
        Run("signal", ["--", "sh", "-c", "echo before; kill -TERM $$; echo after"], env=env),
        # 15 s from the command's start: ample for two shell builtins even on
        # a loaded machine, and far from the hour the command would sleep.
        Run("timeout", ["--timeout", "15", "--writable", str(scratch), "--",
                        "sh", "-c", "echo started > started.txt; echo sleeping; exec sleep 3600"],
            cwd=scratch, env=env),
        Run("notfound", ["--", "/no/such/program", "x"], env=env),
        Run("forward", ["--", "sh", "-c",
                        'trap "echo got TERM; exit 9" TERM; echo ready; while :; do sleep 0.1; done'], env=env),
    ]
    # Live output: "ready" arrives while the command still runs; then a
    # SIGTERM to the runner must reach the command's trap.
    forward = started[-1]
    forward.first_line = forward.proc.stdout.readline()
    forward.proc.send_signal(signal.SIGTERM)
    for run in started:
        run.finish()
    result = {run.name: run for run in started}
    result["mark"] = env["MARK"]
    result["token"] = token
    result["scratch"] = str(scratch)
    result["cache"] = str(cache)
    result["guest"] = guest
    yield result
    shutil.rmtree(mark_dir, ignore_errors=True)


def _same_fs(a, b):
    return os.stat(a).st_dev == os.stat(b).st_dev


@pytest.mark.bus
def test_exit_status_zero_and_output_streams(runs):
    run = runs["exit0"]
    assert run.returncode == 0, run.stderr
    # stdout carries the command's output and nothing else (no kernel messages).
    assert run.stdout == "out 1\nout 2\nout 3\n"
    lines = run.stderr.splitlines()
    assert [l for l in lines if l.startswith("err ")] == ["err 1", "err 2", "err 3"]
    # One line says which path was taken and why.
    path_lines = [l for l in lines if l.startswith("owmr vcan:")]
    assert len(path_lines) == 1
    assert ("QEMU guest" if runs["guest"] else "native SocketCAN") in path_lines[0]


@pytest.mark.bus
def test_file_written_in_the_project_folder_survives(runs):
    with open(runs["mark"]) as f:
        facts = f.read().splitlines()
    # --writable added a folder: the project folder stayed writable beside it.
    with open(os.path.join(runs["scratch"], "added.txt")) as f:
        assert f.read() == "added\n"
    channels = facts[0].split()[0][len("channels="):].split(",")
    assert len(channels) == 2 and channels[0] != channels[1]
    assert facts[0] == f"channels={','.join(channels)} first={channels[0]} token={runs['token']}"
    assert facts[1] == f"cwd={ROOT}"
    assert "urandom=16" in facts and "null=0" in facts
    # ARPHRD_CAN is 280.
    assert f"link {channels[0]} 280" in facts and f"link {channels[1]} 280" in facts
    if runs["guest"]:
        assert channels == ["vcan0", "vcan1"]
        assert "tmp=tmpfs shm=tmpfs" in facts
        # LCM's multicast reaches the guest's loopback.
        assert "route=1" in facts and "lo=1" in facts


@pytest.mark.bus
def test_exit_status_three_with_a_large_output(runs):
    run = runs["exit3"]
    assert run.returncode == 3, run.stderr
    assert run.stdout == "x" * 1000000 + "\n"
    assert "bye" in run.stderr.splitlines()


@pytest.mark.bus
def test_killed_by_a_signal_gives_128_plus_n(runs):
    run = runs["signal"]
    assert run.returncode == 128 + signal.SIGTERM, run.stderr
    assert run.stdout == "before\n"


@pytest.mark.bus
def test_timeout_kills_the_guest_and_says_so(runs):
    run = runs["timeout"]
    assert run.returncode == 124, run.stderr
    assert "timeout" in run.stderr
    assert run.stdout == "sleeping\n"
    # The command ran in the writable folder under /tmp (a tmpfs inside the
    # guest), wrote there, and nothing of the guest is left running.
    with open(os.path.join(runs["scratch"], "started.txt")) as f:
        assert f.read() == "started\n"
    assert processes_mentioning(runs["scratch"]) == []
    assert run.elapsed < 3600


@pytest.mark.bus
def test_command_not_found_gives_127(runs):
    run = runs["notfound"]
    assert run.returncode == 127
    assert "/no/such/program" in run.stderr


@pytest.mark.bus
def test_output_is_live_and_sigterm_reaches_the_command(runs):
    run = runs["forward"]
    assert run.first_line == "ready\n"
    assert run.returncode == 9, run.stderr
    assert run.stdout == "got TERM\n"


@pytest.mark.bus
def test_concurrent_runners_leave_a_whole_cache(runs):
    if not runs["guest"]:
        pytest.skip("the native path uses no cache")
    names = sorted(os.listdir(runs["cache"]))
    images = [n for n in names if n.startswith("initramfs-")]
    assert len(images) == 1 and images[0].endswith(".cpio"), names
    assert not [n for n in names if ".tmp" in n or n.startswith("tmp-")], names
    with open(os.path.join(runs["cache"], images[0]), "rb") as f:
        data = f.read()
    assert data.startswith(b"070701") and b"TRAILER!!!" in data[-512:]
