"""homing-sitl without the controller: units, encoders, battery, watchdog, impairments,
scenario files, run folder. Time is injected everywhere; the one loop test uses a
tiny in-process responder on loopback (not the real controller: that is test_sitl_e2e)."""

from __future__ import annotations

import json
import math
import socket
import statistics
import threading
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw
from firmware_py.model.battery import Battery, BatteryParams
from firmware_py.model.paper import CHI_0W, TABLE_4
from firmware_py.model.plant import CommandWatchdog, Plant, Scenario
from firmware_py.side import Side
from sim_bridge.cli.sitl import make_run, parse_args
from sim_bridge.eval.evaluator import simulate
from sim_bridge.sitl import mavlink_io as sitl_link
from sim_bridge.sitl import runlog
from sim_bridge.sitl.impairments import DelayLine, LinkImpairments, Loss
from sim_bridge.sitl.report import format_summary, table4_row
from sim_bridge.sitl.scenarios import (
    NAMED_SCENARIOS,
    ScenarioFileError,
    load_scenario_file,
    parse_scenario,
    resolve_scenario,
)
from sim_bridge.world.sensors import SensorSpec

ROOT = Path(__file__).resolve().parent.parent


def parser_for(sysid=1, compid=1):
    return sitl_link.new_mavlink(sysid, compid)


def roundtrip(frame: bytes):
    messages = parser_for().parse_buffer(frame)
    assert messages and len(messages) == 1
    return messages[0]


# --- MAVLink units ----------------------------------------------------------

def test_unit_conversions():
    assert sitl_link.to_usec(1600.0) == 1_600_000_000
    assert sitl_link.to_usec(0.1) * 3 == sitl_link.to_usec(0.3)
    assert sitl_link.from_usec(2_500_000) == 2.5
    assert sitl_link.to_millivolts(16.0) == 16000
    assert sitl_link.to_millivolts(1e6) == 65534 and sitl_link.to_millivolts(-1.0) == 0
    assert sitl_link.to_centiamps(3.256) == 326
    assert sitl_link.to_centiamps(float("nan")) == -1
    assert sitl_link.to_centiamps(1e9) == 32767
    assert sitl_link.to_milliamp_hours(3.6 * 250) == 250  # 1 mAh = 3.6 C
    assert sitl_link.to_hectojoules(48776.6) == 488  # 1 hJ = 100 J
    assert sitl_link.to_percent(0.756) == 76
    assert sitl_link.to_percent(-0.2) == 0 and sitl_link.to_percent(1.7) == 100
    assert sitl_link.to_time_remaining(None) == 0 and sitl_link.to_time_remaining(-3) == 0
    assert sitl_link.to_time_remaining(1234.4) == 1234


def test_thruster_controls_are_hundredths_clipped_and_never_nan():
    assert sitl_link.to_control(60.0) == pytest.approx(0.6)
    assert sitl_link.from_control(0.6) == pytest.approx(60.0)
    assert sitl_link.from_control(-0.25) == pytest.approx(-25.0)
    assert sitl_link.from_control(3.0) == 100.0 and sitl_link.from_control(-3.0) == -100.0
    for bad in (float("nan"), float("inf"), float("-inf")):
        assert sitl_link.from_control(bad) == 0.0


@pytest.mark.parametrize("psi", [0.0, 1.0, -2.5, math.pi / 2, 5.14, 3 * math.pi, -7.0])
def test_yaw_quaternion_roundtrip(psi):
    q = sitl_link.yaw_to_quaternion(psi)
    assert q[0] >= 0.0 and q[1] == q[2] == 0.0
    assert sum(c * c for c in q) == pytest.approx(1.0)
    assert math.remainder(sitl_link.quaternion_to_yaw(q) - psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


# --- encoders -----------------------------------------------------------------

def test_odometry_encoding():
    mav = sitl_link.new_mavlink(1, sitl_link.PLANT_COMPONENT)
    encoder = sitl_link.OdometryEncoder(mav)
    msg = roundtrip(encoder.pack(123_400_000, 70.26, -70.26, 5.14, 0.5, -0.1, 0.07))
    assert msg.get_type() == "ODOMETRY"
    assert msg.get_srcSystem() == 1 and msg.get_srcComponent() == sitl_link.PLANT_COMPONENT != 1
    assert msg.time_usec == 123_400_000
    assert msg.frame_id == mavlink.MAV_FRAME_LOCAL_NED and msg.child_frame_id == mavlink.MAV_FRAME_BODY_FRD
    assert (msg.x, msg.y, msg.z) == pytest.approx((70.26, -70.26, 0.0), abs=1e-5)
    assert math.remainder(sitl_link.quaternion_to_yaw(msg.q) - 5.14, 2 * math.pi) == pytest.approx(0, abs=1e-6)
    assert (msg.vx, msg.vy, msg.vz, msg.yawspeed) == pytest.approx((0.5, -0.1, 0.0, 0.07), abs=1e-6)
    assert math.isnan(msg.pose_covariance[0]) and math.isnan(msg.velocity_covariance[0])
    assert msg.quality == 100 and msg.reset_counter == 0
    # the encoder reuses its message object: a second pack is independent of the first
    second = roundtrip(encoder.pack(200_000, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0))
    assert (second.time_usec, second.x, second.y) == (200_000, 1.0, 2.0)


def test_battery_status_encoding():
    battery = Battery(BatteryParams(usable_energy_j=46e3))
    battery.draw(500.0, 36.0, 0.0)  # 18 kJ
    frame = sitl_link.battery_status(sitl_link.new_mavlink(1, 197), battery.status())
    msg = roundtrip(frame)
    status = battery.status()
    assert msg.voltages[0] == round(status.voltage_v * 1000) and list(msg.voltages[1:]) == [65535] * 9
    assert msg.current_battery == round(status.current_a * 100)
    assert msg.energy_consumed == 180  # hJ
    assert msg.current_consumed == round(status.charge_used_c / 3.6)  # mAh
    assert msg.battery_remaining == round(100 * (1 - 18 / 46))
    assert msg.time_remaining == round((46e3 - 18e3) / 500.0)
    assert msg.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_OK


def test_decode_actuators():
    mav = sitl_link.new_mavlink(1, 1)
    frame = mavlink.MAVLink_hil_actuator_controls_message(
        5, [0.42, -0.1] + [0.0] * 14, sitl_link.ARMED_FLAG, sitl_link.LOCKSTEP_FLAG).pack(mav)
    a_port, a_stbd, armed = sitl_link.decode_actuators(roundtrip(frame))
    assert (a_port, a_stbd) == pytest.approx((42.0, -10.0)) and armed


def test_split_frames_and_tlog_readable_by_mavutil(tmp_path):
    mav = sitl_link.new_mavlink(1, 197)
    frames = [sitl_link.heartbeat(mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER),
              sitl_link.OdometryEncoder(mav).pack(100_000, 1.0, 2.0, 0.3, 0.0, 0.0, 0.0),
              sitl_link.heartbeat(mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER)]
    assert sitl_link.split_frames(b"".join(frames)) == frames
    assert [sitl_link.message_id(f) for f in frames] == [0, mavlink.MAVLINK_MSG_ID_ODOMETRY, 0]
    tlog = sitl_link.TlogWriter(tmp_path / "x.tlog")
    tlog.write_datagram(b"".join(frames))  # one datagram, three frames, three timestamps
    tlog.write(frames[1])
    tlog.close()
    from pymavlink import mavutil
    log = mavutil.mavlink_connection(str(tmp_path / "x.tlog"))
    types = []
    while True:
        msg = log.recv_match()
        if msg is None:
            break
        types.append(msg.get_type())
        assert msg._timestamp > 1e9  # a wall-clock time stamp, not garbage
    assert types == ["HEARTBEAT", "ODOMETRY", "HEARTBEAT", "ODOMETRY"]


def test_parse_url():
    assert str(sitl_link.parse_url("udpout:127.0.0.1:4560")) == "udpout:127.0.0.1:4560"
    assert sitl_link.parse_url("udp:127.0.0.1:14550").mode == "in"
    assert sitl_link.parse_url("udpin:0.0.0.0:14550").mode == "in"
    for bad in ("tcp:127.0.0.1:5760", "udpout:127.0.0.1", "udpout:127.0.0.1:x", "udpin:h:70000"):
        with pytest.raises(ValueError):
            sitl_link.parse_url(bad)


def test_udp_link_survives_a_missing_peer():
    link = sitl_link.UdpLink(f"udpout:127.0.0.1:{sitl_link.free_udp_port()}", sitl_link.new_mavlink(1, 197))
    try:
        for _ in range(3):  # ICMP port unreachable must never raise
            link.send(sitl_link.heartbeat(link.mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER))
            assert link.recv(0.01) == []
    finally:
        link.close()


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


# --- the thruster driver's watchdog -----------------------------------------------

def test_watchdog_holds_the_last_command_then_cuts_to_zero():
    dog = CommandWatchdog(0.5)
    assert dog.command(0) == (0.0, 0.0)  # nothing received yet
    dog.update(1_000_000, 42.0, 0.0)
    assert dog.command(1_000_000) == (42.0, 0.0)
    assert dog.command(1_500_000) == (42.0, 0.0)  # exactly the timeout: still held
    assert dog.live(1_500_000) and not dog.live(1_500_001)
    assert dog.command(1_600_000) == (0.0, 0.0)
    assert dog.expired_steps == 1
    dog.update(1_700_000, -5.0, 3.0)  # a new command revives the thruster
    assert dog.command(1_700_000) == (-5.0, 3.0)
    with pytest.raises(ValueError):
        CommandWatchdog(0.0)


def test_watchdog_steps_at_dt():
    """With dT = 0.1 s and a 0.5 s timeout, five more periods fly the last command."""
    dog = CommandWatchdog(0.5)
    dog.update(0, 30.0, 0.0)
    applied = [dog.command(i * 100_000)[0] for i in range(10)]
    assert applied == [30.0] * 6 + [0.0] * 4


# --- navigation and link impairments ------------------------------------------------

def test_nav_noise_dropout_and_determinism():
    state = (10.0, -5.0, 1.0, 0.3, 0.0, 0.1)

    def links(noise=0.0, dropout=None, seed=0):
        return LinkImpairments(SensorSpec(fix_noise_m=noise), 0.1, dropout, seed=seed)

    assert links().navigation(30, 3_000_000, 3.0, state) == (3_000_000, state)
    a, b = links(0.5, seed=7), links(0.5, seed=7)
    samples = [a.navigation(i, i * 100_000, 0.1 * i, state)[1] for i in range(200)]
    assert samples == [b.navigation(i, i * 100_000, 0.1 * i, state)[1] for i in range(200)]
    assert samples != [links(0.5, seed=8).navigation(i, i * 100_000, 0.1 * i, state)[1] for i in range(200)]
    dx = [s[0] - 10.0 for s in samples]
    assert abs(sum(dx) / len(dx)) < 0.15 and 0.35 < math.sqrt(sum(d * d for d in dx) / len(dx)) < 0.65
    assert all(s[2:] == state[2:] for s in samples)  # heading and velocities untouched
    gap = links(dropout=(10.0, 2.0))
    assert gap.navigation(99, 9_900_000, 9.9, state) is not None and gap.navigation(100, 10_000_000, 10.0, state) is None
    assert gap.navigation(119, 11_900_000, 11.9, state) is None
    assert gap.navigation(120, 12_000_000, 12.0, state) is not None


def test_loss_is_deterministic_and_about_p():
    drops = [Loss(0.1, 3, "up").drop() for _ in range(1)]
    loss = Loss(0.1, 3, "up")
    pattern = [loss.drop() for _ in range(5000)]
    again = Loss(0.1, 3, "up")
    assert pattern == [again.drop() for _ in range(5000)]
    other = Loss(0.1, 3, "down")
    assert pattern != [other.drop() for _ in range(5000)]  # directions are independent streams
    assert 400 < loss.lost < 600 and drops is not None
    never = Loss(0.0, 3, "up")
    assert not any(never.drop() for _ in range(1000))


def test_delay_line():
    line = DelayLine(2)
    for step in range(5):
        line.push(step, step * 10)
        assert line.due(step) == ([] if step < 2 else [(step - 2) * 10])
    assert DelayLine(0).due(0) == []


# --- scenarios -------------------------------------------------------------------

def test_named_scenarios_are_the_papers_initial_conditions():
    assert set(NAMED_SCENARIOS) == {"chi0w", "A", "B", "C"}
    assert NAMED_SCENARIOS["chi0w"].values["x0"] == CHI_0W
    assert NAMED_SCENARIOS["B"].values["x0"][:3] == (-60.0, -55.0, math.pi / 2)
    assert resolve_scenario("c").values["x0"][:2] == (-30.0, -75.0)


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.yaml")), ids=lambda p: p.name)
def test_example_scenario_files_load(path):
    spec = load_scenario_file(path)
    assert spec.name and spec.source == str(path)
    assert "x0" in spec.values


def test_scenario_file_values_and_relative_coeffs(tmp_path):
    (tmp_path / "tables").mkdir()
    path = tmp_path / "s.yaml"
    path.write_text("name: trial\nx0: [1, 2, 0.5]\ntarget: [3, 4]\nlambda: 0.95\nfailed_side: port\n"
                    "coeffs: tables/t.yaml\nnav_dropout: [100, 5]\nloss_up: 0.1\nseed: 4\n")
    spec = load_scenario_file(path)
    assert spec.name == "trial"
    assert spec.values["x0"] == (1.0, 2.0, 0.5, 0.0, 0.0, 0.0)
    assert spec.values["target"] == (3.0, 4.0) and spec.values["lam"] == 0.95
    assert spec.values["failed_side"] is Side.PORT and spec.values["nav_dropout"] == (100.0, 5.0)
    assert spec.values["coeffs"] == str((tmp_path / "tables" / "t.yaml").resolve())
    assert spec.values["seed"] == 4 and spec.values["loss_up"] == 0.1


@pytest.mark.parametrize("text, key", [
    ("x0: [1, 2]\n", "x0"),
    ("failed_side: left\n", "failed_side"),
    ("duration: -5\n", "duration"),
    ("loss_up: 1.5\n", "loss_up"),
    ("nav_dropout: [5]\n", "nav_dropout"),
    ("seed: 1.5\n", "seed"),
    ("lambda: true\n", "lambda"),
    ("integrater: rk4\n", "integrater"),
    ("schema: other/1\n", "schema"),
    ("- 1\n- 2\n", "top level"),
    ("x0: [1, 2, 3\n", "line"),
])
def test_scenario_file_errors_are_one_line_naming_file_and_key(tmp_path, text, key):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioFileError) as error:
        load_scenario_file(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"{path}: {key}")


def test_unknown_scenario_name():
    with pytest.raises(ScenarioFileError, match="named scenarios"):
        resolve_scenario("D")
    with pytest.raises(ScenarioFileError, match="cannot read"):
        resolve_scenario("/nonexistent/x.yaml")


def test_command_line_wins_over_the_scenario_file(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("x0: B\nlambda: 0.95\nduration: 300\nbattery_energy: 46000\n")
    args, _, name = parse_args(["--scenario", str(path), "--lambda", "0.05"])
    assert name == "s" and args.lam == 0.05 and args.duration == 300.0
    assert args.x0[:2] == (-60.0, -55.0) and args.battery_energy == 46000.0
    args, _, name = parse_args(["--x0", "A", "--lambda", "0.5"])
    assert name == "A"
    assert parse_args(["--x0", "1,2,3"])[2] == "custom"
    assert parse_args([])[2] == "chi0w"  # the default scenario


def test_usage_errors_are_one_line(capsys):
    for argv in (["--law", "reference"], ["--scenario", "nowhere"], ["--lambda", "0.33"],
                 ["--plant", "tcp:1:2"], ["--loss-up", "2"]):
        with pytest.raises(SystemExit) as stop:
            make_run(argv)
        assert stop.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "homing-sitl: error:" in err


@pytest.mark.parametrize("argv, field", [
    (["--dt", "4e-7"], "dt must be in [0.001"),  # time_usec rounded to 0: every sample stale, 60 % commanded
    (["--current", "1e300,1e300"], "--current"),
    (["--nav-noise", "1e300"], "--nav-noise"),
    (["--x0", "1e39,0,0"], "--x0"),
    (["--target", "0,-1e12"], "--target"),
    (["--duration", "1e300"], "--duration"),
    (["--battery-energy", "1e300"], "--battery-energy"),
])
def test_values_the_plant_cannot_fly_are_one_line_each(capsys, argv, field):
    """These ran (--dt 4e-7: 191,453 samples dropped as stale while the report
    said replies_missed 0) or ended in an OverflowError traceback."""
    with pytest.raises(SystemExit) as stop:
        make_run(["--x0", "10,0,0", *argv] if argv[0] != "--x0" else argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("homing-sitl: error:") and field in err, err


@pytest.mark.parametrize("text, field", [
    ("reach_radius: 1e300\n", "reach_radius"),
    ("x0: [1.0e+39, 0, 0]\n", "x0"),
    ("dt: 4.0e-7\n", "dt must be in"),
])
def test_a_scenario_file_the_plant_cannot_fly_is_one_line(tmp_path, capsys, text, field):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(SystemExit) as stop:
        make_run(["--scenario", str(path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and field in err, err


def test_a_scenario_file_that_is_not_utf8_names_the_file(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"name: Doca de Pedrou\xe7os\nx0: A\n")
    with pytest.raises(SystemExit) as stop:
        make_run(["--scenario", str(path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "UTF-8" in err, err


# --- summary -------------------------------------------------------------------

def test_table4_row_only_for_the_papers_set_up():
    assert table4_row(Scenario(), 0.05) == TABLE_4[0.05]
    assert table4_row(Scenario(), 0.5) == TABLE_4[0.50]
    assert table4_row(Scenario(), 0.3) is None
    assert table4_row(Scenario(failed_side="port"), 0.05) is None
    assert table4_row(Scenario(duration=100.0), 0.05) is None


def _record(**changes):
    record = {"j_ise": 3.7879e6, "j_e": 4.8777e4, "t_reach_s": 1102.8, "final_distance_m": 1.64, "lambda": 0.05,
              "scenario_name": "chi0w", "mode": "lockstep", "speed": None, "controller": "spawned",
              "real_time_factor": 400.0, "wall_s": 4.0, "steps": 16001, "replies_missed": 0, "lost_up": 0,
              "lost_down": 0, "watchdog_steps": 0, "energy_left_j": 151e3, "battery_exhausted_s": None,
              "battery_remaining_pct": 75.6, "scenario": {"battery_energy_j": 200e3}, "completed": True,
              "run_dir": "runs/x", "plot": "runs/x/trajectory.png", "notes": [], "lambda_changes": [],
              "lambda_final": 0.05}
    record.update(changes)
    return record


def test_summary_shows_table4_with_j_ise_divided_by_ten():
    text = format_summary(_record(), Scenario())
    assert "paper Table 4" in text and "3.7879e+06 (printed /10)" in text and "4.8772e+04" in text
    assert "18.48 min" in text and "18.38 min" in text
    assert "runs/x/trajectory.png" in text and "16001 steps" in text
    other = format_summary(_record(lam=0.3), Scenario(x0=(1.0, 2.0, 0.0, 0.0, 0.0, 0.0)))
    assert "paper Table 4" not in other


# --- run folder -------------------------------------------------------------------

def test_run_folder_csv_and_plot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    first = runlog.make_run_dir(None, "chi 0w/x")
    second = runlog.make_run_dir(None, "chi 0w/x")
    assert first != second and first.parent == Path("runs") and "chi_0w_x" in first.name
    rows = [runlog.Row(t_s=0.1 * i, x_m=10.0 - 0.01 * i, y_m=0.0, psi_rad=0.3 * i, u_mps=0.1, v_mps=0.0,
                       r_radps=0.0, a_port=30.0, a_stbd=0.0, power_w=40.0, cmd_port=30.0, cmd_stbd=0.0,
                       distance_m=10.0 - 0.01 * i, energy_used_j=4.0 * i, battery_pct=100.0, current_n_mps=0.0,
                       current_e_mps=-0.05, reply=1)
            for i in range(50)]
    runlog.write_csv(first / "states.csv", rows)
    back = runlog.read_csv(first / "states.csv")
    header = list(back[0])
    assert len(back) == 50 and len(header) == len(runlog.CSV_COLUMNS)
    units = ("_s", "_m", "_rad", "_mps", "_radps", "_pct", "_w", "_j", "_flag")
    assert all(name.endswith(units) for name in header), header  # every column says its unit
    assert back[10]["x_m"] == pytest.approx(9.9) and back[10]["reply_flag"] == 1.0
    assert back[10]["a_port_pct"] == 30.0 and back[10]["cmd_port_pct"] == 30.0
    assert all(-math.pi <= r["psi_rad"] <= math.pi for r in back)  # wrapped (the rows go to 14.7 rad)
    assert back[49]["psi_rad"] == pytest.approx(math.remainder(14.7, 2 * math.pi))
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure
    labels = []
    save = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda fig, *a, **k: (labels.extend(ax.get_ylabel() for ax in fig.axes),
                                                                   save(fig, *a, **k))[1])
    png = runlog.plot_run(first / "p.png", rows, (0.0, 0.0), 1.5, "t")
    assert png and Path(png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "thruster command (% of full thrust)" in labels


# --- the lockstep loop against a scripted responder (no controller) -------------------

class Responder(threading.Thread):
    """Answers ODOMETRY with HIL_ACTUATOR_CONTROLS (armed, lockstep) carrying a
    constant 40 on the port thruster, except in a silent window of simulated time."""

    def __init__(self, silent=(None, None), disarmed=(None, None)):
        super().__init__(daemon=True)
        self.disarmed = disarmed  # a window of simulated time in which it answers 0, disarmed
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.silent = silent
        self.stop = False
        self.mav = sitl_link.new_mavlink(1, 1)
        self.seen_battery = 0
        self.odometry_times: list[float] = []
        self.odometry: list = []  # the messages as they came

    def run(self):
        while not self.stop:
            try:
                data, peer = self.sock.recvfrom(65536)
            except OSError:
                continue
            for msg in self.mav.parse_buffer(data) or []:
                if msg.get_type() == "BATTERY_STATUS":
                    self.seen_battery += 1
                if msg.get_type() != "ODOMETRY":
                    continue
                t = msg.time_usec * 1e-6
                self.odometry_times.append(t)
                self.odometry.append(msg)
                if self.silent[0] is not None and self.silent[0] <= t < self.silent[1]:
                    continue
                off = self.disarmed[0] is not None and self.disarmed[0] <= t < self.disarmed[1]
                reply = mavlink.MAVLink_hil_actuator_controls_message(
                    msg.time_usec, [0.0 if off else 0.4] + [0.0] * 15, 0 if off else sitl_link.ARMED_FLAG,
                    sitl_link.LOCKSTEP_FLAG)
                self.sock.sendto(reply.pack(self.mav), peer)


def test_lockstep_loop_watchdog_and_missed_replies(tmp_path):
    responder = Responder(silent=(5.0, 7.0))
    responder.start()
    try:
        run, _ = make_run(["--plant", f"udpout:127.0.0.1:{responder.port}", "--x0", "10,0,0", "--duration", "10",
                           "--lambda", "0.05", "--reply-timeout", "0.02", "--command-timeout", "0.5",
                           "--run-dir", str(tmp_path / "run"), "--no-plot", "--quiet",
                           "--battery-energy", "46000"], out=None)
        record = run.run()
    finally:
        responder.stop = True
        responder.join(2)
    assert record["steps"] == 101 and record["completed"]
    assert record["replies_missed"] == 20  # t = 5.0 .. 6.9 s
    rows = runlog.read_csv(tmp_path / "run" / "states.csv")
    by_t = {round(r["t_s"], 1): r for r in rows}
    assert by_t[4.9]["a_port_pct"] == pytest.approx(40.0) and by_t[4.9]["reply_flag"] == 1
    assert by_t[5.0]["reply_flag"] == 0 and by_t[5.0]["a_port_pct"] == pytest.approx(40.0)  # held
    assert by_t[5.4]["a_port_pct"] == pytest.approx(40.0)  # 0.5 s after the last command: still held
    assert by_t[5.5]["a_port_pct"] == 0.0 and by_t[6.9]["a_port_pct"] == 0.0  # the watchdog cut it
    assert by_t[7.0]["a_port_pct"] == pytest.approx(40.0)  # the controller is back
    assert all(r["a_stbd_pct"] == 0.0 for r in rows)  # the failed thruster never turns
    assert record["watchdog_steps"] == 15
    assert responder.seen_battery >= 10  # 1 Hz of simulated time
    assert record["energy_left_j"] == pytest.approx(46000.0 - record["j_e"])
    # the tlog holds the traffic of both directions
    from pymavlink import mavutil
    log = mavutil.mavlink_connection(record["tlog"])
    counts: dict[str, int] = {}
    while (msg := log.recv_match()) is not None:
        counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
    assert counts["ODOMETRY"] >= 101 and counts["HIL_ACTUATOR_CONTROLS"] >= 81 and counts["BATTERY_STATUS"] >= 10


def test_fast_actuator_decoder_agrees_with_pymavlink():
    mav = sitl_link.new_mavlink(1, 1)
    cases = [(123_400_000, [0.6, 0.0] + [0.0] * 14, 128 | 1, 1),
             (5, [-0.25, 0.5] + [0.0] * 14, 0, 0),
             (0, [0.0] * 16, 0, 0),  # MAVLink 2 truncates the zero tail: the shortest payload
             (2**40, [0.1 * k for k in range(16)], 255, 2**63)]
    for t, controls, mode, flags in cases:
        frame = mavlink.MAVLink_hil_actuator_controls_message(t, controls, mode, flags).pack(mav)
        fast = sitl_link.fast_actuators(frame)
        msg = roundtrip(frame)
        assert fast == (1, msg.time_usec, msg.controls[0], msg.controls[1], msg.mode, msg.flags)
    good = bytearray(mavlink.MAVLink_hil_actuator_controls_message(7, [0.3] + [0.0] * 15, 128, 1).pack(mav))
    bad_crc = bytes(good[:-1]) + bytes([good[-1] ^ 0xFF])
    assert sitl_link.fast_actuators(bad_crc) is None
    assert sitl_link.fast_actuators(bytes(good) + bytes(good)) is None  # two frames: the slow path
    assert sitl_link.fast_actuators(sitl_link.heartbeat(mav, 0)) is None
    signed = bytearray(good)
    signed[2] = 1
    assert sitl_link.fast_actuators(bytes(signed)) is None
    assert sitl_link.fast_actuators(b"") is None


def test_parse_scenario_in_memory():
    spec = parse_scenario({"x0": "A", "lambda": 0.95, "current": [0, -0.0596]})
    assert spec.name == "scenario" and spec.values["lam"] == 0.95
    assert spec.values["x0"][:2] == (-86.0, -19.0) and spec.values["current"] == (0.0, -0.0596)
    with pytest.raises(ScenarioFileError, match="<memory>: target"):
        parse_scenario({"target": "north"})


def _impaired_run(tmp_path, name, extra, responder=None):
    responder = responder or Responder()
    responder.start()
    try:
        run, _ = make_run(["--plant", f"udpout:127.0.0.1:{responder.port}", "--x0", "10,0,0", "--duration", "10",
                           "--reply-timeout", "0.05", "--run-dir", str(tmp_path / name), "--no-plot", "--quiet",
                           *extra], out=None)
        record = run.run()
    finally:
        responder.stop = True
        responder.join(2)
    return record, runlog.read_csv(tmp_path / name / "states.csv"), responder


def test_impairments_are_deterministic_and_never_stall_the_lockstep(tmp_path):
    extra = ["--nav-dropout", "2,1", "--loss-up", "0.2", "--loss-down", "0.2", "--nav-noise", "0.5", "--seed", "3"]
    first, rows, responder = _impaired_run(tmp_path, "a", extra)
    second, rows_again, _ = _impaired_run(tmp_path, "b", extra)
    assert first["replies_missed"] == 0  # the link knows what it dropped: no timeouts
    assert first["lost_up"] > 5 and first["lost_down"] > 5
    assert (first["lost_up"], first["lost_down"], first["j_e"]) == (second["lost_up"], second["lost_down"],
                                                                    second["j_e"])
    assert [r["a_port_pct"] for r in rows] == [r["a_port_pct"] for r in rows_again]
    sent = [t for t in responder.odometry_times if t > 0]  # the priming messages carry t = 0
    assert sent and not any(2.0 <= t < 3.0 for t in sent)  # the dropout
    assert all(r["a_port_pct"] == 0.0 for r in rows if 2.6 <= r["t_s"] < 3.0)  # watchdog during the dropout


def test_delay_shifts_commands_by_whole_steps(tmp_path):
    record, rows, responder = _impaired_run(tmp_path, "d", ["--delay", "0.3"])
    assert record["replies_missed"] == 0
    first_thrust = min(r["t_s"] for r in rows if r["a_port_pct"] > 0.0)
    # the first measurement reaches the controller at 0.3 s, its command the plant at 0.6 s
    assert first_thrust == pytest.approx(0.6)
    assert min(t for t in responder.odometry_times if t > 0) == pytest.approx(0.0 + 0.1)


def test_the_sensors_as_the_controller_receives_them(tmp_path):
    """--sensors acoustic, over the real plant link: a fix a second (5 % lost), each 1 s late
    with 3 m of noise, NaN position between fixes; heading 1 deg off with 0.051 rad of noise;
    water-relative velocities with 0.01 m/s of noise. Judged against the truth in states.csv."""
    responder = Responder()
    responder.start()
    try:
        run, _ = make_run(["--plant", f"udpout:127.0.0.1:{responder.port}", "--x0", "60,0,0", "--duration", "600",
                           "--lambda", "0.05", "--sensors", "acoustic", "--seed", "2", "--reply-timeout", "0.05",
                           "--run-dir", str(tmp_path / "run"), "--no-plot", "--quiet"], out=None)
        run.run()
    finally:
        responder.stop = True
        responder.join(2)
    truth = {round(r["t_s"], 1): r for r in runlog.read_csv(tmp_path / "run" / "states.csv")}
    mission = [m for m in responder.odometry if m.time_usec > 0]  # t > 0: after the priming messages (t = 0)
    assert len(mission) == 6000  # one message per step, whether or not a fix arrived
    fixes = [m for m in mission if math.isfinite(m.x)]
    assert all(math.isnan(m.y) for m in mission if not math.isfinite(m.x))
    assert 0.92 * 599 < len(fixes) < 0.98 * 599  # 1 Hz, 5 % lost
    errors = [m.x - truth[round(m.time_usec * 1e-6 - 1.0, 1)]["x_m"] for m in fixes]  # where it was 1 s before
    inliers = [e for e in errors if abs(e) < 15.0]  # 2 % are 25 m outliers
    assert statistics.pstdev(inliers) == pytest.approx(3.0, rel=0.15) and abs(statistics.fmean(inliers)) < 0.5
    heading = [math.remainder(sitl_link.quaternion_to_yaw(m.q) - truth[round(m.time_usec * 1e-6, 1)]["psi_rad"],
                              2 * math.pi) for m in mission]
    assert statistics.fmean(heading) == pytest.approx(math.radians(1.0), abs=0.004)
    assert statistics.pstdev(heading) == pytest.approx(0.051, rel=0.1)
    surge = [m.vx - truth[round(m.time_usec * 1e-6, 1)]["u_mps"] for m in mission]
    assert statistics.pstdev(surge) == pytest.approx(0.01, rel=0.1)


def test_a_disarm_during_the_run_is_noted_in_the_summary(tmp_path):
    record, rows, _ = _impaired_run(tmp_path, "x", [], Responder(disarmed=(3.0, 4.0)))
    assert record["disarmed_at_s"] == [pytest.approx(3.0)]
    assert any("disarmed during the run at t = 3.0 s" in note for note in record["notes"]), record["notes"]
    summary = json.loads((tmp_path / "x" / "summary.json").read_text())
    assert summary["disarmed_at_s"] == record["disarmed_at_s"] and summary["notes"] == record["notes"]
    quiet, _, _ = _impaired_run(tmp_path, "y", [])
    assert quiet["disarmed_at_s"] == [] and not any("disarmed" in note for note in quiet["notes"])


def test_speed_needs_realtime_and_realtime_is_relayed_to_14550_by_default(capsys):
    with pytest.raises(SystemExit) as stop:
        make_run(["--speed", "10"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--speed needs --realtime" in err
    for argv, forward in ((["--spawn-controller", "--realtime"], "udpout:127.0.0.1:14550"),
                          (["--spawn-controller", "--realtime", "--speed", "5"], "udpout:127.0.0.1:14550"),
                          (["--spawn-controller"], None),
                          (["--spawn-controller", "--realtime", "--gcs-forward", "off"], None),
                          (["--spawn-controller", "--gcs-forward", "udpout:127.0.0.1:9"], "udpout:127.0.0.1:9")):
        run, _ = make_run(argv, out=None)
        assert run.opt.gcs_forward == forward, argv
