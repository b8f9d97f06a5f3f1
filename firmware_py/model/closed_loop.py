"""The ideal closed loop: a homing law (firmware_py.law, firmware_py.adaptive) stepping the one
plant model (firmware_py.model.plant), with the paper's costs: J_ISE (20), J_E (21), their
standardised forms and J_Tot(std) (REPRODUCTION in the docs), the time of first entry into a
reach radius, the final distance. Pure Python: the service's rollouts fly it
(firmware_py.model.rollout), and homing-eval and the predictions run it through
sim_bridge.eval.evaluator.simulate, which adds the simulator's navigation sensors (``measure``:
what the controller gets instead of the truth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol

from firmware_py.avoidance import PARAMS as AVOIDANCE_PARAMS
from firmware_py.avoidance import ROUTE_WORK_PER_STEP, Avoidance, margin_for
from firmware_py.fence import Fence, FenceIndex
from firmware_py.hold import HoldGate, hold_step
from firmware_py.inputs import NavSample
from firmware_py.model.costs import standardised
from firmware_py.model.medusa import State
from firmware_py.model.plant import Plant, Sample, Scenario
from firmware_py.navigation import NavigationSettings
from firmware_py.route_zones import prepared
from firmware_py.pickup import PARAMS as PICKUP_PARAMS
from firmware_py.pickup import PickupChoice, pickup_predictor
from firmware_py.sea_current_estimate import DEFAULT_TAU_S as CURRENT_TAU_S
from firmware_py.side import Side
from firmware_py.step import Navigation, Situation, feed_policy, law_command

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
    """The fence the closed loop homes round as the controller does (firmware_py.avoidance): the zones,
    their index, the rally points (local, m) and the avoidance and pickup parameters (FTC_OA_*,
    FTC_PU_*; the defaults where not given)."""

    fence: Fence
    index: FenceIndex
    rally: tuple[tuple[float, float], ...] = ()
    params: tuple[tuple[str, float], ...] = ()
    #: Whether the loop estimates the current for the margin (FTC_OA_CUR_K); a rollout, whose margin is
    #: given, does not.
    estimate_current: bool = True

    def parameters(self) -> dict[str, float]:
        return {**{d.name: d.default for d in (*AVOIDANCE_PARAMS, *PICKUP_PARAMS)}, **dict(self.params)}


class _Attached:
    """A StateLaw's command function as a law (it reads the plant's state, not the arguments)."""

    def __init__(self, command, failed_side: Side):
        self.command, self.failed_side = command, failed_side


class ClosedLoop:
    """The closed loop, resumable: ``advance(n)`` runs up to n control periods and says how many
    it ran; ``simulate`` runs it to the end, a rollout (firmware_py.model.rollout) a slice at a time.

    Each step decides as the controller core does (firmware_py.step): navigation on ``measure``'s
    samples (the truth without it: a fix at every step, which the estimator takes as it is), the
    hold gate, the battery policy fed (a law with ``observe``: the energy left is the plant's), the
    law's command. The vehicle is armed at t = 0 and T_f is the scenario's duration. One thing it
    knows that a controller does not: once the plant's battery is empty nothing it commands reaches
    the water, so the law is no longer evaluated (the command is 0; the rollouts fly on to T_f)."""

    def __init__(self, law: Law | StateLaw, scenario: Scenario, record: bool = False, hold: HoldGate | None = None,
                 measure: Measure | None = None, navigation: NavigationSettings | None = None,
                 route: RouteSetup | None = None):
        if law.failed_side != scenario.failed_side:
            raise ValueError(f"law is for a failed {law.failed_side} thruster, scenario has {scenario.failed_side}")
        attach = getattr(law, "attach", None)  # a StateLaw (sim_bridge.mpc.law)
        if attach is not None and measure is not None:
            raise ValueError("a law that reads the plant's state (an MPC) cannot fly on sensors")
        self.law, self.scenario, self.hold = law, scenario, hold
        self.plant = Plant(scenario)
        self._law = law if attach is None else _Attached(attach(self.plant), law.failed_side)
        self.trajectory: list[Sample] | None = [] if record else None
        self._measure = measure
        # the controller's own estimate of the sea only for a law that adapts (firmware_py.adaptive)
        # (and for the route's margin, which widens with the current: firmware_py.avoidance)
        estimate = hasattr(law, "observe") or (route is not None and route.estimate_current)
        self.navigation = Navigation(navigation or NavigationSettings(), CURRENT_TAU_S if estimate else None)
        #: With ``route``: the route round its fence that the law homes along, as in the controller.
        self.route = route
        self.avoidance = Avoidance() if route is not None and not route.fence.empty else None
        if self.avoidance is not None:
            prepared(route.index)  # here, not in the first step's slice (as the service's upload check does)
        self._route_params = None if route is None else route.parameters()
        #: With rally points and a battery policy: the pickup point it homes to, as in the controller.
        self.pickup = PickupChoice() if route is not None and route.rally and hasattr(law, "policy") else None
        self.said: list[tuple[float, str, str]] = []  # (t, severity, text) of what the avoidance said

    @property
    def done(self) -> bool:
        return self.plant.done

    def advance(self, steps: int) -> int:
        """Run up to ``steps`` more control periods (fewer at the end); returns how many ran."""
        plant, hold, law, navigation = self.plant, self.hold, self._law, self.navigation
        avoidance, route, pickup = self.avoidance, self.route, self.pickup
        home = self.scenario.target
        horizon = self.scenario.duration
        observe = getattr(self.law, "observe", None)
        to_thrusters, step, battery = plant.command, plant.step, plant.battery
        measure, trajectory = self._measure, self.trajectory
        estimating = measure is not None or navigation.currents is not None
        record = trajectory is not None
        count = min(steps, plant.n + 1 - plant.index)
        for _ in range(count):
            t_s = plant.t_s
            x, y, psi, u, v, r = state = plant.state
            known = True
            if estimating:
                fix = (x, y)
                if measure is not None:  # the controller's view: measured heading, velocities, yaw rate; fixes
                    fix_x, fix_y, psi, u, v, r = measure(plant.index, state)
                    fix = None if fix_x != fix_x else (fix_x, fix_y)
                position = navigation.update(t_s, fix, psi, u, v)
                known = position is not None
                if known:
                    x, y = position
            target = home if pickup is None else pickup.target(home)
            holding = False
            if observe is not None or hold is not None:
                distance = math.hypot(x - target[0], y - target[1]) if known else None
                if hold is not None:
                    holding = hold_step(hold, distance)
                if observe is not None:
                    nav = NavSample(t_s, x, y, psi, 0.0, u, v, r) if known else None
                    here = Situation(nav, distance, None)
                    way = fence_margin = None
                    if avoidance is not None and self._route_params["FTC_OA_EN"]:
                        way = avoidance.way(x, y) if known else None
                        fence_margin = (route.fence, margin_for(self._route_params, navigation.estimate),
                                        route.index)
                    feed_policy(self.law, t_s, plant.energy_left_j, here, horizon - t_s, hold is not None, holding,
                                navigation, target, way, fence_margin)
            drive = known and not holding and not (battery is not None and battery.depleted)
            steer = target
            work = 0 if avoidance is None else avoidance.work
            if avoidance is not None and known:
                steer = avoidance.steer(t_s, route.fence, route.index, x, y, target, route.rally, self._route_params,
                                        self._say(t_s), navigation.estimate,
                                        "recovery point" if target == home else "pickup point", home)
                if steer is None:  # no route (yet): hold
                    drive, steer = False, target
            if pickup is not None and known:  # for the steps to come, as the controller core (Controller._step)
                spent = 0 if avoidance is None else avoidance.work - work
                self._choose_pickup(t_s, x, y, horizon - t_s, hold is not None, ROUTE_WORK_PER_STEP - spent)
            to_thrusters(*law_command(law, drive, x, y, psi, r, u, steer, t_s))
            sample = step(record)
            if record:
                trajectory.append(sample)
        return count

    def _say(self, t_s: float):
        return lambda severity, text: self.said.append((t_s, severity, text))

    def _choose_pickup(self, t_s: float, x: float, y: float, time_left_s: float, hold: bool, budget: int) -> None:
        """The pickup point from here, as the controller core chooses it (Controller._choose_pickup)."""
        route, params, navigation = self.route, self._route_params, self.navigation
        setup = None
        if self.avoidance is not None and params["FTC_OA_EN"]:
            setup = (route.fence, route.index, margin_for(params, navigation.estimate))
        predict = pickup_predictor(self.law.policy, self.plant.energy_left_j, time_left_s, hold, navigation.estimate,
                                   x, y, setup is not None)
        self.pickup.update(t_s, x, y, self.scenario.target, route.rally, params, predict, setup, max(budget, 0),
                           self._say(t_s))

    def result(self, lam: float | None = None) -> Result:
        out = self.plant.outcome()
        return Result(j_ise=out["j_ise"], j_e=out["j_e"], **standardised(out["j_ise"], out["j_e"], lam),
                      t_reach_s=out["t_reach_s"], final_distance_m=out["final_distance_m"],
                      final_state=self.plant.state, battery_exhausted_s=out["battery_exhausted_s"],
                      energy_left_j=out["energy_left_j"], energy_to_reach_j=out["energy_to_reach_j"],
                      trajectory=self.trajectory)
