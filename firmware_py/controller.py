"""The controller core: validated input, commands and the published status round the control step
(firmware_py.control_step, which every evaluator flies too).

Pure: no sockets, no clock (every method takes ``now``, seconds on the
controller clock), no file I/O (persistence is injected as callbacks). The
service feeds it SI input from firmware_py.mavlink and sends what it computes.

Command methods return a MAV_RESULT name without the prefix (ACCEPTED,
TEMPORARILY_REJECTED, DENIED, FAILED); what an operator must hear about is
queued as :class:`~firmware_py.modes.Event` in ``events``.
"""

from __future__ import annotations

import math
from typing import Callable, Iterator, Mapping

from firmware_py.battery_monitor import BatteryCheckSettings, BatteryMonitor
from firmware_py.coefficients import CoefficientTable
from firmware_py.control_step import ControlStep
from firmware_py.geo import Origin, to_local
from firmware_py.geofence import CheckedPlan, Geofence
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
from firmware_py.law_selector import LawSelector, home_of
from firmware_py.modes import MODE_STATUS, Event, Mode, ModeMachine
from firmware_py.params import ParamError, ParamStore
from firmware_py.persistence import Persistence
from firmware_py.plan_file import Plan
from firmware_py.planner import RolloutModel, RolloutPlanner
from firmware_py.policy import usable_energy
from firmware_py.sea_current_estimate import CurrentEstimate
from firmware_py.status import Status
from firmware_py.step import ControlOutput, Navigation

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
        self.origin = origin
        self.events: list[Event] = []
        #: The armed state, the parameters and the restart marker (firmware_py.persistence).
        self.persistence = Persistence(self.emit, persist_params, persist_armed, mark_unsaved, saved_armed,
                                       persist_plan)
        #: The battery state believed (firmware_py.battery_monitor judges each report).
        self.battery_monitor = BatteryMonitor(BatteryCheckSettings.from_params(params))
        self._battery_follows = params.values  # the parameter values its settings came from
        #: The control step (firmware_py.control_step): the modes, the estimators, the fence in force, the
        #: route, the pickup point and the battery policy, fed from here.
        self.control = ControlStep(params, LawSelector(table, default_lambda, rollouts, planners), self.energy_left,
                                   self.emit, self._say, origin, estimates_current=True)
        self.drops = dict.fromkeys(DROP_REASONS, 0)
        self.order = SampleOrder()
        self.fuser = NavFuser()
        self.clock: float | None = None
        #: The snapshot the ground-station side reads (firmware_py.status), published after each step
        #: and each command.
        self.status: Status = self.publish(0.0)

    # -- the step's parts the service and the ground-station side read ---------

    @property
    def modes(self) -> ModeMachine:
        return self.control.modes

    @property
    def laws(self) -> LawSelector:
        return self.control.laws

    @property
    def geofence(self) -> Geofence:
        """The fence and rally points in force, and the breach verdict (firmware_py.geofence)."""
        return self.control.geofence

    @property
    def navigation(self) -> Navigation:
        return self.control.navigation

    @property
    def nav(self) -> NavSample | None:
        """The navigation sample in use (None: no valid position)."""
        return self.control.nav

    @property
    def output(self) -> ControlOutput:
        """The last step's."""
        return self.control.output

    # -- events and counters ---------------------------------------------------

    def emit(self, severity: str, text: str, audit: bool = False) -> None:
        """Queue an event; ``audit``: something that took effect (never held back, see Event)."""
        self.events.append(Event(severity, text, audit))

    def _say(self, severity: str, text: str) -> None:
        """What the route and the pickup tell the operator (it took effect)."""
        self.events.append(Event(severity, text, True))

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
            self.control.source_restarted()
        return self.control.estimate(sample, now)

    def _fused(self, result: NavSample | str | None, now: float) -> bool:
        if self.fuser.restarted:
            self.control.source_restarted()
        if isinstance(result, str):
            self.drops[result] += 1
            return False
        return result is not None and self.control.estimate(result, now)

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
        if self.params.values is not self._battery_follows:  # a parameter changed (ParamStore replaces values)
            self._battery_follows = self.params.values
            monitor.settings = BatteryCheckSettings.from_params(self.params)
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
            self.control.clock_reset(now, now - self.clock)
            self.battery_monitor.reset_clock()
            self.emit("NOTICE", f"Clock went back from {self.clock:.1f} s to {now:.1f} s: timers reset",
                      audit=True)
        self.clock = now

    # -- battery policy --------------------------------------------------------

    def energy_left(self, now: float) -> float | None:
        """Usable energy left (J) from a fresh BATTERY_STATUS and FTC_BATT_J; None if unknown."""
        if not self.battery_fresh(now):
            return None
        return usable_energy(self.battery.remaining, self.battery.energy_consumed, self.params["FTC_BATT_J"])

    @property
    def energy_critical(self) -> bool:
        """No coefficient set fits the energy left (a verdict that has held ENERGY_VERDICT_S)."""
        return self.control.report.energy_critical

    def publish(self, now: float | None = None) -> Status:
        """Publish (and return) the status snapshot at ``now`` (default: the controller clock)."""
        if now is None:
            now = self.clock if self.clock is not None else 0.0
        params, control = self.params, self.control
        modes = control.modes
        self.status = Status(
            now, modes.mode, modes.armed, self.system_status, control.nav if modes.nav_valid(now) else None,
            control.output, self.battery, self.battery_time is not None, self.battery_fresh(now), control.law_ok,
            tuple(self.counter_values()), self.drops[MALFORMED], self.current_estimate, control.outlook,
            home_of(params), (params["FTC_SAT_MIN"], params["FTC_SAT_MAX"]),
            params.enum("FTC_FAIL_SIDE").working_channel, control.geofence.report(bool(params["FTC_FENCE_EN"])),
            control.route_target, control.route_work_max)
        return self.status

    @property
    def system_status(self) -> str:
        """MODE_STATUS of the mode, raised to CRITICAL while no coefficient set fits the battery."""
        modes = self.control.modes
        status = MODE_STATUS[modes.mode]
        if (self.energy_critical or self.control.avoidance.no_route) and modes.armed and status == "ACTIVE":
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
        out = self.control.decide(now, paced=False, battery_empty=False)  # (the battery: a controller cannot know)
        self.publish(now)
        return out

    def lockstep(self, odo: Odometry) -> ControlOutput:
        """Lockstep: the ODOMETRY's time is the clock; exactly one output per call,
        from this sample if it is valid, else from the last valid one (which may
        have timed out: NAV_FAILSAFE)."""
        now = odo.t
        self.advance(now)
        self.on_input(odo, now)
        out = self.control.decide(now, paced=True, battery_empty=False)
        self.publish(now)
        return out

    # -- the fence and rally points --------------------------------------------

    def replace_plan(self, plan: Plan) -> None:
        """Put the fence and rally points of ``plan`` in force and keep them (a save that fails is said
        and retried, like a parameter change); FenceError (one line) and nothing changed if the plan
        may not replace the one in force (firmware_py.geofence)."""
        self.install_plan(self.check_plan(plan))

    def check_plan(self, plan: Plan) -> CheckedPlan:
        """What ``plan`` is in the local frame, checked against the recovery point now (FenceError if it
        may not be put in force). The costly part of a replacement (its index), and the only part that
        may run off the control loop (firmware_py.mavlink.mission runs it in a thread)."""
        return self.control.geofence.check(plan, home_of(self.params))

    def install_plan(self, checked: CheckedPlan) -> None:
        """Put the plan :meth:`check_plan` gave in force (firmware_py.control_step.ControlStep.install_plan:
        FenceError and nothing changed if the recovery point has moved into it since) and keep it."""
        self.control.install_plan(checked, self.clock if self.clock is not None else 0.0)
        self.persistence.save_plan(checked.plan)

    def set_fence_enabled(self, enabled: bool) -> str:
        """MAV_CMD_DO_FENCE_ENABLE: FTC_FENCE_EN."""
        return "ACCEPTED" if self.set_param("FTC_FENCE_EN", 1 if enabled else 0) else "DENIED"

    # -- commands --------------------------------------------------------------

    def preflight(self) -> str | None:
        """Why the controller cannot arm (None if it can)."""
        return self.control.preflight()

    def arm(self, now: float, resume: bool = False) -> str:
        if self.modes.armed:
            return "ACCEPTED"
        problem = self.preflight()
        if problem is not None:
            self.emit("WARNING", f"Arming denied: {problem}")
            return "DENIED"
        self.control.arm(now)
        if resume:
            self.emit("NOTICE", "Resuming homing after a restart (was armed)", audit=True)
        else:
            self.emit("INFO", "Armed", audit=True)
            self.persistence.save_armed(True)
        self.control.update_mode(now)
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
        self.control.disarm(now)
        self.persistence.save_armed(False)
        if was_armed:
            self.emit("INFO", "Disarmed", audit=True)
        self.control.update_mode(now)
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
        self.control.set_params(changes)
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
