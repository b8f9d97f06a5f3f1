"""The battery policy's rollouts: the planner's slicing and timing (pure, a fake model), the
policy's ranking by an outlook, the rollout model against the flight it predicts, and a
pickup-grid case that only the rollouts bring within the bar."""

import math

import pytest

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.model.closed_loop import ClosedLoop
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import Scenario
from firmware_py.model.rollout import RolloutFactory, automatic_law
from firmware_py.model.vehicle import PAPER
from firmware_py.planner import (
    COAST,
    LeadIn,
    Outlook,
    PlannerSettings,
    RolloutPlanner,
    Standing,
)
from firmware_py.policy import CoefficientPolicy, PolicySettings, SetPrediction
from sim_bridge.eval import pickup_grid as G
from sim_bridge.eval.evaluator import simulate

TABLE = load_table(default_table_path())


class FakeRollout:
    """A rollout that takes ``length`` steps and ends ``final`` m away."""

    def __init__(self, length: int, final: float):
        self.length, self.final, self.ran = length, final, 0

    def advance(self, steps: int) -> int:
        used = min(steps, self.length - self.ran)
        self.ran += used
        return used

    @property
    def done(self) -> bool:
        return self.ran >= self.length

    @property
    def final_distance_m(self) -> float:
        return self.final


def standing(t=0.0, time_left=100.0):
    return Standing(t, (50.0, 0.0, 0.0, 0.0, 0.0, 0.0), False, (0.0, 0.0), 10_000.0, time_left)


class FakeModel:
    """Rollouts of 40 steps ending theta[0] m away (the thruster off: 5 m)."""

    def __init__(self, refuse: bool = False):
        self.built, self.refuse = [], refuse

    def steps(self, stand):
        return 40

    def __call__(self, stand, theta, lead):
        if self.refuse:
            raise ValueError("x0 must be finite")
        rollout = FakeRollout(40, 5.0 if theta is None else float(theta[0]))
        self.built.append((stand, theta, lead, rollout))
        return rollout


def fake_planner(steps_per_tick=25, period_s=60.0, first_s=10.0, model=None):
    model = model or FakeModel()
    thetas = {0.1: (7.0,), 0.5: (3.0,), 0.9: (9.0,)}
    return RolloutPlanner(model, thetas, PlannerSettings(period_s, steps_per_tick, first_s)), model.built


def test_the_planner_starts_after_first_s_then_every_period():
    planner, _ = fake_planner()
    assert not planner.due(100.0)  # the first call starts the clock
    assert not planner.due(109.9)
    assert planner.due(110.0)
    planner.begin(standing(110.0))
    assert not planner.due(115.0)  # a round is running
    while planner.advance() is None:
        pass
    assert not planner.due(169.9) and planner.due(170.0)


def test_a_round_is_stepped_within_the_budget_and_gives_every_set_and_coasting():
    planner, built = fake_planner(steps_per_tick=25)
    planner.due(0.0)
    planner.begin(standing(10.0), (3.0,), 5.0)
    assert len(built) == 4 and built[-1][1] is None  # three sets, then the thruster off
    ticks, outlook = 0, None
    while outlook is None:
        before = sum(r.ran for *_, r in built)
        outlook = planner.advance()
        assert sum(r.ran for *_, r in built) - before <= 25
        ticks += 1
    assert ticks == math.ceil(4 * 40 / 25)
    # every rollout flew the set in force for as many control periods as the round took
    assert {lead for *_, lead, _ in built} == {LeadIn((3.0,), ticks, 5.0)}
    assert outlook.t_s == 10.0 and outlook.steps == 160
    assert dict(outlook.final_m) == {0.1: 7.0, 0.5: 3.0, 0.9: 9.0, COAST: 5.0}
    assert outlook.best() == 3.0 and planner.rounds == 1 and not planner.running


def test_a_start_the_model_refuses_is_not_retried_every_tick():
    planner, _ = fake_planner(period_s=60.0, first_s=0.0, model=FakeModel(refuse=True))
    assert planner.due(0.0)
    with pytest.raises(ValueError):
        planner.begin(standing(0.0))
    assert not planner.due(1.0) and planner.due(60.0) and not planner.running


def test_bad_planner_settings_are_refused():
    with pytest.raises(ValueError, match="period"):
        RolloutPlanner(lambda s, t: None, {}, PlannerSettings(period_s=-1.0))
    with pytest.raises(ValueError, match="steps per tick"):
        RolloutPlanner(lambda s, t: None, {}, PlannerSettings(steps_per_tick=0))


# -- the policy ranks by the outlook --------------------------------------------------

DIST = (0.0, 50.0, 100.0)
SETS = tuple(SetPrediction(lam, DIST, (0.0, 560.0 + 40 * k, 1110.0 + 80 * k), homing_power_w=30.0 - k,
                           wait_power_w=28.0, hold_power_w=26.0) for k, lam in enumerate((0.05, 0.5, 0.95)))


def short_policy(initial=0.5):
    return CoefficientPolicy(SETS, PolicySettings(reserve_j=0.0, hysteresis_j=0.0, min_dwell_s=20.0), initial)


def test_the_outlook_overrules_a_prediction_that_ends_farther_than_the_closest_plus_the_margin():
    p = short_policy()
    chosen = p.update(0.0, 20_000.0, 100.0, 1600.0)  # nothing fits: the predictions' pick
    assert chosen.fits is False
    other = next(s.lam for s in SETS if s.lam != chosen.lam)
    finals = {s.lam: 30.0 for s in SETS} | {other: 20.0, COAST: 60.0}
    d = p.update(100.0, 20_000.0, 100.0, 1500.0, outlook=Outlook(90.0, finals, 1))
    assert d.lam == other and d.changed and not d.coast
    assert d.predicted_final_m == 20.0 and d.reason.startswith("rollouts:")
    assert d.fits is False  # the verdict on the energy is still the predictions'


def test_the_set_in_force_stays_within_the_margin_then_the_predictions_choice_then_the_closest():
    p = short_policy()
    pick = p.update(0.0, 20_000.0, 100.0, 1600.0).lam  # in force from here
    a, b = [s.lam for s in SETS if s.lam != pick]
    # within 2 m of the closest: the set in force stays
    near = {pick: 21.5, a: 20.0, b: 40.0, COAST: 60.0}
    d = p.update(100.0, 20_000.0, 100.0, 1500.0, outlook=Outlook(90.0, near, 1))
    assert d.lam == pick and not d.changed
    # far: the closest is taken ...
    far = {pick: 30.0, a: 20.0, b: 21.0, COAST: 60.0}
    assert p.update(200.0, 20_000.0, 100.0, 1400.0, outlook=Outlook(190.0, far, 1)).lam == a
    # ... and kept while it stays within the margin, even if another becomes a little closer
    drift = {pick: 30.0, a: 20.5, b: 19.0, COAST: 60.0}
    assert p.update(300.0, 20_000.0, 100.0, 1300.0, outlook=Outlook(290.0, drift, 1)).lam == a
    # the set in force far, the predictions' choice (pick) within the margin: the predictions decide
    back = {pick: 19.5, a: 30.0, b: 19.0, COAST: 60.0}
    d = p.update(400.0, 20_000.0, 100.0, 1200.0, outlook=Outlook(390.0, back, 1))
    assert d.lam == pick and d.changed and not d.reason.startswith("rollouts:")


def test_the_outlook_can_choose_coasting_and_the_dwell_still_applies():
    p = short_policy()
    p.update(0.0, 20_000.0, 100.0, 1600.0)
    coast = {s.lam: 30.0 for s in SETS} | {COAST: 10.0}
    assert p.update(5.0, 20_000.0, 100.0, 1595.0, outlook=Outlook(0.0, coast, 1)).changed is False  # dwell
    d = p.update(25.0, 20_000.0, 100.0, 1575.0, outlook=Outlook(0.0, coast, 1))
    assert d.coast and d.changed and p.coasting and d.predicted_final_m == 10.0


# -- the model is the flight ----------------------------------------------------------

def test_the_closed_loop_in_slices_is_simulate():
    scenario = Scenario.for_vehicle(PAPER, duration=300.0, current=(0.03, -0.02), battery_energy_j=6000.0,
                                    reach_radius=3.0)
    law = FourierLaw(TABLE.row(0.5).theta, TABLE.lower, TABLE.upper, scenario.failed_side)
    whole = simulate(law, scenario, hold=HoldGate(3.0, 6.0))
    loop = ClosedLoop(law, scenario, hold=HoldGate(3.0, 6.0))
    sizes = []
    while not loop.done:
        sizes.append(loop.advance(777))
    assert sum(sizes) == scenario.steps + 1 and sizes[-1] < 777
    assert loop.result().summary() == whole.summary()


@pytest.mark.parametrize("lam, holding", [(0.05, False), (0.95, True)])
def test_a_rollout_from_the_start_is_the_fixed_sets_flight(lam, holding):
    """Started where the flight starts, in its current and with its battery, a rollout ends where
    flying that set ends, to the bit: the policy ranks the sets by their very flights."""
    x0 = NAMED_INITIAL_CONDITIONS["B"]
    scenario = Scenario.for_vehicle(PAPER, x0=x0, duration=900.0, current=(-0.04, 0.03), battery_energy_j=22_000.0,
                                    reach_radius=3.0)
    gate = HoldGate(3.0, 6.0)
    gate.holding = holding
    theta = TABLE.row(lam).theta
    flown = simulate(FourierLaw(theta, TABLE.lower, TABLE.upper, scenario.failed_side), scenario, hold=gate)
    model = RolloutFactory(scenario, TABLE.lower, TABLE.upper, (3.0, 6.0))
    rollout = model(Standing(0.0, x0, holding, (-0.04, 0.03), 22_000.0, 900.0), theta)
    while not rollout.done:
        rollout.advance(1000)
    assert rollout.final_distance_m == flown.final_distance_m
    coasting = model(Standing(0.0, x0, False, (-0.04, 0.03), 22_000.0, 900.0), None)
    coasting.advance(10**6)
    x, y = x0[0] - 0.04 * 900.0, x0[1] + 0.03 * 900.0  # at rest, the current carries it
    assert coasting.final_distance_m == pytest.approx(math.hypot(x, y), rel=2e-3)


def test_the_lead_in_flies_the_set_in_force_until_the_round_ends():
    x0 = NAMED_INITIAL_CONDITIONS["A"]
    scenario = Scenario.for_vehicle(PAPER, x0=x0, duration=400.0, reach_radius=3.0)
    fast, slow = TABLE.row(0.05).theta, TABLE.row(0.95).theta
    model = RolloutFactory(scenario, TABLE.lower, TABLE.upper, None)
    start = Standing(0.0, x0, False, None, None, 400.0)

    def final(theta, lead):
        rollout = model(start, theta, lead)
        rollout.advance(10**6)
        return rollout.final_distance_m

    def flown(theta):
        return simulate(FourierLaw(theta, TABLE.lower, TABLE.upper, scenario.failed_side), scenario).final_distance_m

    assert final(slow, LeadIn(fast, model.steps(start), 5.0)) == flown(fast)  # never switched
    assert final(slow, LeadIn(fast, 0, 0.0)) == flown(slow)  # switched at once
    switched = final(slow, LeadIn(fast, 1000, 5.0))  # 100 s of the fast set, then the slow one
    assert switched not in (flown(fast), flown(slow)) and math.isfinite(switched)
    assert final(None, LeadIn(fast, 0, 5.0)) == final(None, None)  # coasting from the start


def test_a_rollout_round_a_fence_is_the_closed_loop_s_flight_round_it_to_the_point_homed_to():
    """With the fence (and the margin of now) in the standing, a rollout homes round it as the avoidance
    does, to the standing's target (the pickup point), and ends where the closed loop flying the same
    route ends; its index is built once for the rollouts of a round, or the controller's is used."""
    from firmware_py.fence import Fence, FenceIndex, PolygonZone
    import dataclasses

    from firmware_py.avoidance import RouteFence
    from firmware_py.model.closed_loop import RouteSetup
    x0 = NAMED_INITIAL_CONDITIONS["A"]
    target = (10.0, -5.0)
    wall = Fence(polygons=(PolygonZone(((x0[0] / 2 - 2, -80.0), (x0[0] / 2 + 2, -80.0), (x0[0] / 2 + 2, 80.0),
                                        (x0[0] / 2 - 2, 80.0)), False),))
    scenario = Scenario.for_vehicle(PAPER, x0=x0, duration=2500.0, reach_radius=3.0)
    theta = TABLE.row(0.5).theta
    index = FenceIndex(wall)
    setup = RouteSetup(wall, index, (), (("FTC_OA_MARGIN", 9.0), ("FTC_OA_CUR_K", 0.0), ("FTC_OA_NAV", 0.0)),
                       estimate_current=False)
    flown = simulate(FourierLaw(theta, TABLE.lower, TABLE.upper, scenario.failed_side),
                     dataclasses.replace(scenario, target=target), route=setup)
    model = RolloutFactory(scenario, TABLE.lower, TABLE.upper, None)
    for given in (index, None):
        rollout = model(Standing(0.0, x0, False, None, None, 2500.0, target, RouteFence(wall, 9.0, given)), theta)
        rollout.advance(10**6)
        assert rollout.final_distance_m == flown.final_distance_m < 3.0
        assert rollout.loop.avoidance.route is not None and len(rollout.loop.avoidance.route.points) > 2
    straight = model(Standing(0.0, x0, False, None, None, 2500.0, target), theta)
    straight.advance(10**6)
    assert straight.loop.avoidance.replans == 0 and straight.loop.avoidance.route is None
    own = model(Standing(0.0, x0, False, None, None, 2500.0), theta).loop.plant  # no target: the model's own
    assert (own.x_r, own.y_r) == scenario.target
    kept = Standing(0.0, x0, False, None, None, 1.0, target, RouteFence(wall, 9.0, index))
    assert kept.portable().route == RouteFence(wall, 9.0, None)


def test_the_automatic_law_abandons_a_round_it_cannot_start_and_keeps_flying():
    scenario = Scenario.for_vehicle(PAPER, duration=300.0, battery_energy_j=5000.0, reach_radius=3.0)
    law = automatic_law(TABLE, scenario, HoldGate(3.0, 6.0), planner=PlannerSettings(60.0, 100, 0.0))
    bad = Standing(0.0, (math.nan, 0.0, 0.0, 0.0, 0.0, 0.0), False, None, 5000.0, 300.0)
    law.observe(0.0, 5000.0, 90.0, 300.0, True, None, lambda: bad)
    assert law.planner_error.startswith("rollouts abandoned: x0") and not law.planner.running
    assert law.last_decision is not None and math.isfinite(law.command(50.0, 0.0, 0.0, 0.0, 0.0))


@pytest.mark.slow
def test_a_grid_case_the_predictions_lose_is_won_with_the_rollouts():
    """C, 0.9 v_f towards 45 deg, T_f 1.1x the fastest arrival, 0.8x the cheapest need: the
    predictions alone end more than the slack beyond the best fixed set; with the rollouts the
    automatic choice ends within it."""
    (case,) = G.grid_cases(TABLE, starts=("C",), fractions=(0.9,), directions=(45.0,), horizon_factors=(1.1,),
                           battery_factors=(0.8,))
    outcome = G.fly(case, TABLE)
    assert outcome.passed, outcome
    scenario = Scenario.for_vehicle(PAPER, x0=G.STARTS["C"], duration=case.horizon_s, current=case.current,
                                    reach_radius=3.0, battery_energy_j=case.battery_j)
    hold = HoldGate(3.0, 6.0)
    without = automatic_law(TABLE, scenario, hold, planner=PlannerSettings(period_s=0.0))
    alone = simulate(without, scenario, hold=hold).final_distance_m
    assert alone > outcome.best_fixed_m + G.SLACK_M, (alone, outcome.best_fixed_m)
    assert outcome.auto_m < alone - 3.0
