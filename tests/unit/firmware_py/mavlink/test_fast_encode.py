"""firmware_py.mavlink.fast_encode: the very bytes pymavlink's ``MAVLink.send`` writes (trailing
zeros trimmed, CRC_EXTRA, sequence number, counters), for the two frames the lockstep packs every
step, over random values, every sequence number and the edge payloads; and the controller's reply
through it (the SITL's ODOMETRY: tests/unit/sim_bridge/sitl/test_mavlink_io.py)."""

from __future__ import annotations

import random

import pytest
from firmware_py.mavlink import fast_encode
from firmware_py.mavlink.dialect import mavlink

HIL = mavlink.MAVLink_hil_actuator_controls_message


class Capture:
    def __init__(self):
        self.frames: list[bytes] = []

    def write(self, buf) -> None:
        self.frames.append(bytes(buf))


def link(sysid=7, compid=191, seq=0):
    mav = mavlink.MAVLink(Capture(), srcSystem=sysid, srcComponent=compid)
    mav.seq = seq
    return mav


def hil_cases(rng: random.Random):
    nan, inf = float("nan"), float("inf")
    yield rng.getrandbits(63), [rng.uniform(-1, 1)] + [0.0] * 15, 129, 1
    yield rng.getrandbits(40), [0.0, rng.uniform(-1, 1)] + [0.0] * 14, 1, 0
    yield 0, [0.0] * 16, 0, 0  # all zero: MAVLink 2 keeps one byte
    yield 2**64 - 1, [rng.uniform(-1e6, 1e6) for _ in range(16)], 255, 2**64 - 1
    yield 5, [nan, inf, -inf, -0.0] + [0.0] * 12, 128, 0
    yield 1, [0.0] * 15 + [1e-30], 0, 0  # the last float's bytes end in non-zero


@pytest.mark.parametrize("seed", range(4))
def test_the_reply_frame_is_the_bytes_pymavlink_sends(seed):
    rng = random.Random(seed)
    for seq in (0, 1, 254, 255):
        for time_usec, controls, mode, flags in hil_cases(rng):
            slow, fast = link(seq=seq), link(seq=seq)
            slow.send(HIL(time_usec, controls, mode, flags))
            assert fast_encode.can_send_fast(fast)
            fast_encode.send(fast, HIL, (time_usec, flags, *controls, mode))
            assert fast.file.frames == slow.file.frames
            assert (fast.seq, fast.total_packets_sent, fast.total_bytes_sent) == \
                   (slow.seq, slow.total_packets_sent, slow.total_bytes_sent)


def test_signing_or_a_send_callback_is_left_to_pymavlink():
    mav = link()
    mav.signing.sign_outgoing = True
    assert not fast_encode.can_send_fast(mav)
    mav = link()
    mav.set_send_callback(lambda msg: None)
    assert not fast_encode.can_send_fast(mav)


def test_the_controller_reply_is_the_same_frame_as_before_and_falls_back_when_signing():
    """Plant.reply through the fast path gives what pymavlink's message gave, and a signed link
    still gets a signed frame."""
    from types import SimpleNamespace

    from firmware_py.mavlink.plant import Plant
    from firmware_py.modes import Mode
    from firmware_py.step import ActuatorCommand

    class Params(dict):
        def enum(self, name):
            return SimpleNamespace(working_channel=0)

    params = Params()
    for signed in (False, True):
        mav = link(seq=9)
        if signed:
            mav.signing.secret_key = bytes(range(32))
            mav.signing.sign_outgoing = True
            mav.signing.timestamp = 10**12
        plant = Plant(SimpleNamespace(mav=mav), core=None, vehicle_sysid=1)
        plant.odometry_time_usec = 123_456_789
        plant.reply(SimpleNamespace(mode=Mode.HOMING, actuator=ActuatorCommand(0, 0.375)), True, params)
        frame = mav.file.frames[-1]
        assert bool(frame[2] & 0x01) is signed
        if not signed:
            expected = link(seq=9)
            expected.send(HIL(123_456_789, [0.375] + [0.0] * 15, 129, 1))
            assert frame == expected.file.frames[0]
