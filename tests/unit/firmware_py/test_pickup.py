"""firmware_py.pickup: the pickup point (the recovery point or a rally point) judged by the battery
policy's predictions, with hysteresis and a dwell, said when it changes; the way measured along the
route round a fence, within the step's budget of segment tests; the policy's closest_at_horizon.
And the controller core: it homes to the pickup chosen, reports it as the point homed to, and keeps
HOME at the recovery point."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from firmware_py import pickup as P
from firmware_py.avoidance import PARAMS as AVOIDANCE_PARAMS
from firmware_py.avoidance import RouteFence
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.sliced_work import PIECE_MAX_UNITS

PARAMS = {**{d.name: d.default for d in (*P.PARAMS, *AVOIDANCE_PARAMS)}, "FTC_HOME_X": 0.0, "FTC_HOME_Y": 0.0}
HOME = (0.0, 0.0)
RALLY = ((100.0, 0.0), (0.0, 100.0))


def pickup(rally=RALLY, params=PARAMS, say=None) -> P.PickupChoice:
    """A PickupChoice with ``rally`` points in force (what it reads of a Geofence)."""
    return P.PickupChoice(SimpleNamespace(rally=tuple(rally)), params, say)


class Said:
    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def __call__(self, severity: str, text: str) -> None:
        self.lines.append((severity, text))


def by_way(point, way_m):
    """A stand-in for the policy: it gets 50 m along the way by T_f."""
    return max(way_m - 50.0, 0.0)


def test_without_rally_points_or_a_policy_the_pickup_is_the_recovery_point():
    assert pickup(()).update(0.0, 90.0, 0.0, by_way, None, 0) == HOME
    choice = pickup()
    assert choice.update(0.0, 90.0, 0.0, None, None, 0) == HOME
    assert pickup(params={**PARAMS, "FTC_PU_EN": 0}).update(0.0, 90.0, 0.0, by_way, None, 0) == HOME
    assert choice.surveys == 0 and choice.changes == 0


def test_the_rally_point_predicted_closest_is_taken_said_once_and_kept_within_the_hysteresis():
    said = Said()
    choice = pickup(say=said)
    # from (90, 0): the recovery point 90 m away (40 m short at T_f), rally point 1 10 m away (there)
    assert choice.update(0.0, 90.0, 0.0, by_way, None, 0) == RALLY[0]
    assert choice.predicted == {HOME: 40.0, RALLY[0]: 0.0, RALLY[1]: pytest.approx(math.hypot(90, 100) - 50)}
    assert said.lines == [("NOTICE", "Pickup: rally point 1, predicted 0 m from it at T_f (the recovery point: 40 m)")]
    # next survey, from where the recovery point is better, but by 2 m, less than FTC_PU_HYST: kept
    t = P.SURVEY_PERIOD_S + PARAMS["FTC_PU_DWELL"]
    assert choice.update(t, 48.0, 0.0, by_way, None, 0) == RALLY[0]
    assert choice.predicted[HOME] == 0.0 and choice.predicted[RALLY[0]] == pytest.approx(2.0)
    assert choice.changes == 1
    assert pickup().update(0.0, 48.0, 0.0, by_way, None, 0) == HOME  # afresh: the recovery point
    # from the far side the recovery point is 10 m better or more: back to it
    t += P.SURVEY_PERIOD_S
    assert choice.update(t, -60.0, 0.0, by_way, None, 0) == HOME
    assert said.lines[-1] == ("NOTICE", "Pickup: the recovery point, predicted 10 m from it at T_f "
                                        "(rally point 1: 110 m)")


def test_a_change_waits_for_the_dwell_and_an_unknown_energy_changes_nothing():
    params = {**PARAMS, "FTC_PU_DWELL": 100.0}
    choice = pickup(params=params)
    choice.update(0.0, 90.0, 0.0, by_way, None, 0)
    assert choice.point == RALLY[0]
    choice.update(P.SURVEY_PERIOD_S, -60.0, 0.0, by_way, None, 0)  # better, but within the dwell
    assert choice.point == RALLY[0] and choice.surveys == 2
    choice.update(100.0 + 0.1, -60.0, 0.0, by_way, None, 0)  # the next survey is past the dwell
    assert choice.point is None and choice.changes == 2
    unknown = pickup(params=params)
    unknown.update(0.0, 90.0, 0.0, lambda point, way: None, None, 0)
    assert unknown.point is None and unknown.surveys == 1


def test_new_rally_points_are_judged_afresh_from_the_recovery_point():
    said = Said()
    in_force = SimpleNamespace(rally=RALLY)
    choice = P.PickupChoice(in_force, PARAMS, said)
    choice.update(0.0, 90.0, 0.0, by_way, None, 0)
    assert choice.point == RALLY[0]
    in_force.rally = ((0.0, 500.0),)  # uploaded
    assert choice.update(1.0, 90.0, 0.0, by_way, None, 0) == HOME
    assert said.lines[-1] == ("NOTICE", "Pickup: the recovery point (the rally points or the fence changed)")


WALL = Fence(polygons=(PolygonZone(((40.0, -60.0), (44.0, -60.0), (44.0, 60.0), (40.0, 60.0)), False),))


def test_round_a_fence_the_way_is_the_route_measured_within_the_step_budget():
    """A wall between the vehicle and the recovery point: its way is the route round the wall (longer than
    the line), measured over steps of at most ``budget`` units of work (and the piece under way); rally point
    1, on the vehicle's side, wins."""
    keep = RouteFence(WALL, 5.0, FenceIndex(WALL))
    choice = pickup()
    given, steps = [], 0
    while True:
        given.append(choice.update(0.1 * steps, 90.0, 0.0, by_way, keep, 40))
        steps += 1
        if choice.predicted:
            break
        assert steps < 500
    assert all(point == HOME for point in given[:-1]) and given[-1] == RALLY[0] and steps > 1
    assert choice.work <= (40 + PIECE_MAX_UNITS) * steps
    # the recovery point's way bends round the wall's end: at least the two legs via its corner
    round_wall = math.hypot(90.0 - 44.0, 65.0) + math.hypot(44.0, 65.0)
    assert choice.predicted[HOME] >= round_wall - 50.0 - 1.0 > 90.0 - 50.0


def test_the_policy_s_closest_at_horizon_is_zero_where_a_set_arrives_and_the_least_of_the_sets_else():
    from firmware_py.policy import CoefficientPolicy, SetPrediction, coasting_distance
    slow = SetPrediction(0.95, (0.0, 100.0, 1000.0), (0.0, 2000.0, 20000.0), 5.0, 1.0, 1.0)  # 0.05 m/s
    fast = SetPrediction(0.05, (0.0, 100.0, 1000.0), (0.0, 1000.0, 10000.0), 20.0, 1.0, 1.0)  # 0.1 m/s
    policy = CoefficientPolicy((slow, fast))
    assert policy.closest_at_horizon(50.0, 1000.0, 1e9, False) == 0.0  # either arrives
    # 100 m in 500 s: neither gets there; the fast set halfway, the slow a quarter of the way
    final = policy.closest_at_horizon(100.0, 500.0, 1e9, False)
    assert final == pytest.approx(min(p.distance_at_horizon(100.0, 500.0, 1e9, False) for p in (slow, fast)))
    assert final == pytest.approx(50.0)  # the fast set's half-way
    dry = policy.closest_at_horizon(100.0, 500.0, 0.0, False)
    assert dry == pytest.approx(coasting_distance(100.0, 500.0, None))  # no energy: where it is


def test_the_controller_core_homes_to_the_rally_point_it_chose_as_the_closed_loop_does():
    """chi0w on 25 kJ, too little for the recovery point 99 m off, a rally point 30 m off: the core
    chooses it, says so, reports it as the point homed to (HOME stays the recovery point) and waits
    there; the closed loop (homing-eval's) flies the same flight to the bit."""
    from helpers_core import TABLE, odometry

    from firmware_py import inputs as I
    from firmware_py import law_selector
    from firmware_py.adaptive import AdaptiveFourierLaw
    from firmware_py.controller import Controller
    from firmware_py.fence import Fence
    from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
    from firmware_py.hold import HoldGate
    from firmware_py.model.closed_loop import RouteSetup
    from firmware_py.model.paper import CHI_0W
    from firmware_py.model.plant import Plant, Scenario
    from firmware_py.params import ParamStore
    from firmware_py.plan_file import Plan, RallyPoint
    from firmware_py.service.param_registry import registry
    from sim_bridge.eval.evaluator import simulate

    rally, energy = (70.0, 40.0), 25_000.0
    scenario = Scenario(x0=CHI_0W, battery_energy_j=energy, reach_radius=3.0, duration=1600.0)
    store = ParamStore(registry(), law_selector.param_fixups(TABLE))
    store.update({"FTC_LAMBDA": -1.0, "FTC_BATT_J": energy, "FTC_ARRIVE_R": 3.0, "FTC_HOLD_REL": 6.0,
                  "FTC_TF": 1600.0})
    core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)
    core.replace_plan(Plan(rally=(RallyPoint(*to_geodetic(*rally, DEFAULT_ORIGIN)),)))
    plant = Plant(scenario)
    core.arm(0.0)
    texts, targets = [], set()
    while not plant.done:
        t = plant.t_s
        core.on_input(I.Battery(voltage=15.8, current=1.8, remaining=plant.battery.remaining_fraction,
                                energy_consumed=plant.battery.energy_used_j, charge_consumed=None), t)
        out = core.lockstep(odometry(t, plant.state))
        texts += [e.text for e in core.take_events()]
        targets.add(core.status.route_target)
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    chosen = [text for text in texts if text.startswith("Pickup:")]
    assert chosen and chosen[0].startswith("Pickup: rally point 1, predicted ") and len(chosen) == 1
    assert core.control.pickup.point == pytest.approx(rally) and core.status.home == (0.0, 0.0)
    assert targets >= {core.control.pickup.point}
    assert math.dist(plant.state[:2], rally) < 10.0  # waiting at the rally point, not short of the recovery point
    reference = AdaptiveFourierLaw(TABLE, "starboard", initial_lambda=0.5)
    expected = simulate(reference, scenario, hold=HoldGate(3.0, 6.0),
                        route=RouteSetup(Fence(), FenceIndex(Fence()), (core.control.pickup.point,)))
    assert plant.battery.energy_used_j == pytest.approx(expected.j_e, rel=1e-9)
    assert plant.state == pytest.approx(expected.final_state, abs=1e-6)
