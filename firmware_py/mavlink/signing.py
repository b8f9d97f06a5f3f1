"""MAVLink 2 signing: the stricter signature check, the signing clock, which messages
must be signed, the key file, and the persisted signing state (the last timestamps of
the signed streams, so a recorded command stays a replay after a restart)."""

from __future__ import annotations

import hashlib
import hmac
import os
import time
from pathlib import Path
from typing import Callable, Iterable, NamedTuple

from firmware_py.mavlink.dialect import mavlink
from firmware_py.params import write_atomic
from firmware_py.yamlfile import read_regular, read_yaml

#: Messages that need a valid signature when signing is on (commands and writes).
SIGNED_ONLY = frozenset({
    mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT,
    mavlink.MAVLINK_MSG_ID_PARAM_SET, mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
    # the fence and rally points: every message that writes or ends an upload (an unsigned item could
    # otherwise be slipped into a signed operator's upload under the operator's sysid)
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL,
    mavlink.MAVLINK_MSG_ID_MISSION_ITEM, mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT, mavlink.MAVLINK_MSG_ID_MISSION_ACK,
})
#: 1 Jan 2015, the epoch of MAVLink signing timestamps (10 us units).
SIGNING_EPOCH = 1420070400
#: A new signed stream is accepted if its timestamp is at most this far (10 us units) behind ours.
SIGNING_NEW_STREAM_WINDOW = 6_000_000  # 60 s, as pymavlink and the MAVLink signing spec
#: A signed frame whose timestamp is more than this (10 us units) ahead of our wall clock is refused,
#: however good its signature: accepting it would make every later frame of its stream a "replay"
#: (its timestamp persists), and our own timestamps, which follow the highest seen, would wrap past
#: 2^48 to 0. The vehicle's clock must therefore be within 5 minutes of the ground station's.
SIGNING_FUTURE_WINDOW = 30_000_000  # 300 s
#: Signed streams remembered per link (only a key holder can add one).
MAX_SIGNED_STREAMS = 64
SIGNING_TIMESTAMP_MAX = (1 << 48) - 1
#: Why a frame was refused by the signature check (keys of UdpLink.sig_rejects).
SIG_UNSIGNED, SIG_BAD, SIG_REPLAY, SIG_FUTURE = "unsigned", "bad", "replayed", "future"
SIGNING_STATE_SCHEMA = "homing-controller-signing/1"
MISSING = object()  # read_signing_state: no file


class SigningMAVLink(mavlink.MAVLink):
    """pymavlink's MAVLink with a stricter signature check.

    pymavlink 2.4 records a stream's timestamp *before* it verifies the
    signature, so one forged frame with a timestamp near 2**48 locks the real
    ground station out until a restart (every later frame looks "old"), and
    any sender can add streams without bound. Here the signature is verified
    first (in constant time); only then is the timestamp compared with the
    stream's last one (equal or older: a replay) or, for a new stream, with
    our own clock (more than 60 s behind: a replay), and recorded. A timestamp
    more than 5 minutes ahead of our wall clock is refused (SIG_FUTURE), and one
    not after ``replay_floor`` is a replay whatever its stream.
    """

    def __init__(self, file, srcSystem: int = 0, srcComponent: int = 0) -> None:
        super().__init__(file, srcSystem, srcComponent)
        self.sig_failure = SIG_BAD  # why the last check_signature() failed
        #: Signed frames stamped at or before this are replays, on any stream: set at a start whose last
        #: run could not save its signing state (what it accepted is newer than what was loaded).
        self.replay_floor = 0

    def check_signature(self, msgbuf, srcSystem: int, srcComponent: int) -> bool:
        signing = self.signing
        digest = hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            self.sig_failure = SIG_BAD
            return False
        low, high = self.mav_sign_unpacker.unpack(msgbuf[-12:-6])
        timestamp = low | (high << 32)
        if timestamp > signing_now() + SIGNING_FUTURE_WINDOW:
            self.sig_failure = SIG_FUTURE
            return False
        if timestamp <= self.replay_floor:
            self.sig_failure = SIG_REPLAY
            return False
        key = (msgbuf[-13], srcSystem, srcComponent)
        streams = signing.stream_timestamps
        last = streams.get(key)
        if last is not None:
            if timestamp <= last:
                self.sig_failure = SIG_REPLAY
                return False
        else:
            if timestamp + SIGNING_NEW_STREAM_WINDOW < signing.timestamp:
                self.sig_failure = SIG_REPLAY
                return False
            if len(streams) >= MAX_SIGNED_STREAMS:  # forget the stream heard from longest ago
                del streams[min(streams, key=streams.__getitem__)]
        streams[key] = timestamp
        signing.timestamp = max(signing.timestamp, timestamp)
        return True


def signing_now(wall: float | None = None) -> int:
    """Now as a MAVLink signing timestamp (10 us since 1 Jan 2015); 0 for a clock before then."""
    wall = time.time() if wall is None else wall
    return max(0, min(SIGNING_TIMESTAMP_MAX, int((wall - SIGNING_EPOCH) * 100000)))


def allow_unsigned(_mav: object, msg_id: int) -> bool:
    """With signing on: commands and writes need a signature; telemetry/reads do not."""
    return msg_id not in SIGNED_ONLY


def plant_allow_unsigned(required: Callable[[], bool]) -> Callable[[object, int], bool]:
    """With signing on the plant link: nothing unsigned while ``required()`` (FTC_SIGN_PLANT = 1)."""
    return lambda _mav, _msg_id: not required()


def load_signing_key(path: str) -> bytes:
    """The 32-byte secret of a key file; ValueError (one line) if unusable: not a regular
    file, not owned by the service's user, accessible by group or others, not 32 bytes."""
    try:
        key, info = read_regular(path, 32)  # a FIFO or a device is refused, never waited on
    except OSError as error:
        raise ValueError(f"{path}: cannot read signing key: {error.strerror or error}") from None
    if info.st_uid != os.geteuid():
        raise ValueError(f"{path}: signing key is owned by uid {info.st_uid}, not by the service's user "
                         f"(uid {os.geteuid()})")
    if info.st_mode & 0o077:
        raise ValueError(f"{path}: signing key is accessible by group or others "
                         f"(mode {info.st_mode & 0o777:04o}); chmod 600 it")
    if len(key) != 32:
        raise ValueError(f"{path}: signing key must be exactly 32 bytes, got {len(key) if len(key) < 33 else 'more'}")
    if key == bytes(32):
        raise ValueError(f"{path}: signing key is all zeros")
    return key


# --- the persisted signing state ---------------------------------------------------------

class SigningState(NamedTuple):
    """What read_signing_state found: our timestamp, {link name: {(link_id, sysid, compid):
    timestamp}}, what was wrong with the file (None if nothing was), and the replay floor
    (SigningMAVLink.replay_floor; 0: none)."""

    timestamp: int
    links: dict[str, dict]
    problem: str | None = None
    floor: int = 0


def _timestamp(value: object) -> int:
    """A persisted signing timestamp: an integer in [0, 2^48 - 1], else ValueError."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= SIGNING_TIMESTAMP_MAX:
        raise ValueError(f"timestamp {value!r} is not an integer in [0, 2^48 - 1]")
    return value


def _stream_key(text: object) -> tuple[int, int, int]:
    """LINK/SYSID/COMPID, each 0..255, else ValueError."""
    parts = str(text).split("/")
    if len(parts) != 3 or not all(part.isdigit() and int(part) <= 255 for part in parts):
        raise ValueError(f"stream {str(text)[:40]!r} is not LINK/SYSID/COMPID")
    return int(parts[0]), int(parts[1]), int(parts[2])


def read_signing_state(path: Path, wall: float | None = None) -> SigningState:
    """The signing state persisted by write_signing_state. Whatever is wrong with the file
    (unreadable, damaged, a timestamp that does not fit) never raises: the state is then
    empty (replays are judged by the clock alone) and ``problem`` says why. A timestamp more
    than SIGNING_FUTURE_WINDOW ahead of the clock (``wall``, s since 1970; now by default) is
    dropped: it would lock its stream out, and make our own timestamps wrap."""
    try:
        document = read_yaml(path, ValueError, missing=MISSING)
    except ValueError as error:
        return SigningState(0, {}, f"unreadable ({error})")
    if document is MISSING:
        return SigningState(0, {})
    latest = signing_now(wall) + SIGNING_FUTURE_WINDOW
    dropped = 0
    try:
        if not isinstance(document, dict) or document.get("schema") != SIGNING_STATE_SCHEMA:
            raise ValueError(f"schema is not {SIGNING_STATE_SCHEMA}")
        timestamp = _timestamp(document.get("timestamp", 0))
        if timestamp > latest:
            timestamp, dropped = 0, 1
        floor = _timestamp(document.get("floor", 0))
        if floor > latest:
            floor, dropped = 0, dropped + 1
        links = {}
        for name in ("gcs", "plant"):
            entries = document.get(name) or {}
            if not isinstance(entries, dict):
                raise ValueError(f"{name} is not a mapping")
            streams = {}
            for key, value in entries.items():
                stamp = _timestamp(value)
                if stamp > latest:
                    dropped += 1
                    continue
                streams[_stream_key(key)] = stamp
            links[name] = streams
    except ValueError as error:
        return SigningState(0, {}, f"damaged ({path}: {error})")
    if dropped:
        return SigningState(timestamp, links, f"{path}: {dropped} timestamp(s) from the future dropped", floor)
    return SigningState(timestamp, links, floor=floor)


def signing_state_text(timestamp: int, links: dict[str, dict], floor: int = 0) -> str:
    lines = ["# homing-controller: last timestamps of signed MAVLink streams (replay protection).",
             f"schema: {SIGNING_STATE_SCHEMA}", f"timestamp: {timestamp}"]
    if floor:  # (only after a start that found its signing state unsaved)
        lines.append(f"floor: {floor}")
    for name, streams in links.items():
        lines.append(f"{name}:" if streams else f"{name}: {{}}")
        lines += [f"  {a}/{b}/{c}: {value}" for (a, b, c), value in sorted(streams.items())]
    return "\n".join(lines) + "\n"


def write_signing_state(path: Path, links: Iterable) -> None:
    """Persist the signing state of ``links`` (UdpLinks, by their names) atomically; OSError if
    it cannot be written."""
    timestamp, floor, streams = 0, 0, {}
    for link in links:
        link_timestamp, streams[link.name] = link.signing_state()
        timestamp, floor = max(timestamp, link_timestamp), max(floor, link.mav.replay_floor)
    write_atomic(path, signing_state_text(timestamp, streams, floor), private=True)
