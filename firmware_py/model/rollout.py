"""The battery policy's rollout model (firmware_py.planner.RolloutModel): a coefficient set,
or the thruster off, flown from where the vehicle stands to T_f in the one plant model and
closed loop (firmware_py.model.plant, firmware_py.model.closed_loop.ClosedLoop), pure Python like them, so
the onboard service runs it without numpy.

The rollout starts with the thrusters at rest (their lag and delay states are not
measured), in a constant current equal to the estimate (still water if there is none),
with the battery at the energy left (unlimited if unknown), and with the hold gate of the
service (arrival and release radii) in the state the vehicle is in. It homes to the point the
vehicle homes to (the recovery point, or the pickup point chosen) and, with a fence, round it at the
margin of now: the closed loop flies the control step itself (firmware_py.control_step), its
avoidance with it (firmware_py.avoidance).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, Sequence

from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import CoefficientTable
from firmware_py.hold import HoldGate
from firmware_py.law import saturated_command
from firmware_py.fence import Fence, FenceIndex
from firmware_py.model.closed_loop import ClosedLoop, RouteSetup
from firmware_py.model.plant import MAGNITUDE_LIMIT, Scenario
from firmware_py.model.vehicle import Vehicle
from firmware_py.modes import DEFAULT_HOLD_RADII
from firmware_py.planner import LeadIn, PlannerSettings, RolloutPlanner, Standing
from firmware_py.policy import CoefficientBlend, PolicySettings
from firmware_py.route_zones import prepared
from firmware_py.side import Side


class LeadInLaw:
    """The law a rollout flies: the coefficients in force (None: the thruster off) for the lead-in's
    steps, then the candidate's (None: off), blended in as the battery policy switches
    (firmware_py.policy.CoefficientBlend), through the one law (firmware_py.law.saturated_command).
    ``t`` is the plant's time, as the closed loop gives it."""

    def __init__(self, failed_side: Side, lower: float, upper: float, theta: Sequence[float] | None,
                 lead: LeadIn | None, dt: float):
        self.failed_side, self.lower, self.upper = failed_side, lower, upper
        self.after = None if theta is None else tuple(theta)
        self.before = self.after if lead is None else lead.theta
        self.switch_s = 0.0 if lead is None else lead.steps * dt
        self.blend = None
        if lead is not None and lead.blend_s > 0 and self.before is not None and self.after is not None \
                and self.before != self.after:
            self.blend = CoefficientBlend(self.before, lead.blend_s)
            self.blend.retarget(self.switch_s, self.after)

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float:
        if t < self.switch_s:
            theta = self.before
        elif self.blend is not None:
            theta = self.blend.theta(t)
        else:
            theta = self.after
        if theta is None:
            return 0.0
        return saturated_command(x, y, psi, x_r, y_r, theta, self.lower, self.upper, self.failed_side)


class PlantRollout:
    """One rollout: the closed loop from a Standing to T_f."""

    def __init__(self, scenario: Scenario, hold: HoldGate | None, lower: float, upper: float,
                 theta: Sequence[float] | None, lead: LeadIn | None, route: RouteSetup | None = None):
        law = LeadInLaw(scenario.failed_side, lower, upper, theta, lead, scenario.dt)
        self.loop = ClosedLoop(law, scenario, hold=hold, route=route)

    @property
    def done(self) -> bool:
        return self.loop.done

    def advance(self, steps: int) -> int:
        return self.loop.advance(steps)

    @property
    def final_distance_m(self) -> float:
        plant = self.loop.plant
        return math.hypot(plant.state[0] - plant.x_r, plant.state[1] - plant.y_r)  # as the plant's outcome


class RolloutFactory:
    """Builds rollouts in the vehicle, target, control period and failed side of ``template``, with
    the table's saturation limits and the hold radii (None: no hold)."""

    def __init__(self, template: Scenario, lower: float, upper: float,
                 hold_radii: tuple[float, float] | None = DEFAULT_HOLD_RADII):
        self.template, self.lower, self.upper, self.hold_radii = template, lower, upper, hold_radii

    def _route(self, standing: Standing) -> RouteSetup | None:
        """The fence the rollout homes round, at the margin of the standing (its current share held:
        the rollout's current is the constant estimate), or None. A rollout tells no one of a breach
        (FTC_FENCE_EN 0: its verdict would be heard by nobody)."""
        if standing.route is None:
            return None
        fence, margin, index = standing.route
        return RouteSetup(fence, index if index is not None else index_of(fence), (),
                          (("FTC_OA_MARGIN", margin), ("FTC_OA_CUR_K", 0.0), ("FTC_OA_NAV", 0.0),
                           ("FTC_FENCE_EN", 0)), estimate_current=False)

    def steps(self, standing: Standing) -> int:
        """Control periods of a rollout from ``standing``: to T_f and the sample there."""
        return int(round(self._duration(standing) / self.template.dt)) + 1

    def _duration(self, standing: Standing) -> float:
        dt = self.template.dt
        return round(min(max(standing.time_left_s, 0.0), MAGNITUDE_LIMIT) / dt) * dt

    def __call__(self, standing: Standing, theta: Sequence[float] | None, lead: LeadIn | None = None) -> PlantRollout:
        energy = standing.energy_left_j
        battery = None if energy is None or not math.isfinite(energy) else min(max(energy, 1e-6), MAGNITUDE_LIMIT)
        scenario = dataclasses.replace(self.template, x0=standing.state, duration=self._duration(standing),
                                       current=standing.current_ne or (0.0, 0.0), current_variation=None,
                                       battery_energy_j=battery, target=standing.target or self.template.target)
        gate = None
        if self.hold_radii is not None:
            gate = HoldGate(*self.hold_radii)
            gate.holding = standing.holding
        return PlantRollout(scenario, gate, self.lower, self.upper, theta, lead, self._route(standing))


#: The index of the last fence a rollout was given without one (a helper process: one per fence, not
#: per round; kept here, not in a factory, whose copy goes to the helper with every round).
_LAST_INDEX: list = []


def index_of(fence: Fence) -> FenceIndex:
    """The fence's index, built once for as long as the fence is the same."""
    if not _LAST_INDEX or not (_LAST_INDEX[0] is fence or _LAST_INDEX[0] == fence):
        _LAST_INDEX[:] = [fence, prepared(FenceIndex(fence))]
    return _LAST_INDEX[1]


def planner_for(table: CoefficientTable, scenario: Scenario, hold: HoldGate | None,
                settings: PlannerSettings = PlannerSettings()) -> RolloutPlanner:
    """The planner for flying ``table`` in ``scenario``'s vehicle, target, control period and failed
    side, with ``hold``'s radii (None: no hold)."""
    radii = None if hold is None else (hold.arrive_radius_m, hold.release_radius_m)
    model = RolloutFactory(scenario, table.lower, table.upper, radii)
    return RolloutPlanner(model, {row.lam: row.theta for row in table.rows}, settings)


def automatic_law(table: CoefficientTable, scenario: Scenario, hold: HoldGate | None,
                  settings: PolicySettings = PolicySettings(), planner: PlannerSettings = PlannerSettings(),
                  initial_lambda: float | None = None) -> AdaptiveFourierLaw:
    """The battery-driven law (FTC_LAMBDA = -1) as the service flies it, rollouts included."""
    return AdaptiveFourierLaw(table, scenario.failed_side, settings, initial_lambda,
                              planner=planner_for(table, scenario, hold, planner))


class ServiceRollouts:
    """The onboard service's rollout models (firmware_py.law_selector.LawSelector): ``vehicle`` (the
    config's), with the recovery point, control period, failed side and hold radii of the
    parameters (firmware_py.planner.MODEL_PARAMS) and the law's saturation limits."""

    def __init__(self, vehicle: Vehicle):
        self.vehicle = vehicle

    def __call__(self, params: Mapping[str, float], lower: float, upper: float) -> RolloutFactory:
        template = Scenario.for_vehicle(self.vehicle, target=(params["FTC_HOME_X"], params["FTC_HOME_Y"]),
                                        dt=1.0 / params["FTC_RATE_HZ"], failed_side=Side(int(params["FTC_FAIL_SIDE"])),
                                        reach_radius=params["FTC_ARRIVE_R"])
        radii = (params["FTC_ARRIVE_R"], params["FTC_HOLD_REL"]) if params["FTC_HOLD_EN"] else None
        return RolloutFactory(template, lower, upper, radii)
