"""Control laws for homing with a single stern thruster (pure Python, no numpy).

Every function here is pure: no clocks, no I/O, no globals. The simulator, the
evaluators and the onboard service all call these very functions.

Conventions (see ../shared/REPRODUCTION.md):

* Angles in rad; the paper's x, y, psi are a local NED frame (x north, y east,
  psi yaw from north), which is also MAVLink's local frame.
* The relative angle uses the bearing *from the recovery point to the vehicle*
  (eq. 24 plus pi): this is what produced Table B.8. Eq. (23)-(24) as printed
  drive the vehicle away from home.
* Commands are the paper's dimensionless thruster references in [-100, 100].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from firmware_py.side import Side

TWO_PI = 2.0 * math.pi

#: Safe interval of eq. (17): 60 % of the propeller's maximum speed.
DEFAULT_COMMAND_LIMITS = (-60.0, 60.0)
#: The yaw rate and surge speed that multiply the extended law's series by one (LawShape): about a
#: fifth of the turn rate and a third of the speed at full thrust, so their coefficients are of the
#: main series' size.
DEFAULT_RATE_SCALE = 0.1  # rad/s
DEFAULT_SURGE_SCALE = 0.2  # m/s
#: The longest hold of a sampled law (s): beyond the vehicle's time constants a hold is only a delay.
MAX_HOLD_S = 5.0
#: The range of each series' scale (LawShape): a scale far below what the vehicle does makes the law
#: bang-bang at once (and 1e-308 makes it inf - inf = NaN, i.e. 0), one far above makes the series nothing.
SCALE_RANGES = {"rate_scale": (1e-3, 10.0, "rad/s"), "surge_scale": (1e-3, 10.0, "m/s")}


def wrap_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi] (rad). Finite input only."""
    return math.remainder(angle, TWO_PI)


def relative_angle(x: float, y: float, psi: float, x_r: float, y_r: float) -> float:
    """alpha = psi - atan2(y - y_r, x - x_r), wrapped to [-pi, pi] (rad).

    The bearing is taken from the recovery point (x_r, y_r) to the vehicle
    (REPRODUCTION.md §1). psi and psi + 2*pi*m give the same alpha.
    """
    return math.remainder(psi - math.atan2(y - y_r, x - x_r), TWO_PI)


def fourier_series(alpha: float, theta: Sequence[float]) -> float:
    """h(alpha, theta) of eq. (25) for any order N.

    theta = (b0, b1, c1, b2, c2, ..., bN, cN), 2N + 1 numbers. The harmonics
    come from the Chebyshev recurrence (two trig calls whatever N is).
    """
    cos_a = math.cos(alpha)
    sin_a = math.sin(alpha)
    value = 0.5 * theta[0]
    cos_j, sin_j = cos_a, sin_a  # cos(j*alpha), sin(j*alpha) for j = 1
    cos_prev, sin_prev = 1.0, 0.0  # j = 0
    two_cos = 2.0 * cos_a
    for j in range(1, (len(theta) - 1) // 2 + 1):
        value += theta[2 * j - 1] * cos_j + theta[2 * j] * sin_j
        cos_j, cos_prev = two_cos * cos_j - cos_prev, cos_j
        sin_j, sin_prev = two_cos * sin_j - sin_prev, sin_j
    return value


def saturate(value: float, lower: float, upper: float) -> float:
    """min(upper, max(lower, value)) of eq. (26); NaN maps to 0 (thruster off)."""
    if value != value:  # NaN: never pass it to a thruster
        return 0.0
    return upper if value > upper else lower if value < lower else value


def side_angle(alpha: float, failed_side: Side) -> float:
    """The angle (or yaw rate) the law is evaluated at: alpha, or -alpha for a failed port
    thruster (Section 2.2.1: the mirror image of the starboard-failed case, where every
    angle and turn changes sign)."""
    return alpha if failed_side is Side.STARBOARD else -alpha


def saturated_command(x: float, y: float, psi: float, x_r: float, y_r: float, theta: Sequence[float],
                      lower: float, upper: float, failed_side: Side) -> float:
    """The paper's law (23)-(26) on the working thruster: sat(h(alpha, theta)) at the failed side's
    alpha. Written once: FourierLaw, the battery policy's blended law and its rollouts all call it."""
    alpha = relative_angle(x, y, psi, x_r, y_r)
    return saturate(fourier_series(alpha if failed_side is Side.STARBOARD else -alpha, theta), lower, upper)


def thruster_pair(command: float, failed_side: Side) -> tuple[float, float]:
    """(a_port, a_starboard) with ``command`` on the working thruster, 0 on the failed one."""
    return (command, 0.0) if failed_side is Side.STARBOARD else (0.0, command)


@dataclass(frozen=True)
class LawShape:
    """What a law reads beyond alpha, and how its coefficients are laid out.

    The extended law is a = sat(h(alpha, theta) + (r / r_s) h(alpha, phi) + (u / u_s) h(alpha, psi)),
    h the series (25): a yaw-rate series phi of order M (``rate_order``; 0: none) and a surge
    series psi of order K (``surge_order``; 0: none), both scaled so their coefficients are of the
    main series' size; evaluated every ``hold_s`` seconds and held in between (0: every control
    step). The hold gives the law a clock: a pulse held for a fraction of the yaw time constant
    turns the vehicle less for the same surge than a steady thrust, which a law of the state
    alone, evaluated at 10 Hz, cannot do (README). A design vector is theta ++ phi ++ psi.
    The default shape is the paper's law."""

    rate_order: int = 0
    rate_scale: float = DEFAULT_RATE_SCALE  # rad/s
    surge_order: int = 0
    surge_scale: float = DEFAULT_SURGE_SCALE  # m/s
    hold_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rate_order", "surge_order"):
            order = getattr(self, name)
            if isinstance(order, bool) or not isinstance(order, int) or order < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {order!r}")
        for name, (low, high, unit) in SCALE_RANGES.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and low <= value <= high):
                raise ValueError(f"{name} must be a number in [{low:g}, {high:g}] {unit}, got {value!r}")
        if not (isinstance(self.hold_s, (int, float)) and math.isfinite(self.hold_s) and 0.0 <= self.hold_s <= MAX_HOLD_S):
            raise ValueError(f"hold_s must be in [0, {MAX_HOLD_S:g}] s, got {self.hold_s!r}")

    @property
    def extended(self) -> bool:
        """False for the paper's law (schemas 1 and 2)."""
        return bool(self.rate_order or self.surge_order or self.hold_s)

    def sizes(self) -> tuple[int, int]:
        """How many numbers phi and psi have (0 for a series the law does not have)."""
        return (2 * self.rate_order + 1 if self.rate_order else 0, 2 * self.surge_order + 1 if self.surge_order else 0)

    def split(self, vector: Sequence[float]) -> tuple[Sequence[float], Sequence[float], Sequence[float]]:
        """theta ++ phi ++ psi -> (theta, phi, psi); works on tuples, lists and numpy's last axis."""
        rate, surge = self.sizes()
        array = hasattr(vector, "shape")
        count = vector.shape[-1] if array else len(vector)
        main = count - rate - surge
        if main < 1 or main % 2 != 1:
            raise ValueError(f"{count} coefficients do not hold a series of 2N+1 and the shape's {rate} + {surge}")

        def part(start: int, stop: int | None):
            return vector[..., start:stop] if array else vector[start:stop]
        return part(0, main), part(main, main + rate), part(main + rate, None)


PAPER_SHAPE = LawShape()


def law_value(alpha: float, yaw_rate: float, surge: float, theta: Sequence[float], rate_theta: Sequence[float],
              surge_theta: Sequence[float], shape: LawShape) -> float:
    """The unsaturated law h(alpha, theta) + (r / r_s) h(alpha, phi) + (u / u_s) h(alpha, psi) (LawShape);
    an empty phi or psi adds nothing. alpha and r already mirrored for the failed side (side_angle;
    u is its own mirror image)."""
    value = fourier_series(alpha, theta)
    if rate_theta:
        value += yaw_rate / shape.rate_scale * fourier_series(alpha, rate_theta)
    if surge_theta:
        value += surge / shape.surge_scale * fourier_series(alpha, surge_theta)
    return value


def check_coefficients(theta: Sequence[float], rate_theta: Sequence[float], surge_theta: Sequence[float],
                       shape: LawShape) -> None:
    """ValueError unless theta has 2N+1 finite numbers and phi, psi the shape's 2M+1, 2K+1 (or none)."""
    rate, surge = shape.sizes()
    if len(theta) % 2 != 1:
        raise ValueError(f"theta needs 2N+1 numbers, got {len(theta)}")
    for name, series, size in (("theta", theta, len(theta)), ("rate_theta", rate_theta, rate),
                               ("surge_theta", surge_theta, surge)):
        if len(series) != size:
            raise ValueError(f"{name} needs {size} numbers for the law's shape, got {len(series)}")
        if not all(math.isfinite(c) for c in series):
            raise ValueError(f"{name} has a non-finite coefficient")


@dataclass(frozen=True)
class FourierLaw:
    """The saturated Fourier-series law (23)-(26), for either failed side; with a shape that has a
    rate or surge series it also reads r and u: a = sat(law_value(...)). The hold
    of a shape is SampledLaw's (this law is pure and evaluates every call)."""

    theta: tuple[float, ...]
    lower: float = DEFAULT_COMMAND_LIMITS[0]
    upper: float = DEFAULT_COMMAND_LIMITS[1]
    failed_side: Side = Side.STARBOARD
    rate_theta: tuple[float, ...] = ()
    surge_theta: tuple[float, ...] = ()
    shape: LawShape = PAPER_SHAPE

    def __post_init__(self) -> None:
        object.__setattr__(self, "failed_side", Side.parse(self.failed_side))
        check_coefficients(self.theta, self.rate_theta, self.surge_theta, self.shape)
        if not (math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower <= self.upper):
            raise ValueError(f"bad command limits [{self.lower}, {self.upper}]")

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float:
        """The working thruster's command a in [lower, upper]; ``r`` the yaw rate (rad/s) and ``u``
        the surge speed (m/s), read only by a law with those series; ``t`` (s) by none."""
        side = self.failed_side
        if not (self.rate_theta or self.surge_theta):
            return saturated_command(x, y, psi, x_r, y_r, self.theta, self.lower, self.upper, side)
        alpha = side_angle(relative_angle(x, y, psi, x_r, y_r), side)
        return saturate(law_value(alpha, side_angle(r, side), u, self.theta, self.rate_theta, self.surge_theta,
                                  self.shape), self.lower, self.upper)


class SampledLaw:
    """A law evaluated every ``hold_s`` seconds of the caller's clock ``t`` and held in between
    (LawShape.hold_s): the one piece of state of the extended law. It evaluates at the first call
    at least hold_s - period_s / 2 after the last evaluation, so a fixed-rate caller whose ticks
    are a little late or early holds round(hold_s / period_s) periods all the same (the batch
    kernels' hold, which needs hold_s to be whole periods). A clock that goes back, a new
    recovery point and the first call evaluate at once; the controller resets the law whenever
    it stops driving (firmware_py.step.control_output), so a resumed flight never flies a
    command computed before the break."""

    def __init__(self, law: FourierLaw, hold_s: float, period_s: float = 0.1):
        if not (math.isfinite(hold_s) and 0.0 < hold_s <= MAX_HOLD_S):
            raise ValueError(f"hold must be in (0, {MAX_HOLD_S:g}] s, got {hold_s!r}")
        if not (math.isfinite(period_s) and 0.0 < period_s):
            raise ValueError(f"control period must be a finite number > 0 s, got {period_s!r}")
        self.law, self.hold_s, self.period_s, self.failed_side = law, hold_s, period_s, law.failed_side
        self.lower, self.upper = law.lower, law.upper
        self._held = 0.0
        self._evaluated_s: float | None = None
        self._target: tuple[float, float] | None = None

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float:
        last = self._evaluated_s
        if last is None or not last <= t < last + self.hold_s - 0.5 * self.period_s or self._target != (x_r, y_r):
            self._held = self.law.command(x, y, psi, x_r, y_r, r, u, t)
            self._evaluated_s, self._target = t, (x_r, y_r)
        return self._held

    def reset(self) -> None:
        """Forget the held command: the next call evaluates."""
        self._evaluated_s = None


@dataclass(frozen=True)
class ReferenceLaw:
    """The switching law (35)-(36) of Chaos et al. (2022); Table 2 defaults.

    a = a0 + delta_a * sign(sin(psi + delta_psi - psi_r)), with
    psi_r = atan2(y_r - y, x_r - x) as printed (bearing vehicle -> point).
    For a failed port thruster the angle psi - psi_r is mirrored, as for the
    Fourier law.
    """

    a0: float = 45.0
    delta_a: float = 15.0
    delta_psi: float = math.radians(-63.0)
    failed_side: Side = Side.STARBOARD

    def __post_init__(self) -> None:
        object.__setattr__(self, "failed_side", Side.parse(self.failed_side))

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float:
        heading_error = side_angle(psi - math.atan2(y_r - y, x_r - x), self.failed_side)
        s = math.sin(heading_error + self.delta_psi)
        return self.a0 + (self.delta_a if s > 0.0 else -self.delta_a if s < 0.0 else 0.0)
