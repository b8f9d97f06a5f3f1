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

import math
import os
import socket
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
from firmware_py.modes import MODE_STATUS, Mode  # noqa: E402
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
MAX_DATAGRAM = 65535


# --- transport --------------------------------------------------------------

class UdpLink:
    """One MAVLink 2 link over UDP with its own sequence numbers and signing state."""

    def __init__(self, url: str, sysid: int, name: str) -> None:
        kind, host, port = parse_udp_url(url)
        self.url = url
        self.name = name
        self.listening = kind == "in"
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
        self.mav = mavlink.MAVLink(self, sysid, COMPONENT_ID)
        self.mav.robust_parsing = True
        self.send_errors = 0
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

    def receive(self) -> Iterator[tuple[object, tuple[str, int]]]:
        """Every message waiting on the socket (non-blocking), with its sender address.

        Undecodable data and rejected signatures are counted, not returned.
        """
        sock = self.sock
        parse = self.mav.parse_buffer
        while True:
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. an ICMP error reported late; try again on the next poll
                return
            try:
                messages = parse(data)
            except mavlink.MAVError:
                self.on_drop(MALFORMED)
                continue
            if messages:
                for msg in messages:
                    msg_id = msg._header.msgId
                    if msg_id < 0:
                        if msg_id == mavlink.MAVLINK_MSG_ID_BAD_DATA:
                            self.on_drop(UNSIGNED if "signature" in msg.reason else MALFORMED)
                        continue  # bad data, or a message not in the dialect
                    yield msg, addr

    def enable_signing(self, key: bytes, allow_unsigned: Callable[[object, int], bool]) -> None:
        signing = self.mav.signing
        signing.secret_key = key
        signing.sign_outgoing = True
        signing.link_id = 0
        signing.timestamp = int((time.time() - SIGNING_EPOCH) * 100000)
        signing.allow_unsigned_callback = allow_unsigned

    def close(self) -> None:
        self.sock.close()


def load_signing_key(path: str) -> bytes:
    """The 32-byte secret of a key file; ValueError (one line) if unusable."""
    try:
        info = os.stat(path)
        with open(path, "rb") as stream:
            key = stream.read(33)
    except OSError as error:
        raise ValueError(f"{path}: cannot read signing key: {error.strerror or error}") from None
    if info.st_mode & 0o077:
        raise ValueError(f"{path}: signing key is accessible by group or others "
                         f"(mode {info.st_mode & 0o777:04o}); chmod 600 it")
    if len(key) != 32:
        raise ValueError(f"{path}: signing key must be exactly 32 bytes, got {len(key) if len(key) < 33 else 'more'}")
    return key


def allow_unsigned(_mav: object, msg_id: int) -> bool:
    """With signing on: commands and writes need a signature; telemetry/reads do not."""
    return msg_id not in SIGNED_ONLY


# --- conversions (MAVLink units <-> SI) -------------------------------------

def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Yaw (rad, from north) of q = [w, x, y, z]; scale-free, NaN in -> NaN out."""
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def deg_e7(deg: float) -> int:
    return int(round(deg * 1e7))


def to_mm(metres: float) -> int:
    return int(round(metres * 1000.0))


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
        """Plant input only from the vehicle's system (not from our own component)."""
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
        controls = self._controls
        # Only the working thruster may be non-zero: starboard failed -> port (channel 0).
        if params["FTC_FAIL_SIDE"] == 1:
            controls[0], controls[1] = _motor(out.a_port, lower, upper) * 0.01, 0.0
        else:
            controls[0], controls[1] = 0.0, _motor(out.a_stbd, lower, upper) * 0.01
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
        current = -1 if b.current is None else max(-32767, min(32767, int(round(b.current * 100.0))))
        remaining = -1 if b.remaining is None else int(round(b.remaining * 100.0))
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
        hdg = int(round(math.degrees(nav.psi) * 100.0)) % 36000
        self.mav.global_position_int_send(
            self.boot_ms(), deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m - nav.z), to_mm(-nav.z),
            int(round(vn * 100.0)), int(round(ve * 100.0)), 0, hdg)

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
        active = 0b01 if core.params["FTC_FAIL_SIDE"] == 1 else 0b10
        self.mav.actuator_output_status_send(int(self.now * 1e6), active, values)

    def send_home(self) -> None:
        x, y = self.core.params["FTC_HOME_X"], self.core.params["FTC_HOME_Y"]
        lat, lon = to_geodetic(x, y, self.origin)
        self.mav.home_position_send(deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m), x, y, 0.0,
                                    [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(self.now * 1e6))
        self.home_sent = (x, y)

    def send_origin(self) -> None:
        o = self.origin
        self.mav.gps_global_origin_send(deg_e7(o.lat_deg), deg_e7(o.lon_deg), to_mm(o.alt_m), int(self.now * 1e6))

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
            if not int(p[0]) & CUSTOM_MODE_FLAG:
                core.emit("WARNING", "DO_SET_MODE: only custom modes (1 STANDBY, 2 HOMING)")
                result = "DENIED"
            else:
                result = core.set_mode(int(p[1]), now)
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
                msg_id = int(p[0]) if math.isfinite(p[0]) else -1
            after = self.senders.get(msg_id)
            result = "ACCEPTED" if after is not None else "DENIED"
        elif cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(p[0], p[1])
        elif cmd == mavlink.MAV_CMD_GET_MESSAGE_INTERVAL:
            msg_id = int(p[0]) if math.isfinite(p[0]) else -1
            every = self.streams.get(msg_id)
            result = "ACCEPTED" if every is not None or msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT else "DENIED"
            if result == "ACCEPTED":
                interval = 1_000_000 if every is None else (int(every.period * 1e6) if every.period > 0 else -1)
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
        if every is None or interval_us < -1:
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

