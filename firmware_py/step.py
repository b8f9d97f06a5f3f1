"""What one control step decides, defined once (pure; SI; time injected). The controller core
(firmware_py.controller, on validated input from the links) and the in-process closed loop
(firmware_py.model.closed_loop, on the plant's sensors or its truth: homing-eval, the
predictions, the rollouts) both decide through here:

- ``Navigation``: the position between fixes and the sea's current, fed once per sample (a
  position is valid while its fix is fresh: otherwise the NAV failsafe, thruster off);
- ``firmware_py.hold.hold_step``: the hold gate, which moves with the distance while there is a
  position and lets go without one (it judges afresh when the position returns);
- ``feed_policy``: the battery policy fed what the vehicle knows (the energy left, the distance,
  the time to T_f, the current along the line of sight, and where it stands, for the rollouts);
- ``law_command``: the law's command on the working thruster while it may drive, 0 otherwise (a
  held law starts afresh when driving resumes).

The controller core adds what only it has: arming, the modes and their events, the parameters.
"""

from __future__ import annotations

import math
from typing import Mapping, NamedTuple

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
                way: tuple[float, tuple[float, float]] | None = None, fence_margin: tuple | None = None):
    """Feed the battery-driven law (firmware_py.adaptive) what the vehicle knows now; its decision, if
    it took one. Where the vehicle stands (for the rollouts) is built only when a round starts.
    ``home``: the point homed to (the recovery point or the pickup point). ``way``: (m along the route
    flown, the point homed to) round a fence; the straight line to ``home`` without (the current's
    components are taken along the line to the point homed to). ``fence_margin``: (fence, margin m,
    index) the rollouts home round, as the avoidance does (firmware_py.planner.Standing.route); None: none."""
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
                            energy_j, time_left_s, home, fence_margin)
    return law.observe(now, energy_j, distance, time_left_s, hold_enabled, current, standing, fence_margin is not None)


def law_command(law, drive: bool, x: float, y: float, psi: float, r: float, u: float, home: tuple[float, float],
                now: float) -> tuple[float, float]:
    """(a_port, a_starboard): the law's command on the working thruster at the navigation sample's
    (x, y, psi, r, u) while it may ``drive``, else 0 (the vehicle is positively buoyant: 0 is safe);
    a held law (firmware_py.law.SampledLaw) starts afresh whenever it does not drive, so a resumed
    flight never flies a command from before the break."""
    if not drive:
        reset = getattr(law, "reset", None)
        if reset is not None:
            reset()
        return 0.0, 0.0
    return thruster_pair(law.command(x, y, psi, home[0], home[1], r, u, now), law.failed_side)


class ControlOutput(NamedTuple):
    """What a step of the controller core gave: its time, the mode, the command on each thruster, the
    lambda in use and where the vehicle stood (relative angle, distance; None without navigation)."""

    t: float
    mode: Mode
    a_port: float  # [-100, 100]
    a_stbd: float
    lam: float  # the lambda in use
    alpha: float | None  # rad, relative angle (None without navigation)
    distance: float | None  # m to the recovery point


def control_step(now: float, mode: Mode, here: Situation, params: Mapping[str, float], law, lam: float,
                 steer: tuple[float, float] | None) -> ControlOutput:
    """The controller core's command in ``mode``: the law homing to ``steer`` (the recovery point, or
    the route's next point: firmware_py.avoidance) in a driving mode (HOMING) with a navigation sample;
    0 in every other, and while ``steer`` is None (no route: hold) (law_command)."""
    nav = here.nav
    drive = nav is not None and mode in DRIVING_MODES and steer is not None
    if drive:
        a_port, a_stbd = law_command(law, True, nav.x, nav.y, nav.psi, nav.r, nav.u, steer, now)
    else:
        a_port, a_stbd = law_command(law, False, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0), now)
    return ControlOutput(now, mode, a_port, a_stbd, lam, here.alpha, here.distance)


def home_of(params: Mapping[str, float]) -> tuple[float, float]:
    """The recovery point of the parameters (FTC_HOME_X, FTC_HOME_Y)."""
    return params["FTC_HOME_X"], params["FTC_HOME_Y"]
