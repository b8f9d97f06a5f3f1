"""MAVLink side of the SITL plant: unit conversions, message encoding, lean UDP links.

Everything inside the bridge is SI (m, s, rad, W, J, V, A, C). MAVLink units
appear only here, in the ``to_*`` / ``from_*`` functions and the encoders that
use them. They are the plant's side of the wire, written on purpose apart from the
flight code's (firmware_py.mavlink.units), as the vehicle's navigation system and
thruster driver are: a unit or sign wrong in one is caught by the other, which the
tests check both ways (tests/unit/sim_bridge/sitl/test_wire_both_ways.py). The URL
spelling and the frame boundaries are the flight code's (no unit in them).

The links are plain UDP sockets with a pymavlink ``MAVLink`` object for packing
and parsing (no ``mavutil``): a lockstep mission is ~16,000 round trips, and
every microsecond on the plant side counts.

URLs follow mavutil's spelling: ``udpout:HOST:PORT`` sends to HOST:PORT (and
listens on the ephemeral port it sends from), ``udpin:HOST:PORT`` (or
``udp:HOST:PORT``) binds HOST:PORT and answers whoever spoke last.
"""

from __future__ import annotations

import math
import socket
import struct
import time
from dataclasses import dataclass
from typing import Callable, Iterable

from pymavlink.dialects.v20 import common as mavlink
from pymavlink.generator.mavcrc import x25crc

from firmware_py.mavlink import fast_encode
from firmware_py.mavlink.link import split_datagram
from firmware_py.mavlink.link import parse_udp_url

# --------------------------------------------------------------------------
# MAVLink units (the only conversions in the bridge)
# --------------------------------------------------------------------------

_TWO_PI = 2.0 * math.pi
_ODOMETRY = mavlink.MAVLink_odometry_message
UINT16_MAX = 65535
INT16_MAX = 32767
NAN = float("nan")


def to_usec(seconds: float) -> int:
    """s -> integer us (MAVLink time_usec)."""
    return int(round(seconds * 1e6))


def from_usec(usec: int) -> float:
    """integer us -> s."""
    return usec * 1e-6


def yaw_to_quaternion(psi: float) -> list[float]:
    """[w, x, y, z] of a pure yaw psi (rad) about NED's down axis (roll = pitch = 0), w >= 0."""
    half = 0.5 * math.remainder(psi, _TWO_PI)
    return [math.cos(half), 0.0, 0.0, math.sin(half)]


def quaternion_to_yaw(q: Iterable[float]) -> float:
    """Yaw (rad, in [-pi, pi]) of a [w, x, y, z] attitude quaternion (ZYX Euler)."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def to_control(command: float) -> float:
    """Thruster reference in [-100, 100] -> HIL_ACTUATOR_CONTROLS value in [-1, 1]."""
    return command / 100.0


def from_control(control: float) -> float:
    """HIL_ACTUATOR_CONTROLS value -> thruster reference, clipped to [-100, 100];
    NaN or infinity (never a thrust) -> 0, as a thruster driver would reject it."""
    if not math.isfinite(control):
        return 0.0
    command = control * 100.0
    return 100.0 if command > 100.0 else -100.0 if command < -100.0 else command


def to_millivolts(volts: float) -> int:
    """V -> mV for BATTERY_STATUS.voltages (uint16; UINT16_MAX means 'no cell')."""
    return max(0, min(UINT16_MAX - 1, int(round(volts * 1000.0))))


def to_centiamps(amps: float) -> int:
    """A -> cA for current_battery (int16; -1 means unknown)."""
    if not math.isfinite(amps):
        return -1
    return max(-INT16_MAX, min(INT16_MAX, int(round(amps * 100.0))))


def to_milliamp_hours(coulombs: float) -> int:
    """C -> mAh for current_consumed (1 mAh = 3.6 C)."""
    return int(round(coulombs / 3.6))


def to_hectojoules(joules: float) -> int:
    """J -> hJ for energy_consumed (1 hJ = 100 J)."""
    return int(round(joules / 100.0))


def to_percent(fraction: float) -> int:
    """Fraction in [0, 1] -> integer % in [0, 100] for battery_remaining."""
    return max(0, min(100, int(round(fraction * 100.0))))


def to_time_remaining(seconds: float | None) -> int:
    """s -> int32 s for time_remaining (0 means unknown)."""
    if seconds is None or not math.isfinite(seconds) or seconds <= 0:
        return 0
    return min(2**31 - 1, int(round(seconds)))


# --------------------------------------------------------------------------
# Encoders
# --------------------------------------------------------------------------

#: Component id the plant speaks with (not the controller's 1).
PLANT_COMPONENT = mavlink.MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY  # 197: "the navigation system"
GCS_SYSID = 255
GCS_COMPONENT = mavlink.MAV_COMP_ID_MISSIONPLANNER  # 190

ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # 128
LOCKSTEP_FLAG = 1  # HIL_ACTUATOR_CONTROLS.flags bit 0 (HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP)
HIL_ACTUATOR_CONTROLS_ID = mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS
_UNKNOWN_COVARIANCE = [NAN] + [0.0] * 20
_ESTIMATOR_TYPE = getattr(mavlink, "MAV_ESTIMATOR_TYPE_SIM", mavlink.MAV_ESTIMATOR_TYPE_UNKNOWN)


class OdometryEncoder:
    """Packs ODOMETRY (local NED pose, body-FRD velocities) from SI values.

    The frame is packed from its wire-order values by ``firmware_py.mavlink.fast_encode``
    (the bytes pymavlink gives, ~10 us instead of ~40); with signing on, pymavlink packs a
    reused message object. Like ``msg.pack(mav)``, it does not move the sequence number.
    """

    def __init__(self, mav: mavlink.MAVLink):
        self.mav = mav
        self.msg = mavlink.MAVLink_odometry_message(
            0, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_FRD, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0],
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _UNKNOWN_COVARIANCE, _UNKNOWN_COVARIANCE, 0, _ESTIMATOR_TYPE, 100)
        m = self.msg
        # the wire-order fields after yawspeed: both covariances, then the frame ids and the rest
        self._tail = (*m.pose_covariance, *m.velocity_covariance, m.frame_id, m.child_frame_id, m.reset_counter,
                      m.estimator_type, m.quality)

    def pack(self, t_us: int, x: float, y: float, psi: float, u: float, v: float, r: float) -> bytes:
        half = 0.5 * math.remainder(psi, _TWO_PI)  # w >= 0
        mav = self.mav
        if fast_encode.can_send_fast(mav):
            return fast_encode.frame(_ODOMETRY, (t_us, x, y, 0.0, math.cos(half), 0.0, 0.0, math.sin(half),
                                                 u, v, 0.0, 0.0, 0.0, r, *self._tail),
                                     mav.seq, mav.srcSystem, mav.srcComponent)
        msg = self.msg
        msg.time_usec = t_us
        msg.x = x
        msg.y = y
        msg.q = [math.cos(half), 0.0, 0.0, math.sin(half)]
        msg.vx = u
        msg.vy = v
        msg.yawspeed = r
        return msg.pack(mav)


def battery_status(mav: mavlink.MAVLink, status) -> bytes:
    """BATTERY_STATUS from a ``firmware_py.model.battery.BatteryStatus`` (SI)."""
    voltages = [to_millivolts(status.voltage_v)] + [UINT16_MAX] * 9
    msg = mavlink.MAVLink_battery_status_message(
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LION, INT16_MAX, voltages,
        to_centiamps(status.current_a), to_milliamp_hours(status.charge_used_c),
        to_hectojoules(status.energy_used_j), to_percent(status.remaining_fraction),
        to_time_remaining(status.time_remaining_s), status.charge_state)
    return msg.pack(mav)


def heartbeat(mav: mavlink.MAVLink, mav_type: int, autopilot: int = mavlink.MAV_AUTOPILOT_INVALID,
              base_mode: int = 0, system_status: int = mavlink.MAV_STATE_ACTIVE) -> bytes:
    return mavlink.MAVLink_heartbeat_message(mav_type, autopilot, base_mode, 0, system_status, 3).pack(mav)


def decode_actuators(msg) -> tuple[float, float, bool]:
    """(a_port, a_stbd, armed) from HIL_ACTUATOR_CONTROLS (controls[0] port, [1] starboard)."""
    controls = msg.controls
    return from_control(controls[0]), from_control(controls[1]), bool(msg.mode & ARMED_FLAG)


_HIL = mavlink.MAVLink_hil_actuator_controls_message
_HIL_LENGTH = 81  # time_usec, flags (uint64), controls[16] (float), mode (uint8): wire order
_HIL_STRUCT = struct.Struct("<QQ16fB")
_HIL_EXTRA = bytes([_HIL.crc_extra])
_PAD = bytes(_HIL_LENGTH)


def fast_actuators(data: bytes) -> tuple[int, int, float, float, int, int] | None:
    """(sysid, time_usec, controls[0], controls[1], mode, flags) when ``data`` is exactly
    one unsigned MAVLink 2 HIL_ACTUATOR_CONTROLS frame with a good CRC; else None (then
    parse it with pymavlink). A quarter of pymavlink's parse time, on the lockstep's hot path."""
    full = fast_actuator_controls(data)
    if full is None:
        return None
    sysid, time_usec, controls, mode, flags = full
    return sysid, time_usec, controls[0], controls[1], mode, flags


def fast_actuator_controls(data: bytes) -> tuple[int, int, tuple, int, int] | None:
    """(sysid, time_usec, controls (all 16), mode, flags): fast_actuators with every channel."""
    n = len(data) - 12
    if (n < 1 or n > _HIL_LENGTH or data[0] != 0xFD or data[1] != n or data[2] != 0
            or data[7] != HIL_ACTUATOR_CONTROLS_ID or data[8] != 0 or data[9] != 0):
        return None
    crc = x25crc(data[1:10 + n])
    crc.accumulate(_HIL_EXTRA)
    if crc.crc != data[10 + n] | (data[11 + n] << 8):
        return None
    payload = data[10:10 + n] + _PAD[n:] if n < _HIL_LENGTH else data[10:10 + n]
    fields = _HIL_STRUCT.unpack(payload)
    return data[5], fields[0], fields[2:18], fields[18], fields[1]


def new_mavlink(sysid: int, compid: int) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.robust_parsing = True  # skip garbage instead of raising
    return mav


# --------------------------------------------------------------------------
# Frames and the tlog
# --------------------------------------------------------------------------

def split_frames(data: bytes) -> list[bytes]:
    """A datagram's MAVLink frames, located by their length fields (no CRC check:
    firmware_py.mavlink.link.split_datagram); what is not a whole frame is kept as one blob.

    pymavlink senders put one message in a datagram, but nothing forces it; the
    tlog needs one timestamp per message.
    """
    frames, whole = split_datagram(data)
    out = [data[start:end] for start, end, _ in frames]
    if not whole:
        out.append(data[frames[-1][1] if frames else 0:])
    return out


def message_id(frame: bytes) -> int:
    """The message id of one frame, or -1."""
    if len(frame) >= 10 and frame[0] == 0xFD:
        return frame[7] | (frame[8] << 8) | (frame[9] << 16)
    if len(frame) >= 6 and frame[0] == 0xFE:
        return frame[5]
    return -1


class TlogWriter:
    """mavutil's telemetry-log format: each frame prefixed by a big-endian uint64
    of the wall-clock time in us. Readable by ``mavlogdump.py``."""

    def __init__(self, path):
        self.path = str(path)
        self._file = open(self.path, "wb", buffering=1 << 20)
        self._pack = struct.Struct(">Q").pack
        self.frames = 0

    def write(self, frame: bytes, wall_s: float | None = None) -> None:
        if self._file is None:
            return
        self._file.write(self._pack(int((time.time() if wall_s is None else wall_s) * 1e6)) + frame)
        self.frames += 1

    def write_datagram(self, data: bytes) -> None:
        now = time.time()
        for frame in split_frames(data):
            self.write(frame, now)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


class NullTlog:
    frames = 0

    def write(self, frame: bytes, wall_s: float | None = None) -> None:
        pass

    def write_datagram(self, data: bytes) -> None:
        pass

    def close(self) -> None:
        pass


# --------------------------------------------------------------------------
# UDP links
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class LinkURL:
    mode: str  # "out" (send to host:port) or "in" (bind host:port)
    host: str
    port: int

    def __str__(self) -> str:
        return f"udp{self.mode}:{self.host}:{self.port}"


def parse_url(url: str) -> LinkURL:
    """udpout:HOST:PORT, udpin:HOST:PORT or udp:HOST:PORT (= udpin), as the service reads them
    (firmware_py.mavlink.link.parse_udp_url). ValueError otherwise."""
    mode, host, port = parse_udp_url(url)
    return LinkURL(mode, host, port)


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port nobody has bound on ``host`` right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


class UdpLink:
    """One MAVLink-over-UDP endpoint with its own parser; logs every frame to the tlog.

    Send errors (nobody listening, ICMP refusals) are swallowed: a link to a
    controller that is restarting must not stop the plant.
    """

    def __init__(self, url: str | LinkURL, mav: mavlink.MAVLink, tlog=None):
        self.url = parse_url(url) if isinstance(url, str) else url
        self.mav = mav
        self.tlog = tlog if tlog is not None else NullTlog()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
        if self.url.mode == "in":
            self.sock.bind((self.url.host, self.url.port))
            self.remote = None  # learnt from the first datagram
        else:
            self.sock.bind(("0.0.0.0", 0))
            self.remote = (self.url.host, self.url.port)
        self._timeout = None
        self.sock.settimeout(None)
        self.bytes_in = self.bytes_out = 0

    @property
    def local_port(self) -> int:
        return self.sock.getsockname()[1]

    def fileno(self) -> int:
        return self.sock.fileno()

    def send(self, frame: bytes) -> bool:
        """Send one packed frame (and log it). False when there is nobody to send to."""
        self.tlog.write(frame)
        return self._sendto(frame)

    def send_datagram(self, data: bytes, log: bool = True) -> bool:
        """Send a datagram as it is (a relay); logged frame by frame unless ``log`` is False."""
        if log:
            self.tlog.write_datagram(data)
        return self._sendto(data)

    def _sendto(self, data: bytes) -> bool:
        if self.remote is None:
            return False
        try:
            self.sock.sendto(data, self.remote)
        except OSError:
            return False
        self.bytes_out += len(data)
        return True

    def send_msg(self, msg) -> bool:
        return self.send(msg.pack(self.mav))

    def recv_datagram(self, timeout: float | None) -> bytes | None:
        """One datagram within ``timeout`` s (0: poll), or None. Learns the peer on udpin."""
        if timeout != self._timeout:
            self.sock.settimeout(timeout if timeout is None or timeout > 0 else 0.0)
            self._timeout = timeout
        try:
            data, address = self.sock.recvfrom(65536)
        except (BlockingIOError, socket.timeout, InterruptedError):
            return None
        except OSError:  # e.g. ECONNREFUSED from an earlier send
            return None
        if self.url.mode == "in":
            self.remote = address
        self.bytes_in += len(data)
        return data

    def parse(self, data: bytes) -> list:
        """Log and parse a datagram into messages (bad frames are dropped)."""
        self.tlog.write_datagram(data)
        try:
            messages = self.mav.parse_buffer(data)
        except Exception:  # a malformed frame must never kill the plant
            return []
        return messages or []

    def recv(self, timeout: float | None) -> list:
        data = self.recv_datagram(timeout)
        return [] if data is None else self.parse(data)

    def drain(self, handler: Callable[[bytes], None] | None = None, limit: int = 10_000) -> int:
        """Read everything waiting without blocking; hand each datagram to ``handler``."""
        count = 0
        while count < limit:
            data = self.recv_datagram(0)
            if data is None:
                break
            count += 1
            if handler is not None:
                handler(data)
        return count

    def close(self) -> None:
        self.sock.close()
