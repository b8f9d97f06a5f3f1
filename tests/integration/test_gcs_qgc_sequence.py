"""What QGroundControl does when it connects (its InitialConnectStateMachine, and what a
Vehicle asks for on creation), done with pymavlink against the real homing-controller
process over loopback UDP: nothing a ground station waits on may be missing.

QGroundControl itself cannot be installed here (no screen, no package); the sequence is
its own: PROTOCOL_VERSION, AUTOPILOT_VERSION, component information, the standard modes,
the full parameter list, the mission, fence and rally counts, the home position.
"""

from __future__ import annotations

import json
import struct
import time

import pytest
from helpers_mavlink import mavlink
from pymavlink.generator.mavcrc import x25crc

from firmware_py.service.param_registry import registry

pytestmark = pytest.mark.sitl

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
#: PROTOCOL_VERSION (#300) as MAVLink's generated C headers define it: no pymavlink dialect has it.
PROTOCOL_VERSION_CRC_EXTRA, PROTOCOL_VERSION_LEN = 217, 22


def protocol_version(frame: bytes) -> tuple[int, int, int]:
    """(version, min_version, max_version) of a MAVLink 2 PROTOCOL_VERSION frame, its CRC checked."""
    frame = bytes(frame)
    n = frame[1]
    assert frame[0] == 0xFD and frame[7] | frame[8] << 8 | frame[9] << 16 == 300
    crc = x25crc(frame[1:10 + n])
    crc.accumulate(bytes([PROTOCOL_VERSION_CRC_EXTRA]))
    assert crc.crc == frame[10 + n] | frame[11 + n] << 8, "bad CRC: not PROTOCOL_VERSION as defined"
    payload = frame[10:10 + n] + bytes(PROTOCOL_VERSION_LEN - n)  # MAVLink 2 trims trailing zeros
    return struct.unpack_from("<HHH", payload)


#: The site's fence as a deployment gives it (config ``fence``): a keep-out zone and a rally point.
SITE_PLAN = {"fileType": "Plan", "version": 1,
             "geoFence": {"version": 2, "circles": [], "polygons": [
                 {"version": 1, "inclusion": False,
                  "polygon": [[38.6940, -9.2210], [38.6940, -9.2200], [38.6945, -9.2200], [38.6945, -9.2210]]}]},
             "rallyPoints": {"version": 2, "points": [[38.6930, -9.2215, 0.0]]}}


def test_qgroundcontrol_connect_sequence_finds_everything_it_waits_on(start, tmp_path):
    (tmp_path / "site.plan").write_text(json.dumps(SITE_PLAN))
    s = start(config="param_defaults: {FTC_RATE_HZ: 20}\nfence: site.plan\n")
    hb = s.connect_gcs()
    assert hb.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1

    def request(msg_id, *params):
        ack = s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, msg_id, *params)
        assert ack.result == ACCEPTED, (msg_id, ack)
        return ack

    # a Vehicle is created: PROTOCOL_VERSION (max_version >= 200 enables QGC's fence and rally managers)
    assert s.command(mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION, 1).result == ACCEPTED
    reply = s.gcs.wait(("UNKNOWN_300", "PROTOCOL_VERSION"), timeout=3.0)  # no dialect here knows it
    version, min_version, max_version = protocol_version(reply.get_msgbuf())
    assert version == 200 and max_version >= 200 and min_version <= 200
    # 1. AUTOPILOT_VERSION: capabilities decide what QGC asks for next
    request(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    version = s.gcs.wait("AUTOPILOT_VERSION", timeout=3.0)
    for cap in (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2, mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
                mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY, mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT):
        assert version.capabilities & cap, cap
    assert version.flight_sw_version >> 24 == 0 and (version.flight_sw_version >> 16) & 0xFF == 1  # 0.1.0
    # 2. component information: any answer at all lets QGC go on (we have none to give)
    for msg_id in (397, 395):  # COMPONENT_METADATA, COMPONENT_INFORMATION
        assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, msg_id).result in (mavlink.MAV_RESULT_DENIED,
                                                                             mavlink.MAV_RESULT_UNSUPPORTED)
    # 3. the standard modes: param2 = 0, every mode; done when mode_index reaches number_modes
    request(mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES, 0)
    modes = []
    while not modes or modes[-1].mode_index < modes[-1].number_modes:
        modes.append(s.gcs.wait("AVAILABLE_MODES", timeout=3.0))
    assert [m.mode_index for m in modes] == list(range(1, len(modes) + 1))
    names = {m.custom_mode: m.mode_name for m in modes}
    assert names[hb.custom_mode] == "STANDBY"  # the heartbeat's mode is one of them, by name
    assert set(names.values()) == {"STANDBY", "HOMING", "NAV_FAILSAFE", "HOLD", "FAULT"}
    safe_recovery = [m for m in modes if m.standard_mode == mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY]
    assert [m.mode_name for m in safe_recovery] == ["HOMING"]
    selectable = {m.mode_name for m in modes if not m.properties & mavlink.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE}
    assert selectable == {"STANDBY", "HOMING"}
    # 4. the full parameter list
    s.gcs.mav.param_request_list_send(1, 1)
    params = {}
    deadline = time.monotonic() + 5.0
    while len(params) < len(registry()) and time.monotonic() < deadline:
        m = s.gcs.wait("PARAM_VALUE", timeout=max(0.1, deadline - time.monotonic()))
        params[m.param_index] = m
    assert sorted(params) == list(range(len(registry())))
    assert {m.param_count for m in params.values()} == {len(registry())}
    # 5. mission, then fence and rally (the capabilities say both): counts with their mission_type, then each
    # item with MISSION_REQUEST_INT, and QGC's final ACK
    downloaded = {}
    for mission_type in (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_FENCE,
                         mavlink.MAV_MISSION_TYPE_RALLY):
        s.gcs.mav.mission_request_list_send(1, 1, mission_type)
        count = s.gcs.wait("MISSION_COUNT", lambda m: m.mission_type == mission_type, timeout=3.0)
        items = []
        for seq in range(count.count):
            s.gcs.mav.mission_request_int_send(1, 1, seq, mission_type)
            item = s.gcs.wait("MISSION_ITEM_INT", lambda m: m.mission_type == mission_type and m.seq == seq,
                              timeout=3.0)
            items.append((item.command, item.param1, item.x, item.y))
        downloaded[mission_type] = items
        s.gcs.mav.mission_ack_send(1, 1, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    assert downloaded == {
        mavlink.MAV_MISSION_TYPE_MISSION: [],
        mavlink.MAV_MISSION_TYPE_FENCE: [(vertex, 4.0, round(lat * 1e7), round(lon * 1e7))
                                         for lat, lon in SITE_PLAN["geoFence"]["polygons"][0]["polygon"]],
        mavlink.MAV_MISSION_TYPE_RALLY: [(mavlink.MAV_CMD_NAV_RALLY_POINT, 0.0, 386930000, -92215000)]}
    # 6. the home position, as QGC keeps asking until it has one
    request(mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    home = s.gcs.wait("HOME_POSITION", timeout=3.0)
    assert home.latitude != 0 and home.longitude != 0
    # 7. with navigation, no sensor a ground station would flag (present and enabled but unhealthy)
    end = time.monotonic() + 1.5
    status = None
    while time.monotonic() < end or status is None:
        s.send_odometry(30.0, -20.0, 0.5)
        for m in s.gcs.drain(0.05):
            if m.get_type() == "SYS_STATUS":
                status = m
    unhealthy = (status.onboard_control_sensors_present & status.onboard_control_sensors_enabled
                 & ~status.onboard_control_sensors_health)
    assert unhealthy == 0, hex(unhealthy)
    assert status.onboard_control_sensors_present & mavlink.MAV_SYS_STATUS_GEOFENCE  # the site's fence ...
    assert status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_GEOFENCE  # ... not breached
    assert s.terminate() == 0


def test_attitude_battery_and_current_mode_are_streamed_requestable_and_interval_settable(start):
    s = start(config="param_defaults: {FTC_RATE_HZ: 20}\n")
    s.connect_gcs()
    attitude, battery = mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_BATTERY_STATUS

    def feed(duration):
        got = []
        end = time.monotonic() + duration
        while time.monotonic() < end:
            s.send_odometry(40.0, 25.0, 2.5)
            s.plant.mav.battery_status_send(0, 0, 0, 2000, [15200] + [65535] * 9, 250, 1000, 1200, 80)
            got += s.gcs.drain(0.05)
        return got

    got = feed(1.5)
    att = [m for m in got if m.get_type() == "ATTITUDE"]
    bat = [m for m in got if m.get_type() == "BATTERY_STATUS"]
    assert len(att) >= 5 and att[-1].yaw == pytest.approx(2.5, abs=1e-6) and (att[-1].roll, att[-1].pitch) == (0, 0)
    assert bat and (bat[-1].voltages[0], bat[-1].current_battery, bat[-1].battery_remaining) == (15200, 250, 80)
    assert (bat[-1].current_consumed, bat[-1].energy_consumed) == (1000, 1200)  # mAh and hJ as they came
    assert any(m.get_type() == "CURRENT_MODE" for m in got)
    for msg_id, name in ((attitude, "ATTITUDE"), (battery, "BATTERY_STATUS"),
                         (mavlink.MAVLINK_MSG_ID_CURRENT_MODE, "CURRENT_MODE")):
        assert s.command(mavlink.MAV_CMD_REQUEST_MESSAGE, msg_id).result == ACCEPTED
        s.gcs.wait(name, timeout=2.0)
        assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 500_000).result == ACCEPTED
        s.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, msg_id)
        interval = s.gcs.wait("MESSAGE_INTERVAL", lambda m: m.message_id == msg_id, timeout=2.0)
        assert interval.interval_us == 500_000
    assert s.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, -1).result == ACCEPTED  # off
    got = feed(1.2)
    assert not any(m.get_type() == "ATTITUDE" for m in got)
    assert 1 <= sum(m.get_type() == "BATTERY_STATUS" for m in got) <= 4  # 2 Hz now
    assert s.terminate() == 0
