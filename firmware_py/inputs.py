"""The controller's input from the plant: one typed SI value per plant message, and its
validation (pure; no clock).

The plant link (firmware_py.mavlink.plant) turns each accepted message into one of
:class:`Odometry` (ODOMETRY), :class:`LocalPosition` (LOCAL_POSITION_NED),
:class:`Attitude` (ATTITUDE) or :class:`Battery` (BATTERY_STATUS), all SI; the
controller core takes any of them (Controller.on_input). Whatever is not finite, out of
range or in an unexpected frame is rejected with a reason (a drop counter) and never
reaches the law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

#: Position limit (m) in the local frame; farther is not a homing mission.
POSITION_LIMIT = 1.0e6

# Reasons for dropping input (the keys of the drop counters).
NON_FINITE = "non_finite"
OUT_OF_RANGE = "out_of_range"
BAD_FRAME = "bad_frame"
UNEXPECTED_SYSTEM = "unexpected_system"
UNSIGNED = "unsigned"
STALE = "stale"
MALFORMED = "malformed"
IMPLAUSIBLE = "implausible"  # a battery report not believed (firmware_py.battery_monitor)
DROP_REASONS = (NON_FINITE, OUT_OF_RANGE, BAD_FRAME, UNEXPECTED_SYSTEM, UNSIGNED, STALE, MALFORMED, IMPLAUSIBLE)

#: Frames an ODOMETRY must use (names of MAV_FRAME without the prefix).
ODOMETRY_FRAME = "LOCAL_NED"
ODOMETRY_CHILD_FRAME = "BODY_FRD"


@dataclass(slots=True)
class Odometry:
    """ODOMETRY as the plant link hands it over (SI; psi already from q). In lockstep it is
    the one input that makes a step."""

    t: float  # s, source clock (time_usec / 1e6)
    frame: str
    child_frame: str
    x: float  # m north
    y: float  # m east
    z: float  # m down
    q: tuple[float, float, float, float]  # w, x, y, z
    psi: float  # rad, yaw from north
    u: float  # m/s surge (body)
    v: float  # m/s sway (body)
    r: float  # rad/s yaw rate


class NavSample(NamedTuple):
    """A validated navigation sample: the paper's x, y, psi (+ extras for telemetry).

    As check_odometry returns it, x and y are both NaN when the sample carries no position
    fix (heading and velocities only, between acoustic fixes); the controller's position
    estimator fills them in, and only a sample with a position becomes ``Controller.nav``.
    (A named tuple: immutable, and built every step, by the core and the closed loop, at a fraction
    of a frozen dataclass's cost.)"""

    t: float  # s, source clock
    x: float
    y: float
    psi: float
    z: float = 0.0  # m down; 0 if unknown
    u: float = 0.0  # m/s; 0 if unknown
    v: float = 0.0
    r: float = 0.0
    velocities_known: bool = True  # u and v were measured (False: they are the 0 of unknown)

    @property
    def has_fix(self) -> bool:
        return self.x == self.x


@dataclass(frozen=True, slots=True)
class LocalPosition:
    """LOCAL_POSITION_NED as the plant link hands it over (SI): one half of a navigation sample."""

    t: float  # s, source clock (time_boot_ms / 1e3)
    x: float  # m north
    y: float  # m east
    z: float  # m down
    vx: float  # m/s north
    vy: float  # m/s east


@dataclass(frozen=True, slots=True)
class Attitude:
    """ATTITUDE as the plant link hands it over (SI): the other half of a navigation sample."""

    t: float  # s, source clock (time_boot_ms / 1e3)
    yaw: float  # rad, from north
    yawspeed: float  # rad/s


#: Beyond these an unused field is a sensor or encoding fault, not a measurement: it is
#: reported as unknown (0) rather than streamed on to the ground station. MEDUSA moves at
#: about 1 m/s and turns at well under 1 rad/s; 11 km is the deepest sea.
MAX_PLAUSIBLE_SPEED = 20.0  # m/s
MAX_PLAUSIBLE_YAW_RATE = 10.0  # rad/s
MAX_PLAUSIBLE_DEPTH = 11_000.0  # m


def _plausible(value: float, limit: float) -> bool:
    return math.isfinite(value) and abs(value) <= limit


def _finite_or_zero(value: float, limit: float = math.inf) -> float:
    """Unknown (non-finite, or beyond a plausible ``limit``) -> 0."""
    return value if _plausible(value, limit) else 0.0


def check_position(x: float, y: float) -> str | None:
    if not (math.isfinite(x) and math.isfinite(y)):
        return NON_FINITE
    if abs(x) > POSITION_LIMIT or abs(y) > POSITION_LIMIT:
        return OUT_OF_RANGE
    return None


def check_yaw(psi: float) -> str | None:
    if not math.isfinite(psi):
        return NON_FINITE
    if abs(psi) > 2.0 * math.pi + 1e-6:
        return OUT_OF_RANGE
    return None


def check_odometry(odo: Odometry) -> NavSample | str:
    """A NavSample, or the reason (a DROP_REASONS string) to drop the message."""
    if odo.frame != ODOMETRY_FRAME or odo.child_frame != ODOMETRY_CHILD_FRAME:
        return BAD_FRAME
    no_fix = math.isnan(odo.x) and math.isnan(odo.y)  # a sample between position fixes
    problem = None if no_fix else check_position(odo.x, odo.y)
    if problem:
        return problem
    w, qx, qy, qz = odo.q
    norm2 = w * w + qx * qx + qy * qy + qz * qz
    if not math.isfinite(norm2) or not math.isfinite(odo.psi):
        return NON_FINITE
    if not 0.81 <= norm2 <= 1.21:  # |q| in [0.9, 1.1]
        return OUT_OF_RANGE
    # z and the velocities are not used by the law: unknown (NaN) is allowed.
    u, v = _finite_or_zero(odo.u, MAX_PLAUSIBLE_SPEED), _finite_or_zero(odo.v, MAX_PLAUSIBLE_SPEED)
    return NavSample(odo.t, odo.x, odo.y, odo.psi, _finite_or_zero(odo.z, MAX_PLAUSIBLE_DEPTH), u, v,
                     _finite_or_zero(odo.r, MAX_PLAUSIBLE_YAW_RATE),
                     _plausible(odo.u, MAX_PLAUSIBLE_SPEED) and _plausible(odo.v, MAX_PLAUSIBLE_SPEED))


class SampleOrder:
    """Rejects duplicated or reordered samples of one source (by its own clock).

    A sample older than the last accepted one by more than ``window`` s is a
    restarted source, not a late packet: it is accepted ("reset").
    """

    def __init__(self) -> None:
        self.last: float | None = None

    def check(self, t: float, window: float) -> str:
        last = self.last
        if last is None or t > last:
            self.last = t
            return "ok"
        if last - t > window:
            self.last = t
            return "reset"
        return STALE


class NavFuser:
    """LOCAL_POSITION_NED + ATTITUDE -> NavSample when both are within the
    navigation timeout of each other (on the source's time_boot_ms clock).

    Each half must be newer than the last one of its kind (SampleOrder): a source that
    re-sends the same time_boot_ms, or whose time goes back, is stale, as for ODOMETRY,
    so a frozen source times out to NAV_FAILSAFE instead of being fresh for ever.
    """

    def __init__(self) -> None:
        self.position: tuple | None = None  # t, x, y, z, vx, vy, velocities known
        self.attitude: tuple[float, float, float] | None = None  # t, yaw, yawspeed
        self.position_order, self.attitude_order = SampleOrder(), SampleOrder()
        #: The last half came from a restarted source (its time went back by more than the timeout).
        self.restarted = False

    def _stale(self, order: SampleOrder, t: float, other: tuple | None, timeout: float) -> str | None:
        verdict = order.check(t, timeout)
        # One restart of the source is one notice: for the first of its halves to go back.
        self.restarted = verdict == "reset" and (other is None or other[0] - t > timeout)
        return STALE if verdict == STALE else None

    def on_position(self, t: float, x: float, y: float, z: float, vx: float, vy: float,
                    timeout: float) -> NavSample | str | None:
        problem = check_position(x, y) or self._stale(self.position_order, t, self.attitude, timeout)
        if problem:
            return problem
        known = _plausible(vx, MAX_PLAUSIBLE_SPEED) and _plausible(vy, MAX_PLAUSIBLE_SPEED)
        self.position = (t, x, y, _finite_or_zero(z, MAX_PLAUSIBLE_DEPTH), _finite_or_zero(vx, MAX_PLAUSIBLE_SPEED),
                         _finite_or_zero(vy, MAX_PLAUSIBLE_SPEED), known)
        return self._fuse(timeout)

    def on_attitude(self, t: float, yaw: float, yawspeed: float, timeout: float) -> NavSample | str | None:
        problem = check_yaw(yaw) or self._stale(self.attitude_order, t, self.position, timeout)
        if problem:
            return problem
        self.attitude = (t, yaw, _finite_or_zero(yawspeed, MAX_PLAUSIBLE_YAW_RATE))
        return self._fuse(timeout)

    def _fuse(self, timeout: float) -> NavSample | str | None:
        if self.position is None or self.attitude is None:
            return None
        tp, x, y, z, vx, vy, known = self.position
        ta, psi, r = self.attitude
        if abs(tp - ta) > timeout:
            return STALE
        c, s = math.cos(psi), math.sin(psi)
        return NavSample(max(tp, ta), x, y, psi, z, c * vx + s * vy, -s * vx + c * vy, r, known)


@dataclass(frozen=True, slots=True)
class Battery:
    """BATTERY_STATUS in SI as the plant link hands it over, and (after check_battery, with
    nonsense made unknown) the battery state; None = unknown."""

    voltage: float | None = None  # V
    current: float | None = None  # A
    remaining: float | None = None  # fraction 0..1
    energy_consumed: float | None = None  # J
    charge_consumed: float | None = None  # C


def check_battery(voltage: float | None, current: float | None, remaining: float | None,
                  energy_consumed: float | None, charge_consumed: float | None) -> tuple[Battery, bool]:
    """The battery state with nonsense fields set unknown, and whether any field was nonsense."""
    bad = False

    def keep(value: float | None, low: float, high: float) -> float | None:
        nonlocal bad
        if value is None:
            return None
        if not (math.isfinite(value) and low <= value <= high):
            bad = True
            return None
        return value

    battery = Battery(keep(voltage, 0.0, 1000.0), keep(current, -1000.0, 1000.0), keep(remaining, 0.0, 1.0),
                      keep(energy_consumed, 0.0, 1e12), keep(charge_consumed, 0.0, 1e9))
    return battery, bad
