"""The host's side of processor-in-the-loop, without a bus: the runner's MCU
service (owmr.vcan_mcu) boots the real serial-line image on the real
qemu-system-arm, and its USART speaks slcan on the socket where the guest's
serial port would be."""

import json
import os
import socket
import subprocess
import sys
import time

import pytest

from owmr import paths, pil, vcan_mcu
from owmr import protocol as p

ELF = paths.firmware_slcan_elf()


def service(tmp_path):
    return vcan_mcu.Service(str(tmp_path))


def request(svc, elf, port=0):
    vcan_mcu.publish(os.path.join(svc.dir, f"{port}.cfg"), b"")
    vcan_mcu.publish(os.path.join(svc.dir, f"{port}.req"), json.dumps({"elf": elf, "config": f"{port}.cfg"}).encode())
    svc.poll()


def answer(svc, port, ext):
    path = os.path.join(svc.dir, f"{port}.{ext}")
    return open(path).read() if os.path.exists(path) else None


def test_the_guest_serial_ports_listen_on_the_runners_sockets(tmp_path):
    args = vcan_mcu.qemu_args(str(tmp_path), ports=2)
    assert args == ["-chardev", f"socket,id=mcu0,path={tmp_path}/mcu0.sock,server=on,wait=off",
                    "-device", "isa-serial,chardev=mcu0,index=1",
                    "-chardev", f"socket,id=mcu1,path={tmp_path}/mcu1.sock,server=on,wait=off",
                    "-device", "isa-serial,chardev=mcu1,index=2"]
    assert vcan_mcu.guest_tty(0) == "/dev/ttyS1"


@pytest.mark.parametrize("elf, why", [("relative.elf", "must be absolute"), ("/nonexistent/owmr.elf", "")])
def test_a_request_for_an_unusable_image_is_answered_with_the_reason(tmp_path, elf, why):
    svc = service(tmp_path)
    request(svc, elf)
    failed = answer(svc, 0, "failed")
    assert failed is not None and answer(svc, 0, "started") is None
    assert why in failed and (why or "/nonexistent/owmr.elf" in failed)
    assert not os.path.exists(os.path.join(svc.dir, "0.req")), "the request was not consumed"


def read_line(conn, deadline):
    buf = b""
    while time.monotonic() < deadline:
        try:
            chunk = conn.recv(1)
        except socket.timeout:
            continue
        if not chunk:
            break
        buf += chunk
        if chunk == b"\r":
            return buf
    return None


@pytest.mark.skipif(not os.path.exists(ELF), reason="the serial-line image is not built (make firmware)")
def test_the_service_boots_the_image_whose_usart_speaks_slcan_and_stops_it(tmp_path):
    svc = service(tmp_path)
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(vcan_mcu.socket_path(str(tmp_path), 0))
    listener.listen(1)
    listener.settimeout(20.0)
    try:
        from owmr import mcu

        vcan_mcu.publish(os.path.join(svc.dir, "0.cfg"), mcu.config_blob(["--mode", "realtime"]))
        vcan_mcu.publish(os.path.join(svc.dir, "0.req"), json.dumps({"elf": ELF, "config": "0.cfg"}).encode())
        svc.poll()
        assert answer(svc, 0, "started"), answer(svc, 0, "failed")
        conn, _ = listener.accept()
        conn.settimeout(0.2)
        # Bytes before the firmware enables its USART are lost: close until it answers (owmr.pil).
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline:
            conn.sendall(b"C\r")
            if read_line(conn, time.monotonic() + 0.2) == b"\r":
                break
        else:
            pytest.fail("the MCU never answered the close command")
        time.sleep(0.1)
        conn.sendall(b"S8\rO\r")
        hb = f"t{p.heartbeat_id(p.NODE_FW):03X}"
        deadline = time.monotonic() + 20.0
        line = None
        while time.monotonic() < deadline:
            line = read_line(conn, deadline)
            if line is None or line.startswith(hb.encode()):
                break
        assert line is not None and line.startswith(hb.encode()), f"no heartbeat line {hb}... from the MCU"
        svc.poll()
        assert answer(svc, 0, "stopped") is None, "the emulator ended on its own"
        vcan_mcu.publish(os.path.join(svc.dir, "0.stop"), b"")
        svc.poll()
        assert answer(svc, 0, "stopped") is not None
        conn.close()
    finally:
        svc.close()
        listener.close()


def test_pil_refuses_a_missing_image_before_anything_starts(tmp_path):
    r = subprocess.run([sys.executable, "-m", "owmr.pil", "--elf", str(tmp_path / "none.elf"), "--channel", "vcan0",
                        "--", "--mode", "lockstep"], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "none.elf" in r.stderr and "Traceback" not in r.stderr


def test_pil_command_names_the_image_make_firmware_writes():
    argv = pil.command("vcan0", ["--mode", "lockstep"], "out/x")
    assert argv[:3] == [sys.executable, "-m", "owmr.pil"]
    assert argv[argv.index("--elf") + 1] == ELF
    assert argv[argv.index("--") + 1:] == ["--mode", "lockstep"]


def test_run_refuses_pil_for_a_map_scenario():
    r = subprocess.run([sys.executable, "-m", "owmr.cli", "run", paths.scenario("warehouse_static.yaml"),
                        "--firmware", "pil"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--firmware pil" in r.stderr, r.stderr


def test_run_without_qemu_says_so_before_anything_starts(tmp_path):
    env = dict(os.environ, PATH=str(tmp_path))  # no qemu-system-arm on it
    r = subprocess.run([sys.executable, "-m", "owmr.cli", "run", paths.scenario("point_to_point.yaml"),
                        "--firmware", "pil", "--channel", "vcan0", "--out", str(tmp_path / "run")],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode != 0 and "qemu-system-arm is not installed" in r.stderr, r.stderr
    assert not (tmp_path / "run").exists(), "the run started before it found qemu missing"
