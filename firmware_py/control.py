"""The control step and input validation (pure; SI units; time injected).

Input arrives here already converted to SI by firmware_py.mavlink. Whatever is not
finite, out of range or in an unexpected frame is rejected with a reason and
never reaches the law. The control step evaluates the saturated Fourier law of
``firmware_py.law`` for the active mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import CoefficientTable
from firmware_py.law import FourierLaw, relative_angle, thruster_pair
from firmware_py.modes import DRIVING_MODES, Mode, hold_fixup
from firmware_py.params import FLOAT, INT, ParamDef, ParamError, ParamStore
from firmware_py.policy import PolicySettings
from firmware_py.side import Side

#: FTC_LAMBDA value meaning "chosen by the battery policy" (firmware_py.adaptive); a table
#: without predictions flies the configured default_lambda instead.
AUTO_LAMBDA = -1.0
#: Position limit (m) in the local frame; farther is not a homing mission.
POSITION_LIMIT = 1.0e6
#: A float32 lambda from a ground station matches a table row within this.
LAMBDA_MATCH = 1e-6

PARAMS = (
    ParamDef("FTC_LAMBDA", FLOAT, AUTO_LAMBDA, -1.0, 1.0, "",
             "Energy weight lambda: a row of the coefficient table, or -1 = automatic: the battery "
             "policy picks the row (the configured default_lambda if the table has no predictions)."),
    ParamDef("FTC_FAIL_SIDE", INT, 1, 1, 2, "",
             "Failed stern thruster: 1 = starboard (drive port), 2 = port (drive starboard with h(-alpha)).",
             enum=Side),
    ParamDef("FTC_HOME_X", FLOAT, 0.0, -POSITION_LIMIT, POSITION_LIMIT, "m",
             "Recovery point, north (local NED)."),
    ParamDef("FTC_HOME_Y", FLOAT, 0.0, -POSITION_LIMIT, POSITION_LIMIT, "m",
             "Recovery point, east (local NED)."),
    ParamDef("FTC_SAT_MIN", FLOAT, -60.0, -100.0, 100.0, "%",
             "Lower saturation of the thruster command (must be < FTC_SAT_MAX)."),
    ParamDef("FTC_SAT_MAX", FLOAT, 60.0, -100.0, 100.0, "%",
             "Upper saturation of the thruster command (must be > FTC_SAT_MIN)."),
)

# Reasons for dropping input (the keys of the drop counters).
NON_FINITE = "non_finite"
OUT_OF_RANGE = "out_of_range"
BAD_FRAME = "bad_frame"
UNEXPECTED_SYSTEM = "unexpected_system"
UNSIGNED = "unsigned"
STALE = "stale"
MALFORMED = "malformed"
DROP_REASONS = (NON_FINITE, OUT_OF_RANGE, BAD_FRAME, UNEXPECTED_SYSTEM, UNSIGNED, STALE, MALFORMED)

#: Frames an ODOMETRY must use (names of MAV_FRAME without the prefix).
ODOMETRY_FRAME = "LOCAL_NED"
ODOMETRY_CHILD_FRAME = "BODY_FRD"


def table_lambda(table: CoefficientTable, value: float) -> float | None:
    """The table's own lambda nearest ``value`` if within LAMBDA_MATCH, else None."""
    best = min(table.lambdas, key=lambda lam: abs(lam - value))
    return best if abs(best - value) <= LAMBDA_MATCH else None


def param_fixups(table: CoefficientTable):
    """Cross-parameter checks of this module for a ParamStore."""

    def fixup(values: dict[str, float]) -> dict[str, float]:
        lam = values["FTC_LAMBDA"]
        if lam != AUTO_LAMBDA:
            row = table_lambda(table, lam)
            if row is None:
                have = ", ".join(f"{x:g}" for x in table.lambdas)
                raise ParamError(f"FTC_LAMBDA: {lam:g} is not a row of {table.name} ({have}) nor -1")
            values["FTC_LAMBDA"] = row
        if not values["FTC_SAT_MIN"] < values["FTC_SAT_MAX"]:
            raise ParamError(f"FTC_SAT_MIN ({values['FTC_SAT_MIN']:g}) must be below "
                             f"FTC_SAT_MAX ({values['FTC_SAT_MAX']:g})")
        return values

    return [fixup, hold_fixup]


# --- input ------------------------------------------------------------------

@dataclass(slots=True)
class Odometry:
    """ODOMETRY as firmware_py.mavlink hands it over (SI; psi already from q)."""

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


@dataclass(frozen=True, slots=True)
class NavSample:
    """A validated navigation sample: the paper's x, y, psi (+ extras for telemetry)."""

    t: float  # s, source clock
    x: float
    y: float
    psi: float
    z: float = 0.0  # m down; 0 if unknown
    u: float = 0.0  # m/s; 0 if unknown
    v: float = 0.0
    r: float = 0.0


#: Beyond these an unused field is a sensor or encoding fault, not a measurement: it is
#: reported as unknown (0) rather than streamed on to the ground station. MEDUSA moves at
#: about 1 m/s and turns at well under 1 rad/s; 11 km is the deepest sea.
MAX_PLAUSIBLE_SPEED = 20.0  # m/s
MAX_PLAUSIBLE_YAW_RATE = 10.0  # rad/s
MAX_PLAUSIBLE_DEPTH = 11_000.0  # m


def _finite_or_zero(value: float, limit: float = math.inf) -> float:
    """Unknown (non-finite, or beyond a plausible ``limit``) -> 0."""
    return value if math.isfinite(value) and abs(value) <= limit else 0.0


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
    problem = check_position(odo.x, odo.y)
    if problem:
        return problem
    w, qx, qy, qz = odo.q
    norm2 = w * w + qx * qx + qy * qy + qz * qz
    if not math.isfinite(norm2) or not math.isfinite(odo.psi):
        return NON_FINITE
    if not 0.81 <= norm2 <= 1.21:  # |q| in [0.9, 1.1]
        return OUT_OF_RANGE
    # z and the velocities are not used by the law: unknown (NaN) is allowed.
    return NavSample(odo.t, odo.x, odo.y, odo.psi, _finite_or_zero(odo.z, MAX_PLAUSIBLE_DEPTH),
                     _finite_or_zero(odo.u, MAX_PLAUSIBLE_SPEED), _finite_or_zero(odo.v, MAX_PLAUSIBLE_SPEED),
                     _finite_or_zero(odo.r, MAX_PLAUSIBLE_YAW_RATE))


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
    navigation timeout of each other (on the source's time_boot_ms clock)."""

    def __init__(self) -> None:
        self.position: tuple[float, float, float, float, float, float] | None = None  # t, x, y, z, vx, vy
        self.attitude: tuple[float, float, float] | None = None  # t, yaw, yawspeed

    def on_position(self, t: float, x: float, y: float, z: float, vx: float, vy: float,
                    timeout: float) -> NavSample | str | None:
        problem = check_position(x, y)
        if problem:
            return problem
        self.position = (t, x, y, _finite_or_zero(z, MAX_PLAUSIBLE_DEPTH), _finite_or_zero(vx, MAX_PLAUSIBLE_SPEED),
                         _finite_or_zero(vy, MAX_PLAUSIBLE_SPEED))
        return self._fuse(timeout)

    def on_attitude(self, t: float, yaw: float, yawspeed: float, timeout: float) -> NavSample | str | None:
        problem = check_yaw(yaw)
        if problem:
            return problem
        self.attitude = (t, yaw, _finite_or_zero(yawspeed, MAX_PLAUSIBLE_YAW_RATE))
        return self._fuse(timeout)

    def _fuse(self, timeout: float) -> NavSample | str | None:
        if self.position is None or self.attitude is None:
            return None
        tp, x, y, z, vx, vy = self.position
        ta, psi, r = self.attitude
        if abs(tp - ta) > timeout:
            return STALE
        c, s = math.cos(psi), math.sin(psi)
        return NavSample(max(tp, ta), x, y, psi, z, c * vx + s * vy, -s * vx + c * vy, r)


@dataclass(frozen=True, slots=True)
class Battery:
    """Battery state in SI; None = unknown."""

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


# --- the law and the control step -------------------------------------------

@dataclass(frozen=True, slots=True)
class ControlOutput:
    t: float
    mode: Mode
    a_port: float  # [-100, 100]
    a_stbd: float
    lam: float  # the lambda in use
    alpha: float | None  # rad, relative angle (None without navigation)
    distance: float | None  # m to the recovery point


class LawSelector:
    """The law for the current parameters, rebuilt only when they change: a FourierLaw
    for a fixed lambda, the battery-driven AdaptiveFourierLaw for FTC_LAMBDA = -1."""

    def __init__(self, table: CoefficientTable, default_lambda: float) -> None:
        lam = table_lambda(table, default_lambda)
        if lam is None:
            raise ValueError(f"default_lambda {default_lambda:g} is not a row of {table.path}")
        self.table = table
        self.default_lambda = lam
        self.key: tuple | None = None
        self.law: FourierLaw | None = None
        self.changed = False  # set when the law is rebuilt; cleared by take_change()

    def automatic(self, params: Mapping[str, float]) -> bool:
        """FTC_LAMBDA = -1 and the table carries the predictions the policy needs."""
        return params["FTC_LAMBDA"] == AUTO_LAMBDA and bool(self.table.predictions)

    def effective_lambda(self, params: Mapping[str, float]) -> float:
        lam = params["FTC_LAMBDA"]
        if lam != AUTO_LAMBDA:
            return lam
        if isinstance(self.law, AdaptiveFourierLaw) and self.automatic(params):
            return self.law.lam
        return self.default_lambda

    def get(self, params: ParamStore) -> FourierLaw | AdaptiveFourierLaw:
        """The law; KeyError if the lambda has no row, ValueError for bad limits."""
        side, lower, upper = params.enum("FTC_FAIL_SIDE"), params["FTC_SAT_MIN"], params["FTC_SAT_MAX"]
        if self.automatic(params):
            key = ("auto", lower, upper, side, PolicySettings.from_params(params))
        else:
            key = (self.effective_lambda(params), lower, upper, side)
        if key == self.key and self.law is not None:
            return self.law
        if key[0] == "auto":
            # a policy rebuilt mid-mission starts from the set in force, not from the default
            start = self.law.lam if isinstance(self.law, AdaptiveFourierLaw) else self.default_lambda
            law = AdaptiveFourierLaw(self.table, side, key[4], initial_lambda=start, lower=lower, upper=upper)
        else:
            law = FourierLaw(self.table.row(key[0]).theta, lower, upper, side)
        self.key, self.law, self.changed = key, law, True
        return law

    def take_change(self) -> bool:
        changed, self.changed = self.changed, False
        return changed

    def describe(self) -> str:
        lam, lower, upper = self.key[:3]
        law = self.law
        which = "automatic (battery policy)" if lam == "auto" else f"{lam:g}"
        return (f"Coefficients: lambda={which} ({self.table.name}), saturation [{lower:g}, {upper:g}], "
                f"{law.failed_side} failed, driving {law.failed_side.other}")


def control_step(now: float, mode: Mode, nav: NavSample | None, params: Mapping[str, float],
                 law: FourierLaw, lam: float) -> ControlOutput:
    """Thruster commands for ``mode``: the law in HOMING, 0 in every other mode."""
    xr, yr = params["FTC_HOME_X"], params["FTC_HOME_Y"]
    if nav is None:
        return ControlOutput(now, mode, 0.0, 0.0, lam, None, None)
    alpha = relative_angle(nav.x, nav.y, nav.psi, xr, yr)
    distance = math.hypot(nav.x - xr, nav.y - yr)
    if mode in DRIVING_MODES:
        a_port, a_stbd = thruster_pair(law.command(nav.x, nav.y, nav.psi, xr, yr), law.failed_side)
    else:
        a_port = a_stbd = 0.0
    return ControlOutput(now, mode, a_port, a_stbd, lam, alpha, distance)
