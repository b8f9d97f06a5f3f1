"""What the stages of a control step compute (pure; SI; time injected). The step itself, the
stages in their order, is firmware_py.control_step's, which the controller core and the in-process
closed loop both fly:

- ``Navigation``: the position between fixes and the sea's current, fed once per sample (a
  position is valid while its fix is fresh: otherwise the NAV failsafe, thruster off);
- ``situation``: where the vehicle stands relative to the point it homes to, once a step;
- ``feed_policy``: the battery policy fed what the vehicle knows (the energy left, the distance,
  the time to T_f, the current along the line of sight, and where it stands, for the rollouts);
- ``control_output``: the law's command on the working thruster while it may drive, 0 otherwise
  (a held law starts afresh when driving resumes), and the actuator command the wire carries
  (``thrust_fraction``: finite, inside the saturation, 0 stays 0).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

from firmware_py.inputs import NavSample
from firmware_py.law import relative_angle, thruster_pair
from firmware_py.modes import DRIVING_MODES, Mode
from firmware_py.navigation import NavigationSettings, PositionEstimator
from firmware_py.planner import Standing
from firmware_py.sea_current_estimate import (
    DEFAULT_TAU_S,
    CurrentEstimate,
    CurrentEstimator,
    in_line_of_sight,
)
from firmware_py.side import Side

if TYPE_CHECKING:
    from firmware_py.avoidance import RouteFence


class Situation(NamedTuple):
    """Where the vehicle stands, computed once a step: the navigation sample in use, its distance
    (m) to the recovery point and its relative angle alpha (rad, not mirrored); all None without a
    sample. The mode machine, the battery policy and the law all take it. (Named tuples, this and
    ControlOutput: immutable, and built every step at a fraction of a frozen dataclass's cost.)"""

    nav: NavSample | None
    distance: float | None
    alpha: float | None


NO_SITUATION = Situation(None, None, None)


def situation(nav: NavSample | None, home: tuple[float, float]) -> Situation:
    """The situation of ``nav`` relative to the recovery point ``home`` (m, local NED)."""
    if nav is None:
        return NO_SITUATION
    xr, yr = home
    return Situation(nav, math.hypot(nav.x - xr, nav.y - yr), relative_angle(nav.x, nav.y, nav.psi, xr, yr))


class Navigation:
    """The position estimate between fixes (firmware_py.navigation) and the sea's current
    (firmware_py.sea_current_estimate), fed once per sample. ``current_tau_s`` None: no current
    estimate (a law that does not adapt needs none)."""

    def __init__(self, settings: NavigationSettings = NavigationSettings(),
                 current_tau_s: float | None = DEFAULT_TAU_S):
        self.position = PositionEstimator(settings)
        self.currents = None if current_tau_s is None else CurrentEstimator(current_tau_s)
        self.estimate: CurrentEstimate | None = None  # the latest current estimate, once a sample came

    def update(self, t: float, fix: tuple[float, float] | None, psi: float, u: float, v: float,
               velocities_known: bool = True, now: float | None = None) -> tuple[float, float] | None:
        """Feed one sample (source time ``t``; ``fix`` None between fixes; ``now`` the controller's
        clock, when it is not ``t``); the position estimate, None while there is no valid one."""
        if self.currents is not None:
            self.estimate = self.currents.update(t, fix, psi, u if velocities_known else None,
                                                 v if velocities_known else None)
        return self.position.update(t, fix, psi, u, v, now)

    def restart(self) -> None:
        """The source's time went back: what the estimators learnt is of another clock."""
        self.position = PositionEstimator(self.position.settings)
        if self.currents is not None:
            self.currents = CurrentEstimator(self.currents.tau)
        self.estimate = None

    @property
    def current_ne(self) -> tuple[float, float] | None:
        """The current estimate (m/s north, east), None until it is known."""
        estimate = self.estimate
        if estimate is None or not (math.isfinite(estimate.north_mps) and math.isfinite(estimate.east_mps)):
            return None
        return estimate.north_mps, estimate.east_mps


def feed_policy(law, now: float, energy_j: float | None, here: Situation, time_left_s: float, hold_enabled: bool,
                holding: bool, navigation: Navigation, home: tuple[float, float],
                way: tuple[float, tuple[float, float]] | None, route_fence: RouteFence | None):
    """Feed the battery-driven law (firmware_py.adaptive) what the vehicle knows now; its decision, if
    it took one. Where the vehicle stands (for the rollouts) is built only when a round starts.
    ``home``: the point homed to (the recovery point or the pickup point). ``way``: (m along the route
    flown, the point homed to) round a fence; the straight line to ``home`` without (the current's
    components are taken along the line to the point homed to). ``route_fence``: the fence routes keep
    clear of now (firmware_py.avoidance.RouteFence), which the rollouts home round too
    (firmware_py.planner.Standing.route); None: none."""
    nav = here.nav
    distance = math.inf if here.distance is None else here.distance
    towards = home
    if way is not None:
        distance, towards = way
    current = None
    if nav is not None and navigation.estimate is not None:
        current = in_line_of_sight(navigation.estimate, nav.x, nav.y, towards[0], towards[1])
    standing = None
    if nav is not None:
        def standing() -> Standing:
            return Standing(now, (nav.x, nav.y, nav.psi, nav.u, nav.v, nav.r), holding, navigation.current_ne,
                            energy_j, time_left_s, home, route_fence)
    return law.observe(now, energy_j, distance, time_left_s, hold_enabled, current, standing, route_fence is not None)


def thrust_percent(value: float, lower: float, upper: float) -> float:
    """A thruster command (%) as it may be sent: finite, inside the saturation [lower, upper] (and
    [-100, 100]), 0 stays 0 (the safe command, whatever the saturation)."""
    if value != value or value in (math.inf, -math.inf) or value == 0.0:
        return 0.0
    value = upper if value > upper else lower if value < lower else value
    return 100.0 if value > 100.0 else -100.0 if value < -100.0 else value


def thrust_fraction(value: float, lower: float, upper: float) -> float:
    """A thruster command (%) as an actuator value in [-1, 1], checked by thrust_percent."""
    return thrust_percent(value, lower, upper) * 0.01


class ActuatorCommand(NamedTuple):
    """What the thrusters are sent: the working thruster's actuator channel (0 port, 1 starboard:
    firmware_py.side.Side.working_channel) and its command as a fraction of full thrust in [-1, 1],
    saturated (thrust_fraction); the failed thruster's channel is 0. The MAVLink adapter encodes it,
    and still sends 0 on the failed channel and 0 outside the driving modes, whatever it says."""

    channel: int
    fraction: float


class ControlOutput(NamedTuple):
    """What a step gave: its time, the mode, the command on each thruster (%), the lambda in use (None:
    a law given whole that has none), where the vehicle stood (relative angle, distance; None without
    navigation), the working thruster's channel and the saturation (%, FTC_SAT_MIN and FTC_SAT_MAX),
    which make the actuator command the wire carries (``actuator``)."""

    t: float
    mode: Mode
    a_port: float  # [-100, 100]
    a_stbd: float
    lam: float | None  # the lambda in use
    alpha: float | None  # rad, relative angle (None without navigation)
    distance: float | None  # m to the point homed to
    working_channel: int
    saturation: tuple[float, float]

    @property
    def actuator(self) -> ActuatorCommand:
        """The actuator command: the working thruster's command saturated, as a fraction (made when it
        is read: the closed loop's plant takes the command in %, the controller's link this)."""
        channel = self.working_channel
        lower, upper = self.saturation
        return ActuatorCommand(channel, thrust_fraction(self.a_port if channel == 0 else self.a_stbd, lower, upper))


def idle_output(now: float, mode: Mode, lam: float | None, working: Side,
                saturation: tuple[float, float]) -> ControlOutput:
    """0 on both thrusters at ``now`` in ``mode`` (no law, a failed step, or before the first step)."""
    return ControlOutput(now, mode, 0.0, 0.0, lam, None, None, working.working_channel, saturation)


def control_output(now: float, mode: Mode, here: Situation, saturation: tuple[float, float], law, channel: int,
                   lam: float | None, steer: tuple[float, float] | None, battery_empty: bool) -> ControlOutput:
    """The command in ``mode``: the law homing to ``steer`` (the recovery point, the pickup point, or
    the route's next point: firmware_py.avoidance) on the working thruster in a driving mode (HOMING)
    with a navigation sample; 0 (the vehicle is positively buoyant: 0 is safe) in every other, while
    ``steer`` is None (no route: hold) and once the battery is empty (nothing commanded reaches the
    water: the law is not evaluated). A held law (firmware_py.law.SampledLaw) starts afresh whenever it
    does not drive, so a resumed flight never flies a command from before the break. The actuator
    command is the working thruster's (``channel``: the law's failed side's working channel), saturated to
    ``saturation`` (%, FTC_SAT_MIN and FTC_SAT_MAX: ControlOutput.actuator)."""
    nav = here.nav
    if nav is not None and mode in DRIVING_MODES and steer is not None and not battery_empty:
        command = law.command(nav.x, nav.y, nav.psi, steer[0], steer[1], nav.r, nav.u, now)
    else:
        reset = getattr(law, "reset", None)
        if reset is not None:
            reset()
        command = 0.0
    a_port, a_stbd = thruster_pair(command, law.failed_side)
    return ControlOutput(now, mode, a_port, a_stbd, lam, here.alpha, here.distance, channel, saturation)
