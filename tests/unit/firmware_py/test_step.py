"""One definition of a control step: the controller core (fed SI input, lockstep) and the in-process
closed loop that homing-eval runs produce the same commands, step for step, over a whole mission on
the simulator's navigation sensors, with the battery policy and its rollouts and the hold gate."""

from __future__ import annotations

import math

import pytest

from firmware_py import inputs as I
from firmware_py import law_selector as C
from firmware_py.coefficients import default_table_path, load_table
from firmware_py.controller import Controller
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.hold import HoldGate
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Plant, Scenario
from firmware_py.model.rollout import ServiceRollouts, automatic_law
from firmware_py.model.vehicle import PAPER
from firmware_py.params import ParamStore
from firmware_py.planner import PlannerSettings
from firmware_py.service.param_registry import registry
from sim_bridge.eval.evaluator import simulate
from sim_bridge.world.sensors import SENSOR_PRESETS, NavigationSensors

TABLE = load_table(default_table_path())


def controller_commands(scenario: Scenario, sensors, seed: int, params: dict) -> list[float]:
    """The controller core flown against the plant: each step the sensors' sample (no position
    between fixes) and the battery's energy left, as the evaluator's law sees them."""
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(params)
    core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN, rollouts=ServiceRollouts(PAPER))
    plant = Plant(scenario)
    measure = NavigationSensors(sensors, scenario.dt, seed).measure
    core.arm(0.0)
    commands = []
    while not plant.done:
        t = plant.t_s
        x, y, psi, u, v, r = measure(plant.index, plant.state)
        battery = plant.battery
        core.on_input(I.Battery(remaining=battery.remaining_fraction), t)
        q = (math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))
        out = core.lockstep(I.Odometry(t, "LOCAL_NED", "BODY_FRD", x, y, 0.0, q, psi, u, v, r))
        commands.append(out.a_port)
        plant.command(out.a_port, out.a_stbd)
        plant.step(record=False)
    core.close()
    return commands


# acoustic: latency, losses and outliers; GNSS (the same code on cleaner fixes) with -m long
@pytest.mark.parametrize("sensors", ["acoustic", pytest.param("gnss", marks=pytest.mark.long)])
def test_the_controller_core_and_the_closed_loop_command_alike_on_sensors_with_the_battery_policy(sensors):
    # 800 s on 15 kJ, a round every 200 s: the battery runs out at 506 s after four choices of the policy
    # (the 1600 s mission on 30 kJ, 1033 s and three choices, took 35 s of CPU for the same comparison)
    spec = SENSOR_PRESETS[sensors]
    scenario = Scenario(x0=CHI_0W, duration=800.0, battery_energy_j=15_000.0, reach_radius=3.0,
                        current=(0.02, -0.03))
    hold = HoldGate(3.0, 6.0)
    law = automatic_law(TABLE, scenario, hold, planner=PlannerSettings(period_s=200.0), initial_lambda=0.5)
    evaluated = simulate(law, scenario, hold=hold, sensors=spec, seed=3, record=True)
    # until the battery is empty: from then on the plant drives nothing, and the closed loop no longer
    # evaluates the law (a controller cannot know; the flight is the same)
    assert evaluated.battery_exhausted_s is not None
    flown = int(round(evaluated.battery_exhausted_s / scenario.dt))
    expected = [sample.cmd_port for sample in evaluated.trajectory][:flown]
    commands = controller_commands(scenario, spec, 3, dict(FTC_LAMBDA=-1.0, FTC_BATT_J=15_000.0, FTC_ARRIVE_R=3.0,
                                                           FTC_HOLD_REL=6.0, FTC_TF=800.0, FTC_ROLL_PER=200.0))[:flown]
    differing = [i for i, (a, b) in enumerate(zip(commands, expected)) if a != b]
    assert len(law.changes) >= 3  # the policy chose, and changed its mind: its rollouts are in the comparison
    assert len(commands) == len(expected) > 5_000 and not differing, \
        f"{len(differing)} steps differ, the first at t = {differing[0] * 0.1:.1f} s: {commands[differing[0]]} " \
        f"against {expected[differing[0]]}"
