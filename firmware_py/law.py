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
    """The angle the law is evaluated at: alpha, or -alpha for a failed port
    thruster (Section 2.2.1: the mirror image of the starboard-failed case)."""
    return alpha if failed_side is Side.STARBOARD else -alpha


def thruster_pair(command: float, failed_side: Side) -> tuple[float, float]:
    """(a_port, a_starboard) with ``command`` on the working thruster, 0 on the failed one."""
    return (command, 0.0) if failed_side is Side.STARBOARD else (0.0, command)


@dataclass(frozen=True)
class FourierLaw:
    """The saturated Fourier-series law (23)-(26), for either failed side."""

    theta: tuple[float, ...]
    lower: float = DEFAULT_COMMAND_LIMITS[0]
    upper: float = DEFAULT_COMMAND_LIMITS[1]
    failed_side: Side = Side.STARBOARD

    def __post_init__(self) -> None:
        object.__setattr__(self, "failed_side", Side.parse(self.failed_side))
        if len(self.theta) % 2 != 1:
            raise ValueError(f"theta needs 2N+1 numbers, got {len(self.theta)}")
        if not all(math.isfinite(c) for c in self.theta):
            raise ValueError("theta has a non-finite coefficient")
        if not (math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower <= self.upper):
            raise ValueError(f"bad command limits [{self.lower}, {self.upper}]")

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float) -> float:
        """The working thruster's command a in [lower, upper]."""
        alpha = side_angle(relative_angle(x, y, psi, x_r, y_r), self.failed_side)
        return saturate(fourier_series(alpha, self.theta), self.lower, self.upper)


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

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float) -> float:
        heading_error = side_angle(psi - math.atan2(y_r - y, x_r - x), self.failed_side)
        s = math.sin(heading_error + self.delta_psi)
        return self.a0 + (self.delta_a if s > 0.0 else -self.delta_a if s < 0.0 else 0.0)
