"""``owmr flash [ELF]``: writes a firmware image into an STM32F405/407 through OpenOCD.

OpenOCD opens the debug probe (an ST-Link by default), programs the ELF's
load segments, reads them back to verify them and resets the MCU
(``program ELF verify reset exit``). ``make flash`` runs this command. With
``--config`` it first writes the node's boot options, given as owmr-fw's own
command-line options, into the configuration sector (``make flash CONFIG=...``).

Before anything starts, the ELF is checked: it must be a 32-bit ARM ELF whose
loaded bytes all lie in the on-chip flash, starting at 0x08000000 where the
MCU fetches its vector table (a test image linked for the emulator's address 0
is refused), and ending before the boot configuration sector at 0x080E0000. OpenOCD's output is read as it comes; a failure ends in one line
naming its cause (OpenOCD not installed, no probe on USB, a probe the user may
not open, a probe that finds no MCU, a failed verify) and a non-zero exit.
docs/target.md has the board's side: wiring, transceiver, bring-up.
"""

import argparse
import hashlib
import os
import re
import shlex
import shutil
import struct
import subprocess
import tempfile
import threading

from . import mcu, paths
from .argtypes import positive_float
from .errors import OwmrError, UsageError
from .progress import Progress

# The on-chip flash of the STM32F405/407 (RM0090 section 3.3): 1 MiB from 0x08000000.
FLASH_BASE = 0x08000000
FLASH_SIZE = 1024 * 1024
# Its last sector, 11, holds the node's boot options (owmr.mcu, firmware/port/cortex-m/boot_config.h):
# an image must end before it, or writing the image would erase them.
CONFIG_SECTOR = mcu.CONFIG_ADDR
CONFIG_SECTOR_SIZE = 128 * 1024

DEFAULT_INTERFACE = "interface/stlink.cfg"
DEFAULT_TARGET = "target/stm32f4x.cfg"
DEFAULT_TIMEOUT_S = 120.0

EPILOG = """\
examples:
  owmr flash                                   # build/target/owmr-fw.elf through an ST-Link
  owmr flash build/target/owmr-fw-slcan.elf    # the serial-line image
  owmr flash --serial 066DFF485550755187121632 # one of several probes on the bench
  owmr flash --interface interface/cmsis-dap.cfg
  owmr flash --config="--node-id 2 --autostart"  # and robot 2's boot options
"""

# OpenOCD's lines that mark the progress of `program ... verify reset exit`, in order;
# the configuration record's `program ... verify` has all but the reset.
STAGES = (
    ("Programming Started", "programming"),
    ("Programming Finished", "programmed"),
    ("Verify Started", "verifying"),
    ("Verified OK", "verified"),
    ("Resetting Target", "resetting"),
)
CONFIG_STAGES = tuple((marker, f"{text} the configuration") for marker, text in STAGES[:4])

# ELF header fields (32-bit, little-endian) and the program header type of a loaded segment.
_ELFCLASS32, _ELFDATA2LSB, _EM_ARM, _PT_LOAD = 1, 1, 40, 1


def add_subparser(subparsers):
    parser = subparsers.add_parser("flash", help="write a firmware image into the MCU through OpenOCD",
                                   description=__doc__.split("\n\n")[1], epilog=EPILOG,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("elf", nargs="?", default=None,
                        help="the image to write (default: build/target/owmr-fw.elf, from `make firmware`)")
    parser.add_argument("--openocd", default="openocd", help="the OpenOCD program (default: openocd on PATH)")
    parser.add_argument("--interface", default=DEFAULT_INTERFACE,
                        help=f"OpenOCD's probe script (default {DEFAULT_INTERFACE})")
    parser.add_argument("--target", default=DEFAULT_TARGET,
                        help=f"OpenOCD's MCU script (default {DEFAULT_TARGET})")
    parser.add_argument("--serial", default=None, help="use only the probe with this USB serial number")
    parser.add_argument("--timeout", type=positive_float, default=DEFAULT_TIMEOUT_S,
                        help=f"give up after this many seconds (default {DEFAULT_TIMEOUT_S:g})")
    parser.add_argument("--config", metavar="OPTIONS", default=None,
                        help="also write these owmr-fw options (one string, e.g. \"--node-id 2 --autostart\") "
                             "as the node's boot configuration at 0x080E0000")
    parser.add_argument("--verbose", action="store_true", help="print OpenOCD's own output as it comes")
    parser.set_defaults(func=cmd_flash)


def default_elf():
    return os.path.join(paths.build_dir(), "target", "owmr-fw.elf")


def flash_segments(path):
    """The ELF's loaded bytes as (load address, size) pairs, lowest first.

    UsageError unless path is a 32-bit little-endian ARM ELF whose loaded bytes
    all lie in the flash, the lowest at FLASH_BASE (the vector table)."""
    if not os.path.isfile(path):
        raise UsageError(f"{path}: no such firmware image; `make firmware` builds it")
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"\x7fELF":
        raise UsageError(f"{path}: not an ELF file")
    if len(data) < 52 or data[4] != _ELFCLASS32 or data[5] != _ELFDATA2LSB:
        raise UsageError(f"{path}: not a 32-bit little-endian ELF, so not a Cortex-M image")
    machine, = struct.unpack_from("<H", data, 18)
    if machine != _EM_ARM:
        raise UsageError(f"{path}: an ELF for machine {machine}, not for ARM (40)")
    phoff, = struct.unpack_from("<I", data, 28)
    phentsize, phnum = struct.unpack_from("<HH", data, 42)
    segments = []
    for i in range(phnum):
        at = phoff + i * phentsize
        if at + 32 > len(data):
            raise UsageError(f"{path}: truncated ELF (program header {i} past the end of the file)")
        p_type, _, _, paddr, filesz = struct.unpack_from("<5I", data, at)
        if p_type == _PT_LOAD and filesz > 0:
            segments.append((paddr, filesz))
    if not segments:
        raise UsageError(f"{path}: the ELF loads no bytes")
    segments.sort()
    for addr, size in segments:
        if addr < FLASH_BASE or addr + size > FLASH_BASE + FLASH_SIZE:
            raise UsageError(f"{path}: loads {size} bytes at 0x{addr:08x}, outside the flash "
                             f"0x{FLASH_BASE:08x}..0x{FLASH_BASE + FLASH_SIZE - 1:08x}: "
                             "not an image linked for the board (stm32f4.ld)")
    for addr, size in segments:
        if addr + size > CONFIG_SECTOR and addr < CONFIG_SECTOR + CONFIG_SECTOR_SIZE:
            raise UsageError(f"{path}: loads bytes into 0x{CONFIG_SECTOR:08x}.., the boot configuration "
                             "sector: writing it would erase the node's options")
    if segments[0][0] != FLASH_BASE:
        raise UsageError(f"{path}: nothing at 0x{FLASH_BASE:08x}, where the MCU fetches its vector table")
    return segments


def openocd_command(openocd, elf, interface=DEFAULT_INTERFACE, target=DEFAULT_TARGET, serial=None,
                    config=None):
    """OpenOCD's command line: probe, optional serial filter, MCU, the configuration record's file
    (raw, at CONFIG_SECTOR) if given, then the image's program-verify-reset-exit."""
    cmd = [openocd, "-f", interface]
    if serial:
        cmd += ["-c", f"adapter serial {{{serial}}}"]
    cmd += ["-f", target]
    if config:
        cmd += ["-c", f"program {{{config}}} 0x{CONFIG_SECTOR:08x} verify"]
    return cmd + ["-c", f"program {{{elf}}} verify reset exit"]


def config_record(options):
    """The boot configuration record for owmr-fw's options, given as one string (owmr.mcu's
    config_blob, with its checks: UsageError for an unknown option or a value out of range)."""
    try:
        argv = shlex.split(options)
    except ValueError as exc:
        raise UsageError(f"--config: {exc}")
    return mcu.config_blob(argv), mcu.parse_options(argv)


def _first(lines, pattern):
    rx = re.compile(pattern, re.IGNORECASE)
    return next((line.strip() for line in lines if rx.search(line)), None)


def probe_description(lines):
    """The probe OpenOCD reports (``STLINK V2J37S7 (API v2) VID:PID 0483:3748``), or None."""
    line = _first(lines, r"VID:PID")
    return re.sub(r"^Info\s*:\s*", "", line) if line else None


def diagnose(lines, status, serial=None):
    """The one-line cause of a failed OpenOCD run, from its output lines and exit status.

    Returns (exception class, message): UsageError for a script name OpenOCD does
    not know, OwmrError for everything the hardware or the system refused."""
    missing = _first(lines, r"Can't find \S+")
    if missing:
        name = re.search(r"Can't find (\S+)", missing).group(1)
        return UsageError, (f"OpenOCD has no script {name}: give a name from its scripts folder, "
                            "e.g. interface/stlink.cfg and target/stm32f4x.cfg")
    if _first(lines, r"LIBUSB_ERROR_ACCESS|insufficient permissions"):
        return OwmrError, ("a probe is attached but this user may not open it: install OpenOCD's udev "
                           "rules (Debian's openocd package does), add the user to group plugdev, replug it")
    no_probe = _first(lines, r"open failed|no \S+ device found|unable to find a matching|"
                             r"unable to open \S+ device|No J-Link|couldn't find .*probe")
    if no_probe:
        which = f" with serial {serial}" if serial else ""
        return OwmrError, (f"no ST-Link or other debug probe found{which} (OpenOCD: {_error_text(no_probe)}): "
                           "plug the probe in over USB, or name another probe's script with --interface "
                           "(make flash OPENOCD_INTERFACE=...)")
    if _first(lines, r"init mode failed|Error connecting DP|cannot read IDR|"
                     r"Could not initialize the debug port|unable to connect to the target"):
        probe = probe_description(lines) or "the probe"
        volts = re.search(r"Target voltage:\s*([0-9.]+)", "\n".join(lines))
        volts = f" (it reads {float(volts.group(1)):.2f} V on the board)" if volts else ""
        return OwmrError, (f"{probe} found no MCU{volts}: check the board's power and the SWDIO, SWCLK "
                           "and GND wires, or hold NRST low while OpenOCD connects")
    if _first(lines, r"Verify Failed|checksum mismatch"):
        return OwmrError, "the flash read back differs from the image (verify failed): flash it again"
    last_error = _last_error(lines)
    if _first(lines, r"Programming Failed"):
        return OwmrError, f"programming failed (OpenOCD: {last_error or 'no error line'})"
    if status == 0:
        return OwmrError, "OpenOCD ended without reporting the image verified"
    return OwmrError, f"OpenOCD exited with status {status}" + (f" ({last_error})" if last_error else "")


def _error_text(line):
    return re.sub(r"^.*?Error\s*:\s*", "", line)


def _last_error(lines):
    errors = [line.strip() for line in lines if re.search(r"\bError\b", line)]
    return _error_text(errors[-1]) if errors else None


def run_openocd(cmd, timeout_s, stages=STAGES, verbose=False, progress=None):
    """Runs OpenOCD to its end, showing how far it got along stages; returns (exit status,
    output lines). OwmrError on a timeout."""
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                errors="replace")
    except OSError as exc:
        raise OwmrError(f"cannot start {cmd[0]}: {exc.strerror}")
    timed_out = threading.Event()

    def kill():
        timed_out.set()
        proc.kill()

    timer = threading.Timer(timeout_s, kill)
    timer.start()
    lines, stage = [], 0
    try:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if verbose:
                print(line, end="", flush=True)
            if stage < len(stages) and stages[stage][0] in line:
                stage += 1
                if progress is not None:
                    progress.update(stage, stages[stage - 1][1])
        status = proc.wait()
    finally:
        timer.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if timed_out.is_set():
        raise OwmrError(f"OpenOCD did not finish within {timeout_s:g} s (raise --timeout, or check the probe)")
    return status, lines


def cmd_flash(args):
    elf = args.elf or default_elf()
    segments = flash_segments(elf)
    record = config_record(args.config) if args.config is not None else None
    openocd = shutil.which(args.openocd)
    if openocd is None:
        raise OwmrError(f"{args.openocd} is not installed: run `make setup-flash` (Debian package openocd), "
                        "or give --openocd")
    with open(elf, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    size = sum(n for _, n in segments)
    print(f"flash: {elf} ({size} bytes in flash, sha256 {digest[:16]}) through {args.interface}", flush=True)
    with tempfile.TemporaryDirectory(prefix="owmr-flash-") as work:
        config_file, stages = None, STAGES
        if record is not None:
            blob, options = record
            config_file = os.path.join(work, "config.bin")
            with open(config_file, "wb") as f:
                f.write(blob)
            stages = CONFIG_STAGES + STAGES
            print(f"flash: boot configuration at 0x{CONFIG_SECTOR:08x} ({len(blob)} bytes): node id "
                  f"{options['node-id']}, {options['mode']} at {options['rate']} Hz, {options['controller']}"
                  f"{', autostart' if options['autostart'] else ''}", flush=True)
        cmd = openocd_command(openocd, os.path.abspath(elf), args.interface, args.target, args.serial,
                              config_file)
        with Progress(total=len(stages), unit="stage", quiet=args.verbose) as progress:
            progress.update(0, "opening the probe")
            status, lines = run_openocd(cmd, args.timeout, stages, args.verbose, progress)
    verified = sum("Verified OK" in line for line in lines)
    if status != 0 or verified < (2 if record is not None else 1):
        kind, message = diagnose(lines, status, args.serial)
        raise kind(message)
    probe = probe_description(lines) or args.interface
    what = "image and configuration" if record is not None else "image"
    print(f"flash: {what} written, verified and reset through {probe}")
    return 0
