"""The controller core on real navigation and the sea's current:
position fixes at their own rate with the heading stream in between, the position
estimator's parameters, and the current estimate it keeps. In-process, lockstep, against
the one plant model; the evaluator flying the same sensors is the reference."""

from __future__ import annotations

import math

import pytest

from firmware_py import inputs as I
from firmware_py import law_selector as C
from firmware_py.coefficients import default_table_path, load_table
from firmware_py.control_step import SOURCE_RESTARTED
from firmware_py.controller import Controller
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.law import FourierLaw
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Plant, Scenario
from firmware_py.modes import Mode
from firmware_py.navigation import NavigationSettings
from firmware_py.params import ParamStore
from firmware_py.sea_current_estimate import in_line_of_sight
from firmware_py.service.param_registry import registry
from sim_bridge.eval.evaluator import simulate
from sim_bridge.world.sensors import SENSOR_PRESETS, NavigationSensors

TABLE = load_table(default_table_path())
NAN = math.nan


def core(**params) -> Controller:
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(params)
    return Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)


def odometry(t, x, y, psi, u=0.0, v=0.0, r=0.0):
    q = (math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))
    return I.Odometry(t=t, frame="LOCAL_NED", child_frame="BODY_FRD", x=x, y=y, z=0.0, q=q, psi=psi, u=u, v=v, r=r)


def fly(c: Controller, scenario: Scenario, sensors, seed=0, until=None):
    """Lockstep, in-process: the controller core on what the sensors report of the plant."""
    plant = Plant(scenario)
    measure = NavigationSensors(sensors, scenario.dt, seed).measure
    c.arm(0.0)
    step = 0
    while not plant.done and (until is None or plant.t_s < until):
        x, y, psi, u, v, r = measure(step, plant.state)
        out = c.lockstep(odometry(plant.t_s, x, y, psi, u, v, r))
        plant.command(out.a_port, out.a_stbd)
        plant.step()
        step += 1
    return plant


@pytest.mark.parametrize("preset", ["acoustic", "gnss"])
def test_the_controller_flies_on_its_sensors_as_the_evaluator_predicts(preset):
    """Test what you fly: the service's core and homing-eval --sensors run one estimator and one law."""
    scenario = Scenario(x0=CHI_0W, duration=1600.0, current=(0.02, -0.02))
    sensors = SENSOR_PRESETS[preset]
    c = core(FTC_LAMBDA=0.5, FTC_HOLD_EN=0, FTC_FIX_LAT=sensors.fix_latency_s, FTC_FIX_GATE=10.0)
    plant = fly(c, scenario, sensors, seed=7)
    expected = simulate(FourierLaw(TABLE.row(0.5).theta), scenario, 0.5, sensors=sensors,
                        navigation=NavigationSettings.from_params(c.params), seed=7)
    assert plant.state == pytest.approx(expected.final_state, abs=1e-9)
    assert plant.outcome()["j_e"] == pytest.approx(expected.j_e, rel=1e-12)
    assert expected.final_distance_m < 5.0  # and it got there on those sensors


def test_between_fixes_the_position_is_dead_reckoned_and_times_out_to_thruster_off():
    c = core(FTC_LAMBDA=0.5, FTC_HOME_X=100.0, FTC_FIX_TOUT=2.0, FTC_NAV_TOUT=1.0)
    c.arm(0.0)
    assert c.lockstep(odometry(0.0, 0.0, 0.0, 0.0, u=0.5)).mode == Mode.HOMING
    assert "Mode HOMING: navigation valid, homing to the recovery point" in [e.text for e in c.take_events()]
    for k in range(1, 21):  # 2 s of heading and velocity only: 0.5 m/s north
        out = c.lockstep(odometry(0.1 * k, NAN, NAN, 0.0, u=0.5))
        assert out.mode == Mode.HOMING and out.a_port != 0.0
        assert c.nav.x == pytest.approx(0.05 * k) and c.nav.y == 0.0
    c.take_events()
    out = c.lockstep(odometry(2.1, NAN, NAN, 0.0, u=0.5))  # the last fix is older than FTC_FIX_TOUT
    assert (out.a_port, out.a_stbd) == (0.0, 0.0) and c.nav is None
    assert out.mode == Mode.NAV_FAILSAFE  # at once, not FTC_NAV_TOUT later: the ground station sees it
    assert [e.text for e in c.take_events()] == ["Mode NAV_FAILSAFE: no position fix for 2 s, thrusters 0"]
    for k in range(22, 33):
        out = c.lockstep(odometry(0.1 * k, NAN, NAN, 0.0, u=0.5))
    assert out.mode == Mode.NAV_FAILSAFE and (out.a_port, out.a_stbd) == (0.0, 0.0)
    out = c.lockstep(odometry(3.3, 2.0, 0.0, 0.0, u=0.5))  # a fix: homing again, from where the fix says
    assert out.mode == Mode.HOMING and (c.nav.x, c.nav.y) == (2.0, 0.0)
    assert "navigation is back" in c.take_events()[0].text
    assert c.drops[I.NON_FINITE] == 0  # a sample without a fix is not a bad sample ...
    c.lockstep(odometry(3.4, NAN, 1.0, 0.0))
    assert c.drops[I.NON_FINITE] == 1  # ... but half a position is


def test_the_navigation_parameters_take_effect_at_once():
    c = core(FTC_LAMBDA=0.5, FTC_HOME_X=100.0)
    c.arm(0.0)
    c.lockstep(odometry(0.0, 0.0, 0.0, 0.0, u=1.0))
    c.lockstep(odometry(0.1, NAN, NAN, 0.0, u=1.0))
    assert c.nav.x == pytest.approx(0.1)
    assert c.set_param("FTC_NAV_PROP", 0)  # keep the last fix instead
    c.lockstep(odometry(0.2, NAN, NAN, 0.0, u=1.0))
    assert c.nav.x == pytest.approx(0.1)
    assert c.set_param("FTC_FIX_GATE", 5.0)
    c.lockstep(odometry(0.3, 30.0, 0.0, 0.0, u=1.0))  # 30 m off: an outlier
    assert c.nav.x == pytest.approx(0.1) and c.navigation.position.rejected == 1
    assert c.set_param("FTC_CUR_TAU", 30.0) and c.lockstep(odometry(0.4, NAN, NAN, 0.0)) is not None
    assert c.navigation.currents.tau == 30.0
    assert not c.set_param("FTC_FIX_GAIN", 0.0)  # out of its range: refused, as every parameter


def test_the_current_estimate_follows_the_sea_and_reaches_the_policy():
    north, east = 0.03, -0.04  # 0.76 v_f
    scenario = Scenario(x0=CHI_0W, duration=400.0, current=(north, east))
    c = core(FTC_LAMBDA=0.5, FTC_HOLD_EN=0, FTC_FIX_LAT=0.2)
    fly(c, scenario, SENSOR_PRESETS["gnss"], seed=3, until=150.0)
    estimate = c.current_estimate
    assert estimate.velocities_known and estimate.fixes > 500
    assert math.hypot(estimate.north_mps - north, estimate.east_mps - east) < 0.01
    assert estimate.sigma_mps < 0.01
    along, across = in_line_of_sight(estimate, c.nav.x, c.nav.y, 0.0, 0.0)  # as the policy is fed (step.feed_policy)
    dx, dy = -c.nav.x, -c.nav.y  # the point is the origin
    d = math.hypot(dx, dy)
    n, e = estimate.north_mps, estimate.east_mps
    assert along == pytest.approx((n * dx + e * dy) / d - estimate.sigma_mps, abs=1e-12)
    assert abs(across) == pytest.approx(abs(-n * dy + e * dx) / d + estimate.sigma_mps, abs=1e-12)


def test_a_restarted_source_starts_the_estimators_afresh():
    c = core(FTC_LAMBDA=0.5)
    for k in range(50):
        c.on_input(odometry(100.0 + k, 0.1 * k, 0.0, 0.0), 0.1 * k)
    assert c.navigation.currents.fixes == 50
    c.on_input(odometry(1.0, NAN, NAN, 0.0), 5.0)  # time went back by far more than FTC_NAV_TOUT
    assert SOURCE_RESTARTED in [e.text for e in c.take_events()]
    assert c.navigation.currents.fixes == 0 and c.nav is None  # nothing learnt on the old clock holds
    assert c.navigation.position.have_position is False


def test_a_sample_on_another_sources_older_clock_starts_the_estimators_afresh():
    """Found by the fuzz test: ODOMETRY an hour in, then a LOCAL_POSITION_NED + ATTITUDE pair on
    its own time_boot_ms clock (each source's order is fine): the current fit raised OverflowError."""
    c = core(FTC_LAMBDA=0.5, FTC_CUR_TAU=5.0)
    for k in range(50):
        c.on_input(odometry(5000.0 + k, 0.1 * k, 0.0, 0.0, u=0.1), 0.1 * k)
    assert c.navigation.currents.fixes == 50
    c.take_events()
    c.on_input(I.LocalPosition(t=1.0, x=5.0, y=0.0, z=0.0, vx=0.1, vy=0.0), 5.1)
    assert c.on_input(I.Attitude(t=1.0, yaw=0.0, yawspeed=0.0), 5.1)  # the pair is a sample, taken
    assert SOURCE_RESTARTED in [e.text for e in c.take_events()]
    assert c.navigation.currents.fixes == 1 and c.navigation.position.fixes == 1
    assert (c.nav.x, c.nav.y) == (5.0, 0.0)
