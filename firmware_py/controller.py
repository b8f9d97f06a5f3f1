"""The controller core: modes + validated input + control step + commands.

Pure: no sockets, no clock (every method takes ``now``, seconds on the
controller clock), no file I/O (persistence is injected as callbacks). The
service feeds it SI input from firmware_py.mavlink and sends what it computes.

Command methods return a MAV_RESULT name without the prefix (ACCEPTED,
TEMPORARILY_REJECTED, DENIED, FAILED); what an operator must hear about is
queued as :class:`~firmware_py.modes.Event` in ``events``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Iterator, Mapping

from firmware_py.avoidance import ROUTE_WORK_PER_STEP, Avoidance, margin_for
from firmware_py.battery_monitor import BatteryCheckSettings, BatteryMonitor
from firmware_py.coefficients import CoefficientTable
from firmware_py.fence import FenceError
from firmware_py.geo import Origin, to_local
from firmware_py.geofence import Geofence, check_point
from firmware_py.inputs import (
    BAD_FRAME,
    DROP_REASONS,
    IMPLAUSIBLE,
    MALFORMED,
    NON_FINITE,
    OUT_OF_RANGE,
    STALE,
    UNEXPECTED_SYSTEM,
    UNSIGNED,
    Attitude,
    Battery,
    LocalPosition,
    NavFuser,
    NavSample,
    Odometry,
    SampleOrder,
    check_battery,
    check_odometry,
)
from firmware_py.law_selector import LawSelector
from firmware_py.modes import MODE_STATUS, Event, Mode, ModeMachine
from firmware_py.navigation import NavigationSettings
from firmware_py.params import ParamError, ParamStore
from firmware_py.persistence import Persistence
from firmware_py.pickup import PickupChoice, pickup_predictor
from firmware_py.plan_file import Plan
from firmware_py.planner import RolloutModel, RolloutPlanner
from firmware_py.policy import usable_energy
from firmware_py.policy_report import PolicyReport
from firmware_py.sea_current_estimate import (
    CurrentEstimate,
)
from firmware_py.status import Status
from firmware_py.step import (
    ControlOutput,
    Navigation,
    Situation,
    control_step,
    feed_policy,
    home_of,
    situation,
)

#: NAMED_VALUE_INT names of the drop counters (at most 10 characters).
COUNTER_NAMES = {
    NON_FINITE: "DROP_NAN",
    OUT_OF_RANGE: "DROP_RNG",
    BAD_FRAME: "DROP_FRM",
    UNEXPECTED_SYSTEM: "DROP_SYS",
    UNSIGNED: "DROP_SIG",
    STALE: "DROP_STL",
    MALFORMED: "DROP_BAD",
    IMPLAUSIBLE: "DROP_BAT",
}
#: What a navigation source whose time went back by more than FTC_NAV_TOUT is taken for.
SOURCE_RESTARTED = "Navigation time went back: source restarted"
#: BATTERY_STATUS older than this (s) is reported unhealthy.
BATTERY_TIMEOUT = 10.0


class Controller:
    def __init__(self, params: ParamStore, table: CoefficientTable, default_lambda: float,
                 origin: Origin, *, persist_params: Callable[[ParamStore], None] | None = None,
                 persist_armed: Callable[[bool], None] | None = None, saved_armed: bool | None = None,
                 mark_unsaved: Callable[[str], None] | None = None,
                 persist_plan: Callable[[Plan], None] | None = None,
                 rollouts: Callable[[Mapping[str, float], float, float], RolloutModel] | None = None,
                 planners: Callable[..., RolloutPlanner] = RolloutPlanner) -> None:
        self.params = params
        self.modes = ModeMachine(params)
        self.laws = LawSelector(table, default_lambda, rollouts, planners)
        self.origin = origin
        #: The armed state, the parameters and the restart marker (firmware_py.persistence).
        self.persistence = Persistence(self.emit, persist_params, persist_armed, mark_unsaved, saved_armed,
                                       persist_plan)
        #: The fence and rally points in force, and the breach verdict (firmware_py.geofence).
        self.geofence = Geofence(origin)
        #: The route round the fence that the law homes along (firmware_py.avoidance), and its point now.
        self.avoidance = Avoidance()
        #: The pickup point the battery policy chose (firmware_py.pickup): the recovery point or a rally point.
        self.pickup = PickupChoice()
        self.route_target: tuple[float, float] | None = None
        self.route_work_max = 0  # the most fence work in one step (Status.route_work_max)
        #: What the battery policy tells the operator (firmware_py.policy_report).
        self.report = PolicyReport(self.emit)
        self.nav: NavSample | None = None
        #: The battery state believed (firmware_py.battery_monitor judges each report).
        self.battery_monitor = BatteryMonitor(BatteryCheckSettings.from_params(params))
        self.drops = dict.fromkeys(DROP_REASONS, 0)
        self.events: list[Event] = []
        self.order = SampleOrder()
        self.fuser = NavFuser()
        self.clock: float | None = None
        #: Where the vehicle is between position fixes (FTC_NAV_PROP, FTC_FIX_*), and the sea's
        #: current from the same stream (FTC_CUR_TAU); their settings follow the parameters.
        self.navigation = Navigation(NavigationSettings.from_params(params), params["FTC_CUR_TAU"])
        self._estimators_follow = params.values  # the parameter values their settings came from
        self.outlook = None  # the battery policy's last decision (what it expects), for telemetry
        self.output = ControlOutput(0.0, Mode.STANDBY, 0.0, 0.0, self.laws.effective_lambda(params), None, None)
        self.law_ok = self.preflight() is None  # the law could be built at the last step
        #: The snapshot the ground-station side reads (firmware_py.status), published after each step
        #: and each command.
        self.status: Status = self.publish(0.0)

    # -- events and counters ---------------------------------------------------

    def emit(self, severity: str, text: str, audit: bool = False) -> None:
        """Queue an event; ``audit``: something that took effect (never held back, see Event)."""
        self.events.append(Event(severity, text, audit))

    def take_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events

    def drop(self, reason: str) -> None:
        self.drops[reason] += 1

    def counter_values(self) -> Iterator[tuple[str, int]]:
        for reason, count in self.drops.items():
            yield COUNTER_NAMES[reason], count

    # -- input -----------------------------------------------------------------

    def on_input(self, item: Odometry | LocalPosition | Attitude | Battery, now: float) -> bool:
        """Take one plant input (SI) at ``now``: validated, and counted if dropped. True if it
        became the navigation sample (a valid ODOMETRY, or the half that completed a
        LOCAL_POSITION_NED + ATTITUDE pair)."""
        return self._INPUTS[type(item)](self, item, now)

    @property
    def current_estimate(self) -> CurrentEstimate | None:
        """The sea's current as estimated from the navigation stream (None before a sample)."""
        return self.navigation.estimate

    def _accept(self, measured: NavSample, now: float) -> bool:
        """A valid sample (with or without a position fix) through the navigation estimators
        (firmware_py.step.Navigation); it becomes the navigation sample if there is a valid position."""
        params, navigation = self.params, self.navigation
        if params.values is not self._estimators_follow:  # a parameter changed (ParamStore replaces values)
            self._estimators_follow = params.values
            navigation.position.settings = NavigationSettings.from_params(params)
            navigation.currents.tau = params["FTC_CUR_TAU"]
            self.battery_monitor.settings = BatteryCheckSettings.from_params(params)
        last_t = navigation.position.t
        if last_t is not None and measured.t < last_t:
            # Each source's order is checked, but ODOMETRY and LOCAL_POSITION/ATTITUDE run on clocks of
            # their own: a sample from the other one may be older than what the estimators hold.
            self._source_restarted()
        fix = (measured.x, measured.y) if measured.has_fix else None
        position = navigation.update(measured.t, fix, measured.psi, measured.u, measured.v, measured.velocities_known,
                                     now)
        if position is None:  # no fix for FTC_FIX_TOUT (or none yet): where we are is not known,
            if self.nav is not None:  # though the heading stream is fine: thruster off and NAV_FAILSAFE now
                self.modes.nav_lost(f"no position fix for {params['FTC_FIX_TOUT']:g} s")
            self.nav = None
            return False
        if fix != position:
            measured = dataclasses.replace(measured, x=position[0], y=position[1])
        self.nav = measured
        self.modes.on_nav(now)
        return True

    def _source_restarted(self) -> None:
        """The navigation source's time went back: what the estimators learnt is of another clock."""
        self.emit("NOTICE", SOURCE_RESTARTED, audit=True)
        self.navigation.restart()

    def _on_odometry(self, odo: Odometry, now: float) -> bool:
        sample = check_odometry(odo)
        if isinstance(sample, str):
            self.drops[sample] += 1
            return False
        order = self.order.check(sample.t, self.params["FTC_NAV_TOUT"])
        if order == STALE:
            self.drops[STALE] += 1
            return False
        if order == "reset":
            self._source_restarted()
        return self._accept(sample, now)

    def _fused(self, result: NavSample | str | None, now: float) -> bool:
        if self.fuser.restarted:
            self._source_restarted()
        if isinstance(result, str):
            self.drops[result] += 1
            return False
        return result is not None and self._accept(result, now)

    def _on_local_position(self, position: LocalPosition, now: float) -> bool:
        fused = self.fuser.on_position(position.t, position.x, position.y, position.z, position.vx, position.vy,
                                       self.params["FTC_NAV_TOUT"])
        return self._fused(fused, now)

    def _on_attitude(self, attitude: Attitude, now: float) -> bool:
        fused = self.fuser.on_attitude(attitude.t, attitude.yaw, attitude.yawspeed, self.params["FTC_NAV_TOUT"])
        return self._fused(fused, now)

    def _on_battery(self, report: Battery, now: float) -> bool:
        battery, bad = check_battery(report.voltage, report.current, report.remaining, report.energy_consumed,
                                     report.charge_consumed)
        if bad:
            self.drops[OUT_OF_RANGE] += 1
        monitor = self.battery_monitor
        if not monitor.report(now, battery, self.params["FTC_BATT_J"]):
            self.drops[IMPLAUSIBLE] += 1
        notice = monitor.take_notice()
        while notice is not None:
            self.emit(*notice, audit=True)
            notice = monitor.take_notice()
        return False

    @property
    def battery(self) -> Battery:
        """The battery state believed (the last plausible report)."""
        return self.battery_monitor.battery

    @property
    def battery_time(self) -> float | None:
        """When the believed battery state was reported (controller clock; None: never)."""
        return self.battery_monitor.time

    #: The handler of each input type (on_input).
    _INPUTS = {Odometry: _on_odometry, LocalPosition: _on_local_position, Attitude: _on_attitude,
               Battery: _on_battery}

    def battery_fresh(self, now: float) -> bool:
        return self.battery_time is not None and now - self.battery_time <= BATTERY_TIMEOUT

    # -- stepping --------------------------------------------------------------

    def advance(self, now: float) -> None:
        """Move the clock to ``now``; a jump back beyond the nav timeout is a clock reset."""
        if self.clock is not None and now < self.clock - self.params["FTC_NAV_TOUT"]:
            self.modes.clock_reset(now)
            self.laws.clock_reset(now, now - self.clock)
            self.battery_monitor.reset_clock()
            self.report.clock_reset()
            self.pickup.clock_reset(now, now - self.clock)
            self.avoidance.clock_reset(now, now - self.clock)
            self.emit("NOTICE", f"Clock went back from {self.clock:.1f} s to {now:.1f} s: timers reset",
                      audit=True)
        self.clock = now

    def _refresh(self, now: float, here: Situation):
        """Update the mode at ``now`` in the situation ``here``; returns the law (None if it
        cannot be built)."""
        try:
            law = self.laws.get(self.params)
            if self.laws.take_change():
                self.emit("INFO", self.laws.describe(), audit=True)
        except (KeyError, ValueError) as error:
            law = None
            if self.modes.armed:
                self.modes.set_fault(f"no usable law: {error}")
        self.law_ok = law is not None
        self.events.extend(self.modes.update(now, here.distance))
        return law

    # -- battery policy --------------------------------------------------------

    def energy_left(self, now: float) -> float | None:
        """Usable energy left (J) from a fresh BATTERY_STATUS and FTC_BATT_J; None if unknown."""
        if not self.battery_fresh(now):
            return None
        return usable_energy(self.battery.remaining, self.battery.energy_consumed, self.params["FTC_BATT_J"])

    def _observe(self, law, now: float, here: Situation, paced: bool) -> None:
        """Feed the battery-driven law (FTC_LAMBDA = -1) while armed; announce what it decides."""
        if not (self.modes.armed and hasattr(law, "observe")):
            self.outlook = None  # a fixed set, or disarmed: no outlook to report
            if hasattr(law, "suspend"):
                law.suspend()
            return
        time_left = self.time_left(now)
        before, coasting = law.lam, law.coasting
        if law.planner is not None:  # lockstep: a helper's round keeps pace with the steps
            law.planner.paced = paced
        way = None if here.nav is None else self.avoidance.way(here.nav.x, here.nav.y)
        decision = feed_policy(law, now, self.energy_left(now), here, time_left, bool(self.params["FTC_HOLD_EN"]),
                               self.modes.hold, self.navigation, self.pickup.target(home_of(self.params)), way,
                               self._fence_margin())
        self.report.rollouts(law)
        if decision is None:
            return
        self.outlook = decision
        self.report.decision(now, law, before, coasting, decision)

    def time_left(self, now: float) -> float:
        """s to the pickup horizon T_f (FTC_TF from arming)."""
        armed_at = self.modes.armed_at if self.modes.armed_at is not None else now
        return self.params["FTC_TF"] - (now - armed_at)

    def _fence_margin(self) -> tuple | None:
        """(fence, margin m, index) that routes keep now while avoidance is on with a fence; else None."""
        geofence = self.geofence
        if geofence.index is None or not self.params["FTC_OA_EN"]:
            return None
        return geofence.fence, margin_for(self.params, self.navigation.estimate), geofence.index

    def _choose_pickup(self, now: float, law, budget: int) -> None:
        """The pickup point for the steps to come (firmware_py.pickup): judged by the battery policy's
        predictions while armed with rally points; the recovery point otherwise."""
        nav, params = self.nav, self.params
        if nav is None or not (self.geofence.rally or self.pickup.active):
            return  # no rally points: nothing to choose (the open-water step stays as it was)
        policy = getattr(law, "policy", None) if self.modes.armed else None
        geofence = self.geofence
        fence_margin = self._fence_margin()
        predict = None if policy is None else pickup_predictor(
            policy, self.energy_left(now), self.time_left(now), bool(params["FTC_HOLD_EN"]),
            self.navigation.estimate, nav.x, nav.y, fence_margin is not None)
        setup = None if fence_margin is None else (geofence.fence, geofence.index, fence_margin[1])
        self.pickup.update(now, nav.x, nav.y, home_of(params), geofence.rally, params, predict, setup, max(budget, 0),
                           lambda severity, text: self.emit(severity, text, audit=True))

    @property
    def energy_critical(self) -> bool:
        """No coefficient set fits the energy left (a verdict that has held ENERGY_VERDICT_S)."""
        return self.report.energy_critical

    def publish(self, now: float | None = None) -> Status:
        """Publish (and return) the status snapshot at ``now`` (default: the controller clock)."""
        if now is None:
            now = self.clock if self.clock is not None else 0.0
        params, modes = self.params, self.modes
        self.status = Status(
            now, modes.mode, modes.armed, self.system_status, self.nav if modes.nav_valid(now) else None,
            self.output, self.battery, self.battery_time is not None, self.battery_fresh(now), self.law_ok,
            tuple(self.counter_values()), self.drops[MALFORMED], self.current_estimate, self.outlook,
            home_of(params), (params["FTC_SAT_MIN"], params["FTC_SAT_MAX"]),
            params.enum("FTC_FAIL_SIDE").working_channel, self.geofence.report(bool(params["FTC_FENCE_EN"])),
            self.route_target, self.route_work_max)
        return self.status

    @property
    def system_status(self) -> str:
        """MODE_STATUS of the mode, raised to CRITICAL while no coefficient set fits the battery."""
        status = MODE_STATUS[self.modes.mode]
        if (self.energy_critical or self.avoidance.no_route) and self.modes.armed and status == "ACTIVE":
            return "CRITICAL"
        return status

    def use_planners(self, planners: Callable[..., RolloutPlanner]) -> None:
        """Run the battery policy's rounds of rollouts with ``planners`` (the service's: a helper
        process); laws built from now on use them."""
        self.close()
        self.laws.planners, self.laws.key = planners, None

    def close(self) -> None:
        """Stop what the core started (the battery policy's rollout helper)."""
        close = getattr(self.laws.planners, "close", None)
        if close is not None:
            close()

    def step(self, now: float) -> ControlOutput:
        """One control step at ``now`` with the latest navigation sample."""
        self.advance(now)
        return self._step(now, paced=False)

    def lockstep(self, odo: Odometry) -> ControlOutput:
        """Lockstep: the ODOMETRY's time is the clock; exactly one output per call,
        from this sample if it is valid, else from the last valid one (which may
        have timed out: NAV_FAILSAFE)."""
        now = odo.t
        self.advance(now)
        self.on_input(odo, now)
        return self._step(now, paced=True)

    def _step(self, now: float, paced: bool) -> ControlOutput:
        """The step at ``now`` (the clock already there): the situation once, then the mode,
        the battery policy and the law in it."""
        here = situation(self.nav, self.pickup.target(home_of(self.params)))
        law = self._refresh(now, here)
        meter = None if self.geofence.index is None else self.geofence.index.meter
        work = 0 if meter is None else meter.units
        self._watch_fence(now)
        if law is not None:
            self._observe(law, now, here, paced)
        mode = self.modes.mode
        lam = self.laws.effective_lambda(self.params)
        if law is None:
            out = ControlOutput(now, mode, 0.0, 0.0, lam, None, None)
        else:
            avoidance_work = self.avoidance.work
            try:
                out = control_step(now, mode, here, self.params, law, lam, self._steer(now, here))
            except (ArithmeticError, ValueError) as error:  # never expected: input is validated
                out = None
                reason = f"control step failed: {error}"
            else:
                reason = "non-finite thruster command"
            if out is None or not (math.isfinite(out.a_port) and math.isfinite(out.a_stbd)):
                self.modes.set_fault(reason)
                self.events.extend(self.modes.update(now))
                out = ControlOutput(now, self.modes.mode, 0.0, 0.0, lam, None, None)
            # for the steps to come, with what is left of this step's work
            self._choose_pickup(now, law, ROUTE_WORK_PER_STEP - (self.avoidance.work - avoidance_work))
        if meter is not None:
            self.route_work_max = max(self.route_work_max, meter.units - work)
        self.output = out
        self.publish(now)
        return out

    def _steer(self, now: float, here: Situation) -> tuple[float, float] | None:
        """The point the law homes to: the recovery point, or the route's next point round the fence
        (None: hold, no route)."""
        home = home_of(self.params)
        target = self.pickup.target(home)
        nav, geofence = here.nav, self.geofence
        self.route_target = None if target == home else target
        if nav is None or (geofence.index is None and not self.avoidance.active):
            return target
        steer = self.avoidance.steer(now, geofence.fence, geofence.index, nav.x, nav.y, target, geofence.rally,
                                     self.params, lambda severity, text: self.emit(severity, text, audit=True),
                                     self.navigation.estimate, "recovery point" if target == home else "pickup point",
                                     home)
        if self.avoidance.route is not None or self.avoidance.refuge is not None:
            self.route_target = steer
        return steer

    def _watch_fence(self, now: float) -> None:
        """The breach verdict on the estimate in use (held while navigation is not valid)."""
        params = self.params
        valid = self.nav is not None and self.modes.nav_valid(now)
        said = self.geofence.update(now, (self.nav.x, self.nav.y) if valid else None, bool(params["FTC_FENCE_EN"]),
                                    params["FTC_FENCE_DEB"])
        if said is not None:
            self.emit("CRITICAL" if self.geofence.breached else "NOTICE", said, audit=True)

    # -- the fence and rally points --------------------------------------------

    def replace_plan(self, plan: Plan) -> None:
        """Put the fence and rally points of ``plan`` in force and keep them (a save that fails is said
        and retried, like a parameter change); FenceError (one line) and nothing changed if the plan
        may not replace the one in force (firmware_py.geofence)."""
        self.install_plan(plan, self.check_plan(plan))

    def check_plan(self, plan: Plan) -> tuple:
        """What ``plan`` is in the local frame, checked against the recovery point now (FenceError if it
        may not be put in force). The costly part of a replacement (its index), and the only part that
        may run off the control loop (firmware_py.mavlink.mission runs it in a thread)."""
        return self.geofence.check(plan, home_of(self.params))

    def install_plan(self, plan: Plan, checked: tuple) -> None:
        """Put ``plan`` in force with what :meth:`check_plan` gave; the recovery point is judged again
        against it (it may have moved since), FenceError and nothing changed if it is not allowed."""
        check_point(checked[1], *home_of(self.params), "the recovery point (moved while the fence was checked)")
        self.geofence.install(plan, checked)
        fence = plan.fence
        self.emit("INFO", f"Fence: {len(fence.polygons)} polygon(s), {len(fence.circles)} circle(s), "
                          f"{len(plan.rally)} rally point(s) in force", audit=True)
        self.persistence.save_plan(plan)
        self._watch_fence(self.clock if self.clock is not None else 0.0)

    def set_fence_enabled(self, enabled: bool) -> str:
        """MAV_CMD_DO_FENCE_ENABLE: FTC_FENCE_EN."""
        return "ACCEPTED" if self.set_param("FTC_FENCE_EN", 1 if enabled else 0) else "DENIED"

    # -- commands --------------------------------------------------------------

    def preflight(self) -> str | None:
        """Why the controller cannot arm (None if it can)."""
        try:
            self.laws.get(self.params)
        except (KeyError, ValueError) as error:
            return str(error)
        return None

    def arm(self, now: float, resume: bool = False) -> str:
        if self.modes.armed:
            return "ACCEPTED"
        problem = self.preflight()
        if problem is not None:
            self.emit("WARNING", f"Arming denied: {problem}")
            return "DENIED"
        self.modes.arm(now)
        if resume:
            self.emit("NOTICE", "Resuming homing after a restart (was armed)", audit=True)
        else:
            self.emit("INFO", "Armed", audit=True)
            self.persistence.save_armed(True)
        self._refresh(now, situation(self.nav, home_of(self.params)))
        return "ACCEPTED"

    def resume(self, now: float) -> bool:
        """After an unexpected restart whose persisted state is armed: resume homing, but only
        if that state can still be written (firmware_py.persistence). True if resumed."""
        return self.persistence.resume_allowed() and self.arm(now, resume=True) == "ACCEPTED"

    def restarted_by_watchdog(self, was_armed: bool, resumed: bool) -> None:
        """Say that the service manager's watchdog ended the last run (its control loop had stalled: no
        ping for WatchdogSec) and restarted it: CRITICAL if it was armed, with whether homing resumed
        (under FTC_RESUME 1 only, and only if the checks of a resume passed, each said by its own text)."""
        text = "Restarted by the watchdog: the control loop had stalled"
        if not was_armed:
            self.emit("WARNING", text, audit=True)
        elif resumed:
            self.emit("CRITICAL", f"{text} while armed; homing resumed (FTC_RESUME 1)")
        elif not self.params["FTC_RESUME"]:
            self.emit("CRITICAL", f"{text} while armed; not resumed (FTC_RESUME 0)")
        else:
            self.emit("CRITICAL", f"{text} while armed; homing not resumed")

    def disarm(self, now: float) -> str:
        was_armed = self.modes.armed
        self.modes.disarm(now)
        self.report.reset()
        self.outlook = None  # the policy expects nothing of a disarmed vehicle
        self.persistence.save_armed(False)
        if was_armed:
            self.emit("INFO", "Disarmed", audit=True)
        self._refresh(now, situation(self.nav, home_of(self.params)))
        return "ACCEPTED"

    def retry_saving(self) -> None:
        """Try again to save what could not be saved (the service calls this every second)."""
        self.persistence.retry(self.modes.armed, self.params)

    def unsaved_before_restart(self, was_armed: bool, what: str = "parameters") -> None:
        """The last run's restart marker survived its end, saying ``what`` was not saved (firmware_py.persistence)."""
        self.persistence.unsaved_before_restart(was_armed, what)

    def set_mode(self, custom_mode: int, now: float) -> str:
        if custom_mode == Mode.STANDBY:
            return self.disarm(now)
        if custom_mode == Mode.HOMING:
            if not self.modes.armed:
                self.emit("WARNING", "HOMING denied: arm first (arming starts homing)")
                return "DENIED"
            if self.modes.mode in (Mode.HOMING, Mode.NAV_FAILSAFE):
                return "ACCEPTED"
            self.emit("WARNING", f"HOMING denied in {self.modes.mode.name}")
            return "DENIED"
        if custom_mode in (Mode.NAV_FAILSAFE, Mode.HOLD, Mode.FAULT):
            self.emit("WARNING", f"Mode {Mode(custom_mode).name} is entered automatically only")
        else:
            self.emit("WARNING", f"Unknown custom mode {custom_mode}")
        return "DENIED"

    def _store(self, changes: dict[str, float]) -> None:
        """Validate and apply ``changes``; persisted only if a value changed (a change that cannot be
        saved stays in force: firmware_py.persistence)."""
        before = self.params.values
        if "FTC_HOME_X" in changes or "FTC_HOME_Y" in changes:  # the recovery point stays outside every zone
            try:
                self.geofence.check_home(changes.get("FTC_HOME_X", before["FTC_HOME_X"]),
                                         changes.get("FTC_HOME_Y", before["FTC_HOME_Y"]))
            except FenceError as error:
                raise ParamError(str(error)) from None
        self.params.update(changes)
        if self.params.values != before:
            self.persistence.save_params(self.params)

    def set_param(self, name: str, value: float) -> bool:
        """Validate and apply a parameter change (persisted); False if rejected."""
        old = self.params[name]
        try:
            self._store({name: value})
        except ParamError as error:
            self.emit("WARNING", f"{name}={value:g} rejected: {error}")
            return False
        new = self.params[name]
        if new != old:
            self.emit("INFO", f"Parameter {name} = {new:g}", audit=True)
        return True

    def set_home(self, x: float, y: float) -> str:
        """The recovery point (m, local NED): FTC_HOME_X, FTC_HOME_Y."""
        try:
            self._store({"FTC_HOME_X": x, "FTC_HOME_Y": y})
        except ParamError as error:
            self.emit("WARNING", f"Recovery point rejected: {error}")
            return "DENIED"
        self.emit("INFO", f"Recovery point x={self.params['FTC_HOME_X']:.1f} m, y={self.params['FTC_HOME_Y']:.1f} m",
                  audit=True)
        return "ACCEPTED"

    def set_home_here(self, now: float) -> str:
        if self.nav is None or not self.modes.nav_valid(now):
            self.emit("WARNING", "Recovery point not set: no valid navigation")
            return "TEMPORARILY_REJECTED"
        return self.set_home(self.nav.x, self.nav.y)

    def set_home_global(self, lat_deg: float, lon_deg: float) -> str:
        if not (math.isfinite(lat_deg) and math.isfinite(lon_deg) and abs(lat_deg) <= 90.0 and abs(lon_deg) <= 180.0):
            self.emit("WARNING", f"Recovery point rejected: lat={lat_deg!r}, lon={lon_deg!r}")
            return "DENIED"
        return self.set_home(*to_local(lat_deg, lon_deg, self.origin))
