"""The commander node (CANopen node 0x02) as a Python object.

It sends what docs/can-protocol.md assigns to the commander: NMT, ModeCmd,
ConfigCmd, the two pose setpoint halves, the velocity feed-forward (VelFf), the lockstep
acknowledgement (CmdAck) and its own heartbeat (HbCmd), all with correct
E2E fields, and it watches the firmware's FwStatus/TelemErr/HbFw frames.
Used by ``owmr send`` and ``owmr run``.

The heartbeat runs in a thread while ``heartbeat()`` is active; when it stops
(also on Ctrl-C or an exception) the firmware's commander watchdog brings the
robot to a controlled stop: a dead-man's handle.
"""

import math
import random
import threading
import time

from . import protocol as p
from .errors import OwmrError


def _finite(what, **values):
    """OwmrError unless every value is a finite number: NaN passes every range check by
    comparing false, so it is refused before any clamping."""
    bad = {k: v for k, v in values.items() if not math.isfinite(v)}
    if bad:
        raise OwmrError(f"{what}: {', '.join(f'{k} {v!r}' for k, v in bad.items())} is not a finite number")


class Commander:
    def __init__(self, bus, proto=None, fw_node=p.NODE_FW, on_frame=None):
        self.bus = bus
        self.on_frame = on_frame  # called with every received frame
        self.proto = proto or p.Protocol()
        self.fw_node = fw_node
        self.tx = {}
        self.rx = p.E2EReceiver(self.proto)
        self.status = None     # latest FwStatus values
        self.telem = None      # latest TelemErr values
        self.hb_fw = None      # latest HbFw values
        self.diag = None       # latest FwDiag values
        self._stop = threading.Event()
        self._hb_thread = None
        self.hb_gap_max = 0.0  # longest gap between two heartbeats sent (s): how starved this process was
        self._lock = threading.Lock()
        # A fresh setpoint id, different from a previous run's with high probability.
        self._setpoint_id = random.SystemRandom().randrange(1, 256)

    # ---- sending ----
    def _send(self, name, values, frame_id=None):
        with self._lock:
            tx = self.tx.get(name)
            if tx is None:
                tx = self.tx[name] = p.E2ETx(self.proto, name, frame_id=frame_id, node=self.fw_node)
            self.bus.send(tx.message(values))

    def _send_twice(self, name, values):
        # A receiver that still remembers an earlier commander's counter may
        # reject our first frame as a repeat or jump (then resynchronises on
        # it); event messages are idempotent, so the second one is accepted.
        self._send(name, values)
        self._send(name, values)

    def nmt(self, command, node=None):
        self._send_twice(p.NMT, {"command": int(command), "node_id": self.fw_node if node is None else node})

    def start_node(self):
        self.nmt(p.NmtCommand.START)

    def mode(self, controller=None, enable=True, estop=False, reset=False):
        if controller is None:
            controller = self.status["controller"] if self.status else p.CONTROLLER_BLS
        self._send_twice(
            p.MODE_CMD,
            {"controller": int(controller), "enable": int(enable), "estop": int(estop), "reset": int(reset)},
        )

    def estop(self):
        self.mode(estop=True, enable=False)

    def reset(self):
        """ModeCmd reset: clears a latched e-stop or fault. The firmware goes to PRE-OPERATIONAL,
        never straight back to driving: start_node() and a new setpoint drive again."""
        self.mode(reset=True)

    def config(self, param, value):
        """One firmware parameter (ConfigCmd: a ConfigParam id, the value in Q16.16); sent twice,
        like every event, and applying the same value again changes nothing."""
        self._send_twice(p.CONFIG_CMD, {"param": int(param), "value": float(value)})

    def goto(self, x, y, theta, setpoint_id=None, twice=True):
        """Sends both setpoint halves under a new setpoint id (or the one given); returns the id.
        Each half goes twice (an event from a sender the firmware may not know yet) unless
        ``twice`` is false, as for a setpoint streamed every step. A NaN or infinite coordinate
        is refused (OwmrError): wrapped and clamped, a NaN heading would become pi."""
        _finite("setpoint", x=x, y=y, theta=theta)
        theta = math.atan2(math.sin(theta), math.cos(theta))
        theta = max(-3.142, min(3.142, theta))
        if setpoint_id is None:
            self._setpoint_id = self._setpoint_id % 255 + 1
            setpoint_id = self._setpoint_id
        sid = setpoint_id
        # Position and heading half by half: the firmware pairs two halves only within one
        # control period (docs/firmware-node.md), so each pair goes out back to back.
        for _ in range(2 if twice else 1):
            self._send(p.POSE_SP_POS, {"x": x, "y": y, "setpoint_id": sid})
            self._send(p.POSE_SP_HEAD, {"theta": theta, "setpoint_id": sid})
        return sid

    def vel_ff(self, vx, vy, omega, twice=True):
        """Sends the velocity feed-forward (world frame, m/s and rad/s; latched by the firmware);
        a NaN or infinite component is refused (OwmrError)."""
        _finite("velocity feed-forward", vx=vx, vy=vy, omega=omega)
        (self._send_twice if twice else self._send)(p.VEL_FF, {"vx": vx, "vy": vy, "omega": omega})

    def track(self, pose, vel, twice=False):
        """A moving reference's sample: VelFf first, then the pose setpoint under a new id, so
        the feed-forward is in place when the setpoint latches; returns the setpoint id."""
        self.vel_ff(float(vel[0]), float(vel[1]), float(vel[2]), twice=twice)
        return self.goto(float(pose[0]), float(pose[1]), float(pose[2]), twice=twice)

    def send_heartbeat(self):
        self._send(p.HB_CMD, {"nmt_state": int(p.NmtState.OPERATIONAL), "node_state": 0})

    def ack(self, sync_counter, finish=False):
        """CmdAck of a lockstep SYNC: the plant (--wait-commander) may step on."""
        self._send(p.CMD_ACK, {"sync_counter": int(sync_counter), "finish": int(finish)})

    def heartbeat(self, period_s=0.1):
        """Starts the heartbeat thread; use as a context manager to stop it."""
        self._stop.clear()

        def beat():
            last = None
            while not self._stop.is_set():
                try:
                    self.send_heartbeat()
                except Exception:  # a full TX queue must not end the handle silently
                    pass
                now = time.monotonic()
                if last is not None:
                    self.hb_gap_max = max(self.hb_gap_max, now - last)
                last = now
                self._stop.wait(period_s)

        self._hb_thread = threading.Thread(target=beat, name="owmr-heartbeat", daemon=True)
        self._hb_thread.start()
        return self

    def stop_heartbeat(self):
        self._stop.set()
        if self._hb_thread:
            self._hb_thread.join(timeout=1.0)
            self._hb_thread = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop_heartbeat()
        return False

    # ---- receiving ----
    def poll(self, timeout):
        """Receives frames for up to ``timeout`` s (at least one read); updates the latest values."""
        deadline = time.monotonic() + timeout
        while True:
            msg = self.bus.recv(timeout=max(0.0, deadline - time.monotonic()))
            if msg is not None and not msg.is_error_frame and not msg.is_remote_frame:
                self._feed(msg)
            if time.monotonic() >= deadline:
                return

    def _feed(self, msg):
        if self.on_frame is not None:
            self.on_frame(msg)
        fid = msg.arbitration_id
        name = p.HB_FW if fid == p.heartbeat_id(self.fw_node) else None
        if fid not in (self.proto.frame_id(p.FW_STATUS, self.fw_node), self.proto.frame_id(p.TELEM_ERR, self.fw_node),
                       self.proto.frame_id(p.FW_DIAG, self.fw_node)) and name is None:
            return
        name, values, _ = self.rx.feed(fid, msg.data, name=name)
        if values is None:
            return
        if name == p.FW_STATUS:
            self.status = values
        elif name == p.TELEM_ERR:
            self.telem = values
        elif name == p.HB_FW:
            self.hb_fw = values
        elif name == p.FW_DIAG:
            self.diag = values

    def wait_for(self, predicate, timeout):
        """Polls until predicate(self) is true; returns whether it became true in time."""
        deadline = time.monotonic() + timeout
        while not predicate(self):
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.poll(min(0.05, left))
        return True
