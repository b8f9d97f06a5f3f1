"""Decoding an unsigned MAVLink 2 frame without pymavlink's per-field loop.

``MAVLink.decode`` finds each field's place in the unpacked payload anew for every message
(a sum over the field lengths per field); for an ODOMETRY, which the lockstep decodes every
step, that is most of its ~65 us. ``FrameDecoder.decode`` makes the same checks (the
length, the CRC with the message's CRC_EXTRA), unpacks with the same struct and builds the
same message object, with the field places worked out once per message type. Whatever it
does not handle goes to pymavlink as it is: MAVLink 1, signed frames, a link that verifies
signatures, unknown ids and any frame that fails a check (pymavlink then raises its error).
"""

from __future__ import annotations

from firmware_py.mavlink.dialect import mavlink

_MARKER_V2 = 0xFD
_HEADER_V2 = 10


def _places(msgtype) -> tuple[tuple[int, int], ...]:
    """(index in the unpacked tuple, array length) of each constructor argument, in order."""
    order, lengths = msgtype.orders, msgtype.lengths
    return tuple((sum(lengths[:o]), lengths[o]) for o in order)


class FrameDecoder:
    """``decode(frame)`` for one pymavlink ``MAVLink`` object (its signing state decides)."""

    def __init__(self, mav) -> None:
        self.mav = mav
        self._types: dict[int, tuple] = {}

    def _type(self, msg_id: int):
        known = self._types.get(msg_id)
        if known is None:
            msgtype = mavlink.mavlink_map.get(msg_id)
            if msgtype is None:
                return None
            strings = "s" in msgtype.unpacker.format  # char[] fields: NUL-terminated bytes
            known = (msgtype, msgtype.unpacker, msgtype.unpacker.size, msgtype.crc_extra, _places(msgtype), strings)
            self._types[msg_id] = known
        return known

    def decode(self, frame: bytes | bytearray):
        """The message in ``frame`` (one whole frame), as ``MAVLink.decode`` gives it."""
        n = len(frame)
        if (n < _HEADER_V2 + 2 or frame[0] != _MARKER_V2 or frame[2] != 0 or frame[1] != n - _HEADER_V2 - 2
                or self.mav.signing.secret_key is not None):
            return self.mav.decode(bytearray(frame))
        msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
        known = self._type(msg_id)
        if known is None:
            return self.mav.decode(bytearray(frame))
        msgtype, unpacker, size, crc_extra, places, strings = known
        msgbuf = bytearray(frame)
        crcbuf = msgbuf[1:-2]
        crcbuf.append(crc_extra)
        crc = frame[-2] | (frame[-1] << 8)
        if mavlink.x25crc(crcbuf).crc != crc:
            return self.mav.decode(msgbuf)  # pymavlink says what is wrong
        payload = msgbuf[_HEADER_V2:-2]
        if len(payload) < size:
            payload.extend(bytes(size - len(payload)))  # MAVLink 2 trims trailing zeros
        values = unpacker.unpack(payload[:size])
        if strings:
            args = [values[tip].rstrip(b"\x00") if isinstance(values[tip], bytes)
                    else values[tip] if length == 1 else list(values[tip:tip + length]) for tip, length in places]
        else:
            args = [values[tip] if length == 1 else list(values[tip:tip + length]) for tip, length in places]
        msg = msgtype(*args)
        msg._signed = False
        msg._msgbuf = msgbuf
        msg._payload = msgbuf[6:-2]
        msg._crc = crc
        msg._header = mavlink.MAVLink_header(msg_id, 0, frame[3], frame[1], frame[4], frame[5], frame[6])
        return msg
