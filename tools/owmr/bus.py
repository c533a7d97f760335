"""Bus options shared by every owmr command that talks CAN, in python-can's shape.

``--interface/--channel/--bitrate`` are python-can's own options, so the same
command drives a virtual bus (``socketcan`` on vcan) and a real adapter
(``pcan``, ``kvaser``, ``socketcan`` on can0, ...). Without ``--channel`` the
channel comes from ``OWMR_CAN_CHANNEL``, which ``owmr vcan`` sets.

Every bus is opened here, so a kernel without SocketCAN or a missing
interface is said the same way by every tool, as the C tools say it: where
to run the command instead, or how to make the interface.
"""

import errno
import os

import can
import can.cli

from .errors import OwmrError, UsageError

DEFAULT_INTERFACE = "socketcan"
NOMINAL_BITRATE = 1_000_000


def add_bus_arguments(parser):
    """Adds python-can's bus options to an argparse parser."""
    can.cli.add_bus_arguments(parser)


def bus_config(args):
    """The keyword arguments for can.Bus from parsed options and the environment."""
    config = {}
    for key in ("interface", "channel", "bitrate", "fd", "data_bitrate", "timing"):
        if key in args:
            config[key] = getattr(args, key)
    config.update(getattr(args, "bus_kwargs", {}) or {})
    config.setdefault("interface", DEFAULT_INTERFACE)
    if "channel" not in config:
        channel = os.environ.get("OWMR_CAN_CHANNEL")
        if not channel:
            raise UsageError(
                "no CAN channel: give --channel (e.g. -c vcan0 or -i pcan -c PCAN_USBBUS1), "
                "or run under `owmr vcan --`, which sets OWMR_CAN_CHANNEL"
            )
        config["channel"] = channel
    return config


def open_bus(args, **kwargs):
    """Opens the bus the options describe; a clear OwmrError if that fails."""
    config = {**bus_config(args), **kwargs}
    try:
        return can.Bus(**config)
    except (can.CanError, OSError, ValueError, ImportError) as exc:
        raise OwmrError(f"cannot open CAN bus (interface {config['interface']}, channel {config['channel']}): "
                        f"{explain(exc, config['interface'], config['channel'])}") from exc


def open_socketcan(channel):
    """A SocketCAN bus on ``channel`` (what the firmware and the plant run on), or OwmrError."""
    try:
        return can.Bus(interface="socketcan", channel=channel)
    except (OSError, can.CanError) as exc:
        raise OwmrError(f"cannot open CAN interface {channel}: {explain(exc, 'socketcan', channel)}") from exc


def explain(exc, interface, channel):
    """What a failure to open a bus means for the user: for SocketCAN, a kernel without it
    (EAFNOSUPPORT) points to the virtual bus runner, a missing interface (ENODEV) says how to
    add it; anything else is the library's own message."""
    code = getattr(exc, "errno", None)
    if interface == "socketcan" and code == errno.EAFNOSUPPORT:
        return ("this kernel has no SocketCAN (errno 97, EAFNOSUPPORT); run the command on a "
                "virtual bus: `owmr vcan -- CMD ...`, or `owmr vcan exec -- CMD ...` in a running "
                "`owmr vcan up` session (docs/vcan.md)")
    if interface == "socketcan" and code == errno.ENODEV:
        return (f"no CAN interface {channel} (ip link add dev {channel} type vcan && "
                f"ip link set up {channel}, as root; or run inside `owmr vcan --`)")
    return str(exc)


def frame_bits(dlc, stuffing=False):
    """Bits a classic CAN frame with an 11-bit ID occupies on the wire.

    47 bits of overhead (SOF, ID, RTR, IDE, r0, DLC, CRC, delimiters, ACK, EOF,
    intermission) plus 8 per data byte. With ``stuffing`` the worst-case stuff
    bits of the 34 + 8*dlc stuffable bits are added, as canbusload -e does.
    """
    bits = 47 + 8 * dlc
    if stuffing:
        bits += (34 + 8 * dlc - 1) // 4
    return bits
