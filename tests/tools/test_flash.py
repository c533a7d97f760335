"""owmr flash and make flash: the image checks, and every failure that can be made here for real.

The images are tiny ARM ELFs linked here with arm-none-eabi-gcc at the address
each test needs. The no-probe test runs the real OpenOCD against an ST-Link
serial number no probe has, so it cannot touch a board that happens to be
attached; it is skipped only where OpenOCD is not installed (`make setup-flash`).
The success path needs a board: a stand-in program in OpenOCD's place checks
the command line owmr builds and how it reads a run that ends well or hangs.
"""

import os
import shutil
import stat
import struct
import subprocess
import sys
import zlib

import pytest

from owmr import flash, paths
from owmr.errors import OwmrError, UsageError

NO_SUCH_SERIAL = "OWMR-TEST-NO-SUCH-PROBE"


def owmr(*args, env=None, timeout=60):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True,
                          env=env, timeout=timeout)


def link_image(folder, name, origin, nbytes=64, data_at=None):
    """An ARM ELF whose vector table and code load at origin (about nbytes of it), and
    with data_at its read-only data at that address instead."""
    src = folder / f"{name}.c"
    src.write_text(
        "__attribute__((section(\".vectors\"), used)) const unsigned vectors[2] = {0x20001000u, 0u};\n"
        f"__attribute__((used)) const unsigned char pad[{nbytes}] = {{1}};\n"
        "void _start(void) { for (;;) { } }\n")
    lds = folder / f"{name}.ld"
    text = "KEEP(*(.vectors)) *(.text*)" + ("" if data_at is not None else " *(.rodata*)")
    ro = f" .ro 0x{data_at:08x} : {{ *(.rodata*) }}" if data_at is not None else ""
    lds.write_text(f"SECTIONS {{ . = 0x{origin:08x}; .text : {{ {text} }}{ro} }}\n")
    elf = folder / f"{name}.elf"
    subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-nostdlib", "-T", str(lds),
                    "-o", str(elf), str(src)], check=True, capture_output=True)
    return elf


@pytest.fixture(scope="module")
def image(tmp_path_factory):
    return link_image(tmp_path_factory.mktemp("img"), "board", flash.FLASH_BASE)


@pytest.fixture
def fake_openocd(tmp_path):
    """A program in OpenOCD's place: writes its arguments to argv.txt and a copy of every raw
    file it is asked to program at an address to programmed-ADDRESS.bin, prints the file
    output.txt, sleeps SLEEP seconds, exits with STATUS."""
    prog = tmp_path / "openocd"
    prog.write_text(f"#!{sys.executable}\n"
                    "import os, re, shutil, sys, time\n"
                    "here = os.path.dirname(os.path.abspath(__file__))\n"
                    "open(os.path.join(here, 'argv.txt'), 'w').write('\\n'.join(sys.argv[1:]))\n"
                    "for a in sys.argv[1:]:\n"
                    "    m = re.fullmatch(r'program \\{(.*)\\} (0x[0-9a-f]+) verify', a)\n"
                    "    if m:\n"
                    "        shutil.copy(m.group(1), os.path.join(here, f'programmed-{m.group(2)}.bin'))\n"
                    "sys.stderr.write(open(os.path.join(here, 'output.txt')).read())\n"
                    "sys.stderr.flush()\n"
                    "time.sleep(float(os.environ.get('SLEEP', '0')))\n"
                    "sys.exit(int(os.environ.get('STATUS', '0')))\n")
    prog.chmod(prog.stat().st_mode | stat.S_IXUSR)
    return prog


# OpenOCD 0.12's lines for a programmed board and for the failures (the no-probe
# ones as OpenOCD printed them here; the others as its probe and flash drivers word them).
SUCCESS = """Info : STLINK V2J37S7 (API v2) VID:PID 0483:3748
Info : Target voltage: 2.887592
Info : [stm32f4x.cpu] Cortex-M4 r0p1 processor detected
** Programming Started **
Info : device id = 0x10076413
Info : flash size = 1024 KiB
** Programming Finished **
** Verify Started **
** Verified OK **
** Resetting Target **
shutdown command invoked
"""


def test_board_image_segments(image):
    segments = flash.flash_segments(str(image))
    assert segments[0][0] == flash.FLASH_BASE
    assert all(flash.FLASH_BASE <= a and a + n <= flash.FLASH_BASE + flash.FLASH_SIZE for a, n in segments)
    assert sum(n for _, n in segments) >= 64 + 8


@pytest.mark.parametrize("origin, message", [
    (0x00000000, "outside the flash"),                              # linked for the emulator (mps2)
    (0x20000000, "outside the flash"),                              # a RAM image
    (flash.FLASH_BASE + flash.FLASH_SIZE - 32, "outside the flash"),  # runs past the last sector
    (flash.FLASH_BASE + 0x4000, "nothing at 0x08000000"),          # no vector table where the MCU boots
])
def test_images_not_for_the_board_are_refused(tmp_path, origin, message):
    elf = link_image(tmp_path, "wrong", origin)
    with pytest.raises(UsageError, match=message):
        flash.flash_segments(str(elf))


def test_image_reaching_into_the_configuration_sector_is_refused(tmp_path):
    elf = link_image(tmp_path, "big", flash.FLASH_BASE, data_at=flash.CONFIG_SECTOR - 16)
    with pytest.raises(UsageError, match="boot configuration sector"):
        flash.flash_segments(str(elf))
    below = link_image(tmp_path, "below", flash.FLASH_BASE, data_at=flash.CONFIG_SECTOR - 256)
    assert flash.flash_segments(str(below))[-1][0] == flash.CONFIG_SECTOR - 256


def test_non_arm_and_non_elf_files_are_refused(tmp_path):
    with pytest.raises(UsageError, match="not a 32-bit little-endian ELF|not for ARM"):
        flash.flash_segments(sys.executable)
    text = tmp_path / "owmr-fw.elf"
    text.write_text("not an image\n")
    with pytest.raises(UsageError, match="not an ELF file"):
        flash.flash_segments(str(text))


def test_truncated_elf_is_refused(tmp_path, image):
    cut = tmp_path / "cut.elf"
    data = image.read_bytes()
    cut.write_bytes(data[:60])
    with pytest.raises(UsageError, match="truncated ELF"):
        flash.flash_segments(str(cut))


def test_missing_elf_is_a_clear_error_before_openocd(tmp_path):
    missing = tmp_path / "owmr-fw.elf"
    r = owmr("flash", str(missing), "--openocd", str(tmp_path / "never-run"))
    assert r.returncode == 2, r.stderr
    assert f"error: {missing}: no such firmware image" in r.stderr and "make firmware" in r.stderr
    assert "Traceback" not in r.stderr


def test_openocd_not_installed(tmp_path, image):
    env = dict(os.environ, PATH=str(tmp_path))  # a PATH without openocd
    r = owmr("flash", str(image), env=env)
    assert r.returncode == 1, r.stderr
    assert "error: openocd is not installed: run `make setup-flash`" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.skipif(shutil.which("openocd") is None, reason="openocd is not installed (make setup-flash)")
def test_no_probe_attached_real_openocd(image):
    r = owmr("flash", str(image), "--serial", NO_SUCH_SERIAL)
    assert r.returncode == 1, r.stderr
    errors = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, r.stderr
    assert errors[0].startswith(f"error: no ST-Link or other debug probe found with serial {NO_SUCH_SERIAL}")
    assert "Traceback" not in r.stderr


@pytest.mark.skipif(shutil.which("openocd") is None, reason="openocd is not installed (make setup-flash)")
def test_unknown_probe_script_real_openocd(image):
    r = owmr("flash", str(image), "--interface", "interface/owmr-no-such-probe.cfg")
    assert r.returncode == 2, r.stderr
    assert "error: OpenOCD has no script interface/owmr-no-such-probe.cfg" in r.stderr


def test_command_line_and_success(fake_openocd, image):
    (fake_openocd.parent / "output.txt").write_text(SUCCESS)
    r = owmr("flash", str(image), "--openocd", str(fake_openocd), "--interface", "interface/stlink-v2.cfg",
             "--target", "target/stm32f4x.cfg", "--serial", "066DFF48")
    assert r.returncode == 0, r.stderr
    argv = (fake_openocd.parent / "argv.txt").read_text().split("\n")
    assert argv == ["-f", "interface/stlink-v2.cfg", "-c", "adapter serial {066DFF48}", "-f", "target/stm32f4x.cfg",
                    "-c", f"program {{{image}}} verify reset exit"]
    assert "through STLINK V2J37S7 (API v2) VID:PID 0483:3748" in r.stdout
    size = sum(n for _, n in flash.flash_segments(str(image)))
    assert f"({size} bytes in flash" in r.stdout


def test_configuration_record_written_before_the_image(fake_openocd, image):
    record_run = "** Programming Started **\n** Programming Finished **\n** Verify Started **\n** Verified OK **\n"
    (fake_openocd.parent / "output.txt").write_text(SUCCESS.replace("** Programming Started **",
                                                                    record_run + "** Programming Started **", 1))
    r = owmr("flash", str(image), "--openocd", str(fake_openocd), "--config=--node-id 2 --autostart --rate 200")
    assert r.returncode == 0, r.stderr
    argv = (fake_openocd.parent / "argv.txt").read_text().split("\n")
    programs = [a for a in argv if a.startswith("program ")]
    assert len(programs) == 2 and programs[0].endswith(f" 0x{flash.CONFIG_SECTOR:08x} verify")
    assert programs[1] == f"program {{{image}}} verify reset exit"
    blob = (fake_openocd.parent / f"programmed-0x{flash.CONFIG_SECTOR:08x}.bin").read_bytes()
    # boot_config.h: magic "OWMC", version 1, payload length 30, node id, mode, rate, controller,
    # autostart, ..., and a CRC-32 over all before it.
    magic, version, length = struct.unpack_from("<IHH", blob)
    assert (magic, version, length, len(blob)) == (0x434D574F, 1, 30, 8 + 30 + 4)
    node_id, lockstep, rate, controller, autostart = struct.unpack_from("<BBHBB", blob, 8)
    assert (node_id, lockstep, rate, controller, autostart) == (2, 0, 200, 0, 1)
    assert struct.unpack_from("<I", blob, 38)[0] == zlib.crc32(blob[:38])
    assert "image and configuration written, verified and reset" in r.stdout


def test_configuration_needs_both_verified(fake_openocd, image):
    (fake_openocd.parent / "output.txt").write_text(SUCCESS)  # only one program's lines
    r = owmr("flash", str(image), "--openocd", str(fake_openocd), "--config=--node-id 3")
    assert r.returncode == 1
    assert "error: OpenOCD ended without reporting the image verified" in r.stderr


@pytest.mark.parametrize("options, message", [
    ("--node-id 16", "--node-id must be 1..15"),
    ("--speed 3", "unknown owmr-fw option '--speed'"),
    ("--mode 'lockstep", "--config: No closing quotation"),
])
def test_bad_configuration_refused_before_openocd(tmp_path, image, options, message):
    r = owmr("flash", str(image), "--openocd", str(tmp_path / "never-run"), f"--config={options}")
    assert r.returncode == 2, r.stderr
    assert f"error: {message}" in r.stderr and "Traceback" not in r.stderr


def test_exit_0_without_a_verify_is_a_failure(fake_openocd, image):
    (fake_openocd.parent / "output.txt").write_text(SUCCESS.replace("** Verified OK **\n", ""))
    r = owmr("flash", str(image), "--openocd", str(fake_openocd))
    assert r.returncode == 1
    assert "error: OpenOCD ended without reporting the image verified" in r.stderr


def test_hanging_openocd_is_stopped_at_the_timeout(fake_openocd, image):
    (fake_openocd.parent / "output.txt").write_text("Info : clock speed 2000 kHz\n")
    env = dict(os.environ, SLEEP="30")
    r = owmr("flash", str(image), "--openocd", str(fake_openocd), "--timeout", "1", env=env, timeout=20)
    assert r.returncode == 1
    assert "error: OpenOCD did not finish within 1 s" in r.stderr


@pytest.mark.parametrize("output, kind, message", [
    ("Info : clock speed 2000 kHz\nError: open failed\nin procedure 'program'\n** OpenOCD init failed **\n",
     OwmrError, "no ST-Link or other debug probe found (OpenOCD: open failed)"),
    ("Error: unable to find a matching CMSIS-DAP device\n** OpenOCD init failed **\n",
     OwmrError, "no ST-Link or other debug probe found (OpenOCD: unable to find a matching CMSIS-DAP device)"),
    ("Error: No J-Link device found\n", OwmrError, "no ST-Link or other debug probe found"),
    ("Error: libusb_open() failed with LIBUSB_ERROR_ACCESS\nError: open failed\n",
     OwmrError, "a probe is attached but this user may not open it"),
    ("Info : STLINK V2J37S7 (API v2) VID:PID 0483:3748\nInfo : Target voltage: 0.004513\n"
     "Error: init mode failed (unable to connect to the target)\n",
     OwmrError, "STLINK V2J37S7 (API v2) VID:PID 0483:3748 found no MCU (it reads 0.00 V on the board): "
               "check the board's power"),
    (SUCCESS.replace("** Verified OK **", "Error: checksum mismatch - attempting binary compare\n** Verify Failed **"),
     OwmrError, "verify failed"),
    ("** Programming Started **\nError: error writing to flash at address 0x08000000\n** Programming Failed **\n",
     OwmrError, "programming failed (OpenOCD: error writing to flash at address 0x08000000)"),
    ("embedded:startup.tcl:28: Error: Can't find interface/stlnk.cfg\n",
     UsageError, "OpenOCD has no script interface/stlnk.cfg"),
    ("Error: something else entirely\n", OwmrError, "OpenOCD exited with status 1 (something else entirely)"),
])
def test_diagnose(output, kind, message):
    got_kind, got = flash.diagnose(output.splitlines(), 1)
    assert got_kind is kind
    assert message in got
    assert "\n" not in got


def test_make_flash_passes_its_variables(tmp_path):
    elf = tmp_path / "x.elf"
    r = subprocess.run(["make", "-s", "-n", "flash", f"FLASH_ELF={elf}", "OPENOCD_INTERFACE=interface/cmsis-dap.cfg",
                        "OPENOCD_TARGET=target/stm32f4x.cfg", "FLASH_SERIAL=ABC123"],
                       cwd=paths.ROOT, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert f"flash {elf} " in r.stdout
    assert "--interface interface/cmsis-dap.cfg" in r.stdout and "--serial ABC123" in r.stdout
    assert "--config" not in r.stdout
    r = subprocess.run(["make", "-s", "-n", "flash", f"FLASH_ELF={elf}", "CONFIG=--node-id 2 --autostart"],
                       cwd=paths.ROOT, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert '--config="--node-id 2 --autostart"' in r.stdout


def test_make_flash_missing_elf(tmp_path):
    elf = tmp_path / "x.elf"
    r = subprocess.run(["make", "-s", "flash", f"FLASH_ELF={elf}"], cwd=paths.ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode != 0
    assert f"error: {elf}: no such firmware image" in r.stderr


def fake_programs(folder, status, uid):
    """dpkg-query answering STATUS for every package, id -u answering UID, and an apt-get
    that only records that it was called: `make setup-flash` without touching the system."""
    folder.mkdir()
    scripts = {"dpkg-query": f"printf '%s' '{status}'", "id": f"echo {uid}",
               "apt-get": f"echo \"$@\" >> {folder}/apt-get.calls"}
    for name, body in scripts.items():
        prog = folder / name
        prog.write_text(f"#!/bin/sh\n{body}\n")
        prog.chmod(0o755)
    return dict(os.environ, PATH=f"{folder}:{os.environ['PATH']}")


@pytest.mark.parametrize("status, uid, returncode, apt_calls, message", [
    ("install ok installed", 1000, 0, 0, ""),
    ("unknown ok not-installed", 1000, 1, 0, "run as root:  apt-get update && apt-get install -y "
                                             "--no-install-recommends openocd"),
    ("unknown ok not-installed", 0, 0, 2, "setup: apt-get install openocd"),
])
def test_setup_flash(tmp_path, status, uid, returncode, apt_calls, message):
    env = fake_programs(tmp_path / "bin", status, uid)
    r = subprocess.run([os.path.join(paths.ROOT, "firmware", "setup_flash.sh")], env=env, capture_output=True,
                       text=True, timeout=30)
    assert r.returncode == returncode, r.stderr
    assert message in r.stdout + r.stderr
    calls = tmp_path / "bin" / "apt-get.calls"
    lines = calls.read_text().splitlines() if calls.exists() else []
    assert len(lines) == apt_calls
    assert all(line.split()[0] == "update" for line in lines[:-1])
    assert not lines or (lines[-1].split()[0] == "install" and lines[-1].split()[-1] == "openocd")
