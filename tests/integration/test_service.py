"""The real homing-controller process over loopback UDP, with pymavlink (mavutil)
on the test side as the plant and as the ground station.

The service runs as ``python -m firmware_py`` with numpy made unimportable
(see helpers_mavlink.NO_NUMPY_LAUNCHER): it must not need it.
"""

from __future__ import annotations

import math
import os
import random
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers_mavlink import ROOT, Link, as_sent, f32, free_udp_port, mavlink

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw
from firmware_py.mavlink.identity import CUSTOM_MODE
from firmware_py.modes import Mode
from firmware_py.service.param_registry import registry
from firmware_py.side import Side

pytestmark = pytest.mark.sitl

TABLE = load_table(default_table_path())
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
ACCEPTED, DENIED = mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED
REAL32, INT32 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32
STANDBY, HOMING, NAV_FAILSAFE, HOLD = (CUSTOM_MODE[m] for m in (Mode.STANDBY, Mode.HOMING, Mode.NAV_FAILSAFE,
                                                                 Mode.HOLD))
CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED




def law_command(x, y, psi, lam=0.5, side=Side.STARBOARD, home=(0.0, 0.0)):
    """The law's command, computed here independently, for the state as the service receives it."""
    return FourierLaw(TABLE.row(lam).theta, -60.0, 60.0, side).command(*as_sent(x, y, psi), *home)


def same_f32(control: float, command: float) -> bool:
    """A HIL_ACTUATOR_CONTROLS channel (float32) equals command/100 to float32 precision."""
    return abs(control - command / 100.0) <= 1e-7


def texts(link: Link) -> str:
    return "\n".join(m.text for m in link.seen if m.get_type() == "STATUSTEXT")


# --- identity -----------------------------------------------------------------

def test_heartbeat_identity_on_both_links_and_autopilot_version(start):
    s = start()
    hb = s.connect_gcs()
    assert hb.get_msgbuf()[0] == 0xFD  # MAVLink 2 from the first frame
    assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, mavlink.MAV_COMP_ID_AUTOPILOT1)
    assert (hb.type, hb.autopilot) == (mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_GENERIC)
    assert hb.base_mode == mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # not armed
    assert (hb.custom_mode, hb.system_status) == (STANDBY, mavlink.MAV_STATE_STANDBY)

    s.plant.mav.heartbeat_send(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    phb = s.plant.wait("HEARTBEAT", timeout=3.0)
    assert (phb.get_srcSystem(), phb.get_srcComponent(), phb.type) == (1, 1, mavlink.MAV_TYPE_SUBMARINE)

    ack = s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED and (ack.target_system, ack.target_component) == (255, 190)
    version = s.gcs.wait("AUTOPILOT_VERSION")
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert s.terminate() == 0


@pytest.mark.skipif(not (Path(sys.executable).parent / "homing-controller").exists(),
                    reason="console script not installed in this environment")
def test_console_script_starts_the_service(start):
    s = start(launcher=[str(Path(sys.executable).parent / "homing-controller")])
    assert s.connect_gcs().type == mavlink.MAV_TYPE_SUBMARINE
    assert s.terminate() == 0


# --- parameters ---------------------------------------------------------------

def test_parameter_list_set_reject_and_persistence_across_restart(start, tmp_path):
    s = start()
    s.connect_gcs()
    s.gcs.mav.param_request_list_send(1, 1)
    values = {}
    deadline = time.monotonic() + 5.0
    defs = registry()
    while len(values) < len(defs) and time.monotonic() < deadline:
        m = s.gcs.wait("PARAM_VALUE", timeout=deadline - time.monotonic())
        values[m.param_id] = m
    assert set(values) == {d.name for d in defs}
    assert sorted(m.param_index for m in values.values()) == list(range(len(defs)))
    for d in defs:
        m = values[d.name]
        assert m.param_count == len(defs)
        assert m.param_type == REAL32  # integers too: the one type every ground station reads alike
        assert m.param_value == f32(d.default)

    assert s.set_param("FTC_HOME_X", 12.5, REAL32).param_value == 12.5
    assert s.set_param("FTC_FAIL_SIDE", 2, INT32).param_value == 2  # INT32, C cast: still taken
    assert s.set_param("FTC_HOLD_EN", 0, REAL32).param_value == 0  # what MAVProxy and pymavlink send
    assert s.set_param("FTC_HOLD_EN", 1.0, REAL32).param_value == 1

    def rejected(name, value, ptype, error):
        """A rejected PARAM_SET: PARAM_ERROR first (MAVSDK ends its request on it), then the
        unchanged PARAM_VALUE (for clients that wait on that), and a STATUSTEXT naming it."""
        old = s.param(name).param_value
        s.gcs.mav.param_set_send(1, 1, name.encode(), value, ptype)
        reply = s.gcs.wait(("PARAM_ERROR", "PARAM_VALUE"), lambda m: m.param_id == name)
        assert reply.get_type() == "PARAM_ERROR" and reply.error == error
        assert (reply.target_system, reply.target_component) == (255, 190)
        assert s.gcs.wait("PARAM_VALUE", lambda m: m.param_id == name).param_value == old
        s.gcs.wait("STATUSTEXT", lambda m: name in m.text)

    out_of_range = mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    rejected("FTC_RATE_HZ", 500, REAL32, out_of_range)  # out of range
    rejected("FTC_HOLD_EN", 0.5, REAL32, out_of_range)  # not an integer
    rejected("FTC_LAMBDA", 0.33, REAL32, out_of_range)  # not a table row
    rejected("FTC_HOME_X", 1.0, INT32, 7)  # INT32 for a float: MAV_PARAM_ERROR_TYPE_MISMATCH
    rejected("FTC_FAIL_SIDE", 1.0, mavlink.MAV_PARAM_TYPE_UINT8, 7)
    assert s.param("FTC_FAIL_SIDE").param_value == 2
    s.gcs.mav.param_set_send(1, 1, b"FTC_NOPE", 1.0, REAL32)
    assert s.gcs.wait("PARAM_ERROR").error == mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST
    s.gcs.mav.param_request_read_send(1, 1, b"FTC_NOPE", -1)
    assert s.gcs.wait("PARAM_ERROR", lambda m: m.param_id == "FTC_NOPE").error == mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST
    assert s.set_param("FTC_LAMBDA", 0.95, REAL32).param_value == f32(0.95)
    s.gcs.mav.param_request_read_send(1, 1, b"", values["FTC_HOME_Y"].param_index)
    assert s.gcs.wait("PARAM_VALUE").param_id == "FTC_HOME_Y"
    assert s.terminate() == 0

    # a write killed mid-way leaves a temporary beside the file; the next start removes it
    stale = s.param_file.with_name(f".tmp-{s.param_file.name}.k1ll3d")
    stale.write_text("schema: homing-contr")
    s2 = start(param_file=s.param_file)
    s2.connect_gcs()
    assert not stale.exists()
    assert s2.param("FTC_HOME_X").param_value == 12.5
    assert s2.param("FTC_FAIL_SIDE").param_value == 2
    assert s2.param("FTC_LAMBDA").param_value == f32(0.95)
    assert s2.param("FTC_RATE_HZ").param_value == 10
    assert s2.terminate() == 0


def test_nothing_is_written_when_nothing_changes(start):
    """Every PARAM_SET rewrote and fsynced the parameter file, and every DISARM
    the state file, even when nothing changed (5,000 no-op sets: 5,006 writes)."""
    s = start()
    s.connect_gcs()
    state = s.param_file.with_name("params.state.yaml")

    def stamp(path):
        info = path.stat()
        return info.st_ino, info.st_mtime_ns

    assert s.set_param("FTC_HOME_X", 12.5, REAL32).param_value == 12.5  # a change: written
    written = stamp(s.param_file)
    for _ in range(20):
        assert s.set_param("FTC_HOME_X", 12.5, REAL32).param_value == 12.5
        assert s.set_param("FTC_RATE_HZ", 10, INT32).param_value == 10  # its default, never stored
    s.gcs.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                  12.5, 0.0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    for _ in range(5):
        assert s.command(ARM, 0).result == ACCEPTED  # a disarmed vehicle disarmed again
    assert s.param("FTC_HOME_Y").param_value == 0.0
    assert stamp(s.param_file) == written
    assert not state.exists()  # no file says "disarmed" as well as a file that says so
    assert s.set_param("FTC_HOME_X", 13.0, REAL32).param_value == 13.0
    assert stamp(s.param_file) != written and "13.0" in s.param_file.read_text()
    s.arm()
    armed = stamp(state)
    assert s.command(ARM, 1).result == ACCEPTED
    assert stamp(state) == armed  # armed again: nothing new to say
    assert s.command(ARM, 0).result == ACCEPTED
    assert "armed: false" in state.read_text()
    assert s.terminate() == 0


# --- log and status text -------------------------------------------------------

LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} (DEBUG|INFO|WARNING|ERROR|CRITICAL) ")


def test_what_took_effect_is_logged_and_said_even_after_a_flood_of_rejected_requests(start):
    """After a flood of unknown-name PARAM_SETs the STATUSTEXT rate limit also
    dropped the log lines: a real FTC_HOME_X change, ARM and DISARM took effect with no log line,
    no STATUSTEXT, and no "suppressed" count either."""
    s = start()
    s.connect_gcs()
    heard = []
    for batch in range(10):  # read the replies (a PARAM_ERROR each) as they come: 300 unread
        for i in range(30):  # datagrams overflow the test client's own socket buffer
            s.gcs.mav.param_set_send(1, 1, f"FTC_NOPE{30 * batch + i}".encode(), 1.0, REAL32)
        heard += s.gcs.drain(0.03)
    heard += s.gcs.drain(0.3)
    assert s.set_param("FTC_HOME_X", 5.0, REAL32).param_value == 5.0
    s.arm()
    assert s.command(ARM, 0).result == ACCEPTED
    said = [m for m in heard + s.gcs.drain(2.5) + s.gcs.seen if m.get_type() == "STATUSTEXT"]
    texts = [m.text for m in said]
    assert {"Parameter FTC_HOME_X = 5", "Armed", "Disarmed"} <= set(texts), texts
    assert any(t.endswith("status messages suppressed (rate limit)") for t in texts), "\n".join(texts)
    assert s.terminate() == 0
    log = s.stdout
    for line in ("INFO Parameter FTC_HOME_X = 5", "INFO Armed", "INFO Disarmed", "unknown parameter FTC_NOPE0",
                 "log lines about rejected input suppressed (rate limit)"):
        assert line in log, line
    assert log.count("unknown parameter FTC_NOPE") >= 100  # the log's own budget, larger than the radio's


def test_text_from_the_wire_cannot_forge_a_log_line(start):
    """PARAM_SET names with a newline printed stand-alone "INFO Armed" and
    "CRITICAL pwn" lines into the log."""
    s = start()
    s.connect_gcs()
    for name in (b"A\nINFO Armed", b"B\r\nCRITICAL pwn", b"C\x1b[2J\x07"):
        s.gcs.mav.param_set_send(1, 1, name, 1.0, REAL32)
    said = s.gcs.wait("STATUSTEXT", lambda m: "pwn" in m.text)
    assert said.text == "PARAM_SET: unknown parameter B\\r\\nCRITICAL pwn"
    s.gcs.wait("STATUSTEXT", lambda m: "x1b" in m.text)
    assert s.terminate() == 0
    lines = s.stdout.splitlines()
    assert lines and all(LOG_LINE.match(line) for line in lines), [x for x in lines if not LOG_LINE.match(x)]
    assert "unknown parameter A\\nINFO Armed" in s.stdout and "\x1b" not in s.stdout


# --- commands -----------------------------------------------------------------

def test_every_listed_command_is_acknowledged_with_the_right_result(start):
    s = start("--lockstep")
    s.connect_gcs()
    # Not from an allowed ground station: dropped (no ACK); the next ACK is for the next command.
    s.gcs.mav.srcSystem = 100
    s.gcs.mav.command_long_send(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    s.gcs.mav.srcSystem = 255
    # Addressed to another system: ignored.
    s.gcs.mav.command_long_send(42, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack = s.command(mavlink.MAV_CMD_DO_SET_MODE, CUSTOM, HOMING)
    assert ack.result == DENIED  # HOMING while disarmed: arm first
    assert "arm first" in s.gcs.wait("STATUSTEXT", lambda m: "arm" in m.text).text
    assert s.command(mavlink.MAV_CMD_DO_SET_MODE, 0, HOMING).result == DENIED  # not a custom mode
    assert s.command(mavlink.MAV_CMD_DO_SET_MODE, CUSTOM, 2).result == DENIED  # the old number: not a mode now

    assert s.command(ARM, 1).result == ACCEPTED
    hb = s.gcs.wait("HEARTBEAT", lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    assert (hb.custom_mode, hb.system_status) == (NAV_FAILSAFE, mavlink.MAV_STATE_CRITICAL)  # no navigation yet
    assert s.command(mavlink.MAV_CMD_DO_SET_MODE, CUSTOM, HOMING).result == ACCEPTED
    assert s.command(mavlink.MAV_CMD_DO_SET_MODE, CUSTOM, 4, 5).result == ACCEPTED  # MAVSDK's PX4 split: AUTO/RTL
    assert s.command(mavlink.MAV_CMD_DO_SET_STANDARD_MODE, mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY).result == ACCEPTED
    assert s.command(mavlink.MAV_CMD_DO_SET_STANDARD_MODE, mavlink.MAV_STANDARD_MODE_POSITION_HOLD).result == DENIED
    assert s.command(mavlink.MAV_CMD_DO_SET_MODE, CUSTOM, HOLD).result == DENIED
    assert s.command(ARM, 7).result == DENIED
    assert s.command(mavlink.MAV_CMD_DO_SET_MODE, CUSTOM, STANDBY).result == ACCEPTED
    s.gcs.wait("HEARTBEAT", lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
               and m.custom_mode == STANDBY)
    assert s.command(ARM, 1, use_int=True).result == ACCEPTED
    assert s.command(ARM, 0).result == ACCEPTED

    # DO_SET_HOME: current position needs navigation; lat/lon as COMMAND_LONG degrees or COMMAND_INT degE7
    assert s.command(mavlink.MAV_CMD_DO_SET_HOME, 1).result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
    lat, lon = to_geodetic(-40.0, 25.0, DEFAULT_ORIGIN)
    assert s.command(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, 0).result == ACCEPTED
    home = s.gcs.wait("HOME_POSITION", lambda m: abs(m.x + 40.0) < 1.0)
    assert home.y == pytest.approx(25.0, abs=1.0)
    assert s.param("FTC_HOME_X").param_value == pytest.approx(-40.0, abs=1.0)  # float32 degrees: ~0.5 m
    lat, lon = to_geodetic(10.0, -5.0, DEFAULT_ORIGIN)
    ack = s.command(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0,
                    use_int=True, frame=mavlink.MAV_FRAME_GLOBAL_INT)
    assert ack.result == ACCEPTED
    assert s.param("FTC_HOME_X").param_value == pytest.approx(10.0, abs=0.02)
    assert s.param("FTC_HOME_Y").param_value == pytest.approx(-5.0, abs=0.02)
    assert s.command(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0, 0, 0, use_int=True,
                     frame=mavlink.MAV_FRAME_LOCAL_NED).result == DENIED
    assert s.command(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 95.0, 0, 0).result == DENIED

    # REQUEST_MESSAGE / SET_MESSAGE_INTERVAL
    assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN).result == ACCEPTED
    origin = s.gcs.wait("GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude) == (386936000, -92208000)
    assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 9999).result == DENIED
    assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                     100000).result == ACCEPTED
    assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 100000).result == DENIED
    # Anything else: UNSUPPORTED, over COMMAND_LONG and COMMAND_INT
    assert s.command(mavlink.MAV_CMD_NAV_TAKEOFF).result == mavlink.MAV_RESULT_UNSUPPORTED
    assert s.command(mavlink.MAV_CMD_DO_REPOSITION, use_int=True).result == mavlink.MAV_RESULT_UNSUPPORTED

    # SET_POSITION_TARGET_LOCAL_NED sets the recovery point; missions: count 0
    s.gcs.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                  33.0, -21.0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    s.gcs.wait("HOME_POSITION", lambda m: abs(m.x - 33.0) < 1e-3 and abs(m.y + 21.0) < 1e-3)
    s.gcs.mav.mission_request_list_send(1, 1, 0)
    assert s.gcs.wait("MISSION_COUNT").count == 0
    # Only the allowed ground station and our own address got answers.
    acks = [m for m in s.gcs.seen if m.get_type() == "COMMAND_ACK"]
    assert acks[0].command == mavlink.MAV_CMD_DO_SET_MODE
    assert s.terminate() == 0


def test_message_interval_and_request_take_only_what_they_mean(start):
    """SET_MESSAGE_INTERVAL -0.5 us was taken as "off" (only -1 is), and a message
    id of 33.5 was truncated to 33 on set but rounded to 34 on get."""
    s = start("--lockstep")
    s.connect_gcs()
    gpi = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT  # 33
    for p1, p2 in ((gpi, -0.5), (gpi, 2.5), (gpi, -2), (gpi + 0.5, 100000), (-1, 100000)):
        assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, p1, p2).result == DENIED, (p1, p2)
    assert s.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, gpi + 0.5).result == DENIED
    assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION + 0.5).result == DENIED
    assert s.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, gpi).result == ACCEPTED
    assert s.gcs.wait("MESSAGE_INTERVAL").interval_us == 200000  # untouched by what was DENIED
    assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, gpi, 250000).result == ACCEPTED
    assert s.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, gpi).result == ACCEPTED
    assert s.gcs.wait("MESSAGE_INTERVAL", lambda m: m.message_id == gpi).interval_us == 250000
    assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, gpi, -1).result == ACCEPTED
    assert s.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, gpi).result == ACCEPTED
    assert s.gcs.wait("MESSAGE_INTERVAL", lambda m: m.message_id == gpi).interval_us == -1
    assert s.terminate() == 0


# --- control -------------------------------------------------------------------

def test_armed_lockstep_replies_are_the_law_for_the_sent_state(start):
    s = start("--lockstep")
    s.connect_gcs()
    t = s.send_odometry(70.26, 70.26, 5.14)
    reply = s.controls(t)
    assert list(reply.controls) == [0.0] * 16 and reply.flags == mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
    assert reply.mode == mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # disarmed
    s.arm()
    rng = random.Random(3)
    for _ in range(40):
        x, y, psi = rng.uniform(-90, 90), rng.uniform(-90, 90), rng.uniform(-6, 6)
        t = s.send_odometry(x, y, psi)
        reply = s.controls(t)
        assert reply.flags == mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
        assert reply.mode == mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        assert same_f32(reply.controls[0], law_command(x, y, psi))
        assert list(reply.controls[1:]) == [0.0] * 15
    # Invalid input gets its one reply, computed from the last valid state.
    last = reply.controls[0]
    for bad in ({"x": math.nan}, {"frame": mavlink.MAV_FRAME_BODY_FRD}, {"q": [0.0, 0.0, 0.0, 0.0]}):
        args = {"x": 5.0, "y": 5.0, "psi": 0.0, **bad}
        t = s.send_odometry(**args)
        assert s.controls(t).controls[0] == last
    # From another system: dropped, no reply; the next reply is for the next message.
    s.plant.mav.srcSystem = 9
    s.send_odometry(1.0, 2.0, 3.0)
    s.plant.mav.srcSystem = 1
    # The port thruster fails instead: h(-alpha) on the starboard one.
    assert s.set_param("FTC_FAIL_SIDE", 2, INT32).param_value == 2
    t = s.send_odometry(-30.0, 45.0, 1.0)
    reply = s.controls()
    assert reply.time_usec == t
    assert reply.controls[0] == 0.0
    assert same_f32(reply.controls[1], law_command(-30.0, 45.0, 1.0, side=Side.PORT))
    # The drop counters are visible.
    assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT).result == ACCEPTED
    counters = {}
    while len(counters) < 4:
        m = s.gcs.wait("NAMED_VALUE_INT")
        counters[m.name] = m.value
    assert counters["DROP_NAN"] == 1 and counters["DROP_FRM"] == 1 and counters["DROP_RNG"] == 1
    assert counters["DROP_SYS"] == 1
    assert s.terminate() == 0
    assert "DROP_NAN=1" in s.stdout


def test_stale_navigation_failsafe_and_recovery_in_real_time(start):
    s = start(config="param_defaults: {FTC_NAV_TOUT: 0.3, FTC_RATE_HZ: 20}\n")
    s.connect_gcs()
    s.arm()

    def pump(duration: float, send: bool):
        """ODOMETRY at ~20 Hz (or silence) for ``duration`` s: (controls, GCS messages) received."""
        controls, gcs = [], []
        end = time.monotonic() + duration
        while time.monotonic() < end:
            if send:
                s.send_odometry(60.0, -20.0, 1.0)
            controls += [m for m in s.plant.drain(0.05) if m.get_type() == "HIL_ACTUATOR_CONTROLS"]
            gcs += s.gcs.drain()
        return controls, gcs

    def heartbeats(gcs):
        return [(m.custom_mode, m.system_status) for m in gcs if m.get_type() == "HEARTBEAT"]

    expected = law_command(60.0, -20.0, 1.0)
    assert expected != 0.0
    controls, gcs = pump(1.2, True)
    assert controls and same_f32(controls[-1].controls[0], expected) and controls[-1].flags == 0
    assert heartbeats(gcs)[-1] == (HOMING, mavlink.MAV_STATE_ACTIVE)

    controls, gcs = pump(1.2, False)  # navigation goes stale
    assert controls[-1].controls[0] == 0.0 and controls[-1].mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert sum(1 for m in controls if m.controls[0] != 0.0) <= 8  # 0.3 s at 20 Hz, plus scheduling slack
    assert heartbeats(gcs)[-1] == (NAV_FAILSAFE, mavlink.MAV_STATE_CRITICAL)
    assert any(m.get_type() == "STATUSTEXT" and m.severity == mavlink.MAV_SEVERITY_CRITICAL
               and "NAV_FAILSAFE" in m.text for m in gcs)
    status = [m for m in gcs if m.get_type() == "SYS_STATUS"][-1]
    assert status.onboard_control_sensors_present & mavlink.MAV_SYS_STATUS_AHRS
    assert not status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_AHRS

    controls, gcs = pump(1.2, True)  # navigation returns: homing resumes by itself
    assert same_f32(controls[-1].controls[0], expected)
    assert heartbeats(gcs)[-1] == (HOMING, mavlink.MAV_STATE_ACTIVE)
    assert any(m.get_type() == "STATUSTEXT" and "resumed" in m.text for m in gcs)
    status = [m for m in gcs if m.get_type() == "SYS_STATUS"][-1]
    assert status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_AHRS
    assert s.terminate() == 0


def test_local_position_and_attitude_battery_and_ground_station_telemetry(start):
    s = start(config="param_defaults: {FTC_RATE_HZ: 20, FTC_HOME_X: 5.0, FTC_HOME_Y: -5.0}\n"
                     "origin: {lat_deg: 38.5, lon_deg: -9.0, alt_m: 2.0}\n")
    s.connect_gcs()
    s.arm()
    x, y, psi = 40.0, 25.0, -2.0
    controls, gcs = [], []
    end = time.monotonic() + 1.3
    boot_ms = 0
    while time.monotonic() < end:
        boot_ms += 50
        s.plant.mav.local_position_ned_send(boot_ms, x, y, 0.3, 0.5, 0.0, 0.0)
        s.plant.mav.attitude_send(boot_ms, 0.0, 0.0, psi, 0.0, 0.0, 0.02)
        s.plant.mav.battery_status_send(0, 0, 0, 2000, [15200] + [65535] * 9, 250, 1000, 1200, 80)
        controls += [m for m in s.plant.drain(0.05) if m.get_type() == "HIL_ACTUATOR_CONTROLS"]
        gcs += s.gcs.drain()
    expected = FourierLaw(TABLE.row(0.5).theta).command(f32(x), f32(y), f32(psi), 5.0, -5.0)
    assert same_f32(controls[-1].controls[0], expected) and expected != 0.0

    def last(mtype):
        return [m for m in gcs if m.get_type() == mtype][-1]

    status = last("SYS_STATUS")
    assert (status.voltage_battery, status.current_battery, status.battery_remaining) == (15200, 250, 80)
    assert status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    assert status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_AHRS
    from firmware_py.geo import Origin, to_geodetic
    origin = Origin(38.5, -9.0, 2.0)
    lat, lon = to_geodetic(f32(x), f32(y), origin)
    gpi = last("GLOBAL_POSITION_INT")
    assert (gpi.lat, gpi.lon) == (round(lat * 1e7), round(lon * 1e7))
    assert (gpi.alt, gpi.relative_alt) == (1700, -300)  # 0.3 m down from a 2 m origin
    assert gpi.hdg == round(math.degrees(f32(psi)) * 100) % 36000
    assert gpi.vx == pytest.approx(50, abs=1) and gpi.vy == pytest.approx(0, abs=1)  # 0.5 m/s north
    # HOME_POSITION streams every 5 s; ask for it now, as a ground station does on connect
    s.gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, mavlink.MAVLINK_MSG_ID_HOME_POSITION,
                                0, 0, 0, 0, 0, 0)
    home = s.gcs.wait("HOME_POSITION", timeout=3.0)
    hlat, hlon = to_geodetic(5.0, -5.0, origin)
    assert (home.latitude, home.longitude, home.x, home.y) == (round(hlat * 1e7), round(hlon * 1e7), 5.0, -5.0)
    floats = {m.name: m.value for m in gcs if m.get_type() == "NAMED_VALUE_FLOAT"}
    assert floats["FTC_LAMBDA"] == 0.5
    assert floats["FTC_DIST"] == pytest.approx(math.hypot(35.0, 30.0), rel=1e-6)
    alpha = math.remainder(f32(psi) - math.atan2(f32(y) + 5.0, f32(x) - 5.0), 2 * math.pi)
    assert floats["FTC_ALPHA"] == pytest.approx(alpha, abs=1e-6)
    outputs = last("ACTUATOR_OUTPUT_STATUS")
    assert outputs.active == 0b01 and same_f32(outputs.actuator[0], expected) and outputs.actuator[1] == 0.0
    assert s.terminate() == 0


def test_a_frozen_local_position_source_goes_to_nav_failsafe(start):
    """The real process in real time: a LOCAL_POSITION_NED + ATTITUDE source that
    keeps re-sending one time_boot_ms (a frozen navigation filter) or goes back in time."""
    s = start(config="param_defaults: {FTC_NAV_TOUT: 0.3, FTC_RATE_HZ: 20}\n")
    s.connect_gcs()
    s.arm()

    def feed(duration: float, boot_ms) -> list:
        controls, gcs = [], []
        end = time.monotonic() + duration
        while time.monotonic() < end:
            t = boot_ms()
            s.plant.mav.local_position_ned_send(t, 40.0, 25.0, 0.0, 0.5, 0.0, 0.0)
            s.plant.mav.attitude_send(t, 0.0, 0.0, -2.0, 0.0, 0.0, 0.02)
            controls += [m for m in s.plant.drain(0.05) if m.get_type() == "HIL_ACTUATOR_CONTROLS"]
            gcs += s.gcs.drain()
        return controls, gcs

    clock = iter(range(50, 10**6, 50))
    controls, _ = feed(0.8, lambda: next(clock))
    assert controls[-1].controls[0] != 0.0  # homing
    frozen = next(clock)
    controls, gcs = feed(1.2, lambda: frozen)
    assert controls[-1].controls[0] == 0.0 and controls[-1].mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert sum(1 for m in controls if m.controls[0] != 0.0) <= 8  # 0.3 s at 20 Hz, plus scheduling slack
    assert [m.custom_mode for m in gcs if m.get_type() == "HEARTBEAT"][-1] == NAV_FAILSAFE
    back = iter(range(frozen - 10, 0, -10))  # going back, by less than the timeout each time
    controls, _ = feed(0.6, lambda: next(back))
    assert all(m.controls[0] == 0.0 for m in controls)
    controls, _ = feed(0.8, lambda: next(clock))  # a live source again: homing resumes
    assert controls[-1].controls[0] != 0.0
    assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT).result == ACCEPTED
    assert s.gcs.wait("NAMED_VALUE_INT", lambda m: m.name == "DROP_STL").value >= 30
    assert s.terminate() == 0


def test_sigterm_sends_a_last_zero_command_and_a_restart_resumes(start):
    s = start()
    s.connect_gcs()
    s.arm()
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        s.send_odometry(-50.0, 30.0, 2.0)
        s.plant.drain(0.05)
    assert s.controls().controls[0] != 0.0
    assert s.terminate(signal.SIGTERM) == 0
    last = [m for m in s.plant.drain(0.3) if m.get_type() == "HIL_ACTUATOR_CONTROLS"][-1]
    assert list(last.controls) == [0.0] * 16
    assert not last.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    s.gcs.wait("STATUSTEXT", lambda m: "stopping" in m.text, timeout=2.0)

    # The persisted armed state survives SIGTERM: a restart resumes homing ...
    s2 = start(param_file=s.param_file)
    hb = s2.gcs.wait("HEARTBEAT", timeout=10.0)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == NAV_FAILSAFE
    s2.gcs.saw("STATUSTEXT", lambda m: "Resuming" in m.text)
    # ... an explicit disarm does not.
    assert s2.command(ARM, 0).result == ACCEPTED
    assert s2.terminate(signal.SIGINT) == 0
    s3 = start(param_file=s.param_file)
    assert not s3.connect_gcs().base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert s3.terminate() == 0


# --- refusing to start ---------------------------------------------------------------

def _run_expecting_failure(tmp_path, args, code):
    """Run the service that must refuse to start; the plant side (udpout target) must hear nothing."""
    plant_port = free_udp_port()
    listener = Link(f"udpin:127.0.0.1:{plant_port}", 1, 200)
    try:
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        proc = subprocess.run([sys.executable, "-m", "firmware_py", "--plant", f"udpout:127.0.0.1:{plant_port}",
                               "--gcs", f"udpout:127.0.0.1:{free_udp_port()}", *args],
                              capture_output=True, text=True, timeout=30, cwd=str(ROOT), env=env)
        assert proc.returncode == code, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("homing-controller: "), proc.stderr
        assert listener.drain(0.1) == []  # no thruster command, nothing at all
        return lines[0]
    finally:
        listener.close()


def test_invalid_files_refuse_to_start_with_one_line_and_no_command(tmp_path):
    params = ["--param-file", str(tmp_path / "p.yaml")]
    cfg = tmp_path / "c.yaml"
    cfg.write_text("lockstep: false\nrate: 10\n")
    assert "rate: unknown key" in _run_expecting_failure(tmp_path, ["--config", str(cfg), *params], 2)

    bad_table = tmp_path / "t.yaml"
    bad_table.write_text(default_table_path().read_text().replace("theta: [100.53,", "theta: [.nan,", 1))
    cfg.write_text(f"coefficients: {bad_table}\n")
    assert "theta[0]" in _run_expecting_failure(tmp_path, ["--config", str(cfg), *params], 2)

    cfg.write_text("default_lambda: 0.42\n")
    assert "default_lambda" in _run_expecting_failure(tmp_path, ["--config", str(cfg), *params], 2)

    (tmp_path / "p.yaml").write_text("schema: homing-controller-params/1\nvalues: {FTC_SAT_MAX: 900}\n")
    assert "cannot be written" in _run_expecting_failure(tmp_path, ["--param-file", "/proc/nope/params.yaml"], 2)
    assert "FTC_SAT_MAX" in _run_expecting_failure(tmp_path, params, 2)

    key = tmp_path / "key.bin"
    key.write_bytes(os.urandom(32))
    key.chmod(0o644)
    params = ["--param-file", str(tmp_path / "q.yaml")]
    assert "group or others" in _run_expecting_failure(tmp_path, ["--signing-key", str(key), *params], 2)
    key.write_bytes(os.urandom(31))
    key.chmod(0o600)
    assert "32 bytes" in _run_expecting_failure(tmp_path, ["--signing-key", str(key), *params], 2)

    with _busy_port() as busy:
        assert "plant link" in _run_expecting_failure(
            tmp_path, [*params, "--plant", f"udpin:127.0.0.1:{busy}"], 1)


class _busy_port:
    """A loopback UDP port held by someone else."""

    def __enter__(self) -> int:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        return self.sock.getsockname()[1]

    def __exit__(self, *exc) -> None:
        self.sock.close()


# --- signing ---------------------------------------------------------------------

def test_signing_signs_outgoing_and_requires_signed_commands(start, tmp_path):
    key_file = tmp_path / "signing.key"
    key = os.urandom(32)
    key_file.write_bytes(key)
    key_file.chmod(0o600)
    s = start("--signing-key", str(key_file))
    hb = s.connect_gcs()
    assert hb.get_signed() is False  # no key on our side yet: not verified, but ...
    assert hb.get_msgbuf()[2] & mavlink.MAVLINK_IFLAG_SIGNED  # ... the frame carries a signature
    # An unsigned command is dropped; an unsigned read is answered.
    s.gcs.mav.command_long_send(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert s.param("FTC_LAMBDA").param_value == -1.0
    s.gcs.conn.setup_signing(key, sign_outgoing=True)
    ack = s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT)
    assert ack.result == ACCEPTED and ack.get_signed() is True
    assert [m.command for m in s.gcs.seen if m.get_type() == "COMMAND_ACK"] == [ack.command]
    sig = s.gcs.wait("NAMED_VALUE_INT", lambda m: m.name == "DROP_SIG")
    assert sig.value == 1
    assert not s.gcs.wait("HEARTBEAT").base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert s.command(ARM, 1).result == ACCEPTED
    assert s.terminate() == 0
