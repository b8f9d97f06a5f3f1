"""Which battery reports are believed (firmware_py.battery_monitor): a rise beyond a gauge step or a
fall faster than the largest plausible draw is held back, said once, and believed only when such
reports agree among themselves for PERSIST_S."""

from __future__ import annotations

import pytest

from firmware_py.battery_monitor import (
    PERSIST_S,
    RECOVER_S,
    BatteryCheckSettings,
    BatteryMonitor,
)
from firmware_py.inputs import Battery

CAPACITY = 40_000.0


def remaining(fraction: float) -> Battery:
    return Battery(voltage=15.8, current=2.0, remaining=fraction)


def test_a_steady_discharge_is_believed_report_by_report():
    monitor = BatteryMonitor()
    for k in range(600):  # 30 W for 10 min, the gauge in whole percent
        assert monitor.report(float(k), remaining(round(100.0 - 30.0 * k / CAPACITY * 100.0) / 100.0), CAPACITY)
    assert monitor.implausible == 0 and monitor.take_notice() is None


def test_a_gauge_that_flaps_between_full_and_empty_is_not_believed_and_said_once():
    monitor = BatteryMonitor()
    believed = [monitor.report(float(t), remaining(1.0 if t % 2 == 0 else 0.0), CAPACITY) for t in range(40)]
    # after a 0 % not believed, a 100 % is not believed either: it disagrees with the report before it
    assert believed == [True] + [False] * 39 and monitor.battery.remaining == 1.0 and monitor.time == 0.0
    severity, text = monitor.take_notice()
    assert severity == "WARNING" and text.startswith("Battery report implausible (0.0 kJ left 1.0 s after 40.0 kJ)")
    assert monitor.take_notice() is None and monitor.implausible == 39


def test_after_a_report_not_believed_the_next_must_agree_with_it_too():
    """Otherwise the gap since the last believed report widens the bound until the glitch fits."""
    monitor = BatteryMonitor()
    monitor.report(0.0, remaining(0.7), CAPACITY)
    for t in range(1, 30):
        assert not monitor.report(float(t), remaining(0.0 if t % 2 else 0.7), CAPACITY)
    assert not monitor.report(30.0, remaining(0.69), CAPACITY)  # honest again, but 0 % one second before
    assert monitor.report(31.0, remaining(0.69), CAPACITY)


def test_a_counter_that_runs_backwards_is_not_believed():
    monitor = BatteryMonitor()
    for t in range(30):  # energy_consumed falling by 1 kJ a second: the energy left would rise
        believed = monitor.report(float(t), Battery(energy_consumed=30_000.0 - 1000.0 * t), CAPACITY)
        assert believed == (t == 0)
    assert monitor.battery.energy_consumed == 30_000.0


def test_reports_that_agree_on_a_new_level_for_long_enough_are_believed():
    monitor = BatteryMonitor()
    monitor.report(0.0, remaining(0.8), CAPACITY)
    t = 1.0
    while t < 1.0 + PERSIST_S:  # the gauge recalibrated: 20 % from now on
        assert not monitor.report(t, remaining(0.2), CAPACITY)
        t += 1.0
    assert monitor.report(t, remaining(0.2), CAPACITY) and monitor.battery.remaining == 0.2
    assert monitor.take_notice()[1].startswith("Battery report implausible (8.0 kJ left 1.0 s after 32.0 kJ)")
    severity, text = monitor.take_notice()
    assert severity == "WARNING" and "agree on 8.0 kJ left for 10 s" in text
    for k in range(1, int(RECOVER_S) + 2):  # plausible again for RECOVER_S: said once
        monitor.report(t + k, remaining(0.2), CAPACITY)
    assert monitor.take_notice() == ("NOTICE", "Battery reports plausible again")


def test_the_largest_plausible_draw_is_a_parameter_and_no_capacity_judges_nothing():
    strict = BatteryMonitor(BatteryCheckSettings(max_power_w=10.0))
    strict.report(0.0, remaining(1.0), CAPACITY)
    assert not strict.report(10.0, remaining(0.97), CAPACITY)  # 1200 J in 10 s: 120 W > 10 W + a step
    unknown = BatteryMonitor()
    unknown.report(0.0, remaining(1.0), 0.0)
    assert unknown.report(1.0, remaining(0.0), 0.0)  # FTC_BATT_J 0: the energy is unknown anyway


@pytest.mark.parametrize("jump", [-100.0, 0.0])
def test_a_clock_that_went_back_believes_the_next_report(jump):
    monitor = BatteryMonitor()
    monitor.report(100.0, remaining(1.0), CAPACITY)
    monitor.reset_clock()
    assert monitor.time is None
    assert monitor.report(100.0 + jump, remaining(0.5), CAPACITY)
