"""The pack model (firmware_py.model.battery): energy and charge, charge states, exhaustion."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw
from firmware_py.model.battery import Battery, BatteryParams
from firmware_py.model.plant import Plant, Scenario
from sim_bridge.eval.evaluator import simulate

# --- battery ----------------------------------------------------------------------

def test_battery_counts_energy_and_charge():
    battery = Battery(BatteryParams(usable_energy_j=100e3, v_full=16.8, v_empty=15.2))
    assert battery.voltage() == pytest.approx(16.8) and battery.time_remaining() is None
    delivered = battery.draw(160.0, 10.0, 0.0)
    assert delivered == 160.0
    assert battery.energy_used_j == pytest.approx(1600.0)
    assert battery.current_a == pytest.approx(160.0 / 16.8)  # I = P / V
    assert battery.charge_used_c == pytest.approx(10 * 160.0 / 16.8)
    assert battery.remaining_fraction == pytest.approx(0.984)
    assert battery.voltage() == pytest.approx(15.2 + 1.6 * 0.984)
    assert battery.time_remaining() == pytest.approx(98.4e3 / 160.0)


def test_battery_charge_states():
    battery = Battery(BatteryParams(usable_energy_j=1000.0))
    states = []
    for _ in range(20):
        states.append(battery.charge_state())
        battery.draw(50.0, 1.0)
    assert states[0] == mavlink.MAV_BATTERY_CHARGE_STATE_OK
    assert states[16] == mavlink.MAV_BATTERY_CHARGE_STATE_LOW  # 20 % left
    assert states[18] == mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL  # 10 %
    assert states[19] == mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY  # 5 %


def test_battery_exhaustion_gives_what_is_left_then_nothing():
    battery = Battery(BatteryParams(usable_energy_j=1000.0))
    assert battery.draw(400.0, 2.0, 0.0) == 400.0  # 800 J
    assert battery.draw(400.0, 2.0, 2.0) == pytest.approx(100.0)  # the last 200 J over the period
    assert battery.depleted and battery.depleted_at_s == 2.0
    assert battery.draw(400.0, 2.0, 4.0) == 0.0
    assert battery.energy_used_j == 1000.0 and battery.remaining_fraction == 0.0
    assert battery.status().depleted and battery.status().remaining_fraction == 0.0


def test_battery_matches_homing_eval_exhaustion():
    """The plant's battery and homing-eval's --battery-energy agree on J_E and the time it runs out."""
    table = load_table(default_table_path())
    row = table.row(0.05)
    law = FourierLaw(row.theta, table.lower, table.upper)
    scenario = Scenario(duration=400.0, battery_energy_j=8000.0)
    expected = simulate(law, scenario, 0.05)
    assert expected.battery_exhausted_s is not None
    plant = Plant(scenario, command_timeout_s=0.5)  # as the SITL runs it: with the driver's watchdog
    j_e = 0.0
    while not plant.done:  # the law's command every step, as over UDP in lockstep
        state = plant.state
        plant.command(law.command(state[0], state[1], state[2], 0.0, 0.0), 0.0)
        j_e += plant.step().power_w * scenario.dt
    assert j_e == pytest.approx(expected.j_e, rel=1e-12)
    assert plant.battery.depleted_at_s == pytest.approx(expected.battery_exhausted_s)


def test_battery_rejects_nonsense():
    with pytest.raises(ValueError):
        BatteryParams(usable_energy_j=0.0)
    with pytest.raises(ValueError):
        BatteryParams(v_full=15.0, v_empty=16.0)
