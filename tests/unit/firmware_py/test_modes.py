"""The mode and failsafe state machine, with time injected (no sockets, no clock)."""

from __future__ import annotations

import pytest

from firmware_py.modes import MODE_STATUS, Mode, ModeMachine
from firmware_py.timing import Every, FixedRate, JitterStats


def params(**over):
    p = {"FTC_NAV_TOUT": 1.0, "FTC_ARRIVE_R": 3.0, "FTC_TF": 1600.0, "FTC_HOLD_EN": 0, "FTC_HOLD_REL": 6.0,
         "FTC_RESUME": 1}
    p.update(over)
    return p


def texts(events):
    return [e.text for e in events]


def test_starts_in_standby_and_stays_there_while_disarmed_even_with_navigation():
    m = ModeMachine(params())
    assert m.update(0.0) == [] and m.mode == Mode.STANDBY
    m.on_nav(0.0)
    assert m.update(0.1, 50.0) == [] and m.mode == Mode.STANDBY


def test_status_of_each_mode():
    assert MODE_STATUS == {Mode.STANDBY: "STANDBY", Mode.HOMING: "ACTIVE", Mode.NAV_FAILSAFE: "CRITICAL",
                           Mode.HOLD: "ACTIVE", Mode.FAULT: "EMERGENCY"}
    assert [int(m) for m in Mode] == [1, 2, 3, 4, 5]


def test_arming_without_navigation_is_failsafe_until_navigation_arrives():
    m = ModeMachine(params())
    m.arm(0.0)
    events = m.update(0.0)
    assert m.mode == Mode.NAV_FAILSAFE and events[0].severity == "CRITICAL"
    m.on_nav(0.5)
    events = m.update(0.5, 40.0)
    assert m.mode == Mode.HOMING and texts(events)[0] == "Mode HOMING: navigation valid, homing to the recovery point"


def test_navigation_declared_lost_is_failsafe_at_once_and_says_why():
    m = ModeMachine(params(FTC_NAV_TOUT=1.0))
    m.on_nav(0.0)
    m.arm(0.0)
    m.update(0.0, 40.0)
    m.nav_lost("no position fix for 5 s")
    events = m.update(0.1, 40.0)  # well inside FTC_NAV_TOUT
    assert m.mode == Mode.NAV_FAILSAFE and texts(events) == ["Mode NAV_FAILSAFE: no position fix for 5 s, thrusters 0"]
    m.on_nav(0.2)
    assert "resumed" in texts(m.update(0.2, 40.0))[0]


def test_failsafe_timing_is_exactly_the_timeout_and_recovery_is_automatic():
    m = ModeMachine(params(FTC_NAV_TOUT=1.0))
    m.on_nav(10.0)
    m.arm(10.0)
    m.update(10.0, 40.0)
    assert m.mode == Mode.HOMING
    m.update(11.0, 40.0)  # exactly the timeout: still valid
    assert m.mode == Mode.HOMING
    events = m.update(11.001, 40.0)
    assert m.mode == Mode.NAV_FAILSAFE
    assert events[0].severity == "CRITICAL" and "1.0 s" in events[0].text
    assert m.update(30.0, 40.0) == []  # no repeated events while it lasts
    m.on_nav(30.0)
    events = m.update(30.0, 40.0)
    assert m.mode == Mode.HOMING and events[0].severity == "NOTICE"


def test_timeout_parameter_applies_at_once():
    p = params(FTC_NAV_TOUT=5.0)
    m = ModeMachine(p)
    m.on_nav(0.0)
    m.arm(0.0)
    m.update(3.0, 40.0)
    assert m.mode == Mode.HOMING
    p["FTC_NAV_TOUT"] = 2.0
    m.update(3.0, 40.0)
    assert m.mode == Mode.NAV_FAILSAFE


def test_disarm_goes_to_standby_from_any_mode():
    m = ModeMachine(params())
    m.arm(0.0)
    m.update(0.0)
    m.disarm(1.0)
    events = m.update(1.0)
    assert m.mode == Mode.STANDBY and "STANDBY" in events[0].text


def test_fault_latches_until_disarm_and_needs_no_navigation():
    m = ModeMachine(params())
    m.on_nav(0.0)
    m.arm(0.0)
    m.update(0.0, 10.0)
    m.set_fault("no usable law")
    events = m.update(0.1, 10.0)
    assert m.mode == Mode.FAULT and events[0].severity == "EMERGENCY" and "no usable law" in events[0].text
    m.on_nav(0.2)
    m.update(0.2, 10.0)
    assert m.mode == Mode.FAULT
    m.disarm(0.3)
    m.update(0.3)
    m.arm(0.4)
    m.on_nav(0.4)
    m.update(0.4, 10.0)
    assert m.mode == Mode.HOMING and m.fault is None


def test_hold_is_off_by_default():
    m = ModeMachine(params())
    m.on_nav(0.0)
    m.arm(0.0)
    m.update(0.0, 0.5)
    assert m.mode == Mode.HOMING


def test_hold_when_enabled_with_hysteresis():
    m = ModeMachine(params(FTC_HOLD_EN=1, FTC_ARRIVE_R=3.0))
    m.arm(0.0)
    for t, d, expected in [(0.0, 10.0, Mode.HOMING), (0.5, 3.0, Mode.HOMING), (1.0, 2.9, Mode.HOLD), (2.0, 5.0, Mode.HOLD),
                           (3.0, 6.0, Mode.HOLD), (4.0, 6.1, Mode.HOMING), (5.0, 4.0, Mode.HOMING),
                           (6.0, 2.0, Mode.HOLD)]:
        m.on_nav(t)
        m.update(t, d)
        assert m.mode == expected, (t, d)
    # navigation lost in HOLD -> failsafe, and hold is forgotten
    m.update(8.0, 2.0)
    assert m.mode == Mode.NAV_FAILSAFE


def test_arrival_and_pickup_horizon_are_announced_once_per_arming():
    m = ModeMachine(params(FTC_TF=100.0, FTC_ARRIVE_R=3.0))
    m.arm(0.0)
    m.on_nav(50.0)
    assert "Arrived" in texts(m.update(50.0, 2.5))[-1]
    m.on_nav(60.0)
    assert m.update(60.0, 2.0) == []
    m.on_nav(100.0)
    assert "horizon" in texts(m.update(100.0, 2.0))[0]
    m.on_nav(101.0)
    assert m.update(101.0, 2.0) == []
    m.disarm(102.0)
    m.update(102.0)
    m.arm(103.0)
    m.on_nav(103.0)
    assert any("Arrived" in t for t in texts(m.update(103.0, 1.0)))


def test_clock_reset_forgets_navigation_times():
    m = ModeMachine(params())
    m.on_nav(500.0)
    m.arm(500.0)
    m.update(500.0, 10.0)
    m.clock_reset(0.0)
    m.update(0.0, 10.0)
    assert m.mode == Mode.NAV_FAILSAFE  # the old sample is from another run
    m.on_nav(0.1)
    m.update(0.1, 10.0)
    assert m.mode == Mode.HOMING


# --- timing -----------------------------------------------------------------

def test_every_rate_limits_and_reanchors():
    e = Every(1.0)
    assert [e.due(t) for t in (0.0, 0.5, 0.99, 1.0, 1.5, 2.0)] == [True, False, False, True, False, True]
    assert e.due(10.0) is True and e.due(10.5) is False  # fell behind: no burst
    assert e.due(3.0) is True  # clock went back: re-anchored
    assert e.due(3.5) is False
    e.period = 0.0
    assert e.due(100.0) is False


def test_fixed_rate_counts_overruns_and_skips_missed_ticks():
    s = FixedRate(0.1, 0.0)
    assert s.wait_time(0.0) == 0.0
    s.start(0.0005)
    s.finish(0.01)
    assert s.overruns == 0 and s.wait_time(0.01) == pytest.approx(0.09)
    s.start(0.1)
    s.finish(0.35)  # the work took 2.5 periods
    assert s.overruns == 1 and s.next == pytest.approx(0.4)
    assert s.jitter.count == 2 and s.jitter.max == pytest.approx(0.0005)


def test_jitter_percentile():
    j = JitterStats()
    for _ in range(990):
        j.add(0.0001)
    for _ in range(10):
        j.add(0.004)
    assert j.percentile(99.0) == pytest.approx(0.00011, abs=1e-5)
    assert j.percentile(100.0) == pytest.approx(0.004)
    j.add(1.0)  # beyond the histogram: counted in the last bucket, max exact
    assert j.max == 1.0 and j.percentile(100.0) == 1.0


def test_hold_release_radius_is_a_parameter():
    m = ModeMachine(params(FTC_HOLD_EN=1, FTC_ARRIVE_R=3.0, FTC_HOLD_REL=10.0))
    m.arm(0.0)
    for t, d, expected in [(0.0, 2.0, Mode.HOLD), (1.0, 9.9, Mode.HOLD), (2.0, 10.1, Mode.HOMING)]:
        m.on_nav(t)
        m.update(t, d)
        assert m.mode == expected, (t, d)


def test_hold_release_must_exceed_the_arrival_radius():
    from firmware_py.modes import hold_fixup
    from firmware_py.params import ParamError

    with pytest.raises(ParamError, match="FTC_HOLD_REL"):
        hold_fixup({"FTC_HOLD_REL": 3.0, "FTC_ARRIVE_R": 3.0})
    assert hold_fixup({"FTC_HOLD_REL": 6.0, "FTC_ARRIVE_R": 3.0})["FTC_HOLD_REL"] == 6.0


def test_every_can_be_first_due_later():
    from firmware_py.timing import Every

    e = Every(10.0, first=10.0)
    assert [e.due(t) for t in (0.0, 9.99, 10.0, 15.0, 20.0)] == [False, False, True, False, True]
