"""The lockstep loop of a SITL run (sim_bridge.sitl.run) against a scripted responder on
loopback (not the real controller: tests/integration/test_sitl.py), with its impairments."""

from __future__ import annotations

import json
import math
import socket
import statistics
import threading

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim_bridge.cli.sitl import make_run
from sim_bridge.sitl import mavlink_io as sitl_link
from sim_bridge.sitl import runlog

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
