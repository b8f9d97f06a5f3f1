"""One control step, written once (pure; SI; time injected): a navigation sample in, a command out,
through the stages in their order. The controller core (firmware_py.controller: input handling,
commands and telemetry round it) flies it on validated input from the links; the in-process closed loop
(firmware_py.model.closed_loop: homing-eval, the avoidance study, the battery policy's rollouts) on the
plant's sensors or its truth.

=====================  ==========================================================================
 stage                  what it does (docs/controller.md "One control step, in order")
=====================  ==========================================================================
 estimate               the sample through the position estimator and the current's (``Navigation``)
 situation              where the vehicle stands from the point it homes to (the pickup point)
 law and modes          the law for the parameters (rebuilt when they change); the mode and hold
 fence verdict          the breach monitor on the estimate (firmware_py.geofence)
 policy feed            the battery policy fed the energy, the time and the way left (rollouts)
 steer                  the point homed to: the route's next point round the fence, or hold
 command                the law's command on the working thruster, and the actuator command
 next pickup            the pickup point for the steps to come, with the route budget left
=====================  ==========================================================================

What differs between those who fly it is given, by name: the law's source (the parameters' law, or a
law given whole), the energy left (a battery report, or the plant's), whether the step is paced
(lockstep) and whether the battery is empty (only a closed loop knows); a sample the link did not
deliver is a step without one. Mid-flight changes come through the same two doors: ``install_plan``
and ``set_params``.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, Protocol

from firmware_py.avoidance import PARAMS as AVOIDANCE_PARAMS
from firmware_py.avoidance import ROUTE_WORK_PER_STEP, Avoidance, route_fence
from firmware_py.fence import FenceError
from firmware_py.geo import Origin
from firmware_py.geofence import PARAMS as FENCE_PARAMS
from firmware_py.geofence import CheckedPlan, Geofence, check_point
from firmware_py.inputs import NavSample
from firmware_py.law_selector import PARAMS as LAW_PARAMS
from firmware_py.law_selector import home_of
from firmware_py.modes import PARAMS as MODE_PARAMS
from firmware_py.modes import Mode, ModeMachine
from firmware_py.navigation import PARAMS as NAVIGATION_PARAMS
from firmware_py.navigation import NavigationSettings
from firmware_py.params import ParamDef, ParamError, ParamStore
from firmware_py.pickup import PARAMS as PICKUP_PARAMS
from firmware_py.pickup import PickupChoice, pickup_predictor
from firmware_py.sea_current_estimate import PARAMS as CURRENT_PARAMS
from firmware_py.policy_report import PolicyReport
from firmware_py.step import ControlOutput, Navigation, Situation, control_output, feed_policy, idle_output, situation

#: What a navigation source whose time went back by more than FTC_NAV_TOUT is taken for.
SOURCE_RESTARTED = "Navigation time went back: source restarted"


def step_parameters() -> tuple[ParamDef, ...]:
    """The parameters a step reads itself (the controller's registry adds the service's, and those the
    parameters' law is rebuilt by: the battery policy's and its rollouts')."""
    return (*LAW_PARAMS, *MODE_PARAMS, *NAVIGATION_PARAMS, *CURRENT_PARAMS, *FENCE_PARAMS, *AVOIDANCE_PARAMS,
            *PICKUP_PARAMS)


class LawSource(Protocol):
    """Where a step's law comes from: firmware_py.law_selector.LawSelector (the parameters' law, rebuilt
    when they change) or GivenLaw (a law given whole)."""

    def get(self, params): ...

    def take_change(self) -> bool: ...

    def describe(self) -> str: ...

    def effective_lambda(self, params) -> float | None: ...

    def clock_reset(self, now: float, jump: float) -> None: ...


class ControlStep:
    """The step and what it keeps between steps: the estimators, the modes, the plan in force, the
    route, the pickup point, the battery policy's report. ``params``: read at every step (a change
    applies at once); ``laws``: the law's source; ``energy_left(now)``: J left (None: unknown), read
    only when the battery policy or the pickup judge by it; ``emit(severity, text, audit)``: what the
    step tells the operator; ``say(severity, text)``: what the route and the pickup tell (audit);
    ``origin``: the local frame's (plans in degrees); ``estimates_current``: whether the sea's current
    is estimated (FTC_CUR_TAU; a closed loop whose law and margin read none leaves it out)."""

    def __init__(self, params: ParamStore, laws: LawSource, energy_left: Callable[[float], float | None],
                 emit: Callable[..., None], say: Callable[[str, str], None], origin: Origin,
                 estimates_current: bool) -> None:
        self.params, self.laws, self.energy_left, self.emit = params, laws, energy_left, emit
        self.modes = ModeMachine(params)
        #: Where the vehicle is between position fixes (FTC_NAV_PROP, FTC_FIX_*), and the sea's current
        #: from the same stream (FTC_CUR_TAU); their settings follow the parameters.
        self.navigation = Navigation(NavigationSettings.from_params(params),
                                     params["FTC_CUR_TAU"] if estimates_current else None)
        # what the step reads of the parameters once per change (_follow): the parameter values it came
        # from, the recovery point (m) and the saturation (%)
        self._follows = self._home = self._saturation = None
        self._follow()
        #: The fence and rally points in force, and the breach verdict (firmware_py.geofence).
        self.geofence = Geofence(origin)
        #: The route round the fence that the law homes along (firmware_py.avoidance).
        self.avoidance = Avoidance(self.geofence, params, self.navigation, say)
        #: The pickup point the battery policy chose (firmware_py.pickup): the recovery point or a rally point.
        self.pickup = PickupChoice(self.geofence, params, say)
        #: What the battery policy tells the operator (firmware_py.policy_report).
        self.report = PolicyReport(emit)
        self.nav: NavSample | None = None  # the navigation sample in use (its position estimated)
        self.outlook = None  # the battery policy's last decision (what it expects), for telemetry
        #: m, local NED: the point the law homes to when it is not the recovery point (a route's, a pickup's)
        self.route_target: tuple[float, float] | None = None
        #: units, the most geometric work one step has done round the fence (the breach verdict, the route
        #: search, the leg checks, the pickup survey: firmware_py.fence.WorkMeter)
        self.route_work_max = 0
        self.output = self._idle(0.0, Mode.STANDBY, laws.effective_lambda(params))
        self.law_ok = self.preflight() is None  # the law could be built at the last step
        self._law = self._observes = self._suspend = self._channel = None  # the last law stepped, what it can do

    # -- the step ----------------------------------------------------------------

    def step(self, now: float, sample: NavSample | None, *, paced: bool, battery_empty: bool) -> ControlOutput:
        """One step at ``now``: ``sample`` through the estimators (None: none came, or the link dropped
        it: the step flies the last one, which times out to NAV_FAILSAFE), then :meth:`decide`."""
        if sample is not None:
            self.estimate(sample, now)
        return self.decide(now, paced=paced, battery_empty=battery_empty)

    def estimate(self, measured: NavSample, now: float) -> bool:
        """A valid sample (with or without a position fix) through the navigation estimators; it becomes
        the navigation sample if there is a valid position (True)."""
        params, navigation = self.params, self.navigation
        if params.values is not self._follows:
            self._follow()
        t, x, y, psi, _, u, v, _, velocities_known = measured
        last_t = navigation.position.t
        if last_t is not None and t < last_t:
            # Each source's order is checked, but ODOMETRY and LOCAL_POSITION/ATTITUDE run on clocks of
            # their own: a sample from the other one may be older than what the estimators hold.
            self.source_restarted()
        fix = (x, y) if measured.has_fix else None
        position = navigation.update(t, fix, psi, u, v, velocities_known, now)
        if position is None:  # no fix for FTC_FIX_TOUT (or none yet): where we are is not known,
            if self.nav is not None:  # though the heading stream is fine: thruster off and NAV_FAILSAFE now
                self.modes.nav_lost(f"no position fix for {params['FTC_FIX_TOUT']:g} s")
            self.nav = None
            return False
        if fix != position:
            measured = measured._replace(x=position[0], y=position[1])
        self.nav = measured
        self.modes.on_nav(now)
        return True

    def _follow(self) -> None:
        """Take again what the step reads of the parameters once per change, not every step: the
        estimators' settings, the recovery point, the saturation (a change replaces ParamStore.values)."""
        params, navigation = self.params, self.navigation
        self._follows = params.values
        navigation.position.settings = NavigationSettings.from_params(params)
        if navigation.currents is not None:
            navigation.currents.tau = params["FTC_CUR_TAU"]
        self._home = home_of(params)
        self._saturation = (params["FTC_SAT_MIN"], params["FTC_SAT_MAX"])

    def source_restarted(self) -> None:
        """The navigation source's time went back: what the estimators learnt is of another clock."""
        self.emit("NOTICE", SOURCE_RESTARTED, True)
        self.navigation.restart()

    def decide(self, now: float, *, paced: bool, battery_empty: bool) -> ControlOutput:
        """The stages after the estimate at ``now``, with the latest navigation sample. ``paced``: lockstep
        (a helper's round of rollouts keeps pace with the steps); ``battery_empty``: nothing commanded
        reaches the water (the law is not evaluated; a controller cannot know, a closed loop does)."""
        params, geofence, modes = self.params, self.geofence, self.modes
        if params.values is not self._follows:
            self._follow()
        # situation: from the point homed to (the pickup point the last step chose, or the recovery point)
        home = self._home
        point = self.pickup.point
        target = home if point is None else point
        here = situation(self.nav, target)
        # law and modes
        law = self.refresh(now, here)
        # fence verdict (nothing to judge without a zone, once the monitor is clear)
        index = geofence.index
        meter = None if index is None else index.meter  # the fence work of the step (route_work_max)
        work = 0 if meter is None else meter.units
        if index is not None or geofence.breached:
            self.watch_fence(now)
        if law is None:
            out = self.output = self._idle(now, modes.mode, self.laws.effective_lambda(params))
            return out
        if law is not self._law:  # what the law can do, and its thruster's channel, looked up once a law
            self._law, self._observes, self._suspend = law, hasattr(law, "observe"), getattr(law, "suspend", None)
            self._channel = law.failed_side.working_channel
        # policy feed, round the fence routes keep clear of
        keep = None if index is None else route_fence(geofence, params, self.navigation.estimate)
        if self._observes and modes.armed:
            self._feed(law, now, here, paced, target, keep)
        else:
            self.outlook = None  # a fixed set, or disarmed: no outlook to report
            if self._suspend is not None:
                self._suspend()
        lam = self.laws.effective_lambda(params)
        avoidance = self.avoidance
        avoidance_work = avoidance.work
        # steer and command
        try:
            out = control_output(now, modes.mode, here, self._saturation, law, self._channel, lam,
                                 self._steer(now, here, home, target), battery_empty)
        except (ArithmeticError, ValueError) as error:  # never expected: input is validated
            out = None
            reason = f"control step failed: {error}"
        else:
            reason = "non-finite thruster command"
        if out is None or not (math.isfinite(out.a_port) and math.isfinite(out.a_stbd)):
            modes.set_fault(reason)
            for event in modes.update(now):
                self.emit(event.severity, event.text, event.audit)
            out = self._idle(now, modes.mode, lam)
        self.output = out
        # next pickup: for the steps to come, with what is left of this step's work
        if self.nav is not None and (geofence.rally or self.pickup.active):
            self._choose_pickup(now, law, keep, ROUTE_WORK_PER_STEP - (avoidance.work - avoidance_work))
        if meter is not None:
            self.route_work_max = max(self.route_work_max, meter.units - work)
        return out

    def _idle(self, now: float, mode: Mode, lam: float | None) -> ControlOutput:
        """0 on both thrusters at ``now`` (no law, or a failed step)."""
        return idle_output(now, mode, lam, self.params.enum("FTC_FAIL_SIDE"), self._saturation)

    def refresh(self, now: float, here: Situation):
        """The law (None if it cannot be built: FAULT while armed) and the mode at ``now`` in ``here``."""
        laws = self.laws
        try:
            law = laws.get(self.params)
            if laws.take_change():
                self.emit("INFO", laws.describe(), True)
        except (KeyError, ValueError) as error:
            law = None
            if self.modes.armed:
                self.modes.set_fault(f"no usable law: {error}")
        self.law_ok = law is not None
        events = self.modes.update(now, here.distance)
        if events:
            for event in events:
                self.emit(event.severity, event.text, event.audit)
        return law

    def watch_fence(self, now: float) -> None:
        """The breach verdict on the estimate in use (held while navigation is not valid)."""
        params, nav = self.params, self.nav
        valid = nav is not None and self.modes.nav_valid(now)
        said = self.geofence.update(now, (nav.x, nav.y) if valid else None, bool(params["FTC_FENCE_EN"]),
                                    params["FTC_FENCE_DEB"])
        if said is not None:
            self.emit("CRITICAL" if self.geofence.breached else "NOTICE", said, True)

    def _feed(self, law, now: float, here: Situation, paced: bool, target: tuple[float, float], keep) -> None:
        """Feed the battery-driven law (FTC_LAMBDA = -1; armed); tell what it decides."""
        before, coasting = law.lam, law.coasting
        if law.planner is not None:  # lockstep: a helper's round keeps pace with the steps
            law.planner.paced = paced
        nav = here.nav
        way = None if nav is None else self.avoidance.way(nav.x, nav.y)
        decision = feed_policy(law, now, self.energy_left(now), here, self.time_left(now),
                               bool(self.params["FTC_HOLD_EN"]), self.modes.hold, self.navigation, target, way, keep)
        self.report.rollouts(law)
        if decision is None:
            return
        self.outlook = decision
        self.report.decision(now, law, before, coasting, decision)

    def _steer(self, now: float, here: Situation, home: tuple[float, float],
               target: tuple[float, float]) -> tuple[float, float] | None:
        """The point the law homes to: ``target`` (the recovery point or the pickup point), or the route's
        next point round the fence (None: hold, no route)."""
        nav, avoidance = here.nav, self.avoidance
        self.route_target = None if target == home else target
        if nav is None or (self.geofence.index is None and not avoidance.active):
            return target
        steer = avoidance.steer(now, nav.x, nav.y, target)
        if avoidance.route is not None or avoidance.refuge is not None:
            self.route_target = steer
        return steer

    def _choose_pickup(self, now: float, law, keep, budget: int) -> None:
        """The pickup point for the steps to come (firmware_py.pickup; with rally points, or a choice kept):
        judged by the battery policy's predictions while armed; the recovery point otherwise. ``budget``:
        the units of work the survey may spend (what the avoidance left of this step's)."""
        nav, params = self.nav, self.params
        policy = getattr(law, "policy", None) if self.modes.armed else None
        predict = None if policy is None else pickup_predictor(
            policy, self.energy_left(now), self.time_left(now), bool(params["FTC_HOLD_EN"]),
            self.navigation.estimate, nav.x, nav.y, keep is not None)
        self.pickup.update(now, nav.x, nav.y, predict, keep, max(budget, 0))

    def time_left(self, now: float) -> float:
        """s to the pickup horizon T_f (FTC_TF from arming)."""
        armed_at = self.modes.armed_at if self.modes.armed_at is not None else now
        return self.params["FTC_TF"] - (now - armed_at)

    # -- arming, the clock -------------------------------------------------------

    def preflight(self) -> str | None:
        """Why no law can be built now (None if it can)."""
        try:
            self.laws.get(self.params)
        except (KeyError, ValueError) as error:
            return str(error)
        return None

    def arm(self, now: float, holding: bool = False) -> None:
        """Armed at ``now`` (``holding``: inside the hold gate already, firmware_py.modes)."""
        self.modes.arm(now, holding)

    def disarm(self, now: float) -> None:
        self.modes.disarm(now)
        self.report.reset()
        self.outlook = None  # the policy expects nothing of a disarmed vehicle

    def update_mode(self, now: float) -> None:
        """The law and the mode at ``now`` between steps (after a command), judged from the recovery point."""
        self.refresh(now, situation(self.nav, home_of(self.params)))

    def clock_reset(self, now: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s`` to ``now``: every timer stamped on the clock before."""
        self.modes.clock_reset(now)
        self.laws.clock_reset(now, jump_s)
        self.report.clock_reset()
        self.pickup.clock_reset(now, jump_s)
        self.avoidance.clock_reset(now, jump_s)

    # -- mid-flight changes ------------------------------------------------------

    def install_plan(self, checked: CheckedPlan, now: float) -> None:
        """Put a checked plan (firmware_py.geofence.Geofence.check, check_local) in force at ``now``; the
        recovery point is judged again against it (it may have moved since), FenceError and nothing
        changed if it is not allowed. Said (INFO), and the breach verdict judged on the new zones."""
        check_point(checked.index, *home_of(self.params), "the recovery point (moved while the fence was checked)")
        self.geofence.install(checked)
        fence = checked.fence
        self.emit("INFO", f"Fence: {len(fence.polygons)} polygon(s), {len(fence.circles)} circle(s), "
                          f"{len(checked.rally)} rally point(s) in force", True)
        self.watch_fence(now)

    def set_params(self, changes: Mapping[str, float]) -> None:
        """Validate and apply ``changes`` (ParamError, and nothing changed, if rejected): the recovery point
        stays outside every zone in force."""
        params = self.params
        if "FTC_HOME_X" in changes or "FTC_HOME_Y" in changes:
            try:
                self.geofence.check_home(changes.get("FTC_HOME_X", params["FTC_HOME_X"]),
                                         changes.get("FTC_HOME_Y", params["FTC_HOME_Y"]))
            except FenceError as error:
                raise ParamError(str(error)) from None
        params.update(changes)
