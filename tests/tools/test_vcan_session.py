"""`owmr vcan up/exec/shell/down/status`: a bus session reached from separate processes.

One session is started for the module (a guest here, vcan interfaces on a
kernel with SocketCAN); every test talks to it through `owmr vcan exec` or
`shell` as a user in another terminal would. The tests that boot something are
marked `bus` (make suite-vcan); the errors without a session stay in the
quick suite. Session records go to a folder of the test's own
($OWMR_VCAN_SESSIONS), so the user's sessions are never touched.
"""

import json
import os
import pty
import select
import signal
import struct
import subprocess
import sys
import termios
import time
import fcntl
import uuid

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OWMR = [sys.executable, "-m", "owmr.vcan"]
LIMIT_S = 600


def vcan(*args, env, cwd=ROOT, input=None, timeout=LIMIT_S):
    return subprocess.run(OWMR + list(args), cwd=cwd, env=env, input=input, capture_output=True,
                          text=True, timeout=timeout)


def session_env(folder):
    env = dict(os.environ, OWMR_VCAN_SESSIONS=str(folder))
    for key in ("OWMR_CAN_CHANNELS", "OWMR_CAN_CHANNEL", "OWMR_VCAN"):
        env.pop(key, None)
    return env


# ---- no session: errors, no boot ---------------------------------------------------


@pytest.mark.parametrize("verb", [["exec", "--", "true"], ["shell"], ["down"], ["exec", "--name", "other", "true"]])
def test_without_a_session_every_verb_says_how_to_start_one(verb, tmp_path):
    r = vcan(*verb, env=session_env(tmp_path))
    name = "other" if "other" in verb else "default"
    assert r.returncode == 1, r.stderr
    assert f"error: no bus session '{name}' (start one with `owmr vcan up`)" in r.stderr
    assert "Traceback" not in r.stderr


def test_status_without_sessions(tmp_path):
    r = vcan("status", env=session_env(tmp_path))
    assert r.returncode == 0 and "no bus sessions" in r.stdout


@pytest.mark.parametrize("args", [["up", "--name", "a/b"], ["up", "--buses", "9"], ["exec", "--name", ""],
                                  ["exec"], ["--buses", "2", "up"], ["down", "--bogus"]])
def test_bad_session_arguments_are_usage_errors(args, tmp_path):
    r = vcan(*args, env=session_env(tmp_path))
    assert r.returncode == 2, (args, r.stderr)
    assert "error:" in r.stderr and "Traceback" not in r.stderr


def test_a_dead_record_is_shown_dead_and_cleaned_by_down(tmp_path):
    """A session whose daemon is gone (killed, machine rebooted): status says so, exec
    refuses clearly, down removes it."""
    folder = tmp_path / "dead"
    folder.mkdir()
    (folder / "session.json").write_text(json.dumps({
        "name": "dead", "path": "guest", "channels": ["vcan0"], "pid": 2 ** 22 + 7, "pid_start": 1,
        "started": time.time() - 3700, "state": "ready", "writable": [ROOT]}))
    env = session_env(tmp_path)
    st = vcan("status", env=env)
    line = [l for l in st.stdout.splitlines() if l.startswith("dead ")][0]
    assert "guest" in line and "vcan0" in line and "1:01:" in line and "dead: its daemon is not running" in line
    ex = vcan("exec", "--name", "dead", "--", "true", env=env)
    assert ex.returncode == 1 and "the bus session 'dead' is dead" in ex.stderr and "owmr vcan down" in ex.stderr
    dn = vcan("down", "--name", "dead", env=env)
    assert dn.returncode == 0 and "was dead" in dn.stdout
    assert not folder.exists()


def test_down_all_cleans_every_session(tmp_path):
    env = session_env(tmp_path)
    assert vcan("down", "--all", env=env).stdout == "no bus sessions\n"
    for name in ("one", "two"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "session.json").write_text(json.dumps({
            "name": name, "path": "guest", "channels": ["vcan0"], "pid": 2 ** 22 + 9, "pid_start": 1,
            "started": time.time(), "state": "ready", "writable": [ROOT]}))
    r = vcan("down", "--all", env=env)
    assert r.returncode == 0
    assert sorted(l.split("'")[1] for l in r.stdout.splitlines()) == ["one", "two"]
    assert os.listdir(tmp_path) == []


def test_writable_folders_are_merged():
    from owmr.vcan import merge_writable
    assert merge_writable(["/a/b", "/a", "/c", "/a/b/"]) == ["/a", "/c"]
    assert merge_writable(["/ab", "/a"]) == ["/a", "/ab"]


# ---- one live session ---------------------------------------------------------------


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    if os.environ.get("OWMR_VCAN"):
        pytest.skip("already inside `owmr vcan`; this test starts a session of its own")
    folder = tmp_path_factory.mktemp("sessions")
    env = session_env(folder)
    name = f"t{uuid.uuid4().hex[:8]}"
    # A --writable folder outside the project and outside /tmp.
    extra = f"/var/tmp/owmr-session-{name}"
    os.makedirs(extra)
    up = vcan("up", "--buses", "2", "--name", name, "--writable", extra, env=env)
    s = {"env": env, "name": name, "up": up, "extra": extra, "folder": folder}
    try:
        yield s
    finally:
        vcan("down", "--name", name, env=env)
        subprocess.run(["rm", "-rf", extra])


def ex(session, *argv, input=None, cwd=ROOT, opts=()):
    return vcan("exec", "--name", session["name"], *opts, "--", *argv, env=session["env"], input=input, cwd=cwd)


def record(session):
    with open(os.path.join(session["folder"], session["name"], "session.json")) as f:
        return json.load(f)


@pytest.mark.bus
def test_up_prints_the_channels_and_how_to_use_them(session):
    up = session["up"]
    assert up.returncode == 0, up.stderr
    rec = record(session)
    assert len(rec["channels"]) == 2
    assert f"channels {','.join(rec['channels'])}" in up.stdout
    for verb in ("exec", "shell", "down"):
        assert f"owmr vcan {verb} --name {session['name']}" in up.stdout


@pytest.mark.bus
def test_a_second_up_with_the_same_name_is_refused(session):
    r = vcan("up", "--name", session["name"], env=session["env"])
    assert r.returncode == 1 and "already runs" in r.stderr


@pytest.mark.bus
def test_status_lists_the_live_session(session):
    r = vcan("status", env=session["env"])
    rows = [l.split() for l in r.stdout.splitlines()]
    row = [x for x in rows if x and x[0] == session["name"]][0]
    rec = record(session)
    assert row[1] == rec["path"] and row[2] == ",".join(rec["channels"]) and row[-1] == "ready"


@pytest.mark.bus
def test_candump_in_one_exec_sees_cansend_of_another(session):
    ch = record(session)["channels"][1]
    dump = subprocess.Popen(OWMR + ["exec", "--name", session["name"], "--", "candump", "-L", "-n", "1", ch],
                            env=session["env"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        # candump may not listen yet when the first frame goes out: send until it has one.
        for _ in range(30):
            sent = ex(session, "cansend", ch, "123#DEADBEEF")
            assert sent.returncode == 0, sent.stderr
            try:
                out, err = dump.communicate(timeout=2)
                break
            except subprocess.TimeoutExpired:
                continue
        else:
            pytest.fail("candump saw no frame")
    finally:
        dump.kill()
    assert dump.returncode == 0, err
    assert out.split()[1:] == [ch, "123#DEADBEEF"]


@pytest.mark.bus
def test_exit_status_streams_environment_and_directory(session, tmp_path):
    script = "echo out; echo err >&2; echo \"$OWMR_CAN_CHANNELS $OWMR_CAN_CHANNEL $OWMR_VCAN\"; pwd; exit 7"
    r = ex(session, "sh", "-c", script, cwd=tmp_path)
    rec = record(session)
    assert r.returncode == 7
    assert r.stdout.splitlines() == ["out", f"{','.join(rec['channels'])} {rec['channels'][0]} {rec['path']}",
                                     str(tmp_path)]
    assert r.stderr == "err\n"


@pytest.mark.bus
def test_killed_by_a_signal_gives_128_plus_n_and_missing_commands_127(session):
    assert ex(session, "sh", "-c", "kill -KILL $$").returncode == 128 + signal.SIGKILL
    r = ex(session, "/no/such/program")
    assert r.returncode == 127 and "/no/such/program" in r.stderr


@pytest.mark.bus
def test_stdin_is_forwarded_and_ends(session):
    data = "".join(f"line {i}\n" for i in range(20000))
    r = ex(session, "sh", "-c", "wc -l; echo done", input=data)
    assert r.returncode == 0 and r.stdout.split() == ["20000", "done"]
    r = ex(session, "cat", input="ignored", opts=("-n",))
    assert r.returncode == 0 and r.stdout == ""


@pytest.mark.bus
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_to_the_client_reaches_the_command(session, sig):
    name = signal.Signals(sig).name[3:]
    script = f'trap "echo got {name}; exit 9" {name}; echo ready; while :; do sleep 0.1; done'
    proc = subprocess.Popen(OWMR + ["exec", "--name", session["name"], "--", "sh", "-c", script],
                            env=session["env"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline() == "ready\n"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 9, err
    assert out == f"got {name}\n"


@pytest.mark.bus
def test_host_tmp_and_the_writable_folders(session, tmp_path):
    """The host's /tmp is the guest's (read and written both ways), and --writable
    added a folder while the project folder stayed writable."""
    (tmp_path / "from-host.txt").write_text("host wrote this\n")
    mark = os.path.join(ROOT, "build", f"test-session-{session['name']}.txt")
    extra = os.path.join(session["extra"], "extra.txt")
    script = (f"cat {tmp_path}/from-host.txt; echo guest > {tmp_path}/from-guest.txt; "
              f"echo project > {mark}; echo extra > {extra}")
    try:
        r = ex(session, "sh", "-c", script)
        assert r.returncode == 0, r.stderr
        assert r.stdout == "host wrote this\n"
        assert (tmp_path / "from-guest.txt").read_text() == "guest\n"
        with open(mark) as f:
            assert f.read() == "project\n"
        with open(extra) as f:
            assert f.read() == "extra\n"
        # A change on the host is seen at once (the shares are not cached).
        (tmp_path / "from-host.txt").write_text("changed\n")
        assert ex(session, "cat", str(tmp_path / "from-host.txt")).stdout == "changed\n"
    finally:
        if os.path.exists(mark):
            os.remove(mark)


def _pty_run(argv, env, rows, cols, send=None, wait_for=None, timeout=60):
    """Runs ARGV on a new pseudo-terminal of ROWS x COLS; writes SEND once WAIT_FOR
    appeared in the output. Returns (status, output)."""
    pid, fd = pty.fork()
    if pid == 0:
        try:
            os.chdir(ROOT)
            os.execve(argv[0], argv, env)
        finally:
            os._exit(127)
    fcntl.ioctl(fd, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
    os.kill(pid, signal.SIGWINCH)
    out = b""
    end = time.monotonic() + timeout
    sent = send is None
    while time.monotonic() < end:
        if not sent and wait_for.encode() in out:
            os.write(fd, send)
            sent = True
        ready, _, _ = select.select([fd], [], [], 0.5)
        if ready:
            try:
                data = os.read(fd, 4096)
            except OSError:
                break
            if not data:
                break
            out += data
    else:
        os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    os.close(fd)
    return os.waitstatus_to_exitcode(status), out.decode(errors="replace")


@pytest.mark.bus
def test_shell_has_a_terminal_of_the_clients_size(session):
    argv = OWMR + ["shell", "--name", session["name"], "--", "sh", "-c",
                   "test -t 0 && test -t 1 && echo on-a-tty; stty size; tty"]
    status, out = _pty_run(argv, session["env"], 33, 101)
    assert status == 0, out
    assert "on-a-tty" in out and "33 101" in out and "/dev/pts/" in out


@pytest.mark.bus
def test_ctrl_c_in_a_shell_reaches_the_foreground_command(session):
    script = 'trap "echo INTERRUPTED; exit 5" INT; echo waiting; while :; do sleep 0.1; done'
    argv = OWMR + ["shell", "--name", session["name"], "--", "sh", "-c", script]
    status, out = _pty_run(argv, session["env"], 24, 80, send=b"\x03", wait_for="waiting")
    assert status == 5, out
    assert "INTERRUPTED" in out


@pytest.mark.bus
def test_bring_up_goto_and_down_in_three_execs(session, tmp_path):
    """`owmr up`, `owmr send goto`, `owmr down` typed one after another: the nodes
    the first starts live on between the calls."""
    from owmr import paths
    if not (os.path.exists(paths.firmware_bin()) and os.path.exists(paths.world_bin())):
        pytest.skip("needs the built firmware and world (make)")
    folder = os.path.join(ROOT, "build", f"test-session-up-{session['name']}")
    owmr = [sys.executable, "-m", "owmr.cli"]
    try:
        up = ex(session, *owmr, "up", "--noise", "0", "--dir", folder)
        assert up.returncode == 0, up.stdout + up.stderr
        goto = ex(session, *owmr, "send", "goto", "0.3", "0.2", "0", "--timeout", "120", "-q")
        assert goto.returncode == 0, goto.stdout + goto.stderr
    finally:
        down = ex(session, *owmr, "down", "--dir", folder)
    assert down.returncode == 0, down.stderr
    assert "stopped firmware" in down.stdout and "stopped plant" in down.stdout
    subprocess.run(["rm", "-rf", folder])


def _children(pid):
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rpartition(")")[2].split()[1]) == pid:
                        found.append(int(entry))
            except OSError:
                pass
    return found


@pytest.mark.bus
def test_a_guest_that_dies_makes_a_dead_session_that_down_cleans(session):
    """Another session whose QEMU is killed: status shows it dead, exec says so, down cleans it."""
    env, name = session["env"], session["name"] + "x"
    up = vcan("up", "--name", name, env=env)
    assert up.returncode == 0, up.stderr
    with open(os.path.join(session["folder"], name, "session.json")) as f:
        rec = json.load(f)
    if rec["path"] != "guest":
        pytest.skip("a native session has no guest to die")
    for pid in _children(rec["pid"]):
        os.kill(pid, signal.SIGKILL)
    for _ in range(100):
        st = vcan("status", env=env)
        line = [l for l in st.stdout.splitlines() if l.startswith(name + " ")][0]
        if "dead" in line:
            break
        time.sleep(0.2)
    assert "dead: " in line
    r = ex(dict(session, name=name), "true")
    assert r.returncode == 1 and f"the bus session '{name}' is dead" in r.stderr
    dn = vcan("down", "--name", name, env=env)
    assert dn.returncode == 0 and "was dead" in dn.stdout
    assert name + " " not in vcan("status", env=env).stdout


@pytest.mark.bus
def test_down_stops_the_session(session):
    rec = record(session)
    r = vcan("down", "--name", session["name"], env=session["env"])
    assert r.returncode == 0 and "stopped" in r.stdout
    if rec["path"] == "guest":
        assert not os.path.exists(f"/proc/{rec['pid']}")
    else:
        assert not any(os.path.exists(f"/sys/class/net/{c}") for c in rec["channels"])
    st = vcan("status", env=session["env"])
    assert session["name"] not in st.stdout
    again = ex(session, "true")
    assert again.returncode == 1 and f"no bus session '{session['name']}'" in again.stderr
