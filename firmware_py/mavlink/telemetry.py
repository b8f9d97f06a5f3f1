"""The ground-station link's telemetry: the streams (each on its own interval, on the controller
clock), HEARTBEAT, STATUSTEXT and the messages sent on request, all from the core's published
status snapshot (firmware_py.status), never from its insides."""

from __future__ import annotations

import math
from typing import Callable

from firmware_py import __version__
from firmware_py.geo import Origin, to_geodetic
from firmware_py.law import wrap_angle
from firmware_py.mavlink.dialect import (
    MAVLINK_MSG_ID_PROTOCOL_VERSION,
    MAVLink_protocol_version_message,
    mavlink,
)
from firmware_py.mavlink.identity import (
    AVAILABLE,
    CUSTOM_MODE,
    SELECTABLE,
    STANDARD_MODE,
    send_heartbeat,
)
from firmware_py.mavlink.units import (
    INT16_MAX,
    INT32_MAX,
    UINT16_MAX,
    charge_mah,
    current_ca,
    deg_e7,
    energy_hj,
    heading_cdeg,
    percent,
    permille,
    to_boot_ms,
    to_cm_s,
    to_mm,
    to_ms,
    to_usec,
    voltage_mv,
)
from firmware_py.modes import Mode
from firmware_py.status import Status
from firmware_py.timing import Every

SEVERITY = {name: getattr(mavlink, f"MAV_SEVERITY_{name}") for name in
            ("EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG")}
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT  # MAVSDK refuses the mission protocol without it
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE  # QGC downloads the fence and rally points only
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)  # if these are set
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
#: HEARTBEAT's interval (s): 1 Hz on the wall clock, not a stream of ours.
HEARTBEAT_INTERVAL = 1.0


#: POSITION_TARGET_GLOBAL_INT's type_mask for a horizontal position alone (altitude, velocity,
#: acceleration and yaw ignored).
POSITION_ONLY = (mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
                 | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE
                 | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
                 | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
                 | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)


class Telemetry:
    """The streams and the messages sent on request, from the status ``status()`` returns (the core's
    latest snapshot); ``say`` queues a text event (firmware_py.modes.Event) for the operator."""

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
        mavlink.MAVLINK_MSG_ID_FENCE_STATUS: 1.0,  # while a fence is in force
        mavlink.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: 1.0,  # while a route round the fence is flown
    }

    def __init__(self, mav, sysid: int, origin: Origin, stats, status: Callable[[], Status],
                 say: Callable[[str, str], None]) -> None:
        self.mav = mav
        self.sysid = sysid
        self.origin = origin
        self.stats = stats  # object with jitter_p99, jitter_max, step_max (s), overruns, load (0..1)
        self.status = status
        self.say = say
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
            mavlink.MAVLINK_MSG_ID_FENCE_STATUS: self.send_fence_status,
            mavlink.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: self.send_route_target,
            MAVLINK_MSG_ID_PROTOCOL_VERSION: self.send_protocol_version,
        }
        self.text_id = 0
        self.now = 0.0
        self.home_sent: tuple[float, float] | None = None
        self.mode_sent: Mode | None = None  # the mode of the last CURRENT_MODE
        self.breach_sent = False  # the last FENCE_STATUS said breached

    def telemetry(self, now: float) -> None:
        """Send whatever stream is due at ``now`` (controller clock); cheap when nothing is."""
        self.now = now
        for msg_id, every in self.streams.items():
            if every.due(now):
                self.senders[msg_id]()
        if self.status().mode != self.mode_sent:
            self.send_current_mode()  # the standard modes protocol: at once on a change

    def boot_ms(self) -> int:
        return to_boot_ms(self.now)

    def send_heartbeat(self) -> None:
        s = self.status()
        send_heartbeat(self.mav, s.mode, s.armed, s.system_status)

    def send_sys_status(self) -> None:
        s = self.status()
        battery = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
        prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK
        fence = mavlink.MAV_SYS_STATUS_GEOFENCE  # as ArduPilot: present, monitored, not breached
        present = (NAV_SENSORS | CONTROL_SENSORS | prearm | (battery if s.battery_reported else 0)
                   | (fence if s.fence.present else 0))
        enabled = present & ~(fence if not s.fence.enabled else 0)
        health = ((NAV_SENSORS if s.nav is not None else 0)
                  | (0 if s.mode == Mode.FAULT else CONTROL_SENSORS)
                  | (battery if s.battery_fresh else 0)
                  | (prearm if s.can_arm else 0)
                  | (0 if s.fence.breached else fence))
        b = s.battery
        malformed = min(s.malformed, UINT16_MAX)
        self.mav.sys_status_send(present, enabled, health, permille(self.stats.load), voltage_mv(b.voltage),
                                 current_ca(b.current), percent(b.remaining), 0, malformed, 0, 0, 0, 0)

    def send_fence_status(self) -> None:
        """FENCE_STATUS while a fence is in force: the breach verdict, the count, the last breach's time; and
        once after a fence that was breached is cleared, not breached, so a station's last one is true."""
        f = self.status().fence
        if not f.present and not self.breach_sent:
            return
        self.breach_sent = f.breached
        breach_ms = 0 if f.breach_time is None else to_boot_ms(f.breach_time)
        self.mav.fence_status_send(1 if f.breached else 0, min(f.breach_count, UINT16_MAX),
                                   mavlink.FENCE_BREACH_BOUNDARY if f.breached else mavlink.FENCE_BREACH_NONE,
                                   breach_ms, mavlink.FENCE_MITIGATE_NONE)

    def send_route_target(self) -> None:
        """POSITION_TARGET_GLOBAL_INT while the law homes to anything but the recovery point itself: a
        route's next corner (or its goal on the last leg), a refuge it keeps station at, a pickup point
        (firmware_py.pickup); position only."""
        target = self.status().route_target
        if target is None:
            return
        lat, lon = to_geodetic(target[0], target[1], self.origin)
        self.mav.position_target_global_int_send(self.boot_ms(), mavlink.MAV_FRAME_GLOBAL_INT, POSITION_ONLY,
                                                 deg_e7(lat), deg_e7(lon), 0.0, 0, 0, 0, 0, 0, 0, 0, 0)

    def send_attitude(self) -> None:
        """ATTITUDE from the navigation sample (roll and pitch 0: the plant is planar, 3 DOF)."""
        nav = self.status().nav
        if nav is None:
            return  # as GLOBAL_POSITION_INT: nothing rather than a stale attitude
        self.mav.attitude_send(self.boot_ms(), 0.0, 0.0, wrap_angle(nav.psi), 0.0, 0.0, nav.r)

    def send_battery(self) -> None:
        """BATTERY_STATUS of the battery state the controller believes (once reported; unknown fields as the
        spec says)."""
        s = self.status()
        if not s.battery_reported:
            return
        b = s.battery
        self.mav.battery_status_send(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_UNKNOWN, INT16_MAX,
            [voltage_mv(b.voltage)] + [UINT16_MAX] * 9, current_ca(b.current), charge_mah(b.charge_consumed),
            energy_hj(b.energy_consumed), percent(b.remaining))

    def send_current_mode(self) -> None:
        mode = self.status().mode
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
        nav = self.status().nav
        if nav is None:
            return  # no position is better than a stale one presented as current
        lat, lon = to_geodetic(nav.x, nav.y, self.origin)
        c, s = math.cos(nav.psi), math.sin(nav.psi)
        vn, ve = c * nav.u - s * nav.v, s * nav.u + c * nav.v
        self.mav.global_position_int_send(
            self.boot_ms(), deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m - nav.z), to_mm(-nav.z),
            to_cm_s(vn), to_cm_s(ve), 0, heading_cdeg(nav.psi))

    def send_named_floats(self) -> None:
        status = self.status()
        out = status.output
        t = self.boot_ms()
        send = self.mav.named_value_float_send
        if out.alpha is not None:
            send(t, b"FTC_ALPHA", out.alpha)
            send(t, b"FTC_DIST", out.distance)
        send(t, b"FTC_LAMBDA", out.lam)
        estimate = status.current
        if estimate is not None and math.isfinite(estimate.sigma_mps):  # the sea's current, once it is known
            send(t, b"FTC_CUR_N", estimate.north_mps)
            send(t, b"FTC_CUR_E", estimate.east_mps)
            send(t, b"FTC_CUR_SD", estimate.sigma_mps)
        outlook = status.outlook  # what the battery policy expects (FTC_LAMBDA = -1, armed)
        if outlook is not None:
            for name, value in ((b"FTC_ETA", outlook.predicted_reach_s), (b"FTC_E_ARR", outlook.arrival_energy_j),
                                (b"FTC_D_TF", outlook.predicted_final_m)):
                if value is not None and math.isfinite(value):
                    send(t, name, value)

    def send_counters(self) -> None:
        t = self.boot_ms()
        send = self.mav.named_value_int_send
        for name, value in self.status().counters:
            send(t, name.encode(), min(value, INT32_MAX))
        send(t, b"FTC_OVRUN", min(self.stats.overruns, INT32_MAX))
        send(t, b"FTC_OA_WMX", min(self.status().route_work_max, INT32_MAX))
        self.mav.named_value_float_send(t, b"FTC_JIT99", to_ms(self.stats.jitter_p99))
        self.mav.named_value_float_send(t, b"FTC_JITMX", to_ms(self.stats.jitter_max))
        self.mav.named_value_float_send(t, b"FTC_STEPMX", to_ms(self.stats.step_max))

    def send_actuator_status(self) -> None:
        s = self.status()
        command = s.output.actuator
        values = [0.0] * 32
        values[command.channel] = command.fraction
        self.mav.actuator_output_status_send(to_usec(self.now), 1 << s.working_channel, values)

    def send_home(self) -> None:
        x, y = self.status().home
        lat, lon = to_geodetic(x, y, self.origin)
        self.mav.home_position_send(deg_e7(lat), deg_e7(lon), to_mm(self.origin.alt_m), x, y, 0.0,
                                    [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, to_usec(self.now))
        self.home_sent = (x, y)

    def send_home_if_moved(self) -> None:
        """A new recovery point is on the map at once."""
        if self.status().home != self.home_sent:
            self.send_home()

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
        self.say("INFO", f"homing-controller {__version__}, MAVLink 2, sysid {self.sysid}")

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
