"""Who may command the controller: MAVLink 2 signing on the GCS link
(and, with FTC_SIGN_PLANT = 1, on the plant link), replay rejection across restarts, the
ground-station allow-list without a key, and the key file's checks.

The first half drives the MAVLink links in-process (fast, exact); the second the real service
process over loopback UDP.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from helpers_mavlink import ROOT, Service, free_udp_port
from helpers_reliability import (
    RawSender,
    counters,
    encoder,
    forge_signature,
    key_file,
    mavlink,
    odometry,
    pack,
    signing_now,
)

from firmware_py.inputs import MALFORMED, UNSIGNED
from firmware_py.mavlink.ground_station import GroundStation
from firmware_py.mavlink.link import UdpLink
from firmware_py.mavlink.plant import PLANT_MESSAGES
from firmware_py.mavlink.signing import (
    allow_unsigned,
    load_signing_key,
    read_signing_state,
    write_signing_state,
)

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
REAL32, INT32 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32
KEY = bytes(range(1, 33))


# --- the links in-process ----------------------------------------------------------------

@pytest.fixture
def gcs_link():
    link = UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "gcs", GroundStation.MESSAGES)
    drops = []
    link.on_drop = drops.append
    link.enable_signing(KEY, allow_unsigned)
    link.drops = drops
    yield link
    link.close()


def arm_frame(mav, arm: float = 1.0) -> bytes:
    return pack(mav, mavlink.MAVLink_command_long_message(1, 1, ARM, 0, arm, 0, 0, 0, 0, 0, 0))


def test_signed_command_accepted_once_replay_and_older_rejected(gcs_link):
    gcs = encoder(key=KEY)
    first, second = arm_frame(gcs), arm_frame(gcs)
    assert [m.get_signed() for m in gcs_link.decode(first)] == [True]
    assert gcs_link.decode(first) == []  # the same frame again: a replay
    assert [m.command for m in gcs_link.decode(second)] == [ARM]
    assert gcs_link.decode(first) == []  # an older one after a newer: a replay too
    assert gcs_link.sig_rejects == {"unsigned": 0, "bad": 0, "replayed": 2, "future": 0}
    assert gcs_link.drops == [UNSIGNED, UNSIGNED]


def test_unsigned_and_badly_signed_commands_rejected_reads_and_heartbeat_pass(gcs_link):
    plain = encoder()
    assert gcs_link.decode(arm_frame(plain)) == []
    wrong_key = encoder(key=os.urandom(32))
    assert gcs_link.decode(arm_frame(wrong_key)) == []
    assert gcs_link.decode(pack(plain, mavlink.MAVLink_param_set_message(1, 1, b"FTC_HOME_X", 5.0, REAL32))) == []
    read = gcs_link.decode(pack(plain, mavlink.MAVLink_param_request_read_message(1, 1, b"FTC_HOME_X", -1)))
    beat = gcs_link.decode(pack(plain, mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)))
    assert len(read) == 1 and len(beat) == 1 and not gcs_link.signed(read[0])
    assert gcs_link.sig_rejects == {"unsigned": 2, "bad": 1, "replayed": 0, "future": 0}


def test_every_message_that_writes_the_fence_needs_a_signature_and_its_reads_do_not(gcs_link):
    """MISSION_COUNT, ITEM(_INT), CLEAR_ALL and ACK write or end an upload: an unsigned one (a forged item
    slipped into a signed operator's upload under the operator's sysid) is dropped; the downloads pass."""
    plain, signed = encoder(), encoder(key=KEY)
    writes = [mavlink.MAVLink_mission_count_message(1, 1, 1, 1),
              mavlink.MAVLink_mission_item_int_message(1, 1, 0, 0, 5004, 0, 1, 10.0, 0, 0, 0, 386936000, -92208000,
                                                       0.0, 1),
              mavlink.MAVLink_mission_item_message(1, 1, 0, 0, 5004, 0, 1, 10.0, 0, 0, 0, 38.6936, -9.2208, 0.0, 1),
              mavlink.MAVLink_mission_clear_all_message(1, 1, 1),
              mavlink.MAVLink_mission_ack_message(1, 1, 15, 1)]
    for msg in writes:
        assert gcs_link.decode(pack(plain, msg)) == [], msg.get_type()
        assert [m.get_type() for m in gcs_link.decode(pack(signed, msg))] == [msg.get_type()]
    for msg in (mavlink.MAVLink_mission_request_list_message(1, 1, 1),
                mavlink.MAVLink_mission_request_int_message(1, 1, 0, 1)):
        assert len(gcs_link.decode(pack(plain, msg))) == 1
    assert gcs_link.sig_rejects["unsigned"] == len(writes)


def test_a_forged_frame_cannot_lock_the_real_ground_station_out(gcs_link):
    """pymavlink 2.4 stores a stream's timestamp before checking the signature: one forged frame
    with a timestamp near 2**48 would make every later frame of the real GCS look old."""
    gcs = encoder(key=KEY)
    assert len(gcs_link.decode(arm_frame(gcs))) == 1
    forged = forge_signature(arm_frame(gcs), (1 << 48) - 1)
    assert gcs_link.decode(forged) == []
    assert gcs_link.sig_rejects["bad"] == 1
    assert [m.get_signed() for m in gcs_link.decode(arm_frame(gcs))] == [True]


def test_a_validly_signed_far_future_frame_is_refused_and_locks_nobody_out(gcs_link):
    """One frame signed with the key but stamped 2^48 - 50 (a ground station with
    a wrong clock, or a key holder) must not become the stream's last timestamp (every later frame
    a "replay", persisted), nor our own signing clock (our timestamps would wrap to 0)."""
    for stamp in ((1 << 48) - 50, (1 << 48) - 2, signing_now() + 301 * 100_000):
        future = encoder(255, 190, key=KEY, timestamp=stamp)
        assert gcs_link.decode(arm_frame(future)) == []
    assert gcs_link.sig_rejects == {"unsigned": 0, "bad": 0, "replayed": 0, "future": 3}
    assert gcs_link.mav.signing.stream_timestamps == {}
    assert abs(gcs_link.mav.signing.timestamp - signing_now()) < 10 * 100_000
    # the same stream with a true clock, and another one, are obeyed; a few minutes ahead is no offence
    assert len(gcs_link.decode(arm_frame(encoder(255, 190, key=KEY)))) == 1
    assert len(gcs_link.decode(arm_frame(encoder(254, 190, key=KEY, timestamp=signing_now() + 240 * 100_000)))) == 1
    # and what we send is stamped from our clock, not from 2^48 (which wraps to 0 on the wire)
    frame = gcs_link.mav.heartbeat_encode(6, 8, 0, 0, 0).pack(gcs_link.mav)
    assert abs(int.from_bytes(frame[-12:-6], "little") - signing_now()) < 300 * 100_000


def test_forged_frames_add_no_streams(gcs_link):
    gcs = encoder(key=KEY)
    for i in range(500):
        attacker = encoder(i % 250 + 1, i % 7, key=os.urandom(32), link_id=i % 256)
        gcs_link.decode(arm_frame(attacker))
    assert gcs_link.mav.signing.stream_timestamps == {}
    assert gcs_link.decode(arm_frame(gcs))
    assert len(gcs_link.mav.signing.stream_timestamps) == 1


def test_a_new_stream_more_than_a_minute_old_is_a_replay(gcs_link):
    stale = encoder(254, 190, key=KEY, timestamp=signing_now() - 61 * 100_000)
    assert gcs_link.decode(arm_frame(stale)) == []
    assert gcs_link.sig_rejects["replayed"] == 1
    recent = encoder(253, 190, key=KEY, timestamp=signing_now() - 50 * 100_000)
    assert len(gcs_link.decode(arm_frame(recent))) == 1


def test_persisted_stream_timestamps_make_old_frames_replays_after_a_restart():
    gcs = encoder(key=KEY)
    recorded = arm_frame(gcs)
    link = UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "gcs", GroundStation.MESSAGES)
    link.enable_signing(KEY, allow_unsigned)
    assert len(link.decode(recorded)) == 1
    timestamp, streams = link.signing_state()
    link.close()
    fresh = UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "gcs", GroundStation.MESSAGES)
    try:
        fresh.enable_signing(KEY, allow_unsigned)  # no state: the recorded frame is < 60 s old
        assert len(fresh.decode(recorded)) == 1
    finally:
        fresh.close()
    restarted = UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "gcs", GroundStation.MESSAGES)
    try:
        restarted.enable_signing(KEY, allow_unsigned, timestamp=timestamp, streams=streams)
        assert restarted.decode(recorded) == []
        assert len(restarted.decode(arm_frame(gcs))) == 1
    finally:
        restarted.close()


def test_a_replay_floor_refuses_what_was_signed_before_it_on_every_stream_and_persists(tmp_path):
    """A start whose last run could not save its signing state refuses every signed frame stamped before
    it (a known stream's and a new one's, which the 60 s window would let in), obeys those after it, and
    keeps that floor in the state it writes."""
    known, new = encoder(key=KEY), encoder(254, 190, key=KEY)
    recorded_known, recorded_new = arm_frame(known), arm_frame(new)
    floor = signing_now() + 1
    link = UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "gcs", GroundStation.MESSAGES)
    try:
        link.enable_signing(KEY, allow_unsigned, streams={(0, 255, 190): 5}, floor=floor)
        assert link.decode(recorded_known) == [] and link.decode(recorded_new) == []
        assert link.sig_rejects["replayed"] == 2
        assert len(link.decode(arm_frame(encoder(key=KEY, timestamp=floor + 1)))) == 1
        write_signing_state(tmp_path / "signing.yaml", [link])
    finally:
        link.close()
    state = read_signing_state(tmp_path / "signing.yaml")
    assert state.floor == floor and state.problem is None
    assert read_signing_state(tmp_path / "missing.yaml").floor == 0


def test_each_datagram_is_decoded_on_its_own():
    """A truncated frame must not swallow the next datagram's frame (a byte-stream parser keeps
    the partial frame and eats what follows: 2 bytes, b'\\xfd\\xff', cost the next ODOMETRY)."""
    link = UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "plant", PLANT_MESSAGES)
    drops = []
    link.on_drop = drops.append
    try:
        plant = encoder(1, 197)
        frame = pack(plant, odometry(1.0, 2.0, 0.5, 100_000))
        for junk in (b"\xfd\xff", frame[:40], frame[:-1], b"\xfe\x09", bytes(3)):
            assert link.decode(junk) == []
            assert len(link.decode(frame)) == 1
        assert drops == [MALFORMED] * 5
        two = link.decode(frame + pack(plant, odometry(3.0, 4.0, 0.5, 200_000)))
        assert [m.x for m in two] == [1.0, 3.0]
        skipped = link.ignored
        assert link.decode(pack(plant, mavlink.MAVLink_rc_channels_override_message(1, 1, *[1500] * 8))) == []
        assert link.ignored == skipped + 1 and len(drops) == 5  # irrelevant: skipped, not an error
    finally:
        link.close()


@pytest.mark.parametrize("content, mode, expect", [
    (bytes(range(31)), 0o600, "exactly 32 bytes, got 31"),
    (bytes(range(33)), 0o600, "exactly 32 bytes, got more"),
    (b"", 0o600, "exactly 32 bytes, got 0"),
    (bytes(range(32)), 0o640, "group or others"),
    (bytes(range(32)), 0o604, "group or others"),
    (bytes(32), 0o600, "all zeros"),
])
def test_signing_key_file_checks(tmp_path, content, mode, expect):
    path = tmp_path / "key"
    key_file(path, content, mode)
    with pytest.raises(ValueError, match=expect):
        load_signing_key(str(path))


def test_signing_key_must_be_a_regular_file_owned_by_us(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        load_signing_key(str(tmp_path / "missing"))
    with pytest.raises(ValueError, match="not a regular file|cannot read"):
        load_signing_key(str(tmp_path))
    path = tmp_path / "key"
    key_file(path)
    assert len(load_signing_key(str(path))) == 32
    if os.geteuid() == 0:
        os.chown(path, 12345, -1)
        with pytest.raises(ValueError, match="owned by uid 12345"):
            load_signing_key(str(path))


# --- the real service -------------------------------------------------------------------



def gcs_address(s: Service):
    """Where the service's GCS link receives (its udpout socket's address)."""
    s.connect_gcs()
    (address,) = s.gcs.conn.clients
    return address


def armed(s: Service) -> bool:
    return bool(s.gcs.wait("HEARTBEAT", timeout=3.0).base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def test_service_obeys_only_signed_commands_rejects_replays_and_reports_them(start, tmp_path):
    key = key_file(tmp_path / "signing.key")
    s = start("--signing-key", str(tmp_path / "signing.key"))
    addr = gcs_address(s)
    raw = RawSender()
    try:
        plain, forged_by = encoder(), encoder(key=os.urandom(32))
        # Unsigned and badly signed: a command, a parameter write, two recovery-point changes.
        for mav in (plain, forged_by):
            raw.send(arm_frame(mav), addr)
            raw.send(pack(mav, mavlink.MAVLink_param_set_message(1, 1, b"FTC_FAIL_SIDE", 2, INT32)), addr)
            raw.send(pack(mav, mavlink.MAVLink_command_long_message(
                1, 1, mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0, 38.7, -9.2, 0)), addr)
            raw.send(pack(mav, mavlink.MAVLink_set_position_target_local_ned_message(
                0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000, 40.0, 40.0, 0, 0, 0, 0, 0, 0, 0, 0, 0)), addr)
        # A forged frame that would lock the real GCS out with pymavlink's own check.
        gcs = encoder(key=key)
        raw.send(forge_signature(arm_frame(gcs), (1 << 48) - 1), addr)
        time.sleep(0.3)
        assert s.param("FTC_FAIL_SIDE").param_value == 1
        assert s.param("FTC_HOME_X").param_value == 0.0
        assert not armed(s)
        # Signed: obeyed. Replayed: not.
        recorded_arm = arm_frame(gcs)
        raw.send(recorded_arm, addr)
        s.gcs.wait("COMMAND_ACK", lambda m: m.command == ARM and m.result == mavlink.MAV_RESULT_ACCEPTED)
        s.gcs.wait("HEARTBEAT", lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        raw.send(arm_frame(gcs, 0.0), addr)
        s.gcs.wait("HEARTBEAT", lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        raw.send(recorded_arm, addr)
        time.sleep(0.5)
        assert not armed(s)
        n = counters(s)
        assert n["DROP_SIG"] == 10  # 8 unsigned or badly signed + the forged + the replay
        # The report: at most once per 10 s, with the counts.
        report = s.gcs.wait("STATUSTEXT", lambda m: m.text.startswith("Sig reject"), timeout=12.0)
        assert report.text == "Sig reject 10 s: 4 unsigned, 5 bad, 1 replayed", report.text
        assert report.severity == mavlink.MAV_SEVERITY_WARNING
        assert s.terminate() == 0
        assert "sig_unsigned=4 sig_bad=5 sig_replayed=1" in s.stdout
        # After a restart the recorded command is still a replay (the signing state persisted).
        s2 = start("--signing-key", str(tmp_path / "signing.key"), param_file=s.param_file)
        addr2 = gcs_address(s2)
        raw.send(recorded_arm, addr2)
        time.sleep(0.5)
        assert not armed(s2)
        raw.send(arm_frame(gcs), addr2)
        s2.gcs.wait("HEARTBEAT", lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        assert s2.terminate() == 0
        assert "sig_replayed=1" in s2.stdout
    finally:
        raw.close()


def test_signed_plant_input_when_ftc_sign_plant_is_1(start, tmp_path):
    key = key_file(tmp_path / "signing.key")
    s = start("--signing-key", str(tmp_path / "signing.key"), "--lockstep",
              config="param_defaults: {FTC_SIGN_PLANT: 1}\n")
    s.connect_gcs()
    attacker = RawSender()
    try:
        # An unsigned heartbeat "from the vehicle" must not move the thruster commands' address.
        attacker.send(pack(encoder(1, 197), mavlink.MAVLink_heartbeat_message(12, 8, 0, 0, 0, 3)),
                      ("127.0.0.1", s.plant_port))
        t = s.send_odometry(10.0, 10.0, 0.0)  # unsigned: dropped, no reply
        time.sleep(0.3)
        assert [m for m in s.plant.drain(0.2) if m.get_type() == "HIL_ACTUATOR_CONTROLS"] == []
        s.plant.conn.setup_signing(key, sign_outgoing=True)
        t = s.send_odometry(10.0, 10.0, 0.0)
        reply = s.controls(t)
        assert reply.get_signed() is True  # our thruster commands are signed too
        attacker.sock.settimeout(0.3)
        with pytest.raises(OSError):
            attacker.sock.recv(512)  # the attacker never got a command
        assert counters(s)["DROP_SIG"] >= 2  # the heartbeat and the ODOMETRY
        # FTC_SIGN_PLANT = 0 (a signed write): unsigned plant input is accepted again.
        s.gcs.conn.setup_signing(key, sign_outgoing=True)
        assert s.set_param("FTC_SIGN_PLANT", 0, INT32).param_value == 0
        s.plant.conn.mav.signing.sign_outgoing = False
        s.plant.conn.mav.signing.allow_unsigned_callback = lambda _mav, _msg_id: True
        t = s.send_odometry(11.0, 10.0, 0.0)
        assert s.controls(t).get_signed() is False
        assert s.terminate() == 0
    finally:
        attacker.close()


def test_gcs_signing_alone_leaves_the_plant_link_as_it_was(start, tmp_path):
    """A key with FTC_SIGN_PLANT = 0 (the default): unsigned navigation is used and answered."""
    key_file(tmp_path / "signing.key")
    s = start("--signing-key", str(tmp_path / "signing.key"), "--lockstep")
    s.connect_gcs()
    t = s.send_odometry(10.0, 10.0, 0.0)
    reply = s.controls(t)
    assert reply.time_usec == t and not reply.get_msgbuf()[2] & mavlink.MAVLINK_IFLAG_SIGNED
    assert s.terminate() == 0


def test_ftc_sign_plant_needs_a_key(start, tmp_path):
    s = start()
    s.connect_gcs()
    assert s.set_param("FTC_SIGN_PLANT", 1, INT32).param_value == 0
    first = s.gcs.wait("STATUSTEXT", lambda m: "FTC_SIGN_PLANT" in m.text)
    rest = s.gcs.wait("STATUSTEXT", lambda m: m.id == first.id and m.chunk_seq == 1)
    assert "needs a signing key" in first.text + rest.text
    assert s.terminate() == 0
    cfg = tmp_path / "c.yaml"
    cfg.write_text("param_defaults: {FTC_SIGN_PLANT: 1}\n")
    proc = subprocess.run([sys.executable, "-m", "firmware_py", "--config", str(cfg), "--param-file",
                           str(tmp_path / "p.yaml"), "--plant", f"udpin:127.0.0.1:{free_udp_port()}"],
                          capture_output=True, text=True, timeout=30, cwd=str(ROOT),
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "needs a signing key" in proc.stderr


def test_without_a_key_only_allowed_ground_stations_are_obeyed(start):
    s = start(config="gcs_sysids: [250]\n")
    addr = gcs_address(s)
    raw = RawSender()
    try:
        for sysid in (255, 100, 1):  # not on the list (the default 255 included), and our own id
            mav = encoder(sysid, 190)
            raw.send(arm_frame(mav), addr)
            raw.send(pack(mav, mavlink.MAVLink_param_set_message(1, 1, b"FTC_HOME_X", 7.0, REAL32)), addr)
        time.sleep(0.3)
        s.gcs.mav.srcSystem = 250
        assert s.param("FTC_HOME_X").param_value == 0.0
        assert not armed(s)
        assert counters(s)["DROP_SYS"] == 6
        assert s.arm().result == mavlink.MAV_RESULT_ACCEPTED  # the allowed one is obeyed
        assert s.terminate() == 0
    finally:
        raw.close()


def test_security_report_counts_each_kind_once_per_period(tmp_path):
    """In-process (tests/fuzz_harness.py): what the 10-s report says, and that it is quiet after."""
    from fuzz_harness import Harness

    h = Harness(tmp_path, lockstep=False, key=KEY)
    try:
        for mav in (encoder(), encoder(key=os.urandom(32)), encoder(7, 190)):
            h.gcs(arm_frame(mav))
        h.plant(pack(encoder(9, 197, key=KEY), odometry(1.0, 2.0, 0.0, 1000)))  # signed, wrong system
        h.service.security_report()

        def texts():
            out = [h.reader.decode(bytearray(b)) for b in h.gcs_out]
            h.gcs_out.clear()
            return [m.text for m in out if m.get_type() == "STATUSTEXT"]

        assert texts() == ["Sig reject 10 s: 2 unsigned, 1 bad", "Ignored 1 msgs from unknown systems in 10 s"]
        h.service.security_report()
        assert texts() == []
    finally:
        h.close()


def test_signed_but_not_allowed_system_is_still_refused(start, tmp_path):
    key = key_file(tmp_path / "signing.key")
    s = start("--signing-key", str(tmp_path / "signing.key"), config="gcs_sysids: [250]\n")
    addr = gcs_address(s)
    raw = RawSender()
    try:
        raw.send(arm_frame(encoder(200, 190, key=key)), addr)
        time.sleep(0.3)
        assert not armed(s)
        assert counters(s)["DROP_SYS"] >= 1
        assert s.terminate() == 0
    finally:
        raw.close()


def test_no_amplification_param_list_and_status_text_are_rate_limited(tmp_path):
    """A burst of PARAM_REQUEST_LIST gets one list; a burst of rejected PARAM_SETs gets at most
    EVENT_BURST texts, then one line saying how many were held back."""
    from fuzz_harness import Harness

    from firmware_py.service.param_registry import registry as param_defs
    from firmware_py.service.run import EVENT_BURST

    h = Harness(tmp_path, lockstep=False)
    try:
        gcs = encoder()

        def sent(kind: str) -> list:
            out = list(h.gcs_sent)
            h.gcs_sent.clear()
            return [m for m in out if m.get_type() == kind]

        h.gcs(b"".join(pack(gcs, mavlink.MAVLink_param_request_list_message(1, 1)) for _ in range(3)))
        for _ in range(47):
            h.gcs(pack(gcs, mavlink.MAVLink_param_request_list_message(1, 1)))
        assert len(sent("PARAM_VALUE")) == len(param_defs())
        for _ in range(200):
            h.gcs(pack(gcs, mavlink.MAVLink_param_set_message(1, 1, b"FTC_NOPE", 1.0, REAL32)))
        texts = sent("STATUSTEXT")
        assert EVENT_BURST <= len(texts) <= EVENT_BURST + 2, len(texts)
        h.service.text_budget.time -= 2.0  # two seconds later the budget has refilled a little
        h.gcs(pack(gcs, mavlink.MAVLink_param_set_message(1, 1, b"FTC_NOPE", 1.0, REAL32)))
        assert any("suppressed (rate limit)" in m.text for m in sent("STATUSTEXT"))
    finally:
        h.close()
