"""The files the service keeps next to its parameter file,
damaged or replaced by something hostile: the signing state with timestamps that do not fit
(.inf, 2^64, far in the future), a FIFO, a YAML bomb, a symlinked parameter file; and the file
system under them gone read-only or full while the vehicle is armed (a real tmpfs, mounted
here: root only, skipped elsewhere).

These files are the service's own, so a damaged one never stops the start (under systemd's
Restart=always that would be a crash loop): the real process starts at once, takes the safe
default (disarmed; replays judged by the clock alone), logs it and tells the ground station.
A symlinked parameter file is written through to its target.
"""

from __future__ import annotations

import os
import signal
import time

import pytest
from helpers_files import LAUGHS, Tmpfs, armed_on
from helpers_mavlink import mavlink
from helpers_mission import FENCE, ZONE, download, polygon, upload
from helpers_reliability import key_file, signing_now

INT32, REAL32 = mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32
ARM, ACCEPTED = mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_RESULT_ACCEPTED
ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
MISSION_ACCEPTED = mavlink.MAV_MISSION_ACCEPTED
#: A start must be this quick whatever the files hold (it is ~0.5 s).
START_TIMEOUT = 10.0


def signing_state(tmp_path, text: str):
    key_file(tmp_path / "signing.key")
    (tmp_path / "params.signing.yaml").write_text(text)
    return ["--signing-key", str(tmp_path / "signing.key")]


def started_and_said(s, *needles: str) -> str:
    """The service started (a HEARTBEAT), stops cleanly, and its log holds ``needles``."""
    s.connect_gcs(timeout=START_TIMEOUT)
    texts = [m.text for m in s.gcs.seen + s.gcs.drain(1.5) if m.get_type() == "STATUSTEXT"]
    assert s.terminate() == 0
    for needle in needles:
        assert needle in s.stdout, s.stdout
    assert "Traceback" not in s.stdout + s.stderr
    return "\n".join(texts)


DAMAGED_SIGNING_STATES = {
    "timestamp-inf": "schema: homing-controller-signing/1\ntimestamp: .inf\ngcs: {}\nplant: {}\n",
    "timestamp-2^64": "schema: homing-controller-signing/1\ntimestamp: 18446744073709551616\ngcs: {}\nplant: {}\n",
    "stream-2^64": "schema: homing-controller-signing/1\ntimestamp: 1\ngcs:\n  0/255/190: 18446744073709551616\n",
    "stream-negative": "schema: homing-controller-signing/1\ntimestamp: 1\ngcs:\n  0/255/190: -5\n",
    "stream-key-garbage": "schema: homing-controller-signing/1\ntimestamp: 1\ngcs:\n  nonsense: 5\n",
    "bomb": LAUGHS.replace("gcs_sysids", "gcs"),
    "not-utf8": "schema: homing-controller-signing/1\ntimestamp: 1\n# \udcff\n",
}


@pytest.mark.parametrize("case", list(DAMAGED_SIGNING_STATES))
def test_a_damaged_signing_state_is_logged_and_the_service_starts(start, tmp_path, case):
    text = DAMAGED_SIGNING_STATES[case]
    path = tmp_path / "params.signing.yaml"
    args = signing_state(tmp_path, "")
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    said = started_and_said(start(*args), "WARNING Signing state")
    assert "Signing state" in said, said  # the ground station is told too


def test_signing_state_from_the_far_future_is_dropped_not_obeyed(start, tmp_path):
    """A stream timestamp near 2^48 persisted (by the frame of item 7, or by hand) would lock that
    ground station out for ever: it is dropped, and the signed ground station is obeyed."""
    key = key_file(tmp_path / "signing.key")
    (tmp_path / "params.signing.yaml").write_text(
        f"schema: homing-controller-signing/1\ntimestamp: {(1 << 48) - 2}\ngcs:\n  0/255/190: {(1 << 48) - 50}\n")
    s = start("--signing-key", str(tmp_path / "signing.key"))
    s.connect_gcs(timeout=START_TIMEOUT)
    s.gcs.conn.setup_signing(key, sign_outgoing=True)
    ack = s.arm()
    assert ack.get_signed() is True  # our own signatures did not wrap to 0: a signing GCS takes them
    stamp = int.from_bytes(ack.get_msgbuf()[-12:-6], "little")
    assert abs(stamp - signing_now()) < 60 * 100_000
    assert s.terminate() == 0
    assert "from the future" in s.stdout


@pytest.mark.parametrize("which", ["params.state.yaml", "params.signing.yaml"])
def test_a_fifo_in_place_of_a_state_file_does_not_hang_the_start(start, tmp_path, which):
    args = signing_state(tmp_path, "") if which == "params.signing.yaml" else []
    path = tmp_path / which
    path.unlink(missing_ok=True)
    os.mkfifo(path)
    s = start(*args)
    hb = s.connect_gcs(timeout=START_TIMEOUT)
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert s.terminate() == 0
    assert "not a regular file (a FIFO)" in s.stdout


def test_a_yaml_bomb_in_the_armed_state_starts_disarmed_at_once(start, tmp_path):
    (tmp_path / "params.state.yaml").write_text(LAUGHS.replace("gcs_sysids", "armed"))
    t0 = time.monotonic()
    s = start()
    hb = s.connect_gcs(timeout=START_TIMEOUT)
    assert time.monotonic() - t0 < START_TIMEOUT
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert s.terminate() == 0
    assert "aliases" in s.stdout and "starting disarmed" in s.stdout
def test_a_symlinked_parameter_file_is_written_through_to_its_target(start, tmp_path):
    target_dir = tmp_path / "real"
    target_dir.mkdir()
    target = target_dir / "params.yaml"
    target.write_text("schema: homing-controller-params/1\nvalues: {FTC_HOME_X: 4.0}\n")
    target.chmod(0o640)
    link = tmp_path / "params.yaml"
    link.symlink_to(target)
    s = start(param_file=link)
    s.connect_gcs(timeout=START_TIMEOUT)
    assert s.param("FTC_HOME_X").param_value == 4.0
    assert s.set_param("FTC_HOME_Y", -7.0, REAL32).param_value == -7.0
    assert s.terminate() == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert "FTC_HOME_Y: -7.0" in target.read_text() and "FTC_HOME_X: 4.0" in target.read_text()
    assert target.stat().st_mode & 0o777 == 0o640  # its mode kept
    assert sorted(p.name for p in target_dir.iterdir()) == ["params.yaml"]  # no temporary left
    s2 = start(param_file=link)
    s2.connect_gcs(timeout=START_TIMEOUT)
    assert s2.param("FTC_HOME_Y").param_value == -7.0
    assert s2.terminate() == 0



# --- the state file system read-only or full (item 2) ----------------------------------------

@pytest.fixture
def state_fs(tmp_path):
    fs = Tmpfs(tmp_path / "state")
    yield fs
    fs.close()


def armed_with_state_on(start, fs):
    """The service with its files on ``fs``, armed (the state file says so): (service, state file)."""
    s = start(param_file=fs.path / "params.yaml")
    s.connect_gcs()
    s.arm()
    state = fs.path / "params.state.yaml"
    assert state.read_text() == "armed: true\n"
    return s, state


def killed_and_restarted(start, s):
    """SIGKILL (no clean-up at all), then a new service on the same files, connected."""
    s.proc.send_signal(signal.SIGKILL)
    s.proc.wait(10)
    s2 = start(param_file=s.param_file)
    s2.connect_gcs()
    return s2


def test_a_disarm_on_a_read_only_file_system_is_said_and_never_comes_back_armed(start, state_fs):
    """Arm; the state file system goes read-only; DISARM: it was ACCEPTED, the GCS saw only
    "Disarmed" and the file still said armed, so after a SIGKILL the restart resumed HOMING."""
    s, state = armed_with_state_on(start, state_fs)
    state_fs.remount("ro")
    assert s.command(ARM, 0).result == ACCEPTED
    said = s.gcs.wait("STATUSTEXT", lambda m: m.text.startswith("Disarm NOT saved"))
    assert said.severity == mavlink.MAV_SEVERITY_CRITICAL  # a severity that is never rate limited
    assert not armed_on(s)
    s2 = killed_and_restarted(start, s)
    assert state.read_text() == "armed: true\n"  # nothing could change it
    assert not armed_on(s2)
    said = s2.gcs.saw("STATUSTEXT", lambda m: m.text.startswith("Not resuming"))
    assert said.severity == mavlink.MAV_SEVERITY_CRITICAL
    # Writable again: what the controller does (disarmed) is saved within about a second.
    state_fs.remount("rw")
    s2.gcs.wait("STATUSTEXT", lambda m: m.text == "Armed state saved now (disarmed)", timeout=5.0)
    assert state.read_text() == "armed: false\n"
    assert s2.terminate() == 0
    assert "CRITICAL Not resuming homing: the armed state cannot be saved (Read-only file system)" in s2.stdout
    assert "CRITICAL Disarm NOT saved (Read-only file system)" in s.stdout


def test_a_disarm_on_a_full_file_system_removes_the_armed_state(start, state_fs):
    """A full disk cannot take the new file, but it can still unlink the old one: no file is disarmed."""
    s, state = armed_with_state_on(start, state_fs)
    state_fs.fill()
    assert s.command(ARM, 0).result == ACCEPTED
    assert not armed_on(s)
    assert not state.exists()
    s2 = killed_and_restarted(start, s)
    assert not armed_on(s2)
    assert not any(m.get_type() == "STATUSTEXT" and "Resuming" in m.text for m in s2.gcs.seen)
    assert s2.terminate() == 0
    assert "the file is removed instead, which means disarmed" in s.stdout


# --- the signing state on a full file system ----------------------------------------------------

@pytest.fixture
def small_fs(tmp_path):
    fs = Tmpfs(tmp_path / "state", size="64k")
    yield fs
    fs.close()


def signed_on(start, fs, tmp_path):
    """The service with a key and its files on ``fs`` (the runtime folder elsewhere), and a ground
    station that signs everything as link 0: (service, key)."""
    key_path = tmp_path / "signing.key"
    key = key_path.read_bytes() if key_path.exists() else key_file(key_path)
    s = start("--signing-key", str(key_path), param_file=fs.path / "params.yaml",
              config=f"runtime_dir: {tmp_path / 'run'}\n")
    s.connect_gcs()
    s.gcs.conn.setup_signing(key, sign_outgoing=True, link_id=0)
    return s


def sent_and_kept(s, msg) -> bytes:
    """``msg`` signed and sent by the ground station, its bytes kept (what an eavesdropper records)."""
    mav = s.gcs.mav
    frame = bytes(msg.pack(mav))
    mav.seq = (mav.seq + 1) % 256
    s.gcs.conn.write(frame)
    return frame


def clear_fence_recorded(s) -> bytes:
    """The operator's signed MISSION_CLEAR_ALL of the fence (ACCEPTED), as recorded."""
    frame = sent_and_kept(s, s.gcs.mav.mission_clear_all_encode(1, 1, FENCE))
    assert s.gcs.wait("MISSION_ACK", lambda m: m.mission_type == FENCE).type == MISSION_ACCEPTED
    assert download(s.gcs) == []
    return frame


def replayed_after_restart(start, fs, tmp_path, frame: bytes):
    """A new service on the same files; the recorded ``frame`` sent again: (service, fence items in force
    after it)."""
    s2 = signed_on(start, fs, tmp_path)
    s2.gcs.conn.write(frame)
    return s2, len(download(s2.gcs))  # (read after it: the same socket, in order)


def test_a_signing_state_saved_late_still_makes_a_recorded_command_a_replay(start, small_fs, tmp_path):
    """The disk full: a signed clear and a signed upload were ACCEPTED and the signing state was never
    saved again (its save was not retried, an ERROR per slice); after a restart the recorded clear
    cleared the fence. Now its save is retried like the fence's: said once, saved once there is room."""
    s = signed_on(start, small_fs, tmp_path)
    assert upload(s.gcs, polygon(ZONE)) == MISSION_ACCEPTED
    small_fs.fill()
    recorded = clear_fence_recorded(s)
    assert upload(s.gcs, polygon(ZONE)) == MISSION_ACCEPTED
    (small_fs.path / "filler").unlink()
    s.gcs.wait("STATUSTEXT", lambda m: m.text == "Fence and rally points saved now", timeout=5.0)
    s.gcs.saw("STATUSTEXT", lambda m: m.text == "Signing state saved now", timeout=5.0)
    assert s.terminate() == 0
    s2, in_force = replayed_after_restart(start, small_fs, tmp_path, recorded)
    assert in_force == 4  # the replay refused: the fence stays
    assert s2.terminate() == 0
    assert "sig_replayed=1" in s2.stdout
    said = [line for line in s.stdout.splitlines() if "Signing state" in line or "signing state" in line]
    assert len(said) == 2, said  # once each, not once per signed command
    assert "CRITICAL Signing state NOT saved (No space left on device)" in said[0], said
    assert "INFO Signing state saved now" in said[1], said


def test_a_restart_before_the_signing_state_is_saved_refuses_what_was_signed_before_it(start, small_fs, tmp_path):
    """The disk full, a signed clear ACCEPTED, SIGKILL: the restart loaded the older signing state and
    the recorded clear cleared the fence again. Now the restart marker says the signing state was not
    saved, and the restart refuses every signed frame stamped before it; the operator's next command
    (stamped after it) is obeyed."""
    s = signed_on(start, small_fs, tmp_path)
    assert upload(s.gcs, polygon(ZONE)) == MISSION_ACCEPTED
    small_fs.fill()
    recorded = clear_fence_recorded(s)
    s.gcs.saw("STATUSTEXT", lambda m: m.text.startswith("Signing state NOT saved"))
    s.proc.send_signal(signal.SIGKILL)
    s.proc.wait(10)
    s2, in_force = replayed_after_restart(start, small_fs, tmp_path, recorded)
    assert in_force == 4  # (the kept fence: the clear was never saved either)
    s2.gcs.mav.mission_clear_all_send(1, 1, FENCE)  # the operator's own, fresh
    assert s2.gcs.wait("MISSION_ACK", lambda m: m.mission_type == FENCE).type == MISSION_ACCEPTED
    assert download(s2.gcs) == []
    assert s2.terminate() == 0
    assert "sig_replayed=1" in s2.stdout
    assert "signed frames stamped before this start are refused" in s2.stdout
