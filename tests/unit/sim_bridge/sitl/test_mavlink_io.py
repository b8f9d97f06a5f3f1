"""The SITL's side of the wire (sim_bridge.sitl.mavlink_io): units, encoders, the fast
actuator decoder, frames and the tlog, URLs, the UDP link."""

from __future__ import annotations

import math
import random

import pytest
from pymavlink.dialects.v20 import common as mavlink

from firmware_py.model.battery import Battery, BatteryParams
from sim_bridge.sitl import mavlink_io as sitl_link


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


def test_odometry_is_the_frame_pymavlink_packs():
    """The fast packing (firmware_py.mavlink.fast_encode) gives the bytes of pymavlink's own pack."""
    rng = random.Random(3)
    for seq in (0, 77):
        mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        mav.seq = seq
        encoder = sitl_link.OdometryEncoder(mav)
        for _ in range(200):
            t_us = rng.getrandbits(50)
            x, y, u, v, r = (rng.uniform(-300, 300) for _ in range(5))
            psi = rng.uniform(-20, 20)
            fast = encoder.pack(t_us, x, y, psi, u, v, r)
            msg = encoder.msg
            half = 0.5 * math.remainder(psi, 2 * math.pi)
            msg.time_usec, msg.x, msg.y, msg.vx, msg.vy, msg.yawspeed = t_us, x, y, u, v, r
            msg.q = [math.cos(half), 0.0, 0.0, math.sin(half)]
            assert fast == msg.pack(mav)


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
