"""The ideal closed loop: the control step (firmware_py.control_step, the controller core's own)
flying the one plant model (firmware_py.model.plant), with the paper's costs: J_ISE (20), J_E (21),
their standardised forms and J_Tot(std) (REPRODUCTION in the docs), the time of first entry into a
reach radius, the final distance. Pure Python: the service's rollouts fly it
(firmware_py.model.rollout), and homing-eval, the avoidance study and the predictions run it through
sim_bridge.eval.evaluator.simulate, which adds the simulator's navigation sensors (``measure``:
what the controller gets instead of the truth).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

from firmware_py.avoidance import Avoidance
from firmware_py.control_step import ControlStep, step_parameters
from firmware_py.fence import Fence, FenceIndex
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.hold import HoldGate
from firmware_py.inputs import NavSample
from firmware_py.law_selector import GivenLaw, home_of
from firmware_py.model.costs import standardised
from firmware_py.model.medusa import State
from firmware_py.model.plant import Plant, Sample, Scenario
from firmware_py.navigation import NavigationSettings
from firmware_py.modes import hold_fixup
from firmware_py.params import ParamStore
from firmware_py.pickup import PickupChoice
from firmware_py.route_zones import prepared
from firmware_py.side import Side

#: What navigation sensors make of the truth at step i: (fix x, fix y (NaN without a fix), psi, u, v, r).
Measure = Callable[[int, State], tuple[float, float, float, float, float, float]]


class Law(Protocol):
    failed_side: Side

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float: ...


class StateLaw(Protocol):
    """A law that reads the plant's whole state and clock (sim_bridge.mpc.law): simulate hands it the
    plant at the start of the run and calls the command function it returns, with a Law's arguments."""

    failed_side: Side

    def attach(self, plant: Plant) -> Callable[[float, float, float, float, float], float]: ...


@dataclass
class Result:
    j_ise: float  # m^2 s, eq. (20)
    j_e: float  # J, eq. (21)
    j_ise_std: float
    j_e_std: float
    j_tot_std: float | None  # None when no lambda applies (reference law)
    t_reach_s: float | None  # first t_i with distance < reach radius
    final_distance_m: float
    final_state: State
    battery_exhausted_s: float | None = None  # when the battery ran out (None: never)
    energy_left_j: float | None = None  # None with an unlimited battery
    energy_to_reach_j: float | None = None  # J drawn up to and with the first sample inside the reach radius
    trajectory: list[Sample] | None = None  # one per sample t_i (record=True)

    def summary(self) -> dict:
        keys = ("j_ise", "j_e", "j_ise_std", "j_e_std", "j_tot_std", "t_reach_s", "final_distance_m",
                "battery_exhausted_s", "energy_left_j")
        return {k: getattr(self, k) for k in keys}


@dataclass(frozen=True)
class RouteSetup:
    """The fence in force from the start (its zones, their index, the rally points: local, m) and the
    avoidance's and the pickup's parameters (FTC_OA_*, FTC_PU_*; the defaults where not given), which
    the step homes round and chooses by (firmware_py.avoidance, firmware_py.pickup)."""

    fence: Fence
    index: FenceIndex
    rally: tuple[tuple[float, float], ...] = ()
    params: tuple[tuple[str, float], ...] = ()
    #: Whether the loop estimates the current for the margin (FTC_OA_CUR_K); a rollout, whose margin is
    #: given, does not.
    estimate_current: bool = True


@dataclass(frozen=True)
class PlanChange:
    """At ``t_s`` (before the first step at or after it), the fence and rally points put in force
    (local, m; ``index``: the zones' if it is at hand), as an upload is: an empty fence and no rally
    points clear them."""

    t_s: float
    fence: Fence
    rally: tuple[tuple[float, float], ...] = ()
    index: FenceIndex | None = None


@dataclass(frozen=True)
class ParamChange:
    """At ``t_s`` (before the first step at or after it), parameters set, as a PARAM_SET sets them."""

    t_s: float
    values: tuple[tuple[str, float], ...]


class _Attached:
    """A StateLaw's command function as a law (it reads the plant's state, not the arguments)."""

    def __init__(self, command, failed_side: Side):
        self.command, self.failed_side = command, failed_side


#: The closed loop's parameter definitions: the step's, but for two ranges an evaluator needs wider than
#: an operator may set: T_f is the flight's duration (a rollout's may be under a second), and a rollout's
#: route keeps the margin of now, the current's share in it (more than FTC_OA_MARGIN's 500 m in a strong
#: current with a large FTC_OA_CUR_K).
LOOP_PARAMS = tuple(dataclasses.replace(d, min=0.0) if d.name == "FTC_TF"
                    else dataclasses.replace(d, max=math.inf) if d.name == "FTC_OA_MARGIN" else d
                    for d in step_parameters())


def loop_parameters(scenario: Scenario, hold: HoldGate | None, navigation: NavigationSettings,
                    route: RouteSetup | None) -> ParamStore:
    """The parameters the loop's step reads: the recovery point, the failed side and T_f of ``scenario``,
    the hold gate's radii (FTC_HOLD_EN 0 without one), the navigation's settings and the route's."""
    store = ParamStore(LOOP_PARAMS, (hold_fixup,))
    values = {"FTC_HOME_X": scenario.target[0], "FTC_HOME_Y": scenario.target[1],
              "FTC_FAIL_SIDE": int(scenario.failed_side), "FTC_TF": scenario.duration,
              "FTC_HOLD_EN": int(hold is not None),
              "FTC_NAV_PROP": int(navigation.propagate), "FTC_FIX_TOUT": navigation.fix_timeout_s,
              "FTC_FIX_LAT": navigation.fix_latency_s, "FTC_FIX_GATE": navigation.gate_m,
              "FTC_FIX_GAIN": navigation.gain}
    if hold is not None:
        values.update(FTC_ARRIVE_R=hold.arrive_radius_m, FTC_HOLD_REL=hold.release_radius_m)
    if route is not None:
        values.update(route.params)
    store.update(values, "the closed loop's")
    return store


class ClosedLoop:
    """The closed loop, resumable: ``advance(n)`` runs up to n control periods and says how many
    it ran; ``simulate`` runs it to the end, a rollout (firmware_py.model.rollout) a slice at a time.

    Each step is the control step's (firmware_py.control_step.ControlStep), given a sample of
    ``measure`` (the truth without it: a fix at every step, which the estimator takes as it is) and the
    plant's energy left: the law is given whole (``law``, and its battery policy fed when it has one),
    the vehicle armed at t = 0 (inside the hold gate if ``hold`` holds) with T_f the scenario's duration,
    the parameters are ``loop_parameters``' and ``route``'s plan is in force from the start. ``changes``:
    plans put in force and parameters set mid-flight (PlanChange, ParamChange), through the step's
    own install_plan and set_params. One thing the loop knows that a controller does not: once the
    plant's battery is empty nothing it commands reaches the water, so the law is no longer evaluated
    (the command is 0; the rollouts fly on to T_f). ``said``: (t, severity, text) of what the route and
    the pickup said; ``events``: of everything else the step said."""

    def __init__(self, law: Law | StateLaw, scenario: Scenario, record: bool = False, hold: HoldGate | None = None,
                 measure: Measure | None = None, navigation: NavigationSettings | None = None,
                 route: RouteSetup | None = None, changes: Sequence[PlanChange | ParamChange] = ()):
        if law.failed_side != scenario.failed_side:
            raise ValueError(f"law is for a failed {law.failed_side} thruster, scenario has {scenario.failed_side}")
        attach = getattr(law, "attach", None)  # a StateLaw (sim_bridge.mpc.law)
        if attach is not None and measure is not None:
            raise ValueError("a law that reads the plant's state (an MPC) cannot fly on sensors")
        self.law, self.scenario = law, scenario
        self.plant = Plant(scenario)
        flown = law if attach is None else _Attached(attach(self.plant), law.failed_side)
        self.trajectory: list[Sample] | None = [] if record else None
        self._measure = measure
        if navigation is None:  # the controller's defaults; on the truth a fix at every step: nothing to propagate
            navigation = NavigationSettings(propagate=measure is not None)
        self.params = loop_parameters(scenario, hold, navigation, route)
        self.said: list[tuple[float, str, str]] = []
        self.events: list[tuple[float, str, str]] = []
        plant = self.plant
        # the sea's current is estimated only for a law that adapts (firmware_py.adaptive) and for the
        # route's margin, which widens with it (firmware_py.avoidance)
        estimates = hasattr(law, "observe") or (route is not None and route.estimate_current)
        self.control = ControlStep(self.params, GivenLaw(flown), lambda now: plant.energy_left_j, self._heard,
                                   self._said, DEFAULT_ORIGIN, estimates_current=estimates)
        self._clock = 0.0  # the time of the last step (the controller's clock between steps)
        if route is not None:
            self._install(route.fence, route.rally, route.index)
        self.control.arm(0.0, hold is not None and hold.holding)
        self._changes = sorted(changes, key=lambda change: change.t_s)

    @property
    def avoidance(self) -> Avoidance:
        """The route round the fence the law homes along (firmware_py.avoidance)."""
        return self.control.avoidance

    @property
    def pickup(self) -> PickupChoice:
        """The pickup point (firmware_py.pickup)."""
        return self.control.pickup

    @property
    def done(self) -> bool:
        return self.plant.done

    def _heard(self, severity: str, text: str, audit: bool = False) -> None:
        self.events.append((self.plant.t_s, severity, text))

    def _said(self, severity: str, text: str) -> None:
        self.said.append((self.plant.t_s, severity, text))

    def _install(self, fence: Fence, rally, index: FenceIndex | None) -> None:
        control = self.control
        control.install_plan(control.geofence.check_local(fence, rally, home_of(self.params), index), self._clock)

    def _apply(self, change: PlanChange | ParamChange) -> None:
        if isinstance(change, PlanChange):
            self._install(change.fence, change.rally, change.index)
        else:
            self.control.set_params(dict(change.values))

    def advance(self, steps: int) -> int:
        """Run up to ``steps`` more control periods (fewer at the end); returns how many ran."""
        plant, step, changes = self.plant, self.control.step, self._changes
        to_thrusters, integrate, battery = plant.command, plant.step, plant.battery
        measure, trajectory = self._measure, self.trajectory
        record = trajectory is not None
        count = min(steps, plant.n + 1 - plant.index)
        for _ in range(count):
            t_s = plant.t_s
            while changes and changes[0].t_s <= t_s:
                self._apply(changes.pop(0))
            x, y, psi, u, v, r = state = plant.state
            if measure is not None:  # the controller's view: measured heading, velocities, yaw rate; fixes
                x, y, psi, u, v, r = measure(plant.index, state)  # (x, y NaN without a fix)
            # paced: the loop's time is simulated, each step waits for what it owes (lockstep)
            out = step(t_s, NavSample(t_s, x, y, psi, 0.0, u, v, r), paced=True,
                       battery_empty=battery is not None and battery.depleted)
            self._clock = t_s
            to_thrusters(out.a_port, out.a_stbd)
            sample = integrate(record)
            if record:
                trajectory.append(sample)
        return count

    def result(self, lam: float | None = None) -> Result:
        out = self.plant.outcome()
        return Result(j_ise=out["j_ise"], j_e=out["j_e"], **standardised(out["j_ise"], out["j_e"], lam),
                      t_reach_s=out["t_reach_s"], final_distance_m=out["final_distance_m"],
                      final_state=self.plant.state, battery_exhausted_s=out["battery_exhausted_s"],
                      energy_left_j=out["energy_left_j"], energy_to_reach_j=out["energy_to_reach_j"],
                      trajectory=self.trajectory)
