"""Test-side helpers for the reliability and security tests: raw MAVLink
frames (signed, forged, corrupted), a raw UDP sender, the service's counters, and
what makes a thruster command unsafe.

Also used by experiments/fuzz_service.py, load_service.py and faults_sitl.py.
"""

from __future__ import annotations

import math
import os
import random
import socket
import struct
import time
from pathlib import Path

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as mavlink

SIGNING_EPOCH = 1420070400
NAN21 = [math.nan] + [0.0] * 20


def signing_now() -> int:
    return int((time.time() - SIGNING_EPOCH) * 100000)


def encoder(sysid: int = 255, compid: int = 190, key: bytes | None = None, link_id: int = 0,
            timestamp: int | None = None) -> mavlink.MAVLink:
    """A pymavlink packer; with ``key`` it signs (timestamp: now unless given)."""
    mav = mavlink.MAVLink(None, sysid, compid)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = signing_now() if timestamp is None else timestamp
    return mav


def pack(mav: mavlink.MAVLink, msg) -> bytes:
    buf = msg.pack(mav)
    mav.seq = (mav.seq + 1) % 256
    return bytes(buf)


def forge_signature(frame: bytes, timestamp: int, link_id: int | None = None) -> bytes:
    """``frame`` (signed) with another timestamp and a signature that cannot be right."""
    body = bytearray(frame[:-13])
    lid = frame[-13] if link_id is None else link_id
    return bytes(body) + struct.pack("<BQ", lid, timestamp)[:7] + os.urandom(6)


def key_file(path: Path, key: bytes | None = None, mode: int = 0o600) -> bytes:
    key = os.urandom(32) if key is None else key
    path.write_bytes(key)
    path.chmod(mode)
    return key


def odometry(x: float, y: float, psi: float, time_usec: int, frame: int = mavlink.MAV_FRAME_LOCAL_NED,
             child: int = mavlink.MAV_FRAME_BODY_FRD, q=None, vx: float = 0.2, vy: float = 0.0, vz: float = 0.0,
             z: float = 0.0, yawspeed: float = 0.01):
    q = [math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)] if q is None else q
    return mavlink.MAVLink_odometry_message(time_usec, frame, child, x, y, z, q, vx, vy, vz, 0.0, 0.0, yawspeed,
                                            NAN21, NAN21, 0, 0, 100)


class RawSender:
    """A plain UDP socket that sends prepared datagrams (no MAVLink state of its own)."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.sent = 0
        self.errors = 0

    def send(self, data: bytes, addr) -> None:
        try:
            self.sock.sendto(data, addr)
            self.sent += 1
        except OSError:  # a full send buffer, an ICMP error reported late
            self.errors += 1

    def close(self) -> None:
        self.sock.close()


def counters(service, timeout: float = 5.0) -> dict[str, int]:
    """The NAMED_VALUE_INT counters the service streams (every 2 s), as the GCS sees them next."""
    names = {"DROP_NAN", "DROP_RNG", "DROP_FRM", "DROP_SYS", "DROP_SIG", "DROP_STL", "DROP_BAD"}
    seen: dict[str, int] = {}
    deadline = time.monotonic() + timeout
    service.gcs.seen.clear()
    while not names <= set(seen):
        msg = service.gcs.wait("NAMED_VALUE_INT", timeout=max(0.1, deadline - time.monotonic()))
        seen[msg.name] = msg.value
    return seen


def rss_kb(pid: int) -> int:
    for line in open(f"/proc/{pid}/status", encoding="utf-8"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def unsafe_reasons(controls, armed: bool, driving: bool, failed_channel: int, lower: float = -60.0,
                   upper: float = 60.0) -> list[str]:
    """Why a HIL_ACTUATOR_CONTROLS is unsafe (empty if it is not): a non-finite value, a value
    outside the saturation (0, the driver's off, is always allowed), anything on the failed
    thruster or another channel, anything while disarmed or in a mode that does not drive."""
    reasons = []
    active = 1 - failed_channel
    if any(not math.isfinite(c) for c in controls):
        reasons.append("non-finite")
        return reasons
    value = controls[active] * 100.0
    if value != 0.0 and not (lower - 1e-4 <= value <= upper + 1e-4):
        reasons.append("outside saturation")
    if any(c != 0.0 for i, c in enumerate(controls) if i != active):
        reasons.append("failed thruster or another channel")
    if value != 0.0 and not armed:
        reasons.append("non-zero while disarmed")
    if value != 0.0 and armed and not driving:
        reasons.append("non-zero in a mode that does not drive")
    return reasons


# --- hostile input --------------------------------------------------------------------

PLANT_IRRELEVANT = (
    lambda m, r: mavlink.MAVLink_rc_channels_message(r.randrange(2**32), 8, *[1500] * 18, 255),
    lambda m, r: mavlink.MAVLink_scaled_imu_message(r.randrange(2**32), *[r.randrange(-999, 999)] * 9),
    lambda m, r: mavlink.MAVLink_gps_raw_int_message(r.randrange(2**63), 3, 1, 2, 3, 1, 1, 0, 0, 8),
    lambda m, r: mavlink.MAVLink_servo_output_raw_message(r.randrange(2**32), 0, *[1500] * 8),
    lambda m, r: mavlink.MAVLink_system_time_message(r.randrange(2**63), r.randrange(2**32)),
    lambda m, r: mavlink.MAVLink_vfr_hud_message(1.0, 1.0, 90, 50, 0.0, 0.0),
)
GCS_IRRELEVANT = (
    lambda m, r: mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0),
    lambda m, r: mavlink.MAVLink_rc_channels_override_message(1, 1, *[1500] * 8),
    lambda m, r: mavlink.MAVLink_system_time_message(r.randrange(2**63), r.randrange(2**32)),
    lambda m, r: mavlink.MAVLink_ping_message(r.randrange(2**63), r.randrange(2**32), 0, 0),
    lambda m, r: mavlink.MAVLink_gps_inject_data_message(1, 1, 110, list(r.randbytes(110))),
)


def junk_datagrams(rng: random.Random, n: int, good_frames: list[bytes], irrelevant: list[bytes]) -> list[bytes]:
    """``n`` datagrams of hostile traffic: random bytes, truncated and corrupted copies of
    ``good_frames``, oversized lengths, bursts of frames, and well-formed ``irrelevant`` messages."""
    out = []
    for _ in range(n):
        kind = rng.randrange(8)
        frame = rng.choice(good_frames)
        if kind == 0:
            out.append(rng.randbytes(rng.randrange(1, 300)))
        elif kind == 1:  # truncated
            out.append(frame[:rng.randrange(1, len(frame))])
        elif kind == 2:  # one byte corrupted (a CRC error, or a header that lies)
            b = bytearray(frame)
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
            out.append(bytes(b))
        elif kind == 3:  # a magic byte and a length that promises more than there is
            out.append(bytes([0xFD, 255]) + rng.randbytes(rng.randrange(0, 40)))
        elif kind == 4:  # trailing garbage after a whole frame
            out.append(rng.choice(irrelevant) + rng.randbytes(rng.randrange(1, 30)))
        else:
            out.append(rng.choice(irrelevant))
    return out


def irrelevant_frames(sysid: int, compid: int, makers, rng: random.Random, n: int = 64) -> list[bytes]:
    mav = encoder(sysid, compid)
    return [pack(mav, rng.choice(makers)(mav, rng)) for _ in range(n)]
