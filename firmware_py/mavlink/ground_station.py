"""The ground-station link's protocols: parameters, commands, modes (custom and standard),
telemetry streams and STATUSTEXT, for the ground stations allowed to command us."""

from __future__ import annotations

import math
import time
from typing import Callable

from firmware_py import __version__
from firmware_py.geo import Origin, to_geodetic
from firmware_py.inputs import MALFORMED, UNEXPECTED_SYSTEM
from firmware_py.law import wrap_angle
from firmware_py.mavlink.dialect import (
    MAVLINK_MSG_ID_PROTOCOL_VERSION,
    MAVLink_protocol_version_message,
    mavlink,
)
from firmware_py.mavlink.identity import (
    AVAILABLE,
    COMPONENT_ID,
    CUSTOM_MODE,
    CUSTOM_MODE_FLAG,
    SELECTABLE,
    STANDARD_MODE,
    requested_mode,
    send_heartbeat,
)
from firmware_py.mavlink.link import UdpLink
from firmware_py.mavlink.units import (
    INT16_MAX,
    INT32_MAX,
    UINT16_MAX,
    charge_mah,
    clamp_int,
    current_ca,
    deg_e7,
    energy_hj,
    from_deg_e7,
    from_usec,
    heading_cdeg,
    interval_usec,
    percent,
    permille,
    thrust_fraction,
    to_boot_ms,
    to_cm_s,
    to_mm,
    to_ms,
    to_usec,
    voltage_mv,
)
from firmware_py.modes import Mode
from firmware_py.params import INT
from firmware_py.timing import Every

SEVERITY = {name: getattr(mavlink, f"MAV_SEVERITY_{name}") for name in
            ("EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG")}
#: Every parameter is REAL32 on the wire, integer ones too (their values are integral): with
#: MAV_AUTOPILOT_GENERIC, MAVSDK and QGroundControl decode an INT32 PARAM_VALUE bytewise and
#: pymavlink/MAVProxy by C cast, so only REAL32 reads the same everywhere. A PARAM_SET may say
#: REAL32, or INT32 (C cast, as AUTOPILOT_VERSION states) for an integer parameter.
WIRE_PARAM_TYPE = mavlink.MAV_PARAM_TYPE_REAL32
#: MAV_PARAM_ERROR_TYPE_MISMATCH (7) of current common.xml; pymavlink 2.4.50 stops at READ_ONLY (5).
PARAM_ERROR_TYPE_MISMATCH = getattr(mavlink, "MAV_PARAM_ERROR_TYPE_MISMATCH", 7)
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE  # counts of 0: QGC asks only if these are set
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
#: PROTOCOL_VERSION: MAVLink 2 only (x100), from the first frame.
MAVLINK_VERSION = 200
#: SYS_STATUS bits. The navigation system's estimate stands for the sensors a ground station
#: checks: AHRS, the inertial sensors (gyro, accelerometer, compass), the local position
#: (VISION_POSITION: an external estimate) and the global position (GPS: GLOBAL_POSITION_INT,
#: from the local position and the origin; there is no GPS receiver). PREARM_CHECK: an arm
#: would be accepted. GEOFENCE: no fence, never breached (healthy, not present).
NAV_SENSORS = (mavlink.MAV_SYS_STATUS_AHRS | mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
               | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
               | mavlink.MAV_SYS_STATUS_SENSOR_VISION_POSITION | mavlink.MAV_SYS_STATUS_SENSOR_GPS)
CONTROL_SENSORS = mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
GLOBAL_FRAMES = frozenset({
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
#: PARAM_REQUEST_LIST answered at most this often (s, wall clock): it is an amplifier (1 in, N out).
PARAM_LIST_MIN_INTERVAL = 1.0
#: HEARTBEAT's interval (s): 1 Hz on the wall clock, not a stream of ours.
HEARTBEAT_INTERVAL = 1.0
#: What a command handler returns: the MAV_RESULT name (without the prefix) for the COMMAND_ACK,
#: and what to send right after the ACK (None: nothing).
CommandOutcome = tuple[str, Callable[[], None] | None]


def message_id(value: float) -> int | None:
    """A command's message-id parameter (a float): the id if it is a whole number in
    [0, 2^24), else None (33.5 is no message, not 33 nor 34)."""
    if not (math.isfinite(value) and value == int(value) and 0 <= value < 1 << 24):
        return None
    return int(value)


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
        mavlink.MAVLINK_MSG_ID_ATTITUDE: 0.2,
        mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
        mavlink.MAVLINK_MSG_ID_CURRENT_MODE: 1.0,  # and at every mode change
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
            mavlink.MAVLINK_MSG_ID_ATTITUDE: self.send_attitude,
            mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: self.send_battery,
            mavlink.MAVLINK_MSG_ID_CURRENT_MODE: self.send_current_mode,
            MAVLINK_MSG_ID_PROTOCOL_VERSION: self.send_protocol_version,
        }
        self.text_id = 0
        self.now = 0.0
        self.home_sent: tuple[float, float] | None = None
        self.mode_sent: Mode | None = None  # the mode of the last CURRENT_MODE
        self.param_list_sent: float | None = None  # when PARAM_REQUEST_LIST was last answered (monotonic)

    # -- telemetry -----------------------------------------------------------

    def telemetry(self, now: float) -> None:
        """Send whatever stream is due at ``now`` (controller clock); cheap when nothing is."""
        self.now = now
        for msg_id, every in self.streams.items():
            if every.due(now):
                self.senders[msg_id]()
        if self.core.modes.mode != self.mode_sent:
            self.send_current_mode()  # the standard modes protocol: at once on a change

    def boot_ms(self) -> int:
        return to_boot_ms(self.now)

    def send_heartbeat(self) -> None:
        core = self.core
        send_heartbeat(self.mav, core.modes.mode, core.modes.armed, core.system_status)

    def send_sys_status(self) -> None:
        core = self.core
        battery = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
        prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK
        present = NAV_SENSORS | CONTROL_SENSORS | prearm | (battery if core.battery_time is not None else 0)
        fault = core.modes.mode == Mode.FAULT
        health = ((NAV_SENSORS if core.modes.nav_valid(self.now) else 0)
                  | (0 if fault else CONTROL_SENSORS)
                  | (battery if core.battery_fresh(self.now) else 0)
                  | (prearm if core.preflight() is None else 0)
                  | mavlink.MAV_SYS_STATUS_GEOFENCE)
        b = core.battery
        malformed = min(core.drops[MALFORMED], UINT16_MAX)
        self.mav.sys_status_send(present, present, health, permille(self.stats.load), voltage_mv(b.voltage),
                                 current_ca(b.current), percent(b.remaining), 0, malformed, 0, 0, 0, 0)

    def send_attitude(self) -> None:
        """ATTITUDE from the navigation sample (roll and pitch 0: the plant is planar, 3 DOF)."""
        core = self.core
        nav = core.nav
        if nav is None or not core.modes.nav_valid(self.now):
            return  # as GLOBAL_POSITION_INT: nothing rather than a stale attitude
        self.mav.attitude_send(self.boot_ms(), 0.0, 0.0, wrap_angle(nav.psi), 0.0, 0.0, nav.r)

    def send_battery(self) -> None:
        """BATTERY_STATUS as the plant link reported it (once it has; unknown fields as the spec says)."""
        core = self.core
        if core.battery_time is None:
            return
        b = core.battery
        self.mav.battery_status_send(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_UNKNOWN, INT16_MAX,
            [voltage_mv(b.voltage)] + [UINT16_MAX] * 9, current_ca(b.current), charge_mah(b.charge_consumed),
            energy_hj(b.energy_consumed), percent(b.remaining))

    def send_current_mode(self) -> None:
        mode = self.core.modes.mode
        self.mav.current_mode_send(STANDARD_MODE[mode], CUSTOM_MODE[mode], 0)
        self.mode_sent = mode

    def send_available_modes(self, index: int) -> None:
        """AVAILABLE_MODES: the mode at ``index`` (1-based), or every mode for 0."""
        for i, mode in enumerate(AVAILABLE, 1):
            if index in (0, i):
                properties = 0 if mode in SELECTABLE else mavlink.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
                self.mav.available_modes_send(len(AVAILABLE), i, STANDARD_MODE[mode], CUSTOM_MODE[mode], properties,
                                              mode.name.encode())

    def send_protocol_version(self) -> None:
        self.mav.send(MAVLink_protocol_version_message(MAVLINK_VERSION, MAVLINK_VERSION, MAVLINK_VERSION, [0] * 8,
                                                       [0] * 8))

    def send_global_position(self) -> None:
        core = self.core
        nav = core.nav
        if nav is None or not core.modes.nav_valid(self.now):
            return  # no position is better than a stale one presented as current
        lat, lon = to_geodetic(nav.x, nav.y, self.origin)
        c, s = math.cos(nav.psi), math.sin(nav.psi)
        vn, ve = c * nav.u - s * nav.v, s * nav.u + c * nav.v
        self.mav.global_position_int_send(
            self.boot_ms(), deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m - nav.z), to_mm(-nav.z),
            to_cm_s(vn), to_cm_s(ve), 0, heading_cdeg(nav.psi))

    def send_named_floats(self) -> None:
        out = self.core.output
        t = self.boot_ms()
        send = self.mav.named_value_float_send
        if out.alpha is not None:
            send(t, b"FTC_ALPHA", out.alpha)
            send(t, b"FTC_DIST", out.distance)
        send(t, b"FTC_LAMBDA", out.lam)
        estimate = self.core.current_estimate
        if estimate is not None and math.isfinite(estimate.sigma_mps):  # the sea's current, once it is known
            send(t, b"FTC_CUR_N", estimate.north_mps)
            send(t, b"FTC_CUR_E", estimate.east_mps)
            send(t, b"FTC_CUR_SD", estimate.sigma_mps)
        outlook = self.core.outlook  # what the battery policy expects (FTC_LAMBDA = -1, armed)
        if outlook is not None:
            for name, value in ((b"FTC_ETA", outlook.predicted_reach_s), (b"FTC_E_ARR", outlook.arrival_energy_j),
                                (b"FTC_D_TF", outlook.predicted_final_m)):
                if value is not None and math.isfinite(value):
                    send(t, name, value)

    def send_counters(self) -> None:
        t = self.boot_ms()
        send = self.mav.named_value_int_send
        for name, value in self.core.counter_values():
            send(t, name.encode(), min(value, INT32_MAX))
        send(t, b"FTC_OVRUN", min(self.stats.overruns, INT32_MAX))
        self.mav.named_value_float_send(t, b"FTC_JIT99", to_ms(self.stats.jitter_p99))
        self.mav.named_value_float_send(t, b"FTC_JITMX", to_ms(self.stats.jitter_max))

    def send_actuator_status(self) -> None:
        core = self.core
        out = core.output
        lower, upper = core.params["FTC_SAT_MIN"], core.params["FTC_SAT_MAX"]
        values = [0.0] * 32
        values[0] = thrust_fraction(out.a_port, lower, upper)
        values[1] = thrust_fraction(out.a_stbd, lower, upper)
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
        """AUTOPILOT_VERSION, and the same as a line of text (MAVProxy's ``version`` prints
        no AUTOPILOT_VERSION, only what the vehicle says)."""
        major, minor, patch = (int(p) for p in (__version__.split(".") + ["0", "0"])[:3])
        version = (major << 24) | (minor << 16) | (patch << 8) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL
        self.mav.autopilot_version_send(CAPABILITIES, version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                                        0, 0, self.sysid)
        self.core.emit("INFO", f"homing-controller {__version__}, MAVLink 2, sysid {self.sysid}")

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
        self.mav.param_value_send(d.name.encode(), float(store.values[d.name]), WIRE_PARAM_TYPE,
                                  len(store.defs), index)

    def _param_error(self, msg, index: int, error: int) -> None:
        """PARAM_ERROR to the requester: a client that knows it (MAVSDK) ends its request at once."""
        h = msg._header
        self.mav.param_error_send(h.srcSystem, h.srcComponent, msg.param_id.encode("ascii", "replace")[:16],
                                  index, error)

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
            else:
                self._param_error(msg, msg.param_index, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)
        elif msg.param_id in store.index:
            self._param_value(store.index[msg.param_id])
        else:
            self._param_error(msg, -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)

    def on_param_set(self, msg) -> None:
        if not self.for_us(msg.target_system, msg.target_component):
            return
        store = self.core.params
        name = msg.param_id
        if name not in store.index:
            self.core.emit("WARNING", f"PARAM_SET: unknown parameter {name}")
            self._param_error(msg, -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)
            return
        d, index = store.by_name[name], store.index[name]
        types = (WIRE_PARAM_TYPE, mavlink.MAV_PARAM_TYPE_INT32) if d.type == INT else (WIRE_PARAM_TYPE,)
        if msg.param_type not in types:
            self.core.emit("WARNING", f"PARAM_SET {name}={msg.param_value:g} rejected: "
                                      f"type {msg.param_type}, expected {WIRE_PARAM_TYPE} (REAL32)")
            self._param_error(msg, index, PARAM_ERROR_TYPE_MISMATCH)
        elif not self.core.set_param(name, msg.param_value):  # C cast: the float is the value
            self._param_error(msg, index, mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE)
        self._param_value(index)  # after PARAM_ERROR: the value in force, for clients that wait on it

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
        """COMMAND_LONG/INT (``p``: param1..7, ``frame``: COMMAND_INT's, None for COMMAND_LONG):
        the handler's result is acknowledged, then what it asked to send goes out."""
        handler = self.commands.get(msg.command)
        result, after = ("UNSUPPORTED", None) if handler is None else handler(self, p, frame)
        self._ack(msg, result)
        if after is not None:
            after()

    # Command handlers: (params, frame) -> (MAV_RESULT name, what to send after the ACK or None).

    def cmd_arm_disarm(self, p, frame: int | None) -> CommandOutcome:
        core, now = self.core, self.now
        return (core.arm(now) if p[0] == 1.0 else core.disarm(now) if p[0] == 0.0 else "DENIED"), None

    def cmd_set_mode(self, p, frame: int | None) -> CommandOutcome:
        if not clamp_int(p[0], 0, 255) & CUSTOM_MODE_FLAG:
            self.core.emit("WARNING", f"DO_SET_MODE: only custom modes ({CUSTOM_MODE[Mode.STANDBY]} STANDBY, "
                                      f"{CUSTOM_MODE[Mode.HOMING]} HOMING)")
            return "DENIED", None
        mode = requested_mode(p[1], p[2])
        if mode is None:
            self.core.emit("WARNING", f"DO_SET_MODE: unknown custom mode {p[1]:g}")
            return "DENIED", None
        return self.core.set_mode(int(mode), self.now), None

    def cmd_set_standard_mode(self, p, frame: int | None) -> CommandOutcome:
        """MAV_CMD_DO_SET_STANDARD_MODE: SAFE_RECOVERY is HOMING; no other standard mode is ours."""
        wanted = clamp_int(p[0], -1, 255, -1)
        for mode in SELECTABLE:
            if STANDARD_MODE[mode] == wanted and wanted != mavlink.MAV_STANDARD_MODE_NON_STANDARD:
                return self.core.set_mode(int(mode), self.now), None
        self.core.emit("WARNING", f"DO_SET_STANDARD_MODE: standard mode {p[0]:g} is not supported "
                                  f"({mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY} SAFE_RECOVERY = HOMING)")
        return "DENIED", None

    def cmd_set_home(self, p, frame: int | None) -> CommandOutcome:
        core = self.core
        if p[0] == 1.0:
            return core.set_home_here(self.now), None
        if frame is None:
            return core.set_home_global(p[4], p[5]), None
        if frame in GLOBAL_FRAMES:
            return core.set_home_global(from_deg_e7(p[4]), from_deg_e7(p[5])), None
        core.emit("WARNING", f"DO_SET_HOME: frame {frame} is not a global frame")
        return "DENIED", None

    def cmd_request_message(self, p, frame: int | None) -> CommandOutcome:
        msg_id = message_id(p[0])
        if msg_id == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:  # param2: the mode index, 0 = all
            index = clamp_int(p[1], -1, INT32_MAX, -1) if math.isfinite(p[1]) else 0
            if not 0 <= index <= len(AVAILABLE):
                return "DENIED", None
            return "ACCEPTED", lambda: self.send_available_modes(index)
        return self._send_on_request(msg_id)

    def cmd_request_protocol_version(self, p, frame: int | None) -> CommandOutcome:
        return "ACCEPTED", self.send_protocol_version

    def cmd_request_capabilities(self, p, frame: int | None) -> CommandOutcome:
        return self._send_on_request(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)

    def _send_on_request(self, msg_id: int | None) -> CommandOutcome:
        sender = self.senders.get(msg_id)
        return ("ACCEPTED" if sender is not None else "DENIED"), sender

    def cmd_set_message_interval(self, p, frame: int | None) -> CommandOutcome:
        return self._set_interval(p[0], p[1]), None

    def cmd_get_message_interval(self, p, frame: int | None) -> CommandOutcome:
        msg_id = message_id(p[0])
        every = self.streams.get(msg_id)
        if every is None and msg_id != mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            return "DENIED", None
        interval = interval_usec(HEARTBEAT_INTERVAL if every is None else every.period)
        return "ACCEPTED", lambda: self.mav.message_interval_send(msg_id, interval)

    def _set_interval(self, msg_id: float, interval_us: float) -> str:
        """p1 = a message id, p2 = -1 (off), 0 (default) or a whole number of us (MESSAGE_INTERVAL's
        int32); anything else (-0.5, 33.5) is DENIED, not rounded into something."""
        stream = message_id(msg_id)
        every = self.streams.get(stream)
        if every is None or not (math.isfinite(interval_us) and interval_us == int(interval_us)
                                 and -1 <= interval_us <= INT32_MAX):
            return "DENIED"
        if interval_us == -1:
            every.period = 0.0
        elif interval_us == 0:
            every.period = self.DEFAULT_INTERVALS[stream]
        else:
            every.period = from_usec(interval_us)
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
    #: COMMAND_LONG/INT handlers by MAV_CMD; any other command is UNSUPPORTED.
    commands = {
        mavlink.MAV_CMD_COMPONENT_ARM_DISARM: cmd_arm_disarm,
        mavlink.MAV_CMD_DO_SET_MODE: cmd_set_mode,
        mavlink.MAV_CMD_DO_SET_STANDARD_MODE: cmd_set_standard_mode,
        mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION: cmd_request_protocol_version,
        mavlink.MAV_CMD_DO_SET_HOME: cmd_set_home,
        mavlink.MAV_CMD_REQUEST_MESSAGE: cmd_request_message,
        mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: cmd_request_capabilities,
        mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: cmd_set_message_interval,
        mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: cmd_get_message_interval,
    }
    #: What this link decodes: the requests above and the ground station's HEARTBEAT.
    MESSAGES = frozenset(handlers) | {mavlink.MAVLINK_MSG_ID_HEARTBEAT}
