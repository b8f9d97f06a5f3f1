"""Packing an unsigned MAVLink 2 frame from its wire-order values, without pymavlink's message
object: the counterpart of ``fast_decode`` for the frames the lockstep sends every step.

``MAVLink_message._pack`` builds a header object, a bytearray and a CRC object per frame
(~40 us for an ODOMETRY, ~30 us for a HIL_ACTUATOR_CONTROLS on the project's 2-core machine).
``frame`` gives the same bytes (MAVLink 2 trims the payload's trailing zero bytes, keeping
one; the CRC covers the header after the marker, the payload and the message's CRC_EXTRA)
from one struct pack and one CRC call. Signed output is left to pymavlink (``send`` falls
back), so the signature's timestamp and link id stay pymavlink's.
"""

from __future__ import annotations

import struct

from firmware_py.mavlink.dialect import mavlink

_HEADER = struct.Struct("<BBBBBBBHB")  # marker, length, incompat, compat, seq, sysid, compid, id (24 bit)
_CRC = struct.Struct("<H")
_MARKER_V2 = 0xFD

try:  # the C CRC pymavlink itself uses when it is there (fastcrc, one of pymavlink's requirements)
    from fastcrc.crc16 import mcrf4xx as _mcrf4xx

    def _crc(data: bytes) -> int:
        return _mcrf4xx(data, 0xFFFF)
except ImportError:  # pragma: no cover - pymavlink's pure-Python CRC
    def _crc(data: bytes) -> int:
        return mavlink.x25crc(data).crc


def frame(msgtype, values: tuple, seq: int, sysid: int, compid: int) -> bytes:
    """The unsigned MAVLink 2 frame of ``msgtype`` (a pymavlink message class) whose payload
    fields are ``values`` in wire order (``msgtype.unpacker``'s), as pymavlink packs it."""
    payload = msgtype.unpacker.pack(*values)
    payload = payload.rstrip(b"\x00") or payload[:1]
    msg_id = msgtype.id
    head = _HEADER.pack(_MARKER_V2, len(payload), 0, 0, seq, sysid, compid, msg_id & 0xFFFF, msg_id >> 16)
    body = head + payload
    return body + _CRC.pack(_crc(body[1:] + bytes((msgtype.crc_extra,))))


def can_send_fast(mav) -> bool:
    """Whether ``send`` may pack the frame itself: nothing to sign and no send callback."""
    return not mav.signing.sign_outgoing and mav.send_callback is None


def send(mav, msgtype, values: tuple) -> None:
    """What ``mav.send(msg)`` does for an unsigned frame: write it and count it (sequence
    number, packets and bytes sent). The caller has checked ``can_send_fast(mav)``."""
    buf = frame(msgtype, values, mav.seq, mav.srcSystem, mav.srcComponent)
    mav.file.write(buf)
    mav.seq = (mav.seq + 1) % 256
    mav.total_packets_sent += 1
    mav.total_bytes_sent += len(buf)
