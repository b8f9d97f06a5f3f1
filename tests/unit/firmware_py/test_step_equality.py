"""One control step (firmware_py.control_step): the controller core (fed ODOMETRY and BATTERY_STATUS, in
lockstep) and the in-process closed loop that homing-eval, the avoidance study and the rollouts fly command
alike, every step, to the bit, and say the same, over whole flights round a fence on acoustic navigation in
a current, with rally points and the battery policy choosing the pickup: a flight that replans, one with no
route that keeps station, one that falls back to a rally point, one with a fence uploaded (and cleared)
mid-flight, one with parameters set mid-flight, and one short flight with the policy's rollouts. Longer
flights with -m long."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest
from helpers_core import TABLE, odometry

from firmware_py import inputs as I
from firmware_py import law_selector
from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.controller import Controller
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
from firmware_py.geofence import Geofence
from firmware_py.hold import HoldGate
from firmware_py.model.closed_loop import ParamChange, PlanChange, RouteSetup
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Plant, Scenario
from firmware_py.model.rollout import ServiceRollouts, automatic_law
from firmware_py.model.vehicle import PAPER
from firmware_py.params import ParamStore
from firmware_py.plan_file import Plan, RallyPoint, to_geo_fence
from firmware_py.planner import PlannerSettings
from firmware_py.service.param_registry import registry
from sim_bridge.eval.evaluator import closed_loop, run_closed_loop
from sim_bridge.world.sensors import SENSOR_PRESETS, NavigationSensors

ACOUSTIC = SENSOR_PRESETS["acoustic"]
ARRIVE_R, HOLD_REL = 3.0, 6.0
#: What a route and a pickup say (the statements compared besides the commands).
STATEMENTS = ("Route to", "No route", "Pickup:")


def plan_of(fence: Fence, rally=()) -> Plan:
    """A plan as a ground station uploads it (in degrees)."""
    return Plan(fence=to_geo_fence(fence, DEFAULT_ORIGIN),
                rally=tuple(RallyPoint(*to_geodetic(x, y, DEFAULT_ORIGIN)) for x, y in rally))


def rect(x0: float, x1: float, y0: float, y1: float) -> PolygonZone:
    return PolygonZone(((x0, y0), (x0, y1), (x1, y1), (x1, y0)), False)


#: A pier and a buoy across chi0w's line to the recovery point.
PIER = Fence((rect(30.0, 36.0, 10.0, 60.0),))
#: The recovery point walled in, its one opening (4 m, on the north side) narrower than any margin.
BOXED_HOME = Fence((rect(15.0, 18.0, -18.0, -2.0), rect(15.0, 18.0, 2.0, 18.0), rect(-18.0, -15.0, -18.0, 18.0),
                    rect(-18.0, 18.0, 15.0, 18.0), rect(-18.0, 18.0, -18.0, -15.0)))
#: The vehicle's start (60, 0) walled in, its opening (6 m, towards the recovery point) narrower than any margin.
BOXED_START = Fence((rect(50.0, 52.0, -10.0, -3.0), rect(50.0, 52.0, 3.0, 10.0), rect(68.0, 70.0, -10.0, 10.0),
                     rect(50.0, 70.0, -10.0, -8.0), rect(50.0, 70.0, 8.0, 10.0)))


@dataclass(frozen=True)
class Flight:
    """One flight, flown by both: from ``x0`` for ``duration`` s on ``energy_j`` in ``current``, round
    ``fence`` with ``rally`` points, the battery policy (FTC_LAMBDA = -1) choosing the set and the pickup;
    rollouts every ``rollout_period_s`` (0: none)."""

    fence: Fence
    rally: tuple[tuple[float, float], ...]
    x0: tuple[float, ...] = CHI_0W
    duration: float = 1600.0
    energy_j: float = 60_000.0
    current: tuple[float, float] = (0.02, -0.03)
    rollout_period_s: float = 0.0
    seed: int = 3
    params: dict = field(default_factory=dict)
    #: (t, a Plan put in force or a dict of parameters set) in the flight, before the step at t
    changes: tuple = ()

    def scenario(self) -> Scenario:
        return Scenario(x0=self.x0, duration=self.duration, battery_energy_j=self.energy_j, reach_radius=ARRIVE_R,
                        current=self.current)

    def plan(self) -> Plan:
        return plan_of(self.fence, self.rally)

    def parameters(self) -> dict:
        return {"FTC_LAMBDA": -1.0, "FTC_BATT_J": self.energy_j, "FTC_ARRIVE_R": ARRIVE_R, "FTC_HOLD_REL": HOLD_REL,
                "FTC_TF": self.duration, "FTC_OA_NAV": 6.0, "FTC_ROLL_PER": self.rollout_period_s or 200.0,
                **self.params}


FLIGHTS = {
    # the margin grows with the current as it is learnt: the route is planned afresh, more than once
    "replans": Flight(PIER, ((70.0, 40.0), (20.0, 80.0))),
    # no way out of the walls at any margin: no route, and in the current the vehicle keeps station
    "no route, keeping station": Flight(BOXED_START, ((20.0, 40.0),), x0=(60.0, 0.0, math.pi, 0.0, 0.0, 0.0),
                                        duration=600.0),
    # no way to the walled-in recovery point: a rally point instead
    "rally point fallback": Flight(BOXED_HOME, ((60.0, 20.0), (40.0, -40.0)), duration=1000.0, energy_j=30_000.0,
                                   current=(0.01, 0.01)),
    # open water with a rally point beyond the recovery point (judged, never better); at 100 s the pier is
    # uploaded across the way (a route round it), at 900 s everything is cleared (the straight line)
    "fence uploaded mid-flight": Flight(Fence(), ((-40.0, -40.0),),
                                        changes=((100.0, plan_of(PIER, ((-40.0, -40.0),))), (900.0, Plan()))),
    # round the pier, parameters set as PARAM_SETs set them: a wider margin (a route planned afresh), the
    # estimators' settings (an outlier gate, a shorter current time constant), the pickup's hysteresis,
    # avoidance off (the straight line) and on again (a route from where it is)
    "parameters set mid-flight": Flight(PIER, ((-40.0, -40.0),), changes=(
        (300.0, {"FTC_OA_MARGIN": 12.0}), (450.0, {"FTC_FIX_GATE": 10.0, "FTC_CUR_TAU": 60.0}),
        (600.0, {"FTC_PU_HYST": 0.0}), (800.0, {"FTC_OA_EN": 0}), (950.0, {"FTC_OA_EN": 1}))),
    # the recovery point out of reach on 15 kJ: the policy's rollouts (round the fence) and the pickup choose
    "rollouts, pickup": Flight(PIER, ((70.0, 40.0),), duration=800.0, energy_j=15_000.0, rollout_period_s=200.0),
}
#: The same, longer or on another seed: -m long.
LONG_FLIGHTS = {
    "replans, seed 7, 3000 s": Flight(PIER, ((70.0, 40.0), (20.0, 80.0)), duration=3000.0, seed=7),
    "rollouts, pickup, 1600 s": Flight(PIER, ((70.0, 40.0),), duration=1600.0, energy_j=25_000.0,
                                       rollout_period_s=200.0),
    "fence uploaded mid-flight, seed 11": Flight(Fence(), ((70.0, 40.0),), seed=11, current=(-0.03, 0.01),
                                                 changes=((50.0, plan_of(BOXED_HOME, ((60.0, 20.0),))),
                                                          (700.0, plan_of(PIER, ((70.0, 40.0),))))),
}


def controller_flight(flight: Flight):
    """The controller core against the plant: each step BATTERY_STATUS and the sensors' ODOMETRY (no
    position between fixes); the plan uploaded before arming. (commands, statements, the core)."""
    scenario = flight.scenario()
    store = ParamStore(registry(), law_selector.param_fixups(TABLE))
    store.update(flight.parameters())
    core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN,
                      rollouts=ServiceRollouts(PAPER) if flight.rollout_period_s else None)
    core.replace_plan(flight.plan())
    plant = Plant(scenario)
    measure = NavigationSensors(ACOUSTIC, scenario.dt, flight.seed).measure
    core.arm(0.0)
    core.take_events()
    commands, said = [], []
    changes = list(flight.changes)
    while not plant.done:
        t = plant.t_s
        while changes and changes[0][0] <= t:  # an upload, a PARAM_SET: between two steps
            change = changes.pop(0)[1]
            if isinstance(change, Plan):
                core.replace_plan(change)
            else:
                for name, value in change.items():
                    assert core.set_param(name, value)
        x, y, psi, u, v, r = measure(plant.index, plant.state)
        battery = plant.battery
        core.on_input(I.Battery(voltage=15.8, current=1.8, remaining=battery.remaining_fraction,
                                energy_consumed=battery.energy_used_j, charge_consumed=None), t)
        out = core.lockstep(odometry(t, (x, y, psi, u, v, r)))
        said += [(t, e.severity, e.text) for e in core.take_events() if e.text.startswith(STATEMENTS)]
        commands.append((out.a_port, out.a_stbd))
        plant.command(out.a_port, out.a_stbd)
        plant.step(record=False)
    core.close()
    return commands, said, core


def closed_loop_flight(flight: Flight, core: Controller):
    """The same flight in the closed loop, round the fence and to the rally points the core holds (in its
    local frame, to the bit). (commands, statements, the evaluated result, the law)."""
    scenario = flight.scenario()
    hold = HoldGate(ARRIVE_R, HOLD_REL)
    if flight.rollout_period_s:
        law = automatic_law(TABLE, scenario, hold, planner=PlannerSettings(period_s=flight.rollout_period_s),
                            initial_lambda=0.5)
    else:
        law = AdaptiveFourierLaw(TABLE, scenario.failed_side, initial_lambda=0.5)
    params = tuple((name, value) for name, value in flight.parameters().items() if name.startswith(("FTC_OA", "FTC_PU")))
    first = Geofence(DEFAULT_ORIGIN).check(flight.plan(), scenario.target)  # the zones as the core has them (m)
    route = RouteSetup(first.fence, first.index or FenceIndex(first.fence), first.rally, params)
    changes = []
    for t, change in flight.changes:
        if isinstance(change, Plan):
            checked = Geofence(DEFAULT_ORIGIN).check(change, scenario.target)
            changes.append(PlanChange(t, checked.fence, checked.rally))
        else:
            changes.append(ParamChange(t, tuple(change.items())))
    loop = closed_loop(law, scenario, True, hold, ACOUSTIC, None, flight.seed, route, changes)
    evaluated = run_closed_loop(loop, scenario)
    commands = [(sample.cmd_port, sample.cmd_stbd) for sample in evaluated.trajectory]
    said = [(t, severity, text) for t, severity, text in loop.said if text.startswith(STATEMENTS)]
    return commands, said, evaluated, law


@pytest.mark.parametrize("name", [*FLIGHTS, *(pytest.param(name, marks=pytest.mark.long) for name in LONG_FLIGHTS)])
def test_the_controller_core_and_the_closed_loop_command_alike_every_step_to_the_bit(name):
    flight = FLIGHTS.get(name) or LONG_FLIGHTS[name]
    commands, said, core = controller_flight(flight)
    expected, expected_said, evaluated, law = closed_loop_flight(flight, core)
    # until the battery is empty: from then on the plant drives nothing, and the closed loop no longer
    # evaluates the law (a controller cannot know; the flight is the same)
    flown = len(expected)
    if evaluated.battery_exhausted_s is not None:
        flown = int(round(evaluated.battery_exhausted_s / flight.scenario().dt))
    assert len(commands) == len(expected) and flown > 4_000
    differing = [i for i in range(flown) if commands[i] != expected[i]]
    assert not differing, f"{len(differing)} of {flown} steps differ, the first at t = {differing[0] * 0.1:.1f} s: " \
                          f"{commands[differing[0]]} against {expected[differing[0]]}"
    until = flown * flight.scenario().dt
    assert [s for s in said if s[0] < until] == [s for s in expected_said if s[0] < until]
    # what each flight is there for happened
    avoidance, pickup = core.control.avoidance, core.control.pickup
    texts = [text for _, _, text in said]
    if name.startswith("replans"):
        assert avoidance.replans >= 3 and not avoidance.no_route
    elif name == "no route, keeping station":
        assert avoidance.no_route and avoidance.refuge is not None
        assert any(text.startswith("No route") and "keeping station" in text for text in texts), texts
    elif name == "rally point fallback":
        assert any(text.startswith("Route to the rally point") for text in texts), texts
        assert pickup.point in core.geofence.rally
    elif name.startswith("rollouts, pickup"):
        assert len(law.changes) >= 2 and law.planner.rounds >= 3  # the rollouts' outlooks are in the comparison
        assert pickup.point == core.geofence.rally[0]
    elif name == "fence uploaded mid-flight":
        routes = [t for t, _, text in said if text.startswith("Route to")]
        assert routes and routes[0] >= 100.0  # a route round the pier, once it was uploaded
        assert core.geofence.index is None and not core.geofence.rally and not avoidance.active  # cleared
    elif name == "parameters set mid-flight":
        assert core.params["FTC_OA_EN"] == 1 and core.params["FTC_CUR_TAU"] == 60.0
        routes = [t for t, _, text in said if text.startswith("Route to")]
        assert any(300.0 <= t < 450.0 for t in routes) and any(t >= 950.0 for t in routes), said
