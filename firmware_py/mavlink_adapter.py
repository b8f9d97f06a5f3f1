"""The only module that knows pymavlink: UDP transport, MAVLink <-> SI, and the
MAVLink micro-services (heartbeat, parameters, commands, telemetry).

MAVLink units are converted here and nowhere else: quaternion -> yaw (rad),
degE7 <-> deg, mm <-> m, cm/s <-> m/s, cdeg, mV -> V, cA -> A, mAh -> C,
hJ -> J, % -> fraction. Everything handed to the controller core is SI.

pymavlink is used through its generated MAVLink 2 dialect (``common``) with a
small UDP transport of our own: ``mavutil`` is not imported (it pulls in numpy
through mavextra, and we need select() control of the sockets).
"""

from __future__ import annotations

import hashlib
import hmac
import math
import os
import socket
import stat
import time
from typing import Callable, Iterator

os.environ["MAVLINK20"] = "1"  # before pymavlink is imported: MAVLink 2 from the first frame
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from firmware_py import __version__  # noqa: E402
from firmware_py.config import parse_udp_url  # noqa: E402
from firmware_py.control import (  # noqa: E402
    MALFORMED, UNEXPECTED_SYSTEM, UNSIGNED, Odometry,
)
from firmware_py.geo import Origin, to_geodetic  # noqa: E402
from firmware_py.modes import DRIVING_MODES, MODE_STATUS, Mode  # noqa: E402
from firmware_py.params import FLOAT  # noqa: E402
from firmware_py.timing import Every  # noqa: E402

COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1  # 1
UINT16_MAX = 65535
CUSTOM_MODE_FLAG = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
MAV_STATE = {
    "STANDBY": mavlink.MAV_STATE_STANDBY,
    "ACTIVE": mavlink.MAV_STATE_ACTIVE,
    "CRITICAL": mavlink.MAV_STATE_CRITICAL,
    "EMERGENCY": mavlink.MAV_STATE_EMERGENCY,
}
SEVERITY = {name: getattr(mavlink, f"MAV_SEVERITY_{name}") for name in
            ("EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG")}
FRAME_NAMES = {mavlink.MAV_FRAME_LOCAL_NED: "LOCAL_NED", mavlink.MAV_FRAME_BODY_FRD: "BODY_FRD"}
PARAM_TYPES = {FLOAT: mavlink.MAV_PARAM_TYPE_REAL32, "int": mavlink.MAV_PARAM_TYPE_INT32}
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED)
#: Messages that need a valid signature when signing is on (commands and writes).
SIGNED_ONLY = frozenset({
    mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT,
    mavlink.MAVLINK_MSG_ID_PARAM_SET, mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL,
})
GLOBAL_FRAMES = frozenset({
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
#: 1 Jan 2015, the epoch of MAVLink signing timestamps (10 us units).
SIGNING_EPOCH = 1420070400
#: A new signed stream is accepted if its timestamp is at most this far (10 us units) behind ours.
SIGNING_NEW_STREAM_WINDOW = 6_000_000  # 60 s, as pymavlink and the MAVLink signing spec
#: Signed streams remembered per link (only a key holder can add one).
MAX_SIGNED_STREAMS = 64
SIGNING_TIMESTAMP_MAX = (1 << 48) - 1
MAX_DATAGRAM = 65535
#: Why a frame was refused by the signature check (keys of UdpLink.sig_rejects).
SIG_UNSIGNED, SIG_BAD, SIG_REPLAY = "unsigned", "bad", "replayed"
#: Messages each link acts on; every other message id is skipped before it is decoded.
PLANT_MESSAGES = frozenset({
    mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_ODOMETRY, mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
})
INT16_MAX, INT32_MAX, UINT64_MAX = 32767, 2**31 - 1, 2**64 - 1
#: PARAM_REQUEST_LIST answered at most this often (s, wall clock): it is an amplifier (1 in, N out).
PARAM_LIST_MIN_INTERVAL = 1.0


# --- transport --------------------------------------------------------------

class SigningMAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with a stricter signature check.

    pymavlink 2.4 records a stream's timestamp *before* it verifies the
    signature, so one forged frame with a timestamp near 2**48 locks the real
    ground station out until a restart (every later frame looks "old"), and
    any sender can add streams without bound. Here the signature is verified
    first (in constant time); only then is the timestamp compared with the
    stream's last one (equal or older: a replay) or, for a new stream, with
    our own clock (more than 60 s behind: a replay), and recorded.
    """

    def __init__(self, file, srcSystem: int = 0, srcComponent: int = 0) -> None:
        super().__init__(file, srcSystem, srcComponent)
        self.sig_failure = SIG_BAD  # why the last check_signature() failed

    def check_signature(self, msgbuf, srcSystem: int, srcComponent: int) -> bool:
        signing = self.signing
        digest = hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            self.sig_failure = SIG_BAD
            return False
        low, high = self.mav_sign_unpacker.unpack(msgbuf[-12:-6])
        timestamp = low | (high << 32)
        key = (msgbuf[-13], srcSystem, srcComponent)
        streams = signing.stream_timestamps
        last = streams.get(key)
        if last is not None:
            if timestamp <= last:
                self.sig_failure = SIG_REPLAY
                return False
        else:
            if timestamp + SIGNING_NEW_STREAM_WINDOW < signing.timestamp:
                self.sig_failure = SIG_REPLAY
                return False
            if len(streams) >= MAX_SIGNED_STREAMS:  # forget the stream heard from longest ago
                del streams[min(streams, key=streams.__getitem__)]
        streams[key] = timestamp
        signing.timestamp = max(signing.timestamp, timestamp)
        return True


def signing_now(wall: float | None = None) -> int:
    """Now as a MAVLink signing timestamp (10 us since 1 Jan 2015); 0 for a clock before then."""
    wall = time.time() if wall is None else wall
    return max(0, min(SIGNING_TIMESTAMP_MAX, int((wall - SIGNING_EPOCH) * 100000)))


def split_datagram(data: bytes) -> tuple[list[tuple[int, int, int]], bool]:
    """([(start, end, msg_id)], whole) of the MAVLink frames a UDP datagram holds.

    A datagram is one or more whole frames (v2 0xFD or v1 0xFE), located by their
    length fields without decoding them; ``whole`` is False if anything else is
    in it (garbage, a truncated frame), which is then not looked at further.
    """
    frames = []
    i, n = 0, len(data)
    while i < n:
        magic = data[i]
        if magic == 0xFD:
            if n - i < 12:
                return frames, False
            end = i + 12 + data[i + 1] + (13 if data[i + 2] & 0x01 else 0)
            msg_id = data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16)
        elif magic == 0xFE:
            if n - i < 8:
                return frames, False
            end = i + 8 + data[i + 1]
            msg_id = data[i + 5]
        else:
            return frames, False
        if end > n:
            return frames, False
        frames.append((i, end, msg_id))
        i = end
    return frames, True


class UdpLink:
    """One MAVLink 2 link over UDP with its own sequence numbers and signing state.

    Every datagram is decoded on its own (UDP keeps message boundaries): a
    truncated frame or garbage is dropped with its datagram and can never
    swallow the frames of the next one, as a byte-stream parser's leftover
    buffer would. Message ids outside ``accept`` are skipped undecoded.
    """

    def __init__(self, url: str, sysid: int, name: str, accept: frozenset[int] | None = None) -> None:
        kind, host, port = parse_udp_url(url)
        self.url = url
        self.name = name
        self.listening = kind == "in"
        self.accept = accept
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if self.listening:
                self.sock.bind((host, port))
                self.peer: tuple[str, int] | None = None
            else:
                self.peer = (socket.gethostbyname(host), port)
                self.sock.bind(("0.0.0.0", 0))
        except OSError:
            self.sock.close()
            raise
        self.sock.setblocking(False)
        self.mav = SigningMAVLink(self, sysid, COMPONENT_ID)
        self.mav.robust_parsing = True
        self.send_errors = 0
        self.ignored = 0  # well-formed frames of messages this link does not act on
        self.signing = False
        #: Frames refused by the signature check, by reason (unsigned, bad, replayed).
        self.sig_rejects = {SIG_UNSIGNED: 0, SIG_BAD: 0, SIG_REPLAY: 0}
        #: Called with a drop reason for undecodable data and rejected signatures.
        self.on_drop: Callable[[str], None] = lambda reason: None

    # pymavlink calls write() from MAVLink.send()
    def write(self, buf: bytes) -> None:
        peer = self.peer
        if peer is None:
            return
        try:
            self.sock.sendto(buf, peer)
        except OSError:
            self.send_errors += 1

    def fileno(self) -> int:
        return self.sock.fileno()

    def learn_peer(self, addr: tuple[str, int]) -> None:
        if self.listening:
            self.peer = addr

    def decode(self, data: bytes) -> list:
        """The messages of one datagram this link acts on; the rest is counted, not returned."""
        frames, whole = split_datagram(data)
        if not whole:
            self.on_drop(MALFORMED)
        out = []
        accept = self.accept
        decode = self.mav.decode
        for start, end, msg_id in frames:
            if accept is not None and msg_id not in accept:
                self.ignored += 1
                continue
            try:
                msg = decode(bytearray(data[start:end]))
            except mavlink.MAVError as error:
                if "signature" in error.message:
                    signed = data[start] == 0xFD and data[start + 2] & 0x01
                    self.sig_rejects[self.mav.sig_failure if signed else SIG_UNSIGNED] += 1
                    self.on_drop(UNSIGNED)
                else:
                    self.on_drop(MALFORMED)
                continue
            except Exception:  # struct/Unicode errors in pymavlink's decoding of a corrupt frame
                self.on_drop(MALFORMED)
                continue
            if msg._header.msgId < 0:  # a message id unknown to the dialect (accept is None)
                self.ignored += 1
                continue
            out.append(msg)
        return out

    def receive(self, deadline: float | None = None,
                clock: Callable[[], float] = time.monotonic) -> Iterator[tuple[object, tuple[str, int]]]:
        """Every message waiting on the socket (non-blocking), with its sender address;
        with ``deadline`` (on ``clock``), it stops reading once that has passed."""
        sock = self.sock
        decode = self.decode
        while True:
            if deadline is not None and clock() >= deadline:
                return
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. an ICMP error reported late; try again on the next poll
                return
            for msg in decode(data):
                yield msg, addr

    def enable_signing(self, key: bytes, allow_unsigned: Callable[[object, int], bool],
                       sign_outgoing: bool = True, streams: dict | None = None, timestamp: int = 0) -> None:
        """Verify incoming signatures with ``key`` (``allow_unsigned(mav, msg_id)`` decides what
        may come without one), sign what we send, and resume from persisted signing state."""
        signing = self.mav.signing
        signing.secret_key = key
        signing.sign_outgoing = sign_outgoing
        signing.link_id = 0
        signing.timestamp = max(signing_now(), timestamp)
        signing.allow_unsigned_callback = allow_unsigned
        if streams:
            signing.stream_timestamps.update(streams)
        self.signing = True

    def signed(self, msg) -> bool:
        """Whether ``msg`` carried a valid signature for our key (False without signing)."""
        return self.signing and msg._signed

    def tick_signing_clock(self, wall: float | None = None) -> None:
        """Keep our signing timestamp at least at the wall clock (new streams are judged by it)."""
        signing = self.mav.signing
        if self.signing:
            signing.timestamp = max(signing.timestamp, signing_now(wall))

    def signing_state(self) -> tuple[int, dict]:
        """(timestamp, {(link_id, sysid, compid): last timestamp}) to persist."""
        signing = self.mav.signing
        return signing.timestamp, dict(signing.stream_timestamps)

    def close(self) -> None:
        self.sock.close()


def load_signing_key(path: str) -> bytes:
    """The 32-byte secret of a key file; ValueError (one line) if unusable: not a regular
    file, not owned by the service's user, accessible by group or others, not 32 bytes."""
    try:
        with open(path, "rb") as stream:
            info = os.fstat(stream.fileno())
            key = stream.read(33) if stat.S_ISREG(info.st_mode) else b""
    except OSError as error:
        raise ValueError(f"{path}: cannot read signing key: {error.strerror or error}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"{path}: signing key is not a regular file")
    if info.st_uid != os.geteuid():
        raise ValueError(f"{path}: signing key is owned by uid {info.st_uid}, not by the service's user "
                         f"(uid {os.geteuid()})")
    if info.st_mode & 0o077:
        raise ValueError(f"{path}: signing key is accessible by group or others "
                         f"(mode {info.st_mode & 0o777:04o}); chmod 600 it")
    if len(key) != 32:
        raise ValueError(f"{path}: signing key must be exactly 32 bytes, got {len(key) if len(key) < 33 else 'more'}")
    if key == bytes(32):
        raise ValueError(f"{path}: signing key is all zeros")
    return key


def allow_unsigned(_mav: object, msg_id: int) -> bool:
    """With signing on: commands and writes need a signature; telemetry/reads do not."""
    return msg_id not in SIGNED_ONLY


def plant_allow_unsigned(required: Callable[[], bool]) -> Callable[[object, int], bool]:
    """With signing on the plant link: nothing unsigned while ``required()`` (FTC_SIGN_PLANT = 1)."""
    return lambda _mav, _msg_id: not required()


# --- conversions (MAVLink units <-> SI) -------------------------------------

def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Yaw (rad, from north) of q = [w, x, y, z]; scale-free, NaN in -> NaN out."""
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def clamp_int(value: float, low: int, high: int, default: int = 0) -> int:
    """``round(value)`` clipped to [low, high] (a wire field's range); ``default`` if not finite."""
    if value != value or value in (math.inf, -math.inf):
        return default
    return low if value <= low else high if value >= high else int(round(value))


def deg_e7(deg: float) -> int:
    return clamp_int(deg * 1e7, -INT32_MAX, INT32_MAX)


def to_mm(metres: float) -> int:
    return clamp_int(metres * 1000.0, -INT32_MAX, INT32_MAX)


def to_usec(seconds: float) -> int:
    """s -> uint64 us (0 for a negative or non-finite time)."""
    return clamp_int(seconds * 1e6, 0, UINT64_MAX)


def to_cm_s(metres_per_second: float) -> int:
    return clamp_int(metres_per_second * 100.0, -INT16_MAX, INT16_MAX)


def odometry_si(msg) -> Odometry:
    q = msg.q
    return Odometry(
        msg.time_usec * 1e-6,
        FRAME_NAMES.get(msg.frame_id, str(msg.frame_id)),
        FRAME_NAMES.get(msg.child_frame_id, str(msg.child_frame_id)),
        msg.x, msg.y, msg.z, (q[0], q[1], q[2], q[3]), yaw_from_quaternion(q[0], q[1], q[2], q[3]),
        msg.vx, msg.vy, msg.yawspeed,
    )


def battery_si(msg) -> dict[str, float | None]:
    """BATTERY_STATUS -> SI keyword arguments of control.check_battery (None = unknown)."""
    cells = [v for v in msg.voltages if v != UINT16_MAX]
    cells += [v for v in getattr(msg, "voltages_ext", ()) if v not in (0, UINT16_MAX)]
    return {
        "voltage": sum(cells) / 1000.0 if cells else None,  # mV -> V
        "current": None if msg.current_battery == -1 else msg.current_battery / 100.0,  # cA -> A
        "remaining": None if msg.battery_remaining == -1 else msg.battery_remaining / 100.0,  # % -> 1
        "energy_consumed": None if msg.energy_consumed == -1 else msg.energy_consumed * 100.0,  # hJ -> J
        "charge_consumed": None if msg.current_consumed == -1 else msg.current_consumed * 3.6,  # mAh -> C
    }


def _motor(value: float, lower: float, upper: float) -> float:
    """Last line of defence before encoding: finite, inside the saturation, 0 stays 0."""
    if value != value or value in (math.inf, -math.inf) or value == 0.0:
        return 0.0
    value = upper if value > upper else lower if value < lower else value
    return 100.0 if value > 100.0 else -100.0 if value < -100.0 else value


# --- the plant link ---------------------------------------------------------

class Plant:
    """Plant side: navigation/battery in, HIL_ACTUATOR_CONTROLS out."""

    def __init__(self, link: UdpLink, core, vehicle_sysid: int) -> None:
        self.link = link
        self.core = core
        self.sysid = vehicle_sysid
        self._controls = [0.0] * 16

    def accept(self, msg, addr) -> bool:
        """Plant input only from the vehicle's system (not from our own component). With
        FTC_SIGN_PLANT = 1 nothing unsigned gets this far (UdpLink.decode): then only a
        signed message can move the thruster commands' address."""
        header = msg._header
        if header.srcSystem != self.sysid or header.srcComponent == COMPONENT_ID:
            self.core.drop(UNEXPECTED_SYSTEM)
            return False
        self.link.learn_peer(addr)
        return True

    def on_message(self, msg, addr, now: float):
        """Handle one message; an ODOMETRY is returned (not handled) as (Odometry, time_usec)."""
        msg_id = msg._header.msgId
        if msg_id == mavlink.MAVLINK_MSG_ID_ODOMETRY:
            if self.accept(msg, addr):
                return odometry_si(msg), msg.time_usec
        elif msg_id == mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            if self.accept(msg, addr):
                self.core.on_local_position(msg.time_boot_ms * 1e-3, msg.x, msg.y, msg.z, msg.vx, msg.vy, now)
        elif msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE:
            if self.accept(msg, addr):
                self.core.on_attitude(msg.time_boot_ms * 1e-3, msg.yaw, msg.yawspeed, now)
        elif msg_id == mavlink.MAVLINK_MSG_ID_BATTERY_STATUS:
            if self.accept(msg, addr):
                self.core.on_battery(battery_si(msg), now)
        elif msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            self.accept(msg, addr)
        return None

    def send_controls(self, out, armed: bool, time_usec: int, lockstep: bool, params) -> None:
        lower, upper = params["FTC_SAT_MIN"], params["FTC_SAT_MAX"]
        if not armed or out.mode not in DRIVING_MODES:  # 0 in every other mode, whatever out says
            lower = upper = 0.0
        controls = self._controls
        # Only the working thruster may be non-zero: starboard failed -> port (channel 0).
        working = params.enum("FTC_FAIL_SIDE").working_channel
        command = out.a_port if working == 0 else out.a_stbd
        controls[working], controls[1 - working] = _motor(command, lower, upper) * 0.01, 0.0
        mode = CUSTOM_MODE_FLAG | (ARMED_FLAG if armed else 0)
        flags = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP if lockstep else 0
        self.link.mav.send(mavlink.MAVLink_hil_actuator_controls_message(time_usec, controls, mode, flags))

    def send_zero(self, time_usec: int) -> None:
        """The final command: all zero, disarmed flags, not a lockstep reply."""
        self.link.mav.send(mavlink.MAVLink_hil_actuator_controls_message(
            time_usec, [0.0] * 16, CUSTOM_MODE_FLAG, 0))


# --- the ground-station link ------------------------------------------------

def heartbeat(link: UdpLink, mode: Mode, armed: bool, status: str | None = None) -> None:
    """``status``: a MODE_STATUS name (default: the mode's own, see Controller.system_status)."""
    link.mav.heartbeat_send(
        mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_GENERIC,
        CUSTOM_MODE_FLAG | (ARMED_FLAG if armed else 0), int(mode), MAV_STATE[status or MODE_STATUS[mode]])


class GroundStation:
    """Parameter and command protocols, status text and telemetry on the GCS link."""

    #: Telemetry streams: message id -> default interval (s) on the controller clock.
    DEFAULT_INTERVALS = {
        mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.2,
        mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 0.5,
        mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: 0.5,
        mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT: 2.0,
        mavlink.MAVLINK_MSG_ID_HOME_POSITION: 5.0,
        mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: 10.0,
    }

    def __init__(self, link: UdpLink, core, sysid: int, gcs_sysids, origin: Origin, stats) -> None:
        self.link = link
        self.mav = link.mav
        self.core = core
        self.sysid = sysid
        self.gcs_sysids = frozenset(gcs_sysids)
        self.origin = origin
        self.stats = stats  # object with jitter_p99, jitter_max (s), overruns, load (0..1)
        self.streams = {msg_id: Every(period) for msg_id, period in self.DEFAULT_INTERVALS.items()}
        self.senders = {
            mavlink.MAVLINK_MSG_ID_HEARTBEAT: self.send_heartbeat,
            mavlink.MAVLINK_MSG_ID_SYS_STATUS: self.send_sys_status,
            mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self.send_global_position,
            mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: self.send_named_floats,
            mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT: self.send_counters,
            mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: self.send_actuator_status,
            mavlink.MAVLINK_MSG_ID_HOME_POSITION: self.send_home,
            mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: self.send_origin,
            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self.send_version,
        }
        self.text_id = 0
        self.now = 0.0
        self.home_sent: tuple[float, float] | None = None
        self.param_list_sent: float | None = None  # when PARAM_REQUEST_LIST was last answered (monotonic)

    # -- telemetry -----------------------------------------------------------

    def telemetry(self, now: float) -> None:
        """Send whatever stream is due at ``now`` (controller clock); cheap when nothing is."""
        self.now = now
        for msg_id, every in self.streams.items():
            if every.due(now):
                self.senders[msg_id]()

    def boot_ms(self) -> int:
        return int(self.now * 1000.0) & 0xFFFFFFFF

    def send_heartbeat(self) -> None:
        heartbeat(self.link, self.core.modes.mode, self.core.modes.armed, self.core.system_status)

    def send_sys_status(self) -> None:
        core = self.core
        nav = mavlink.MAV_SYS_STATUS_AHRS
        control = mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
        motors = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        battery = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
        present = nav | control | motors | (battery if core.battery_time is not None else 0)
        fault = core.modes.mode == Mode.FAULT
        health = ((nav if core.modes.nav_valid(self.now) else 0)
                  | (0 if fault else control | motors)
                  | (battery if core.battery_fresh(self.now) else 0))
        b = core.battery
        voltage = UINT16_MAX if b.voltage is None else min(int(round(b.voltage * 1000.0)), UINT16_MAX - 1)
        current = -1 if b.current is None else clamp_int(b.current * 100.0, -INT16_MAX, INT16_MAX, -1)
        remaining = -1 if b.remaining is None else clamp_int(b.remaining * 100.0, 0, 100, -1)
        load = max(0, min(1000, int(round(self.stats.load * 1000.0))))
        malformed = min(core.drops[MALFORMED], UINT16_MAX)
        self.mav.sys_status_send(present, present, health, load, voltage, current, remaining,
                                 0, malformed, 0, 0, 0, 0)

    def send_global_position(self) -> None:
        core = self.core
        nav = core.nav
        if nav is None or not core.modes.nav_valid(self.now):
            return  # no position is better than a stale one presented as current
        lat, lon = to_geodetic(nav.x, nav.y, self.origin)
        c, s = math.cos(nav.psi), math.sin(nav.psi)
        vn, ve = c * nav.u - s * nav.v, s * nav.u + c * nav.v
        hdg = clamp_int(math.degrees(nav.psi) * 100.0, -INT32_MAX, INT32_MAX) % 36000
        self.mav.global_position_int_send(
            self.boot_ms(), deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m - nav.z), to_mm(-nav.z),
            to_cm_s(vn), to_cm_s(ve), 0, hdg)

    def send_named_floats(self) -> None:
        out = self.core.output
        t = self.boot_ms()
        send = self.mav.named_value_float_send
        if out.alpha is not None:
            send(t, b"FTC_ALPHA", out.alpha)
            send(t, b"FTC_DIST", out.distance)
        send(t, b"FTC_LAMBDA", out.lam)

    def send_counters(self) -> None:
        t = self.boot_ms()
        send = self.mav.named_value_int_send
        for name, value in self.core.counter_values():
            send(t, name.encode(), min(value, 2**31 - 1))
        send(t, b"FTC_OVRUN", min(self.stats.overruns, 2**31 - 1))
        self.mav.named_value_float_send(t, b"FTC_JIT99", self.stats.jitter_p99 * 1000.0)
        self.mav.named_value_float_send(t, b"FTC_JITMX", self.stats.jitter_max * 1000.0)

    def send_actuator_status(self) -> None:
        core = self.core
        out = core.output
        lower, upper = core.params["FTC_SAT_MIN"], core.params["FTC_SAT_MAX"]
        values = [0.0] * 32
        values[0] = _motor(out.a_port, lower, upper) * 0.01
        values[1] = _motor(out.a_stbd, lower, upper) * 0.01
        active = 1 << core.params.enum("FTC_FAIL_SIDE").working_channel
        self.mav.actuator_output_status_send(to_usec(self.now), active, values)

    def send_home(self) -> None:
        x, y = self.core.params["FTC_HOME_X"], self.core.params["FTC_HOME_Y"]
        lat, lon = to_geodetic(x, y, self.origin)
        self.mav.home_position_send(deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m), x, y, 0.0,
                                    [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, to_usec(self.now))
        self.home_sent = (x, y)

    def send_origin(self) -> None:
        o = self.origin
        self.mav.gps_global_origin_send(deg_e7(o.lat_deg), deg_e7(o.lon_deg), to_mm(o.alt_m), to_usec(self.now))

    def send_version(self) -> None:
        major, minor, patch = (int(p) for p in (__version__.split(".") + ["0", "0"])[:3])
        version = (major << 24) | (minor << 16) | (patch << 8) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL
        self.mav.autopilot_version_send(CAPABILITIES, version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                                        0, 0, self.sysid)

    def statustext(self, severity: str, text: str) -> None:
        """STATUSTEXT, split into 50-character chunks (MAVLink 2 id/chunk_seq) if longer."""
        data = text.encode("ascii", "replace")
        level = SEVERITY.get(severity, mavlink.MAV_SEVERITY_INFO)
        if len(data) <= 50:
            self.mav.statustext_send(level, data)
            return
        self.text_id = self.text_id % 65535 + 1
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")  # the final chunk must be terminated
        for seq, chunk in enumerate(chunks):
            self.mav.statustext_send(level, chunk, self.text_id, seq)

    # -- requests from the ground station -------------------------------------

    def for_us(self, target_system: int, target_component: int) -> bool:
        return target_system in (0, self.sysid) and target_component in (0, COMPONENT_ID)

    def on_message(self, msg, addr, now: float) -> None:
        header = msg._header
        if header.srcSystem not in self.gcs_sysids:
            self.core.drop(UNEXPECTED_SYSTEM)
            return
        if not self.link.signing or msg._signed:  # with signing, only a signed message moves our replies
            self.link.learn_peer(addr)
        self.now = now
        handler = self.handlers.get(header.msgId)
        if handler is not None:
            handler(self, msg)
            params = self.core.params
            if (params["FTC_HOME_X"], params["FTC_HOME_Y"]) != self.home_sent:
                self.send_home()  # a new recovery point is on the map at once

    def _param_value(self, index: int) -> None:
        store = self.core.params
        d = store.defs[index]
        self.mav.param_value_send(d.name.encode(), float(store.values[d.name]), PARAM_TYPES[d.type],
                                  len(store.defs), index)

    def on_param_request_list(self, msg) -> None:
        if self.for_us(msg.target_system, msg.target_component):
            wall, last = time.monotonic(), self.param_list_sent
            if last is not None and wall - last < PARAM_LIST_MIN_INTERVAL:
                return  # one request in, the whole list out: answered at most once a second (wall)
            self.param_list_sent = wall
            for index in range(len(self.core.params.defs)):
                self._param_value(index)

    def on_param_request_read(self, msg) -> None:
        if not self.for_us(msg.target_system, msg.target_component):
            return
        store = self.core.params
        if msg.param_index >= 0:
            if msg.param_index < len(store.defs):
                self._param_value(msg.param_index)
        elif msg.param_id in store.index:
            self._param_value(store.index[msg.param_id])

    def on_param_set(self, msg) -> None:
        if not self.for_us(msg.target_system, msg.target_component):
            return
        store = self.core.params
        name = msg.param_id
        if name not in store.index:
            self.core.emit("WARNING", f"PARAM_SET: unknown parameter {name}")
            return
        d = store.by_name[name]
        if msg.param_type != PARAM_TYPES[d.type]:
            self.core.emit("WARNING", f"PARAM_SET {name}={msg.param_value:g} rejected: "
                                      f"type {msg.param_type}, expected {PARAM_TYPES[d.type]}")
        else:
            self.core.set_param(name, msg.param_value)  # C-cast encoding: the float is the value
        self._param_value(store.index[name])

    def _ack(self, msg, result: str) -> None:
        header = msg._header
        self.mav.command_ack_send(msg.command, getattr(mavlink, f"MAV_RESULT_{result}"), 0, 0,
                                  header.srcSystem, header.srcComponent)

    def on_command_long(self, msg) -> None:
        if self.for_us(msg.target_system, msg.target_component):
            self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                                msg.param7), None)

    def on_command_int(self, msg) -> None:
        if self.for_us(msg.target_system, msg.target_component):
            self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z),
                          msg.frame)

    def _command(self, msg, p, frame: int | None) -> None:
        core, now, cmd = self.core, self.now, msg.command
        after: Callable[[], None] | None = None
        if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            result = (core.arm(now) if p[0] == 1.0 else core.disarm(now) if p[0] == 0.0 else "DENIED")
        elif cmd == mavlink.MAV_CMD_DO_SET_MODE:
            if not clamp_int(p[0], 0, 255) & CUSTOM_MODE_FLAG:
                core.emit("WARNING", "DO_SET_MODE: only custom modes (1 STANDBY, 2 HOMING)")
                result = "DENIED"
            else:
                result = core.set_mode(clamp_int(p[1], -INT32_MAX, INT32_MAX, -1), now)
        elif cmd == mavlink.MAV_CMD_DO_SET_HOME:
            if p[0] == 1.0:
                result = core.set_home_here(now)
            elif frame is None:
                result = core.set_home_global(p[4], p[5])
            elif frame in GLOBAL_FRAMES:
                result = core.set_home_global(p[4] * 1e-7, p[5] * 1e-7)
            else:
                core.emit("WARNING", f"DO_SET_HOME: frame {frame} is not a global frame")
                result = "DENIED"
        elif cmd in (mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            if cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
                msg_id = mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
            else:
                msg_id = clamp_int(p[0], -1, INT32_MAX, -1)
            after = self.senders.get(msg_id)
            result = "ACCEPTED" if after is not None else "DENIED"
        elif cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(p[0], p[1])
        elif cmd == mavlink.MAV_CMD_GET_MESSAGE_INTERVAL:
            msg_id = clamp_int(p[0], -1, INT32_MAX, -1)
            every = self.streams.get(msg_id)
            result = "ACCEPTED" if every is not None or msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT else "DENIED"
            if result == "ACCEPTED":
                interval = 1_000_000 if every is None else (
                    clamp_int(every.period * 1e6, 1, INT32_MAX) if every.period > 0 else -1)
                after = lambda: self.mav.message_interval_send(msg_id, interval)  # noqa: E731
        else:
            result = "UNSUPPORTED"
        self._ack(msg, result)
        if after is not None:
            after()

    def _set_interval(self, msg_id: float, interval_us: float) -> str:
        if not (math.isfinite(msg_id) and math.isfinite(interval_us)):
            return "DENIED"
        every = self.streams.get(int(msg_id))
        if every is None or interval_us < -1 or interval_us > INT32_MAX:  # MESSAGE_INTERVAL is int32 us
            return "DENIED"
        if interval_us == -1:
            every.period = 0.0
        elif interval_us == 0:
            every.period = self.DEFAULT_INTERVALS[int(msg_id)]
        else:
            every.period = interval_us * 1e-6
        every.reset()
        return "ACCEPTED"

    def on_set_position_target_local_ned(self, msg) -> None:
        if not self.for_us(msg.target_system, msg.target_component):
            return
        if msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
            self.core.emit("WARNING", f"SET_POSITION_TARGET_LOCAL_NED: frame {msg.coordinate_frame} is not LOCAL_NED")
            return
        if msg.type_mask & (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE):
            self.core.emit("WARNING", "SET_POSITION_TARGET_LOCAL_NED: x/y ignored by type_mask")
            return
        self.core.set_home(msg.x, msg.y)

    def on_mission_request_list(self, msg) -> None:
        if self.for_us(msg.target_system, msg.target_component):
            h = msg._header
            self.mav.mission_count_send(h.srcSystem, h.srcComponent, 0, msg.mission_type)

    def on_mission_count(self, msg) -> None:
        if self.for_us(msg.target_system, msg.target_component):
            h = msg._header
            self.mav.mission_ack_send(h.srcSystem, h.srcComponent, mavlink.MAV_MISSION_UNSUPPORTED,
                                      msg.mission_type)

    def on_mission_clear_all(self, msg) -> None:
        if self.for_us(msg.target_system, msg.target_component):
            h = msg._header
            self.mav.mission_ack_send(h.srcSystem, h.srcComponent, mavlink.MAV_MISSION_ACCEPTED,
                                      msg.mission_type)

    handlers = {
        mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: on_param_request_list,
        mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ: on_param_request_read,
        mavlink.MAVLINK_MSG_ID_PARAM_SET: on_param_set,
        mavlink.MAVLINK_MSG_ID_COMMAND_LONG: on_command_long,
        mavlink.MAVLINK_MSG_ID_COMMAND_INT: on_command_int,
        mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: on_set_position_target_local_ned,
        mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: on_mission_request_list,
        mavlink.MAVLINK_MSG_ID_MISSION_COUNT: on_mission_count,
        mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: on_mission_clear_all,
    }
    #: What this link decodes: the requests above and the ground station's HEARTBEAT.
    MESSAGES = frozenset(handlers) | {mavlink.MAVLINK_MSG_ID_HEARTBEAT}

