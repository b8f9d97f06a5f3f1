"""End to end over real UDP on loopback: homing-sitl and the real homing-controller
(python -m firmware_py) as separate processes. Every wait is bounded.

Run them alone with:  python -m pytest -m sitl tests/test_sitl_e2e.py
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim_bridge.sitl import runlog
from sim_bridge.sitl.mavlink_io import free_udp_port

pytestmark = pytest.mark.sitl

from repo import ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}


def homing_sitl(*args, timeout=90):
    proc = subprocess.run([sys.executable, "-m", "sim_bridge", *args, "--json"], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def homing_eval(*args):
    proc = subprocess.run([sys.executable, "-m", "sim_bridge.cli.eval", *args, "--json"], capture_output=True,
                          text=True, timeout=60, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


class Listener(threading.Thread):
    """A ground station that only listens (QGroundControl-like), on a udpin port:
    collects the vehicle's HEARTBEATs and GLOBAL_POSITION_INTs. Sends a GCS
    heartbeat back to whoever talks to it."""

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.1)
        self.mav = mavlink.MAVLink(None, 254, 190)
        self.heartbeats = 0
        self.positions: list[tuple[int, int, int]] = []  # (time_boot_ms, lat, lon)
        self.stop = False

    def run(self):
        next_hb = 0.0
        while not self.stop:
            try:
                data, peer = self.sock.recvfrom(65536)
            except OSError:
                continue
            if time.monotonic() >= next_hb:
                self.sock.sendto(mavlink.MAVLink_heartbeat_message(
                    mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3).pack(self.mav), peer)
                next_hb = time.monotonic() + 1.0
            for msg in self.mav.parse_buffer(data) or []:
                if msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
                    continue
                if msg.get_type() == "HEARTBEAT":
                    self.heartbeats += 1
                elif msg.get_type() == "GLOBAL_POSITION_INT":
                    self.positions.append((msg.time_boot_ms, msg.lat, msg.lon))

    def close(self):
        self.stop = True
        self.join(2)
        self.sock.close()


def test_lockstep_chi0w_matches_homing_eval_and_a_gcs_sees_it(tmp_path):
    """The README's run: chi0w, lambda = 0.05, lockstep, spawned controller; J within 0.5 % of
    homing-eval. A ground station on --gcs-forward sees the heartbeat and the position moving."""
    port = free_udp_port()
    gcs = Listener(port)
    gcs.start()
    try:
        record = homing_sitl("--spawn-controller", "--x0", "chi0w", "--lambda", "0.05", "--run-dir",
                             str(tmp_path / "run"), "--gcs-forward", f"udpout:127.0.0.1:{port}")
    finally:
        gcs.close()
    expected = homing_eval("--x0", "chi0w", "--lambda", "0.05", "--battery-energy", "200000")
    assert record["steps"] == 16001 and record["completed"] and record["mode"] == "lockstep"
    assert record["j_ise"] == pytest.approx(expected["j_ise"], rel=5e-3)
    assert record["j_e"] == pytest.approx(expected["j_e"], rel=5e-3)
    assert record["t_reach_s"] == pytest.approx(expected["t_reach_s"], abs=2.0)
    assert record["final_distance_m"] < 3.0
    assert record["replies_missed"] <= 5  # a loaded CI machine may drop the odd one
    for key in ("j_ise_std", "j_e_std", "j_tot_std", "wall_s", "lambda", "law", "scenario"):
        assert key in record
    # what a ground station saw: the vehicle's heartbeat, and GLOBAL_POSITION_INT moving
    assert gcs.heartbeats >= 1
    assert len(gcs.positions) >= 10
    lats = [p[1] for p in gcs.positions]
    lons = [p[2] for p in gcs.positions]
    metres = math.hypot((max(lats) - min(lats)) * 1.11e-2, (max(lons) - min(lons)) * 0.87e-2)  # 1e-7 deg
    assert metres > 30.0, metres
    # the run folder
    run = Path(record["run_dir"])
    rows = runlog.read_csv(run / "states.csv")
    assert len(rows) == 16001 and rows[0]["x_m"] == pytest.approx(70.26)
    assert json.loads((run / "summary.json").read_text())["j_e"] == record["j_e"]
    mavlogdump = shutil.which("mavlogdump.py") or str(Path(sys.executable).parent / "mavlogdump.py")
    if Path(mavlogdump).exists():
        proc = subprocess.run([sys.executable, mavlogdump, "--show-types", record["tlog"]], capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        for kind in ("ODOMETRY", "HIL_ACTUATOR_CONTROLS", "BATTERY_STATUS", "HEARTBEAT", "PARAM_SET",
                     "COMMAND_LONG", "COMMAND_ACK"):
            assert kind in proc.stdout
    if record["plot"] is not None:
        assert Path(record["plot"]).read_bytes()[:4] == b"\x89PNG"


def test_realtime_at_high_speed_reaches_the_point(tmp_path):
    # (--gcs-forward off: a real-time run relays to UDP 14550 by default, where the ground-station client
    # tests listen, in parallel with this one)
    record = homing_sitl("--spawn-controller", "--realtime", "--speed", "20", "--x0", "15,-10,1.0",
                         "--duration", "210", "--lambda", "0.05", "--run-dir", str(tmp_path / "run"), "--no-plot",
                         "--gcs-forward", "off")
    assert record["mode"] == "realtime" and record["completed"]
    assert record["t_reach_s"] is not None, record
    assert record["final_distance_m"] < 4.0
    assert record["wall_s"] == pytest.approx(210 / 20, rel=0.25)  # it kept to its own clock
    # A controller off its rate starves the 0.5 s watchdog (25 ms wall here) for hundreds of the 2100
    # steps; a stall of the shared host costs a few dozen (24 seen once in CI, 0-20 usually).
    assert record["watchdog_steps"] <= 50


def test_port_failed_homes_too(tmp_path):
    """The mirror image of chi0w with the port thruster failed: the controller drives starboard."""
    args = ("--x0", "70.26,-70.26,-5.14", "--failed-side", "port", "--lambda", "0.5", "--duration", "1300")
    record = homing_sitl("--spawn-controller", *args, "--run-dir", str(tmp_path / "run"), "--no-plot")
    expected = homing_eval(*args, "--battery-energy", "200000")
    assert record["t_reach_s"] is not None and record["final_distance_m"] < 3.0
    assert record["j_ise"] == pytest.approx(expected["j_ise"], rel=5e-3)
    assert record["j_e"] == pytest.approx(expected["j_e"], rel=5e-3)
    rows = runlog.read_csv(Path(record["run_dir"]) / "states.csv")
    assert all(r["a_port_pct"] == 0.0 for r in rows) and max(r["a_stbd_pct"] for r in rows) > 30.0


class Controller:
    """homing-controller started by the test, as an operator would (its own param file)."""

    def __init__(self, tmp_path: Path, plant_port: int, gcs_port: int):
        self.argv = [sys.executable, "-m", "firmware_py", "--plant", f"udpin:127.0.0.1:{plant_port}",
                     "--gcs", f"udpout:127.0.0.1:{gcs_port}", "--lockstep",
                     "--param-file", str(tmp_path / "params.yaml")]
        self.log = open(tmp_path / "controller.log", "ab")
        self.proc = None

    def start(self):
        self.proc = subprocess.Popen(self.argv, stdout=self.log, stderr=subprocess.STDOUT, env=ENV, cwd=ROOT)

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.log.close()


class Operator(threading.Thread):
    """A pymavlink ground station on the controller's GCS port: sets the parameters, arms,
    and records the controller's clock (time_boot_ms of GLOBAL_POSITION_INT: simulated
    time in lockstep) so that the test knows how far the mission is."""

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.mav = mavlink.MAVLink(None, 255, 190)
        self.peer = None
        self.params: dict[str, float] = {}
        self.acks: list[tuple[int, int]] = []
        self.armed = False
        self.sim_ms = 0
        self.heartbeats = 0
        self.texts: list[str] = []
        self.stop = False

    def run(self):
        while not self.stop:
            try:
                data, peer = self.sock.recvfrom(65536)
            except OSError:
                continue
            self.peer = peer
            for msg in self.mav.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    self.heartbeats += 1
                    self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                elif kind == "PARAM_VALUE":
                    self.params[msg.param_id] = msg.param_value
                elif kind == "COMMAND_ACK":
                    self.acks.append((msg.command, msg.result))
                elif kind == "GLOBAL_POSITION_INT":
                    self.sim_ms = msg.time_boot_ms
                elif kind == "STATUSTEXT":
                    self.texts.append(msg.text)

    def send(self, msg):
        self.sock.sendto(msg.pack(self.mav), self.peer)

    def wait(self, condition, timeout, what):
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, f"timed out waiting for {what}; texts: {self.texts[-5:]}"
            time.sleep(0.01)

    def set_param(self, name, value, kind):
        self.params.pop(name, None)
        for _ in range(5):
            self.send(mavlink.MAVLink_param_set_message(1, 1, name.encode(), float(value), kind))
            try:
                self.wait(lambda: name in self.params, 1.0, name)
                break
            except AssertionError:
                continue
        assert self.params.get(name) == pytest.approx(value), (name, self.params.get(name))

    def close(self):
        self.stop = True
        self.join(2)
        self.sock.close()


def test_killed_controller_zero_thrust_then_restarted_controller_takes_it_home(tmp_path):
    """The bridge talks to a controller that is already running (armed by a pymavlink GCS).
    SIGKILL mid-run: the plant's watchdog cuts the thrust after --command-timeout; the
    restarted controller resumes armed from its param file and takes the vehicle home."""
    plant_port, gcs_port = free_udp_port(), free_udp_port()
    operator = Operator(gcs_port)
    operator.start()
    controller = Controller(tmp_path, plant_port, gcs_port)
    controller.start()
    bridge = None
    try:
        operator.wait(lambda: operator.heartbeats > 0 and operator.peer is not None, 30, "controller heartbeat")
        real, int32 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32
        for name, value, kind in (("FTC_LAMBDA", 0.05, real), ("FTC_FAIL_SIDE", 1, int32),
                                  ("FTC_HOME_X", 0.0, real), ("FTC_HOME_Y", 0.0, real)):
            operator.set_param(name, value, kind)
        operator.send(mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        operator.wait(lambda: (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_RESULT_ACCEPTED) in operator.acks,
                      10, "arm ack")
        bridge = subprocess.Popen(
            [sys.executable, "-m", "sim_bridge", "--plant", f"udpout:127.0.0.1:{plant_port}", "--x0", "40,40,5.14",
             "--duration", "900", "--reply-timeout", "0.1", "--command-timeout", "0.5", "--lambda", "0.05",
             "--run-dir", str(tmp_path / "run"), "--no-plot", "--json", "--startup-timeout", "30"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
        operator.wait(lambda: operator.sim_ms >= 150_000, 60, "the mission to reach t = 150 s")
        controller.kill()
        killed_at = operator.sim_ms / 1000.0
        time.sleep(1.0)  # the plant goes on alone: ~10 steps at 0.1 s of wall each
        operator.sim_ms = 0
        controller.start()  # same param file: it resumes armed
        out, err = bridge.communicate(timeout=90)
        assert bridge.returncode == 0, err[-3000:]
        record = json.loads(out)
    finally:
        if bridge is not None and bridge.poll() is None:
            bridge.kill()
        controller.stop()
        operator.close()
    assert any("Resum" in text for text in operator.texts), operator.texts
    rows = runlog.read_csv(tmp_path / "run" / "states.csv")
    assert record["replies_missed"] >= 10
    # the outage: the longest stretch of steps without a reply (the controller was dead)
    stretches, current = [], []
    for r in rows:
        if r["reply_flag"] == 0:
            current.append(r)
        elif current:
            stretches.append(current)
            current = []
    assert stretches, "no missed replies after the kill"
    outage = max(stretches, key=len)
    start = outage[0]["t_s"]
    assert start >= killed_at - 1.0
    last_command_t = start - 0.1
    held = [r for r in outage if r["t_s"] - last_command_t <= 0.5 + 1e-9]
    cut = [r for r in outage if r["t_s"] - last_command_t > 0.5 + 1e-9 and r["t_s"] < start + 5.0]
    assert len(held) == 5 and all(r["a_port_pct"] > 0.0 for r in held)
    assert len(cut) >= 3 and all(r["a_port_pct"] == 0.0 and r["power_w"] == pytest.approx(26.0) for r in cut)
    # the restarted controller took it home
    after = [r for r in rows if r["t_s"] > cut[-1]["t_s"]]
    assert sum(r["reply_flag"] for r in after) > 0.9 * len(after)
    assert record["t_reach_s"] is not None and record["t_reach_s"] > killed_at
    assert record["final_distance_m"] < 3.0


def test_a_refused_setting_is_explained_by_what_the_controller_said_about_it(tmp_path):
    """The error quoted the controller's last STATUSTEXT, whatever it was about
    ("controller kept FTC_TF = 1600 ...; it said: Parameter FTC_ARRIVE_R = 1.5")."""
    proc = subprocess.run([sys.executable, "-m", "sim_bridge", "--spawn-controller", "--x0", "10,0,0",
                           "--duration", "2000000", "--run-dir", str(tmp_path / "run"), "--no-plot", "--quiet"],
                          capture_output=True, text=True, timeout=120, cwd=ROOT, env=ENV)
    assert proc.returncode == 1, proc.stderr
    line = proc.stderr.strip().splitlines()[-1]
    assert "kept FTC_TF = 1600 instead of 2e+06; it said: FTC_TF=2e+06 rejected" in line, line


def extended_table(tmp_path: Path) -> Path:
    """Table B.8's lambda = 0.05 row with a yaw-rate and a surge series, sampled every 0.5 s (schema 3)."""
    import yaml

    from firmware_py.coefficients import load_table
    row = load_table(ROOT / "coeffs" / "table_b8.yaml").row(0.05)
    document = {"schema": "homing-coefficients/3", "name": "test-extended", "provenance": {"source": "a test"},
                "series_order": 5, "angle_convention": "bearing_from_recovery_point",
                "saturation": {"lower": -60.0, "upper": 60.0},
                "rate_series": {"order": 1, "scale_radps": 0.1}, "surge_series": {"order": 1, "scale_mps": 0.2},
                "hold_s": 0.5,
                "rows": [{"lambda": 0.05, "theta": list(row.theta), "rate_theta": [-30.0, 8.0, -4.0],
                          "surge_theta": [10.0, -6.0, 3.0]}]}
    path = tmp_path / "extended.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def test_an_extended_law_flies_in_the_sitl_as_homing_eval_predicts(tmp_path):
    """The controller flies a schema-3 table (yaw rate and surge from ODOMETRY, the hold on
    the lockstep clock) and the flight is homing-eval's; the paper's law would fly otherwise."""
    args = ("--coeffs", str(extended_table(tmp_path)), "--x0", "chi0w", "--lambda", "0.05", "--duration", "600")
    record = homing_sitl("--spawn-controller", *args, "--run-dir", str(tmp_path / "run"), "--no-plot")
    expected = homing_eval(*args, "--battery-energy", "200000")
    paper = homing_eval("--x0", "chi0w", "--lambda", "0.05", "--duration", "600", "--battery-energy", "200000")
    assert record["completed"] and record["steps"] == 6001
    assert record["j_ise"] == pytest.approx(expected["j_ise"], rel=5e-3)
    assert record["j_e"] == pytest.approx(expected["j_e"], rel=5e-3)
    assert abs(expected["j_e"] / paper["j_e"] - 1.0) > 0.02  # the extra series change the flight
    rows = runlog.read_csv(Path(record["run_dir"]) / "states.csv")
    commands = [r["a_port_pct"] for r in rows[:50]]
    assert all(commands[5 * k] == commands[5 * k + j] for k in range(10) for j in range(5))  # held 0.5 s
    assert len(set(commands)) > 3


def test_ctrl_c_stops_a_run_started_with_sigint_ignored(tmp_path):
    """A background job (a script's `cmd &`, a CI runner) starts with SIGINT ignored, and Python leaves
    it so: homing-sitl flew on through Ctrl-C, and a test waiting on it timed out. It takes SIGINT
    itself now: outputs written, the controller stopped, exit 130 with the record."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sim_bridge", "--spawn-controller", "--realtime", "--speed", "10", "--x0", "60,40,2.0",
         "--duration", "2000", "--lambda", "0.05", "--run-dir", str(tmp_path / "run"), "--no-plot", "--json",
         "--gcs-forward", "off"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        deadline = time.monotonic() + 60.0
        while not (tmp_path / "run" / "controller.log").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(3.0)  # into the mission
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err[-2000:]
    record = json.loads(out)
    assert not record["completed"] and record["steps"] > 0
