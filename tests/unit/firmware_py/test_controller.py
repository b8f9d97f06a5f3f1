"""The control step, input rejection, lockstep pairing and commands of the pure
core, and the unit conversions at the MAVLink boundary. No sockets."""

from __future__ import annotations

import math
import random

import pytest

from firmware_py import inputs as I
from firmware_py import law_selector as C
from firmware_py import step
from firmware_py.coefficients import default_table_path, load_table
from firmware_py.controller import Controller
from firmware_py.geo import DEFAULT_ORIGIN, Origin, to_geodetic, to_local
from firmware_py.law import FourierLaw
from firmware_py.law_selector import home_of
from firmware_py.modes import Mode
from firmware_py.params import ParamStore
from firmware_py.service.param_registry import registry
from firmware_py.side import Side

TABLE = load_table(default_table_path())


def odo(t=1.0, x=30.0, y=-40.0, psi=0.7, frame="LOCAL_NED", child="BODY_FRD", q=None, **kw):
    if q is None:
        q = (math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))
    fields = dict(t=t, frame=frame, child_frame=child, x=x, y=y, z=0.5, q=q, psi=psi, u=0.3, v=0.01, r=0.02)
    fields.update(kw)
    return I.Odometry(**fields)


def core(**params) -> Controller:
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(params)
    saved, armed = [], []
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN, persist_params=lambda s: saved.append(dict(s.values)),
                   persist_armed=armed.append)
    c.saved, c.armed_log = saved, armed
    return c


def expected(x, y, psi, lam=0.5, side=Side.STARBOARD, home=(0.0, 0.0), lo=-60.0, hi=60.0):
    a = FourierLaw(TABLE.row(lam).theta, lo, hi, side).command(x, y, psi, *home)
    return (a, 0.0) if side == Side.STARBOARD else (0.0, a)


# --- control step ---------------------------------------------------------

@pytest.mark.parametrize("side_param, side", [(1, Side.STARBOARD), (2, Side.PORT)])
def test_control_step_is_the_fourier_law_on_the_working_thruster(side_param, side):
    rng = random.Random(1)
    params = {"FTC_HOME_X": 5.0, "FTC_HOME_Y": -3.0, "FTC_SAT_MIN": -60.0, "FTC_SAT_MAX": 60.0,
              "FTC_FAIL_SIDE": side_param}
    law = FourierLaw(TABLE.row(0.3).theta, -60.0, 60.0, side)
    for _ in range(200):
        x, y, psi = rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-7, 7)
        here = step.situation(I.NavSample(0.0, x, y, psi), home_of(params))
        out = step.control_output(0.0, Mode.HOMING, here, (-60.0, 60.0), law, side.working_channel, 0.3,
                                  home_of(params), False)
        assert (out.a_port, out.a_stbd) == expected(x, y, psi, 0.3, side, (5.0, -3.0))
        working = out.a_port if side is Side.STARBOARD else out.a_stbd
        assert out.actuator == (side.working_channel, working * 0.01)  # within the saturation: as it is
        assert out.distance == pytest.approx(math.hypot(x - 5.0, y + 3.0))
        assert -math.pi <= out.alpha <= math.pi


@pytest.mark.parametrize("mode", [Mode.STANDBY, Mode.NAV_FAILSAFE, Mode.HOLD, Mode.FAULT])
def test_every_mode_but_homing_commands_zero(mode):
    law, saturation = FourierLaw(TABLE.row(0.5).theta), (-60.0, 60.0)
    here = step.situation(I.NavSample(0.0, 70.0, 70.0, 5.14), (0.0, 0.0))
    out = step.control_output(0.0, mode, here, saturation, law, 0, 0.5, (0.0, 0.0), False)
    assert (out.a_port, out.a_stbd, out.actuator) == (0.0, 0.0, (0, 0.0))
    assert out.distance == pytest.approx(70.0 * math.sqrt(2))
    out = step.control_output(0.0, Mode.HOMING, step.situation(None, (0.0, 0.0)), saturation, law, 0, 0.5,
                              (0.0, 0.0), False)
    assert (out.a_port, out.a_stbd, out.alpha, out.distance) == (0.0, 0.0, None, None)
    homing = step.control_output(0.0, Mode.HOMING, here, saturation, law, 0, 0.5, (0.0, 0.0), False)
    assert homing.a_port != 0.0
    empty = step.control_output(0.0, Mode.HOMING, here, saturation, law, 0, 0.5, (0.0, 0.0), True)  # the battery empty
    assert (empty.a_port, empty.a_stbd, empty.actuator) == (0.0, 0.0, (0, 0.0))


# --- input validation -------------------------------------------------------

@pytest.mark.parametrize("changes, reason", [
    ({"frame": "20"}, I.BAD_FRAME), ({"child": "LOCAL_NED"}, I.BAD_FRAME),
    ({"x": math.nan}, I.NON_FINITE), ({"y": math.inf}, I.NON_FINITE), ({"x": -1.0e6 - 1}, I.OUT_OF_RANGE),
    ({"q": (math.nan, 0.0, 0.0, 0.0)}, I.NON_FINITE), ({"q": (0.0, 0.0, 0.0, 0.0)}, I.OUT_OF_RANGE),
    ({"q": (1.2, 0.0, 0.0, 0.0)}, I.OUT_OF_RANGE), ({"psi": math.nan}, I.NON_FINITE),
])
def test_check_odometry_rejects_with_a_reason(changes, reason):
    assert I.check_odometry(odo(**changes)) == reason


def test_check_odometry_accepts_unknown_unused_fields_as_zero():
    sample = I.check_odometry(odo(z=math.nan, u=math.nan, v=math.inf, r=math.nan, q=(0.0, 0.0, 0.0, 1.05)))
    assert isinstance(sample, I.NavSample)
    assert (sample.z, sample.u, sample.v, sample.r) == (0.0, 0.0, 0.0, 0.0) and sample.x == 30.0
    # absurd values (a fuzzed ODOMETRY had vx = 400 m/s) are unknown too; plausible ones pass
    absurd = I.check_odometry(odo(z=-2.0e4, u=400.0, v=-25.0, r=12.0))
    assert (absurd.z, absurd.u, absurd.v, absurd.r) == (0.0, 0.0, 0.0, 0.0)
    fine = I.check_odometry(odo(z=-50.0, u=1.5, v=-0.3, r=0.4))
    assert (fine.z, fine.u, fine.v, fine.r) == (-50.0, 1.5, -0.3, 0.4)
    fuser = I.NavFuser()
    fuser.on_attitude(1.0, 0.5, 50.0, 0.5)
    fused = fuser.on_position(1.0, 3.0, 4.0, 1.0e5, 300.0, 0.2, 0.5)
    assert (fused.z, fused.r) == (0.0, 0.0) and fused.u == pytest.approx(0.2 * math.sin(0.5)) and fused.x == 3.0


def test_sample_order():
    order = I.SampleOrder()
    assert [order.check(t, 1.0) for t in (1.0, 1.1, 1.1, 1.05, 1.2, 0.1, 0.2)] == \
        ["ok", "ok", I.STALE, I.STALE, "ok", "reset", "ok"]


def test_nav_fuser_needs_both_halves_close_in_time():
    fuser = I.NavFuser()
    assert fuser.on_position(1.0, 10.0, 20.0, 0.0, 1.0, 0.0, 1.0) is None
    sample = fuser.on_attitude(1.2, math.pi / 2, 0.1, 1.0)
    assert (sample.x, sample.y, sample.psi, sample.t) == (10.0, 20.0, math.pi / 2, 1.2)
    assert sample.u == pytest.approx(0.0, abs=1e-12) and sample.v == pytest.approx(-1.0)  # north speed, heading east
    assert fuser.on_attitude(3.0, 0.0, 0.0, 1.0) == I.STALE
    assert fuser.on_attitude(3.0, math.nan, 0.0, 1.0) == I.NON_FINITE
    assert fuser.on_attitude(3.0, 7.0, 0.0, 1.0) == I.OUT_OF_RANGE
    assert fuser.on_position(3.0, math.nan, 0.0, 0.0, 0.0, 0.0, 1.0) == I.NON_FINITE


def test_a_frozen_or_reordered_local_position_source_is_stale_and_times_out():
    """LOCAL_POSITION_NED + ATTITUDE re-sent with the same time_boot_ms (or going
    back) kept the navigation fresh, and HOMING on, for ever; ODOMETRY was already checked."""
    c = core(FTC_NAV_TOUT=0.5)
    c.arm(0.0)

    def pair(t_source: float, now: float) -> bool:
        c.on_input(I.LocalPosition(t_source, 30.0, -40.0, 0.0, 0.2, 0.0), now)
        return c.on_input(I.Attitude(t_source, 0.7, 0.0), now)

    assert pair(1.0, 0.0) and c.step(0.0).mode == Mode.HOMING
    stale = c.drops[I.STALE]
    for k in range(1, 11):  # frozen: the same time_boot_ms, again and again
        assert not pair(1.0, 0.1 * k)
    assert c.drops[I.STALE] == stale + 20
    out = c.step(1.0)
    assert out.mode == Mode.NAV_FAILSAFE and (out.a_port, out.a_stbd) == (0.0, 0.0)
    assert not pair(0.8, 1.1)  # back by less than the timeout: a late packet
    assert c.step(1.1).mode == Mode.NAV_FAILSAFE
    assert pair(1.1, 1.2) and c.step(1.2).mode == Mode.HOMING  # newer: fresh again
    c.take_events()
    assert pair(0.2, 1.3) and c.step(1.3).mode == Mode.HOMING  # back by more: a restarted source
    assert [e.text for e in c.take_events()] == ["Navigation time went back: source restarted"]
    assert not pair(0.2, 1.4)  # and it is judged from there on


def test_check_battery():
    b, bad = I.check_battery(15.2, 2.5, 0.8, 1.2e5, 3600.0)
    assert (b.voltage, b.current, b.remaining, b.energy_consumed, b.charge_consumed, bad) == \
        (15.2, 2.5, 0.8, 1.2e5, 3600.0, False)
    b, bad = I.check_battery(math.nan, None, 1.5, -300.0, None)
    assert b == I.Battery() and bad is True


# --- the core: rejection, lockstep pairing, failsafe ----------------------------

def test_rejected_input_never_reaches_the_law_and_is_counted():
    c = core()
    c.arm(0.0)
    assert c.on_input(odo(t=1.0, x=30.0, y=-40.0, psi=0.7), 0.0)
    good = c.step(0.05)
    for bad in (odo(t=1.1, x=math.nan), odo(t=1.2, frame="9"), odo(t=1.3, x=5e6), odo(t=1.0, x=1.0)):
        assert c.on_input(bad, 0.1) is False
    out = c.step(0.1)
    assert (out.a_port, out.a_stbd) == (good.a_port, good.a_stbd) == expected(30.0, -40.0, 0.7)
    assert c.drops == {"non_finite": 1, "out_of_range": 1, "bad_frame": 1, "unexpected_system": 0,
                       "unsigned": 0, "stale": 1, "malformed": 0, "implausible": 0}
    assert dict(c.counter_values())["DROP_NAN"] == 1


def test_lockstep_gives_one_output_per_odometry_from_that_state():
    c = core(FTC_HOME_X=2.0, FTC_HOME_Y=1.0, FTC_LAMBDA=0.05)
    c.arm(0.0)
    rng = random.Random(7)
    for i in range(50):
        t = 0.1 * i
        x, y, psi = rng.uniform(-80, 80), rng.uniform(-80, 80), rng.uniform(-3, 3)
        out = c.lockstep(odo(t=t, x=x, y=y, psi=psi))
        assert out.t == t and out.mode == Mode.HOMING
        assert (out.a_port, out.a_stbd) == expected(x, y, psi, 0.05, home=(2.0, 1.0))


def test_lockstep_failsafe_on_simulated_time_and_recovery():
    c = core(FTC_NAV_TOUT=1.0)
    c.arm(0.0)
    assert c.lockstep(odo(t=10.0)).mode == Mode.HOMING
    # Invalid samples still get exactly one reply each, from the last valid state ...
    out = c.lockstep(odo(t=10.5, x=math.nan))
    assert out.mode == Mode.HOMING and (out.a_port, out.a_stbd) == expected(30.0, -40.0, 0.7)
    # ... until the last valid one is older than the timeout (simulated time).
    out = c.lockstep(odo(t=11.1, x=math.inf))
    assert out.mode == Mode.NAV_FAILSAFE and (out.a_port, out.a_stbd) == (0.0, 0.0)
    assert any(e.severity == "CRITICAL" for e in c.take_events())
    out = c.lockstep(odo(t=11.2, x=-20.0, y=15.0, psi=2.0))
    assert out.mode == Mode.HOMING and (out.a_port, out.a_stbd) == expected(-20.0, 15.0, 2.0)


def test_lockstep_clock_reset_is_a_new_run_not_a_stale_sample():
    c = core()
    c.arm(0.0)
    c.lockstep(odo(t=500.0))
    out = c.lockstep(odo(t=0.0, x=10.0, y=10.0, psi=1.0))
    assert out.mode == Mode.HOMING and (out.a_port, out.a_stbd) == expected(10.0, 10.0, 1.0)
    assert c.drops["stale"] == 0


def test_realtime_failsafe_and_recovery():
    c = core(FTC_NAV_TOUT=0.5)
    c.on_input(odo(t=100.0), 0.0)
    c.arm(0.0)
    assert c.step(0.4).mode == Mode.HOMING
    out = c.step(0.6)
    assert out.mode == Mode.NAV_FAILSAFE and (out.a_port, out.a_stbd) == (0.0, 0.0)
    c.on_input(odo(t=101.0), 0.7)
    assert c.step(0.7).mode == Mode.HOMING


def test_parameter_changes_apply_to_the_next_step_and_announce_coefficients():
    c = core()
    c.arm(0.0)
    c.on_input(odo(), 0.0)
    c.step(0.0)
    c.take_events()
    assert c.set_param("FTC_FAIL_SIDE", 2.0) and c.set_param("FTC_LAMBDA", 0.95)
    out = c.step(0.1)
    assert (out.a_port, out.a_stbd) == expected(30.0, -40.0, 0.7, 0.95, Side.PORT)
    assert out.lam == 0.95
    assert any(t.text.startswith("Coefficients: lambda=0.95") for t in c.take_events())
    assert c.saved[-1]["FTC_LAMBDA"] == 0.95


def test_rejected_param_set_keeps_value_and_explains():
    c = core()
    assert c.set_param("FTC_SAT_MIN", 70.0) is False
    assert c.params["FTC_SAT_MIN"] == -60.0 and c.saved == []
    event = c.take_events()[-1]
    assert event.severity == "WARNING" and "FTC_SAT_MIN" in event.text and "70" in event.text


# --- commands -------------------------------------------------------------

def test_arm_disarm_and_persisted_state():
    c = core()
    assert c.arm(0.0) == "ACCEPTED" and c.modes.armed and c.armed_log == [True]
    assert c.modes.mode == Mode.NAV_FAILSAFE  # armed before navigation: accepted, failsafe until it comes
    assert c.disarm(1.0) == "ACCEPTED" and not c.modes.armed and c.armed_log == [True, False]
    assert c.arm(2.0, resume=True) == "ACCEPTED" and c.armed_log == [True, False]  # resume does not rewrite


def test_a_disarm_that_cannot_be_saved_is_critical_retried_and_a_resume_needs_a_writable_state():
    """The pure part (the real process on a read-only file system is in
    tests/test_hostile_state_files.py)."""
    c = core()
    disk = {"writable": True, "says": None}

    def persist(armed: bool) -> None:
        if not disk["writable"]:
            raise OSError(30, "Read-only file system")
        disk["says"] = armed

    c.persistence.persist_armed = persist
    assert c.arm(0.0) == "ACCEPTED" and disk["says"] is True
    c.take_events()
    disk["writable"] = False
    assert c.disarm(1.0) == "ACCEPTED" and not c.modes.armed  # the disarm itself always takes effect
    critical = [e for e in c.take_events() if e.severity == "CRITICAL"]
    assert [e.text for e in critical] == ["Disarm NOT saved (Read-only file system): retrying every second"]
    c.retry_saving()
    assert c.take_events() == [] and disk["says"] is True  # still failing: said once, not every second
    disk["writable"] = True
    c.retry_saving()
    assert disk["says"] is False and [e.text for e in c.take_events()] == ["Armed state saved now (disarmed)"]
    c.retry_saving()
    assert c.take_events() == []
    # A restart whose state says armed resumes only if that state can still be written.
    restarted = core()
    restarted.persistence.persist_armed = persist
    disk.update(writable=False, says=True)
    assert restarted.resume(0.0) is False and not restarted.modes.armed
    assert restarted.take_events()[-1].severity == "CRITICAL"
    disk["writable"] = True
    restarted.retry_saving()
    assert disk["says"] is False  # what the controller does (disarmed) is what the file says now
    again = core()
    again.persistence.persist_armed = persist
    disk["says"] = True
    assert again.resume(0.0) is True and again.modes.armed


def test_a_restart_by_the_watchdog_is_said_critical_if_it_was_armed_with_whether_homing_resumed():
    def said(c, was_armed, resumed):
        c.take_events()
        c.restarted_by_watchdog(was_armed, resumed)
        return [(e.severity, e.text.split("; ")[-1]) for e in c.take_events()]

    stalled = "Restarted by the watchdog: the control loop had stalled"
    assert said(core(), False, False) == [("WARNING", stalled)]  # nothing to resume: a defect, said
    assert said(core(), True, True) == [("CRITICAL", "homing resumed (FTC_RESUME 1)")]
    assert said(core(FTC_RESUME=0), True, False) == [("CRITICAL", "not resumed (FTC_RESUME 0)")]
    # FTC_RESUME 1, yet a check of the resume failed (the armed state not writable, parameters unsaved)
    assert said(core(), True, False) == [("CRITICAL", "homing not resumed")]


def test_a_change_that_cannot_be_saved_is_in_force_said_retried_and_marked_for_a_restart():
    """A read-only parameter folder: the change is applied and acknowledged, CRITICAL says it is not
    saved, the save is retried until it works ("saved now"), and a restart marker exists meanwhile."""
    c = core()
    disk = {"writable": True, "saved": None}
    marker = []

    def persist(store) -> None:
        if not disk["writable"]:
            raise OSError(30, "Read-only file system")
        disk["saved"] = dict(store.values)

    c.persistence.persist_params, c.persistence.mark_unsaved = persist, marker.append
    c.arm(0.0)
    c.take_events()
    disk["writable"] = False
    assert c.set_home(10.0, -250.0) == "ACCEPTED" and c.params["FTC_HOME_Y"] == -250.0  # in force
    events = c.take_events()
    assert [e.severity for e in events if "NOT saved" in e.text] == ["CRITICAL"], events
    assert marker == ["parameters"] and c.persistence.params_unsaved
    assert c.set_param("FTC_ARRIVE_R", 4.0)  # a second change: said, not CRITICAL again
    assert [e.severity for e in c.take_events() if "not saved" in e.text] == ["WARNING"]
    c.retry_saving()
    assert c.take_events() == [] and disk["saved"] is None  # still failing: quiet
    disk["writable"] = True
    c.retry_saving()
    assert disk["saved"]["FTC_HOME_Y"] == -250.0 and disk["saved"]["FTC_ARRIVE_R"] == 4.0
    assert [e.text for e in c.take_events()] == ["Parameters saved now"] and marker == ["parameters", "parameters", ""]
    c.retry_saving()
    assert c.take_events() == [] and marker == ["parameters", "parameters", ""]


def test_a_restart_that_finds_the_marker_does_not_resume_and_clears_it_once_disarmed():
    armed, marker = [], []
    c = core()
    c.persistence.persist_armed, c.persistence.mark_unsaved = armed.append, marker.append
    c.unsaved_before_restart(was_armed=True)
    event = c.take_events()[0]
    assert event.severity == "CRITICAL" and event.text.startswith("Not resuming homing: parameters changed")
    assert armed == [False] and set(marker) == {""} and not c.modes.armed  # the disarm saved: the marker goes
    # the armed state cannot be saved: the marker stays until the disarm is
    c = core()
    disk = {"writable": False}

    def persist(value):
        if not disk["writable"]:
            raise OSError(30, "Read-only file system")
        armed.append(value)

    c.persistence.persist_armed, c.persistence.mark_unsaved = persist, marker.append
    marker.clear()
    c.unsaved_before_restart(was_armed=True)
    assert marker == ["parameters"]
    disk["writable"] = True
    c.retry_saving()
    assert marker[0] == "parameters" and marker[-1] == "" and armed[-1] is False


def test_arming_is_denied_without_a_coefficient_row():
    store = ParamStore(registry())  # no fixups: the core must defend itself
    store.set("FTC_LAMBDA", 0.33)
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)
    assert c.arm(0.0) == "DENIED" and not c.modes.armed
    assert "lambda=0.33" in c.take_events()[-1].text


def test_missing_row_while_armed_is_a_fault_with_zero_thrust():
    store = ParamStore(registry())
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)
    c.arm(0.0)
    c.on_input(odo(), 0.0)
    assert c.step(0.0).mode == Mode.HOMING
    store.set("FTC_LAMBDA", 0.33)
    out = c.step(0.1)
    assert out.mode == Mode.FAULT and (out.a_port, out.a_stbd) == (0.0, 0.0)
    assert any(e.severity == "EMERGENCY" for e in c.take_events())


def test_set_mode():
    c = core()
    assert c.set_mode(2, 0.0) == "DENIED" and "arm first" in c.take_events()[-1].text
    c.arm(0.0)
    assert c.set_mode(2, 0.0) == "ACCEPTED"
    for mode in (3, 4, 5, 9):
        assert c.set_mode(mode, 0.0) == "DENIED"
    assert c.set_mode(1, 0.0) == "ACCEPTED" and not c.modes.armed


def test_set_home_variants():
    c = core()
    assert c.set_home(12.0, -7.5) == "ACCEPTED" and (c.params["FTC_HOME_X"], c.params["FTC_HOME_Y"]) == (12.0, -7.5)
    assert c.set_home(math.nan, 0.0) == "DENIED" and c.params["FTC_HOME_X"] == 12.0
    assert c.set_home_here(0.0) == "TEMPORARILY_REJECTED"
    c.on_input(odo(x=3.0, y=4.0), 0.0)
    assert c.set_home_here(0.1) == "ACCEPTED" and (c.params["FTC_HOME_X"], c.params["FTC_HOME_Y"]) == (3.0, 4.0)
    lat, lon = to_geodetic(-25.0, 40.0, DEFAULT_ORIGIN)
    assert c.set_home_global(lat, lon) == "ACCEPTED"
    assert c.params["FTC_HOME_X"] == pytest.approx(-25.0, abs=1e-6) and c.params["FTC_HOME_Y"] == pytest.approx(40.0)
    assert c.set_home_global(91.0, 0.0) == "DENIED"
    assert len(c.saved) == 3


def test_geo_round_trip_and_scale():
    origin = Origin(38.7, -9.1, 10.0)
    lat, lon = to_geodetic(111.32, 0.0, origin)
    assert lat - 38.7 == pytest.approx(0.001, rel=1e-3)
    for x, y in [(0.0, 0.0), (1500.0, -800.0), (-3.0, 2.0)]:
        assert to_local(*to_geodetic(x, y, origin), origin) == pytest.approx((x, y), abs=1e-6)


# --- conversions at the MAVLink boundary (no sockets) ---------------------------

def test_adapter_conversions():
    from firmware_py.mavlink import units as A

    for psi in (-3.0, -1.0, 0.0, 0.5, 2.0, 3.1):
        q = (math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))
        assert A.yaw_from_quaternion(*q) == pytest.approx(psi)
        assert A.yaw_from_quaternion(*(1.05 * v for v in q)) == pytest.approx(psi)  # scale-free
    assert math.isnan(A.yaw_from_quaternion(math.nan, 0, 0, 0))
    assert step.thrust_percent(math.nan, -60, 60) == 0.0 and step.thrust_percent(math.inf, -60, 60) == 0.0
    assert step.thrust_percent(75.0, -60, 60) == 60.0 and step.thrust_percent(-75.0, -60, 60) == -60.0
    assert step.thrust_percent(0.0, 10.0, 60.0) == 0.0  # zero is always allowed: the safe command
    assert step.thrust_percent(150.0, -100.0, 200.0) == 100.0
    assert (A.deg_e7(38.6936), A.to_mm(-1.2345)) == (386936000, -1234)

    class Battery:
        voltages = [15200] + [65535] * 9
        voltages_ext = [0, 0, 0, 0]
        current_battery = 250
        battery_remaining = 80
        energy_consumed = 1200
        current_consumed = 1000
    assert A.battery_si(Battery) == {"voltage": 15.2, "current": 2.5, "remaining": 0.8,
                                     "energy_consumed": 120000.0, "charge_consumed": 3600.0}
    Battery.voltages = [65535] * 10
    Battery.current_battery = Battery.battery_remaining = Battery.energy_consumed = Battery.current_consumed = -1
    assert set(A.battery_si(Battery).values()) == {None}


def test_service_modules_do_not_import_numpy():
    import subprocess
    import sys

    code = ("import sys; sys.modules['numpy'] = None\n"
            "import firmware_py.service.run, firmware_py.mavlink.ground_station, firmware_py.mavlink.plant\n"
            "assert 'pymavlink.mavutil' not in sys.modules\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_the_restart_marker_says_what_was_not_saved_and_the_next_start_names_it():
    """A fence that could not be saved marks a restart with the fence's words, not "parameters"."""
    from firmware_py.fence import CircleZone, Fence
    from firmware_py.plan_file import Plan, to_geo_fence

    marker = []
    c = core()

    def persist_plan(plan) -> None:
        raise OSError(28, "No space left on device")

    c.persistence.persist_plan, c.persistence.mark_unsaved = persist_plan, marker.append
    c.persistence.save_plan(Plan(fence=to_geo_fence(Fence(circles=(CircleZone((20.0, 0.0), 5.0, False),)), c.origin)))
    assert marker == ["the fence and rally points"]
    # the next start finds that marker: it names the fence, not the parameters
    armed = []
    c = core()
    c.persistence.persist_armed, c.persistence.mark_unsaved = armed.append, marker.append
    c.unsaved_before_restart(was_armed=True, what=marker[-1])
    event = c.take_events()[0]
    assert event.severity == "CRITICAL"
    assert event.text.startswith("Not resuming homing: the fence and rally points changed before the restart")
    assert armed == [False] and marker[-1] == ""


def test_the_start_reads_what_a_marker_says_and_falls_back_to_parameters(tmp_path):
    from firmware_py.service.startup import unsaved_in_marker

    marker = tmp_path / "params-unsaved-0"
    marker.write_text("/var/lib/params.yaml\nthe fence and rally points\n")
    assert unsaved_in_marker(marker) == "the fence and rally points"
    marker.write_text("/var/lib/params.yaml\n")  # a marker from before it said which
    assert unsaved_in_marker(marker) == "parameters"
    marker.write_text("/var/lib/params.yaml\nrm -rf /\n")  # not words it writes: never echoed
    assert unsaved_in_marker(marker) == "parameters"
    marker.write_text("/var/lib/params.yaml\nparameters and the fence and rally points and the signing state\n")
    assert unsaved_in_marker(marker) == "parameters and the fence and rally points and the signing state"
    marker.write_text("/var/lib/params.yaml\nthe signing state and parameters\n")  # not in the order it writes
    assert unsaved_in_marker(marker) == "parameters"
    assert unsaved_in_marker(tmp_path / "missing") == "parameters"


def test_a_marker_that_cannot_be_written_is_said_in_the_words_of_what_is_unsaved():
    from firmware_py.persistence import Persistence

    said = []

    def fail(*_args):
        raise OSError(30, "Read-only file system")

    p = Persistence(lambda severity, text, *audit: said.append((severity, text)), persist_plan=fail,
                    mark_unsaved=fail)
    p.save_plan(object())
    critical = [text for severity, text in said if text.startswith("Restart marker not written")]
    assert critical == ["Restart marker not written (Read-only file system): a restart may resume homing with "
                        "the older fence and rally points"]
    p.persist_signing = fail
    p.save_signing()
    assert said[-1] == ("CRITICAL", ("Restart marker not written (Read-only file system): a restart may resume homing "
                                     "with the older fence and rally points; a restart may obey recorded signed "
                                     "commands"))
    p.persist_plan = lambda plan: None
    p.retry(False, None)  # the fence saved, the signing state not
    assert said[-1] == ("CRITICAL", ("Restart marker not written (Read-only file system): a restart may obey "
                                     "recorded signed commands"))


def test_a_signing_state_that_cannot_be_saved_is_said_once_retried_and_marked_until_it_is():
    """The signing state's save only logged an OSError and was never tried again: a restart then trusted
    the older timestamps. Now it is said once (CRITICAL), retried quietly, marked meanwhile, and said
    once when saved."""
    from firmware_py.persistence import Persistence

    said, marker, disk = [], [], {"full": True, "writes": 0}

    def persist() -> None:
        if disk["full"]:
            raise OSError(28, "No space left on device")
        disk["writes"] += 1

    p = Persistence(lambda severity, text, *audit: said.append((severity, text)), mark_unsaved=marker.append)
    p.persist_signing = persist
    p.save_signing()
    p.save_signing()  # the next signed command: tried at once, not said again
    assert said == [("CRITICAL", ("Signing state NOT saved (No space left on device): a restart refuses signed "
                                  "frames stamped before it; retrying every second"))]
    assert marker == ["the signing state"]
    p.retry(False, None)
    assert len(said) == 1 and disk["writes"] == 0
    disk["full"] = False
    p.retry(False, None)
    assert said[1:] == [("NOTICE", "Signing state saved now")] and marker[-1] == "" and disk["writes"] == 1
    p.retry(False, None)
    p.save_signing()
    assert len(said) == 2 and disk["writes"] == 2 and marker[-1] == ""


def test_the_signing_state_named_by_the_last_runs_marker_keeps_it_until_saved_and_does_not_block_a_resume():
    from firmware_py.persistence import Persistence, marker_parts

    said, marker = [], []
    p = Persistence(lambda severity, text, *audit: said.append((severity, text)), mark_unsaved=marker.append)
    p.signing_unsaved_before_restart()
    p.save_params(None)  # (another save meanwhile rewrites the marker: the signing state stays named)
    assert p.unsaved() == "the signing state" and not p.resume_blocked
    p.save_plan(object())
    p.params_unsaved = True
    assert marker_parts(p.unsaved()) == ("parameters", "the signing state")
    p.params_unsaved = False
    p.save_signing()  # saved (with the start's floor): nothing more to say, the marker goes
    assert p.unsaved() == "" and marker[-1] == "" and said == []
    assert marker_parts("the fence and rally points and the signing state") == ("the fence and rally points",
                                                                                "the signing state")
    assert marker_parts("") is None and marker_parts("the signing state and parameters") is None
