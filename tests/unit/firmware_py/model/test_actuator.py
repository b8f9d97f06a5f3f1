"""The thrusters' dynamics (firmware_py.model.actuator) alone and inside the plant: the lag's
step response, the delay to within one step, the dead zone, the rate limit, power on
the propeller's speed, and the ideal thruster reproducing the paper's plant exactly."""

from __future__ import annotations

import dataclasses
import math

import pytest

from firmware_py.model.actuator import Thruster
from firmware_py.model.medusa import DEFAULT_PARAMS, thruster_power
from firmware_py.model.plant import Plant, Scenario
from firmware_py.model.vehicle import PAPER, ActuatorParams

POLE = 7.2115  # rad/s, DSOR's thruster model


def step_response(params: ActuatorParams, h: float, steps: int, command: float = 50.0) -> list[float]:
    """The propeller's speed at the start of each step after a step of the command at t = 0."""
    thruster = Thruster(params, h)
    speeds = []
    for _ in range(steps):
        speeds.append(thruster.speed)
        thruster.step(command)
    return speeds


def test_lag_reaches_63_percent_at_one_time_constant():
    h = 1.0 / POLE / 10  # ten steps per time constant
    speeds = step_response(ActuatorParams(lag_pole_rad_s=POLE), h, 60)
    assert speeds[0] == 0.0
    assert speeds[10] / 50.0 == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)  # 63.2 % at t = 1/pole
    assert speeds[59] / 50.0 == pytest.approx(1.0 - math.exp(-5.9), rel=1e-12)
    # what the step drives with is the mean speed over the step: between its start and its end
    thruster = Thruster(ActuatorParams(lag_pole_rad_s=POLE), 0.1)
    _, mean = thruster.step(50.0)
    assert 0.0 < mean < thruster.speed < 50.0


@pytest.mark.parametrize("h", [0.1, 0.025, 0.01])
def test_delay_holds_the_command_back_to_within_one_step(h):
    delay = 0.345
    thruster = Thruster(ActuatorParams(delay_s=delay), h)
    driven = [thruster.step(60.0)[0] for _ in range(100)]
    first = next(k for k, value in enumerate(driven) if value != 0.0)
    assert delay <= first * h < delay + h


def test_dead_zone_drives_nothing_below_it_and_is_not_a_shift():
    thruster = Thruster(ActuatorParams(dead_zone=8.6), 0.1)
    assert thruster.step(8.5) == (0.0, 0.0) and thruster.step(-8.5) == (0.0, 0.0)
    assert thruster.step(8.6) == (8.6, 8.6) and thruster.step(-30.0) == (-30.0, -30.0)


def test_rate_limit_slews_the_command():
    thruster = Thruster(ActuatorParams(rate_limit_per_s=100.0), 0.1)
    driven = [thruster.step(60.0)[0] for _ in range(8)]
    assert driven == pytest.approx([10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 60.0, 60.0])
    assert thruster.step(-60.0)[0] == pytest.approx(50.0)


def test_ideal_thruster_follows_at_once():
    thruster = Thruster(ActuatorParams(), 0.1)
    assert ActuatorParams().ideal and thruster.step(42.0) == (42.0, 42.0) and thruster.step(0.0) == (0.0, 0.0)


def test_power_runs_on_the_propeller_speed_not_the_command():
    """With a slow lag, the first period after a step draws far less than the command would."""
    scenario = Scenario(x0=(50.0, 0.0, 0.0, 0.0, 0.0, 0.0), duration=10.0,
                        actuator=ActuatorParams(lag_pole_rad_s=1.0))
    plant = Plant(scenario)
    plant.command(60.0, 0.0)
    first = plant.step()
    assert first.a_port == pytest.approx(60.0 * (1.0 - (1.0 - math.exp(-0.1)) / 0.1))  # the mean speed
    assert first.power_w == pytest.approx(thruster_power(0.0, 0.0, first.a_port) + DEFAULT_PARAMS.P_hotel)
    assert first.power_w < thruster_power(0.0, 0.0, 60.0) + DEFAULT_PARAMS.P_hotel
    assert first.cmd_port == 60.0  # what the driver holds


def test_a_driver_that_is_off_draws_nothing_while_the_propeller_spins_down():
    scenario = Scenario(x0=(50.0, 0.0, 0.0, 0.0, 0.0, 0.0), duration=10.0,
                        actuator=ActuatorParams(lag_pole_rad_s=2.0))
    plant = Plant(scenario)
    plant.command(60.0, 0.0)
    for _ in range(10):
        plant.step()
    plant.command(0.0, 0.0)
    off = plant.step()
    assert off.a_port > 10.0 and off.power_w == DEFAULT_PARAMS.P_hotel


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_an_ideal_actuator_of_another_vehicle_is_the_paper_plant(integrator):
    """The vehicle file's actuator fields at their ideal values take the paper's path: same numbers."""
    from firmware_py.coefficients import default_table_path, load_table
    from firmware_py.law import FourierLaw
    from sim_bridge.eval.evaluator import simulate

    law = FourierLaw(load_table(default_table_path()).row(0.5).theta)
    base = Scenario(duration=120.0, integrator=integrator)
    tiny = dataclasses.replace(base, actuator=ActuatorParams(lag_pole_rad_s=1e9))  # practically instant
    a, b = simulate(law, base), simulate(law, tiny)
    assert PAPER.actuator.ideal and b.j_ise == pytest.approx(a.j_ise, rel=1e-6) and b.j_e == pytest.approx(a.j_e, rel=1e-6)
