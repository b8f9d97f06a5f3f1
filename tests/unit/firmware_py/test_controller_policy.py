"""The battery policy inside the controller core (FTC_LAMBDA = -1), flown in-process
against the plant: the same decisions and the same run as homing-eval --lambda auto."""

from __future__ import annotations

import math

import pytest
from helpers_core import TABLE, odometry

from firmware_py import inputs as I
from firmware_py import law_selector as C
from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.controller import Controller
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.hold import HoldGate
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Plant, Scenario
from firmware_py.modes import Mode
from firmware_py.params import ParamStore
from firmware_py.service.param_registry import registry
from sim_bridge.eval.evaluator import simulate


def core(**params) -> Controller:
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(params)
    return Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)


def fly(c: Controller, scenario: Scenario, report_battery=True):
    """Lockstep, in-process: the controller core against the plant and the SITL's battery."""
    plant = Plant(scenario)
    battery, events, statuses, lams = plant.battery, [], set(), []
    c.arm(0.0)
    while not plant.done:
        t = plant.t_s
        if report_battery:
            c.on_input(I.Battery(voltage=15.8, current=1.8, remaining=battery.remaining_fraction,
                                 energy_consumed=battery.energy_used_j, charge_consumed=None), t)
        out = c.lockstep(odometry(t, plant.state))
        events += c.take_events()
        statuses.add(c.system_status)
        lams.append(out.lam)
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    return battery, events, statuses, lams


def test_auto_lambda_in_the_controller_is_the_evaluators_policy():
    scenario = Scenario(x0=CHI_0W, battery_energy_j=46_000.0, reach_radius=3.0)
    c = core(FTC_LAMBDA=-1.0, FTC_BATT_J=46_000.0, FTC_ARRIVE_R=3.0, FTC_HOLD_REL=6.0, FTC_TF=1600.0)
    battery, events, statuses, lams = fly(c, scenario)
    reference = AdaptiveFourierLaw(TABLE, "starboard", initial_lambda=0.5)
    expected = simulate(reference, scenario, hold=HoldGate(3.0, 6.0))
    assert battery.depleted_at_s is None and expected.battery_exhausted_s is None
    assert battery.energy_used_j == pytest.approx(expected.j_e, rel=1e-9)
    assert c.laws.law.changes == reference.changes  # the same decisions at the same times
    texts = [e.text for e in events]
    assert sum("Battery policy: lambda" in t for t in texts) == len(reference.changes) - 1 + (reference.changes[0][1] != 0.5)
    assert statuses <= {"ACTIVE", "CRITICAL"} and lams[0] != 0.5


def test_unknown_energy_keeps_the_default_set_without_pretending():
    scenario = Scenario(x0=CHI_0W, duration=120.0, battery_energy_j=46_000.0)
    for kw in ({"report_battery": False}, {}):
        c = core(FTC_LAMBDA=-1.0, FTC_BATT_J=0.0 if kw == {} else 46_000.0)
        _, events, statuses, lams = fly(c, scenario, **kw)
        assert set(lams) == {0.5}
        assert not any("Battery policy" in e.text for e in events)
        assert statuses == {"ACTIVE"}


def test_nothing_fits_flies_the_set_that_ends_closest_and_says_critical():
    scenario = Scenario(x0=CHI_0W, duration=60.0, battery_energy_j=20_000.0)
    c = core(FTC_LAMBDA=-1.0, FTC_BATT_J=20_000.0)
    _, events, statuses, lams = fly(c, scenario)
    assert "CRITICAL" in statuses
    critical = [e.text for e in events if e.severity == "CRITICAL" and "no coefficient set fits" in e.text]
    assert critical and "m from the point at T_f" in critical[0]  # what it expects, said
    law = c.laws.law  # its first choice, at t = 0: 99.4 m out, 20 kJ, 1600 s to T_f
    finals = {p.lam: p.distance_at_horizon(math.hypot(*CHI_0W[:2]), 1600.0, 20_000.0, True)
              for p in law.policy.predictions}
    first = law.changes[0][1]
    assert finals[first] <= min(finals.values()) + 2.0 < finals[0.95]  # not the most economical: it ends short
    assert c.modes.mode == Mode.HOMING  # still homing: closing in is the best it can do
    c.disarm(61.0)
    assert c.system_status == "STANDBY"


def test_fixed_lambda_ignores_the_battery():
    scenario = Scenario(x0=CHI_0W, duration=60.0, battery_energy_j=20_000.0)
    c = core(FTC_LAMBDA=0.05, FTC_BATT_J=20_000.0)
    _, events, statuses, lams = fly(c, scenario)
    assert set(lams) == {0.05} and statuses == {"ACTIVE"}
    assert not any("Battery policy" in e.text for e in events)


@pytest.mark.parametrize("where", ["in the step", "helper process"])
def test_the_controllers_rollouts_are_the_evaluators(where):
    """The service's rollouts (its config's vehicle, the parameters' point, rate and hold radii)
    take the same decisions at the same times as homing-eval's, and each finished round is reported;
    run by the service's helper process (lockstep) they are the same."""
    from firmware_py.model.rollout import ServiceRollouts, automatic_law
    from firmware_py.model.vehicle import PAPER
    from firmware_py.planner import PlannerSettings
    from firmware_py.service.rollout_helper import HelperPlanners, RolloutHelper

    scenario = Scenario(x0=CHI_0W, duration=700.0, battery_energy_j=14_000.0, reach_radius=3.0, current=(0.02, -0.03))
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(dict(FTC_LAMBDA=-1.0, FTC_BATT_J=14_000.0, FTC_ARRIVE_R=3.0, FTC_HOLD_REL=6.0, FTC_TF=700.0,
                      FTC_ROLL_PER=200.0))
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN, rollouts=ServiceRollouts(PAPER))
    if where == "helper process":
        helper = RolloutHelper()
        helper.start()
        c.use_planners(HelperPlanners(helper))
    try:
        battery, events, _, _ = fly(c, scenario)
    finally:
        c.close()
    assert type(c.laws.law.planner).__name__ == ("HelperPlanner" if where == "helper process" else "RolloutPlanner")
    reference = automatic_law(TABLE, scenario, HoldGate(3.0, 6.0), planner=PlannerSettings(period_s=200.0),
                              initial_lambda=0.5)  # the service starts on its default_lambda
    expected = simulate(reference, scenario, hold=HoldGate(3.0, 6.0))
    law = c.laws.law
    assert law.planner.rounds == reference.planner.rounds == 3  # at 120, 320 and 520 s
    assert law.outlook.final_m == reference.outlook.final_m
    assert law.changes == reference.changes
    assert battery.energy_used_j == pytest.approx(expected.j_e, rel=1e-9)
    reports = [e.text for e in events if e.text.startswith("Rollouts from")]
    assert len(reports) == 3 and "coasting" in reports[0]


def test_a_disarm_drops_the_round_in_progress_and_the_outlook():
    from firmware_py.model.rollout import ServiceRollouts
    from firmware_py.model.vehicle import PAPER

    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(dict(FTC_LAMBDA=-1.0, FTC_BATT_J=14_000.0, FTC_TF=700.0, FTC_ROLL_PER=100.0, FTC_ROLL_STEPS=100))
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN, rollouts=ServiceRollouts(PAPER))
    plant = Plant(Scenario(x0=CHI_0W, duration=700.0, battery_energy_j=14_000.0))
    c.arm(0.0)
    while plant.t_s < 125.0:  # the first round starts at 120 s and takes minutes at 100 steps a tick
        t = plant.t_s
        c.on_input(I.Battery(voltage=15.8, current=1.8, remaining=plant.battery.remaining_fraction,
                             energy_consumed=plant.battery.energy_used_j, charge_consumed=None), t)
        out = c.lockstep(odometry(t, plant.state))
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    law = c.laws.law
    assert law.planner.running
    law.outlook = "stale"  # as if a round had finished before
    c.disarm(plant.t_s)
    c.lockstep(odometry(plant.t_s, plant.state))
    assert not law.planner.running and law.outlook is None


def fly_changing(changes=(), duration=600.0, energy=10_000.0, period=20.0, jump=None, gauge=None):
    """The controller core with the service's rollouts (in the step) from chi_0w, lockstep, a battery
    of ``energy``; ``changes``: (t, name, value) PARAM_SETs; ``jump``: (at, by, for) s, the clock
    jumping ahead by ``by`` at ``at`` for ``for`` seconds; ``gauge(t, fraction)``: the battery_remaining
    reported (default: the truth). Returns (commands, events, law), and the system statuses in
    ``law.statuses``."""
    from firmware_py.model.rollout import ServiceRollouts
    from firmware_py.model.vehicle import PAPER

    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(dict(FTC_LAMBDA=-1.0, FTC_BATT_J=energy, FTC_TF=duration, FTC_ROLL_PER=period))
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN, rollouts=ServiceRollouts(PAPER))
    plant = Plant(Scenario(x0=CHI_0W, duration=duration, battery_energy_j=energy))
    pending = sorted(changes)
    commands, events, statuses = [], [], []
    c.arm(0.0)
    while not plant.done:
        t = plant.t_s
        while pending and t >= pending[0][0]:
            _, name, value = pending.pop(0)
            assert c.set_param(name, value)
        stamp = t + jump[1] if jump is not None and jump[0] <= t < jump[0] + jump[2] else t
        fraction = plant.battery.remaining_fraction
        if plant.index % 10 == 0:  # BATTERY_STATUS at 1 Hz, as the SITL's
            c.on_input(I.Battery(voltage=15.8, current=1.8,
                                 remaining=fraction if gauge is None else gauge(t, fraction),
                                 energy_consumed=None if gauge is not None else plant.battery.energy_used_j,
                                 charge_consumed=None), stamp)
        out = c.lockstep(odometry(stamp, plant.state))
        events += c.take_events()
        statuses.append(c.system_status)
        commands.append(out.a_port)
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    law = c.laws.law
    law.statuses = statuses
    return commands, events, law


# a minute or more in-process; its twin over UDP with the real service runs every time
# (tests/integration/test_hostile_service.py::test_a_param_set_mid_mission_does_not_throw_the_policys_decision_away)
@pytest.mark.long
def test_a_param_set_that_rebuilds_the_policy_keeps_its_decision_blend_and_schedule():
    """FTC_POL_HYST 500 -> 501 at 160 s rebuilt the automatic law: it started on its own choice at
    once (lambda 0.25 -> 0.95 without a blend, a step of 7 points in the command) and waited 120 s for
    its first round. Now the policy carries on: the flight is the one without the change."""
    reference, ref_events, ref_law = fly_changing()
    assert ref_law.changes[-1] == (130.0, 0.3)  # the rollouts moved lambda (0.95 -> 0.3), with a blend
    commands, events, law = fly_changing([(160.0, "FTC_POL_HYST", 501.0)])
    assert commands == reference and law.changes == ref_law.changes
    rounds = [e.text for e in events if e.text.startswith("Rollouts from")]
    assert rounds == [e.text for e in ref_events if e.text.startswith("Rollouts from")]
    # a change of the rollouts' own settings builds a new planner: its schedule goes on, no step in the command
    commands, events, law = fly_changing([(165.0, "FTC_ROLL_PER", 25.0)])
    starts = [float(e.text.split("t=")[1].split(" ")[0]) for e in events if e.text.startswith("Rollouts from")]
    # the round from 160 s was in progress at 165 s: dropped (the old settings'), a new one at once, then every 25 s
    assert starts[:4] == [120.0, 140.0, 165.0, 190.0]
    steps = [abs(b - a) for a, b in zip(commands, commands[1:])]
    assert max(steps) <= max(abs(b - a) for a, b in zip(reference, reference[1:])) + 1.0


def test_after_the_clock_went_back_every_timer_of_the_policy_restarts():
    """The clock 3 h ahead for 5 s at 200 s, then back: the policy's next decision, its dwell, the blend
    and the rollouts' schedule stayed on the future clock (no decision, no round for 3 h). Now they go
    on: decisions at once, a round first_s after the reset, and no step in the command. (A 400 s
    mission: the round after the reset is due by 326 s; 600 s cost half as much again.)"""
    duration = 400.0
    commands, events, law = fly_changing(duration=duration, jump=(200.0, 3 * 3600.0, 5.0))
    texts = [e.text for e in events]
    reset = next(i for i, text in enumerate(texts) if text.startswith("Clock went back"))
    after = [text for text in texts[reset:] if text.startswith("Rollouts from")]
    assert after and float(after[0].split("t=")[1].split(" ")[0]) <= 205.0 + 120.0 + 1.0
    assert law.last_decision is not None and law._next_decision_s <= duration + 1.0  # decisions went on
    steps = [abs(b - a) for a, b in zip(commands[1990:2100], commands[1991:2100])]
    assert max(steps) < 5.0  # across the jumps: no step in the command


# a minute or more in-process; its twin over UDP with the real service runs every time
# (tests/integration/test_hostile_service.py::test_battery_reports_that_flap_are_not_believed_and_the_verdict_does_not_flap)
@pytest.mark.long
def test_battery_reports_that_flap_do_not_move_the_policy_nor_its_verdict():
    """battery_remaining alternating 100 % / 0 % every second from 100 s to 140 s: CRITICAL "nothing fits"
    texts and the system status toggled every second, and one 0 % at the end of a dwell moved lambda.
    Now the 0 % reports are not believed (one WARNING), and the flight is the honest gauge's."""
    honest, _, honest_law = fly_changing(gauge=lambda t, fraction: fraction)
    flapping, events, law = fly_changing(
        gauge=lambda t, fraction: (1.0 if int(t) % 2 else 0.0) if 100.0 <= t < 140.0 else fraction)
    texts = [(e.severity, e.text) for e in events]
    implausible = [text for severity, text in texts if "implausible" in text]
    assert len(implausible) == 1
    criticals = [text for severity, text in texts if severity == "CRITICAL" and "Battery" in text]
    assert len(criticals) <= 1 and all(t < 100.0 or t >= 150.0 for t, _ in law.changes[1:])
    toggles = sum(a != b for a, b in zip(law.statuses, law.statuses[1:]))
    assert toggles <= 2
    # no change of the set on the flapping reports; what came before is the honest gauge's
    assert law.changes[:2] == honest_law.changes[:2] and not any(100.0 <= t < 142.0 for t, _ in law.changes)
