"""Every conversion between MAVLink units and SI, in one place, and the clamping of a
value to its wire field. (The SITL plant has its own side of the wire,
sim_bridge.sitl.mavlink_io, kept apart on purpose as a check of this one; the tests run
the two against each other.)

In: q -> yaw (rad), us and ms -> s, degE7 -> deg, BATTERY_STATUS's mV, cA, %, hJ, mAh
-> V, A, fraction, J, C. Out: s -> us and ms, deg -> degE7, m -> mm, m/s -> cm/s,
rad -> cdeg, V -> mV, A -> cA, C -> mAh, J -> hJ, fraction -> % and d% (the thruster command
is a fraction already: firmware_py.step.ActuatorCommand).
"""

from __future__ import annotations

import math

from firmware_py.inputs import Attitude, Battery, LocalPosition, Odometry
from firmware_py.mavlink.dialect import mavlink

UINT16_MAX = 65535  # also "unknown" in BATTERY_STATUS.voltages and SYS_STATUS.voltage_battery
INT16_MAX, INT32_MAX, UINT64_MAX = 32767, 2**31 - 1, 2**64 - 1
#: ODOMETRY frames by name (the core checks names, not MAV_FRAME numbers).
FRAME_NAMES = {mavlink.MAV_FRAME_LOCAL_NED: "LOCAL_NED", mavlink.MAV_FRAME_BODY_FRD: "BODY_FRD"}


def clamp_int(value: float, low: int, high: int, default: int = 0) -> int:
    """``round(value)`` clipped to [low, high] (a wire field's range); ``default`` if not finite."""
    if value != value or value in (math.inf, -math.inf):
        return default
    return low if value <= low else high if value >= high else int(round(value))


# --- in: MAVLink -> SI ------------------------------------------------------------------

def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Yaw (rad, from north) of q = [w, x, y, z]; scale-free, NaN in -> NaN out."""
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def from_usec(usec: float) -> float:
    """us -> s."""
    return usec * 1e-6


def from_ms(ms: float) -> float:
    """ms -> s."""
    return ms * 1e-3


def from_deg_e7(value: float) -> float:
    """degE7 -> deg."""
    return value * 1e-7


def odometry_si(msg) -> Odometry:
    q = msg.q
    return Odometry(
        from_usec(msg.time_usec),
        FRAME_NAMES.get(msg.frame_id, str(msg.frame_id)),
        FRAME_NAMES.get(msg.child_frame_id, str(msg.child_frame_id)),
        msg.x, msg.y, msg.z, (q[0], q[1], q[2], q[3]), yaw_from_quaternion(q[0], q[1], q[2], q[3]),
        msg.vx, msg.vy, msg.yawspeed,
    )


def local_position_si(msg) -> LocalPosition:
    return LocalPosition(from_ms(msg.time_boot_ms), msg.x, msg.y, msg.z, msg.vx, msg.vy)


def attitude_si(msg) -> Attitude:
    return Attitude(from_ms(msg.time_boot_ms), msg.yaw, msg.yawspeed)


def battery_report_si(msg) -> Battery:
    return Battery(**battery_si(msg))


def battery_si(msg) -> dict[str, float | None]:
    """BATTERY_STATUS -> the SI fields of an inputs.Battery (None = unknown)."""
    cells = [v for v in msg.voltages if v != UINT16_MAX]
    cells += [v for v in getattr(msg, "voltages_ext", ()) if v not in (0, UINT16_MAX)]
    return {
        "voltage": sum(cells) / 1000.0 if cells else None,  # mV -> V
        "current": None if msg.current_battery == -1 else msg.current_battery / 100.0,  # cA -> A
        "remaining": None if msg.battery_remaining == -1 else msg.battery_remaining / 100.0,  # % -> 1
        "energy_consumed": None if msg.energy_consumed == -1 else msg.energy_consumed * 100.0,  # hJ -> J
        "charge_consumed": None if msg.current_consumed == -1 else msg.current_consumed * 3.6,  # mAh -> C
    }


# --- out: SI -> MAVLink -----------------------------------------------------------------

def to_usec(seconds: float) -> int:
    """s -> uint64 us (0 for a negative or non-finite time)."""
    return clamp_int(seconds * 1e6, 0, UINT64_MAX)


def to_boot_ms(seconds: float) -> int:
    """s -> uint32 ms (time_boot_ms; wraps)."""
    return int(seconds * 1000.0) & 0xFFFFFFFF


def to_ms(seconds: float) -> float:
    """s -> ms (a float field, e.g. the jitter in NAMED_VALUE_FLOAT)."""
    return seconds * 1000.0


def interval_usec(period_s: float) -> int:
    """A stream's period (s) -> MESSAGE_INTERVAL.interval_us (int32; -1 for a stream that is off)."""
    return clamp_int(period_s * 1e6, 1, INT32_MAX) if period_s > 0 else -1


def deg_e7(deg: float) -> int:
    return clamp_int(deg * 1e7, -INT32_MAX, INT32_MAX)


def to_mm(metres: float) -> int:
    return clamp_int(metres * 1000.0, -INT32_MAX, INT32_MAX)


def to_cm_s(metres_per_second: float) -> int:
    return clamp_int(metres_per_second * 100.0, -INT16_MAX, INT16_MAX)


def heading_cdeg(psi: float) -> int:
    """Yaw (rad) -> heading in cdeg, [0, 36000)."""
    return clamp_int(math.degrees(psi) * 100.0, -INT32_MAX, INT32_MAX) % 36000


def voltage_mv(volts: float | None) -> int:
    """V -> mV (UINT16_MAX: unknown)."""
    return UINT16_MAX if volts is None else min(int(round(volts * 1000.0)), UINT16_MAX - 1)


def current_ca(amps: float | None) -> int:
    """A -> cA (-1: unknown)."""
    return -1 if amps is None else clamp_int(amps * 100.0, -INT16_MAX, INT16_MAX, -1)


def charge_mah(coulombs: float | None) -> int:
    """C -> mAh (int32; -1: unknown)."""
    return -1 if coulombs is None else clamp_int(coulombs / 3.6, 0, INT32_MAX, -1)


def energy_hj(joules: float | None) -> int:
    """J -> hJ (int32; -1: unknown)."""
    return -1 if joules is None else clamp_int(joules / 100.0, 0, INT32_MAX, -1)


def percent(fraction: float | None) -> int:
    """Fraction -> % in [0, 100] (-1: unknown)."""
    return -1 if fraction is None else clamp_int(fraction * 100.0, 0, 100, -1)


def permille(fraction: float) -> int:
    """Fraction -> d% (0.1 %) in [0, 1000], e.g. SYS_STATUS.load."""
    return max(0, min(1000, int(round(fraction * 1000.0))))
