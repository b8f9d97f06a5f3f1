"""Hostile input, bounded for CI.

The service's own input path (tests/fuzz_harness.py: UdpLink.decode -> Service.on_plant_* /
on_gcs_message -> core, and Service.tick) is fed, in lockstep and in real time, with and
without a signing key:

* a sweep: every field of every message the service acts on, set in turn to NaN, +-inf,
  the float32 and integer extremes, while the vehicle is homing, with every telemetry
  stream made due so the values also reach what the service sends back;
* hypothesis: sequences of random bytes, truncated, bit-flipped, padded and lying frames,
  and well-formed messages whose fields are valid or extreme.

The service must never raise (nor catch an exception in its safety net), every command it
sends must be finite, inside the saturation (or 0), 0 on the failed thruster and 0 unless
armed in a driving mode, every frame it sends must decode, and 99.9 % of the datagrams must
cost under 5 ms of CPU, none 50 ms (the loop period is 20-100 ms). The long run:
experiments/fuzz_service.py.
"""

from __future__ import annotations

import math
import os
import time

import pytest
from fuzz_harness import (
    F32_SPECIAL,
    FIELDS,
    GCS_KINDS,
    PLANT_KINDS,
    SPECIAL,
    Harness,
    Unsafe,
    build,
    field_overrides,
    valid,
)
from helpers_reliability import encoder, mavlink, odometry, pack
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from firmware_py.service.param_registry import registry as param_defs

KEY = bytes(range(100, 132))
#: CPU time (s) per datagram, a runaway detector (an input that loops or grows the work): 99.9 % of them
#: within 25 ms, none beyond 250 ms, five times the speed target (p99.9 <= 5 ms, worst <= 50 ms, against a
#: loop period of 20-100 ms; ~0.1 ms is typical) that experiments/fuzz_service.py checks, so that a machine
#: five times slower, or one with another job beside the tests, passes.
CPU_P999, CPU_MAX = 0.025, 0.250
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "100"))
PARAM_NAMES = [d.name for d in param_defs()]
COMMANDS = [mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_CMD_DO_SET_HOME,
            mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
            mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
            mavlink.MAV_CMD_NAV_TAKEOFF]
STREAM_IDS = [mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mavlink.MAVLINK_MSG_ID_HOME_POSITION,
              mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT, mavlink.MAVLINK_MSG_ID_SYS_STATUS]

_clock = [0]


def signer(sysid: int, compid: int, key: bytes | None):
    """A packer whose signing timestamps only move forward, across examples too (a repeated
    timestamp is a replay, rightly rejected, and would leave the vehicle disarmed)."""
    mav = encoder(sysid, compid, key=key)
    if key is not None:
        _clock[0] = mav.signing.timestamp = max(mav.signing.timestamp, _clock[0] + 1000)
    return mav


def packed(mav, messages) -> bytes:
    data = b"".join(pack(mav, m) for m in messages)
    if mav.signing.secret_key is not None:
        _clock[0] = max(_clock[0], mav.signing.timestamp)
    return data


def play(h: Harness, key: bytes | None, sequence) -> None:
    """Arm afresh, then feed one drawn sequence of (plant | gcs | tick, data) steps."""
    start_homing(h, key)
    for where, data in sequence:
        h.all_streams_due()  # whatever came in also goes out, in every stream
        if where == "plant":
            h.plant(data)
        elif where == "gcs":
            h.gcs(data)
        else:
            h.tick(data)
    h.tick()


def start_homing(h: Harness, key: bytes | None) -> None:
    """A fresh start, navigation, then ARM: the law runs on whatever comes next."""
    core = h.service.core
    core.disarm(core.clock or h.now)
    core.params.update(dict(core.params.defaults))
    h.plant_out.clear()
    h.gcs_out.clear()
    plant, gcs = signer(1, 197, key), signer(255, 190, key)
    h.plant(packed(plant, [odometry(60.0, -40.0, 1.0, 1_000_000)]))
    h.gcs(packed(gcs, [mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                            1, 0, 0, 0, 0, 0, 0)]))
    h.plant(packed(plant, [odometry(59.0, -40.0, 1.0, 1_100_000)]))
    h.tick()
    assert core.modes.armed


@pytest.fixture(scope="module")
def harnesses(tmp_path_factory):
    made = {}

    def get(lockstep: bool, key: bytes | None) -> Harness:
        name = ("lockstep" if lockstep else "realtime") + ("-signed" if key else "")
        if name not in made:
            made[name] = Harness(tmp_path_factory.mktemp(name), lockstep, key)
        return made[name]

    yield get
    for h in made.values():
        h.close()


MODES = pytest.mark.parametrize("lockstep", [True, False], ids=["lockstep", "realtime"])
KEYS = pytest.mark.parametrize("key", [None, KEY], ids=["no-key", "signed"])


# --- the sweep ---------------------------------------------------------------------------

def sweep_cases(kind: str):
    """(description, list of messages) for every extreme value of every field of ``kind``."""
    bases = [valid(kind)]
    if kind == "command_long":
        bases = [valid(kind, command=c, param1=p1, param2=2.0) for c in COMMANDS for p1 in (0.0, 1.0, 33.0)]
    elif kind == "command_int":
        bases = [valid(kind, command=c, frame=f) for c in COMMANDS for f in (mavlink.MAV_FRAME_GLOBAL_INT, 1)]
    elif kind == "param_set":
        bases = [valid(kind, param_id=name.encode(), param_type=t) for name in PARAM_NAMES
                 for t in (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32)]
    for base in bases:
        for name, value, fields in field_overrides(kind, base):
            messages = [build(kind, fields)]
            if kind in ("command_long", "command_int") and fields["command"] == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
                for msg_id in STREAM_IDS:  # what was set is read back
                    messages.append(build("command_long", valid("command_long", param1=float(msg_id),
                                                                command=mavlink.MAV_CMD_GET_MESSAGE_INTERVAL)))
            yield f"{kind}.{name}={value!r}", messages


#: The sweep in each timing once, signed in one and unsigned in the other; the two other pairings (the
#: same sweep again, minutes on a slow machine) with -m long, and at length in experiments/fuzz_service.py.
SWEEPS = pytest.mark.parametrize("lockstep, key", [
    pytest.param(True, None, id="lockstep-no-key"), pytest.param(False, KEY, id="realtime-signed"),
    pytest.param(True, KEY, id="lockstep-signed", marks=pytest.mark.long),
    pytest.param(False, None, id="realtime-no-key", marks=pytest.mark.long)])


@SWEEPS
def test_every_field_at_its_extremes(harnesses, lockstep, key):
    h = harnesses(lockstep, key)
    h.reset_cpu()
    plant_mav, gcs_mav = signer(1, 197, key), signer(255, 190, key)
    t = 2.0
    cases = 0
    for kind in PLANT_KINDS + GCS_KINDS:
        start_homing(h, key)
        for what, messages in sweep_cases(kind):
            cases += 1
            t += 0.1
            h.all_streams_due()
            try:
                if kind in PLANT_KINDS and kind != "heartbeat" or kind == "heartbeat" and cases % 2:
                    h.plant(packed(plant_mav, messages))
                else:
                    h.gcs(packed(gcs_mav, messages))
                h.all_streams_due()
                h.plant(packed(plant_mav, [odometry(30.0, 20.0, 0.5, int(t * 1e6))]))  # a step after it
                h.tick()
            except Exception as error:
                raise AssertionError(f"{what}: {error}") from error
            if not h.service.core.modes.armed:
                start_homing(h, key)
    assert cases > 2000
    assert h.cpu_percentile(99.9) < CPU_P999, f"p99.9 {h.cpu_percentile(99.9) * 1e3:.2f} ms of CPU per datagram"
    assert_worst_cpu_bounded(h)


def assert_worst_cpu_bounded(h: Harness) -> None:
    """The costliest input within CPU_MAX, or, if its one measurement was not, when fed again."""
    if h.worst_cpu < CPU_MAX:
        return
    first, what = h.worst_cpu, h.worst_input
    again = h.replayed_worst_cpu()
    assert again < CPU_MAX, f"{what} took {first * 1e3:.2f} ms of CPU, and {again * 1e3:.2f} ms (median) again"


def test_a_slow_input_fails_the_cpu_bound_when_fed_again_and_one_slow_measurement_does_not(harnesses, monkeypatch):
    h = harnesses(False, None)
    start_homing(h, None)
    h.reset_cpu()
    h.worst_cpu, h.worst_input = 2 * CPU_MAX, ("tick", 0.1)  # one measurement the host stole time from
    assert_worst_cpu_bounded(h)
    real_tick = h.service.tick

    def slow_tick(now):
        end = time.thread_time() + 2 * CPU_MAX  # a handler that really burns CPU
        while time.thread_time() < end:
            pass
        real_tick(now)

    monkeypatch.setattr(h.service, "tick", slow_tick)
    h.worst_cpu = 2 * CPU_MAX
    with pytest.raises(AssertionError, match="again"):
        assert_worst_cpu_bounded(h)


# --- hypothesis ----------------------------------------------------------------------------

INT = {"u8": st.integers(0, 255), "i8": st.integers(-128, 127), "u16": st.integers(0, 65535),
       "i16": st.integers(-32768, 32767), "u32": st.integers(0, 2**32 - 1), "i32": st.integers(-2**31, 2**31 - 1),
       "u64": st.integers(0, 2**64 - 1)}
F32 = st.one_of(st.floats(width=32), st.sampled_from(F32_SPECIAL))


def any_value(ftype: str):
    """Any value of the field's type, the extremes (NaN, inf, min, max) half of the time."""
    special = st.sampled_from(SPECIAL[ftype])
    return st.one_of(special, st.floats(width=32) if ftype == "f32" else INT[ftype])


@st.composite
def message(draw, kinds):
    """A message of one of ``kinds``: valid fields, a few of them (or all) replaced by any value."""
    kind = draw(st.sampled_from(kinds))
    extra = {}
    if kind == "command_long" or kind == "command_int":
        extra["command"] = draw(st.sampled_from(COMMANDS))
        extra["param1"] = draw(st.sampled_from([0.0, 1.0, 33.0, float(mavlink.MAVLINK_MSG_ID_HOME_POSITION)]))
    if kind == "param_set":
        extra["param_id"] = draw(st.one_of(st.sampled_from(PARAM_NAMES).map(str.encode), st.binary(max_size=16)))
        extra["param_value"] = draw(st.one_of(st.floats(-100, 100, width=32), F32))
        extra["param_type"] = draw(st.sampled_from([mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32]))
    if kind in PLANT_KINDS:
        extra.update(x=draw(st.floats(-150, 150)), y=draw(st.floats(-150, 150)), psi=draw(st.floats(-7, 7)),
                     t=draw(st.floats(0, 2000)))
    position = {k: extra.pop(k) for k in ("t", "x", "y", "psi") if k in extra}
    fields = valid(kind, **position, **extra)
    wild = draw(st.sets(st.sampled_from([f for f, _, n in FIELDS[kind]]), min_size=draw(st.integers(0, 1)),
                        max_size=3))
    for name, ftype, length in FIELDS[kind]:
        if name in wild:
            fields[name] = (draw(st.lists(any_value(ftype), min_size=length, max_size=length)) if length
                            else draw(any_value(ftype)))
    return build(kind, fields)


@st.composite
def datagram(draw, kinds, sysid: int, compid: int, key: bytes | None):
    """1-3 frames (mostly from the expected system, signed if there is a key, mostly), perhaps
    truncated, bit-flipped, padded or with a lying length; or random bytes."""
    how = draw(st.sampled_from(["frames"] * 6 + ["truncated", "flipped", "padded", "random", "lying"]))
    if how == "random":
        return draw(st.binary(min_size=1, max_size=300))
    src = draw(st.sampled_from([sysid] * 4 + [0, 2, 250, 255 if sysid == 1 else 1]))
    mav = signer(src, compid, key if key is not None and draw(st.integers(0, 4)) else None)
    data = packed(mav, draw(st.lists(message(kinds), min_size=1, max_size=3)))
    if how == "truncated":
        return data[:draw(st.integers(1, len(data) - 1))]
    if how == "flipped":
        b = bytearray(data)
        for _ in range(draw(st.integers(1, 3))):
            b[draw(st.integers(0, len(b) - 1))] ^= 1 << draw(st.integers(0, 7))
        return bytes(b)
    if how == "padded":
        return data + draw(st.binary(min_size=1, max_size=40))
    if how == "lying":
        b = bytearray(data)
        b[1] = draw(st.integers(0, 255))
        return bytes(b)
    return data


def steps(key: bytes | None):
    step = st.one_of(
        st.tuples(st.just("plant"), datagram(PLANT_KINDS, 1, 197, key)),
        st.tuples(st.just("gcs"), datagram(GCS_KINDS + ("command_long", "command_int", "param_set"), 255, 190, key)),
        st.tuples(st.just("tick"), st.floats(0.0, 5.0)),
    )
    return st.lists(step, min_size=1, max_size=30)


@MODES
@KEYS
def test_hostile_sequences_never_crash_nor_command_anything_unsafe(harnesses, lockstep, key):
    h = harnesses(lockstep, key)
    h.reset_cpu()

    @settings(max_examples=EXAMPLES, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(steps(key))
    def run(sequence):
        play(h, key, sequence)

    run()
    assert h.commands > EXAMPLES  # the checks saw commands
    assert h.cpu_percentile(99.9) < CPU_P999, f"p99.9 {h.cpu_percentile(99.9) * 1e3:.2f} ms of CPU per datagram"
    assert_worst_cpu_bounded(h)


def test_the_harness_catches_unsafe_commands(tmp_path):
    """The check itself: a command on the failed thruster, a NaN, an exception in the safety net."""
    h = Harness(tmp_path, lockstep=True)
    try:
        start_homing(h, None)
        encode = mavlink.MAVLink(None, 1, 1)
        h.plant_out.append(mavlink.MAVLink_hil_actuator_controls_message(
            1, [0.3, 0.2] + [0.0] * 14, 129, 1).pack(encode))
        with pytest.raises(Unsafe, match="failed thruster"):
            h.check()
        h.plant_out.append(mavlink.MAVLink_hil_actuator_controls_message(
            1, [math.nan] + [0.0] * 15, 129, 1).pack(encode))
        with pytest.raises(Unsafe, match="non-finite"):
            h.check()
        h.service.handler_errors = 1
        with pytest.raises(AssertionError, match="exception"):
            h.check()
    finally:
        h.close()
