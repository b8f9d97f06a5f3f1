"""MAVLink 2 signing: the stricter signature check, the signing clock, which messages
must be signed, the key file, and the persisted signing state (the last timestamps of
the signed streams, so a recorded command stays a replay after a restart)."""

from __future__ import annotations

import hashlib
import hmac
import logging
import os
import time
from pathlib import Path
from typing import Callable, Iterable

from firmware_py.mavlink.dialect import mavlink
from firmware_py.params import write_atomic
from firmware_py.yamlfile import read_regular, read_yaml

log = logging.getLogger("homing-controller")

#: Messages that need a valid signature when signing is on (commands and writes).
SIGNED_ONLY = frozenset({
    mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT,
    mavlink.MAVLINK_MSG_ID_PARAM_SET, mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL,
})
#: 1 Jan 2015, the epoch of MAVLink signing timestamps (10 us units).
SIGNING_EPOCH = 1420070400
#: A new signed stream is accepted if its timestamp is at most this far (10 us units) behind ours.
SIGNING_NEW_STREAM_WINDOW = 6_000_000  # 60 s, as pymavlink and the MAVLink signing spec
#: Signed streams remembered per link (only a key holder can add one).
MAX_SIGNED_STREAMS = 64
SIGNING_TIMESTAMP_MAX = (1 << 48) - 1
#: Why a frame was refused by the signature check (keys of UdpLink.sig_rejects).
SIG_UNSIGNED, SIG_BAD, SIG_REPLAY = "unsigned", "bad", "replayed"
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
    our own clock (more than 60 s behind: a replay), and recorded.
    """

    def __init__(self, file, srcSystem: int = 0, srcComponent: int = 0) -> None:
        super().__init__(file, srcSystem, srcComponent)
        self.sig_failure = SIG_BAD  # why the last check_signature() failed

    def check_signature(self, msgbuf, srcSystem: int, srcComponent: int) -> bool:
        signing = self.signing
        digest = hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            self.sig_failure = SIG_BAD
            return False
        low, high = self.mav_sign_unpacker.unpack(msgbuf[-12:-6])
        timestamp = low | (high << 32)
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

def read_signing_state(path: Path) -> tuple[int, dict[str, dict]]:
    """(timestamp, {link name: {(link_id, sysid, compid): timestamp}}) of the signed streams
    persisted by write_signing_state; (0, {}) if there is none or it is unreadable (logged)."""
    try:
        document = read_yaml(path, ValueError, missing=MISSING)
    except ValueError as error:
        log.warning("unreadable signing state: %s: replays are checked from the clock only", error)
        return 0, {}
    if document is MISSING:
        return 0, {}
    try:
        if not isinstance(document, dict) or document.get("schema") != SIGNING_STATE_SCHEMA:
            raise ValueError("schema")
        timestamp = int(document.get("timestamp", 0))
        links = {}
        for name in ("gcs", "plant"):
            streams = {}
            for key, value in (document.get(name) or {}).items():
                link_id, sysid, compid = (int(part) for part in str(key).split("/"))
                streams[(link_id, sysid, compid)] = int(value)
            links[name] = streams
    except (TypeError, ValueError, AttributeError):
        log.warning("%s: bad signing state: replays are checked from the clock only", path)
        return 0, {}
    return timestamp, links


def signing_state_text(timestamp: int, links: dict[str, dict]) -> str:
    lines = ["# homing-controller: last timestamps of signed MAVLink streams (replay protection).",
             f"schema: {SIGNING_STATE_SCHEMA}", f"timestamp: {timestamp}"]
    for name, streams in links.items():
        lines.append(f"{name}:" if streams else f"{name}: {{}}")
        lines += [f"  {a}/{b}/{c}: {value}" for (a, b, c), value in sorted(streams.items())]
    return "\n".join(lines) + "\n"


def write_signing_state(path: Path, links: Iterable) -> None:
    """Persist the signing state of ``links`` (UdpLinks, by their names) atomically; OSError if
    it cannot be written."""
    timestamp, streams = 0, {}
    for link in links:
        link_timestamp, streams[link.name] = link.signing_state()
        timestamp = max(timestamp, link_timestamp)
    write_atomic(path, signing_state_text(timestamp, streams))
