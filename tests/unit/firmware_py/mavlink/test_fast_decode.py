"""firmware_py.mavlink.fast_decode: the same message as pymavlink's MAVLink.decode, field for field
and header for header, for every kind of field (arrays, strings, trailing zeros trimmed), and
pymavlink's own errors for what it does not take (a bad CRC, a wrong length, a signed frame)."""

from __future__ import annotations

import math
import random

import pytest

from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.fast_decode import FrameDecoder


def sender(sysid=7, compid=3):
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.seq = 41
    return mav


def messages(rng: random.Random):
    nan = float("nan")
    yield mavlink.MAVLink_odometry_message(
        rng.getrandbits(63), 1, 12, rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), 0.0,
        [rng.uniform(-1, 1) for _ in range(4)], rng.random(), 0.0, 0.0, 0.0, 0.0, rng.uniform(-1, 1),
        [nan] * 21, [rng.random() for _ in range(21)], 0, 5, 100)
    yield mavlink.MAVLink_odometry_message(0, 0, 0, 0.0, 0.0, 0.0, [0.0] * 4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                           [0.0] * 21, [0.0] * 21, 0, 0, 0)  # all zeros: trimmed to 1 byte
    yield mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
    yield mavlink.MAVLink_param_set_message(1, 1, b"FTC_HOME_Y", -250.0, 9)
    yield mavlink.MAVLink_param_set_message(1, 1, b"FTC_LAMBDA_XY12", 0.5, 9)  # 16 characters: no terminator
    yield mavlink.MAVLink_command_long_message(1, 1, 511, 0, 33.0, 200000.0, 0, 0, 0, 0, 0)
    yield mavlink.MAVLink_battery_status_message(0, 1, 0, 2000, [15200] + [65535] * 9, 1234, 99, 888, 57)
    yield mavlink.MAVLink_statustext_message(4, b"Rollouts from t=120 s", 0, 0)
    yield mavlink.MAVLink_hil_actuator_controls_message(rng.getrandbits(40), [rng.uniform(-1, 1)] + [0.0] * 15,
                                                        129, 1)


def same(a, b) -> None:
    assert type(a) is type(b)
    for name, value in a.to_dict().items():
        other = b.to_dict()[name]
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(other), name
        elif isinstance(value, list):
            assert [(math.isnan(x) and math.isnan(y)) or x == y for x, y in zip(value, other)] == [True] * len(value)
        else:
            assert value == other, name
    assert vars(a._header) == vars(b._header)
    assert (a._crc, bytes(a._payload), bytes(a._msgbuf), a._signed) == (b._crc, bytes(b._payload),
                                                                        bytes(b._msgbuf), b._signed)


@pytest.mark.parametrize("seed", range(5))
def test_every_kind_of_message_decodes_as_pymavlink_decodes_it(seed):
    rng = random.Random(seed)
    receiver = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    fast = FrameDecoder(receiver)
    for msg in messages(rng):
        frame = bytes(msg.pack(sender()))
        same(fast.decode(frame), receiver.decode(bytearray(frame)))


def test_what_it_does_not_take_is_pymavlinks_to_refuse():
    receiver = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    fast = FrameDecoder(receiver)
    frame = bytearray(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(sender()))
    bad_crc = bytes(frame[:-1]) + bytes([frame[-1] ^ 0xFF])
    with pytest.raises(mavlink.MAVError, match="CRC"):
        fast.decode(bad_crc)
    with pytest.raises(mavlink.MAVError, match="length"):
        fast.decode(bytes(frame[:-3]) + bytes(frame[-2:]))
    # a link that verifies signatures: pymavlink's checks (an unsigned frame is refused)
    receiver.signing.secret_key = bytes(32)
    receiver.signing.allow_unsigned_callback = lambda mav, msg_id: False
    with pytest.raises(mavlink.MAVError, match="signature"):
        fast.decode(bytes(frame))
    # MAVLink 1 goes to pymavlink
    receiver.signing.secret_key = None
    v1 = mavlink.MAVLink(None, srcSystem=2, srcComponent=1)
    v1.WIRE_PROTOCOL_VERSION = "1.0"
    one = bytes(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(v1, force_mavlink1=True))
    same(fast.decode(one), receiver.decode(bytearray(one)))
