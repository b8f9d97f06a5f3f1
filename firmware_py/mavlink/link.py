"""One MAVLink 2 link over UDP: datagrams in (each decoded on its own, messages the link
does not act on skipped undecoded), frames out (to the peers it has heard, on a listening link),
and the link's signing state."""

from __future__ import annotations

import collections
import socket
import time
from typing import Callable, Iterator

from firmware_py.inputs import MALFORMED, UNSIGNED
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.fast_decode import FrameDecoder
from firmware_py.mavlink.identity import COMPONENT_ID
from firmware_py.mavlink.signing import (
    SIG_BAD,
    SIG_FUTURE,
    SIG_REPLAY,
    SIG_UNSIGNED,
    SIGNED_ONLY,
    SigningMAVLink,
    signing_now,
)

MAX_DATAGRAM = 65535
#: A listening link's peers: at most this many addresses heard from are sent to (the ground-station
#: link's; the plant link keeps one, the last heard: its thruster commands go to one place), and one
#: silent this long (s) is forgotten when another is heard.
GCS_PEERS = 8
PEER_TIMEOUT_S = 30.0


def parse_udp_url(url: str) -> tuple[str, str, int]:
    """("in" | "out", host, port) of a pymavlink UDP connection string.

    udpin:HOST:PORT listens (the peer is learned from what arrives), udp:HOST:PORT
    is the same, udpout:HOST:PORT sends to HOST:PORT and receives the replies.
    """
    kind, _, rest = str(url).partition(":")
    host, _, port = rest.rpartition(":")
    modes = {"udpin": "in", "udp": "in", "udpout": "out"}
    if kind not in modes or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"expected udpin:HOST:PORT, udpout:HOST:PORT or udp:HOST:PORT, got {url!r}")
    return modes[kind], host, int(port)


def split_datagram(data: bytes) -> tuple[list[tuple[int, int, int]], bool]:
    """([(start, end, msg_id)], whole) of the MAVLink frames a UDP datagram holds.

    A datagram is one or more whole frames (v2 0xFD or v1 0xFE), located by their
    length fields without decoding them; ``whole`` is False if anything else is
    in it (garbage, a truncated frame), which is then not looked at further.
    """
    frames = []
    i, n = 0, len(data)
    while i < n:
        magic = data[i]
        if magic == 0xFD:
            if n - i < 12:
                return frames, False
            end = i + 12 + data[i + 1] + (13 if data[i + 2] & 0x01 else 0)
            msg_id = data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16)
        elif magic == 0xFE:
            if n - i < 8:
                return frames, False
            end = i + 8 + data[i + 1]
            msg_id = data[i + 5]
        else:
            return frames, False
        if end > n:
            return frames, False
        frames.append((i, end, msg_id))
        i = end
    return frames, True


class UdpLink:
    """One MAVLink 2 link over UDP with its own sequence numbers and signing state.

    Every datagram is decoded on its own (UDP keeps message boundaries): a
    truncated frame or garbage is dropped with its datagram and can never
    swallow the frames of the next one, as a byte-stream parser's leftover
    buffer would. Message ids outside ``accept`` are skipped undecoded.

    A listening link sends everything to each of the last ``peers`` addresses it has heard
    (learn_peer), as pymavlink's udpin does: a reply sent later than its request (an upload's
    MISSION_ACK, a repeated item request) reaches the station that asked, whoever spoke since.
    """

    def __init__(self, url: str, sysid: int, name: str, accept: frozenset[int] | None = None, peers: int = 1,
                 clock: Callable[[], float] = time.monotonic) -> None:
        kind, host, port = parse_udp_url(url)
        self.url = url
        self.name = name
        self.listening = kind == "in"
        self.accept = accept
        self.max_peers, self.clock = peers, clock
        #: Where frames go: {address: when last heard (s, ``clock``)}, the last heard last.
        self.peers: dict[tuple[str, int], float] = {}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if self.listening:
                self.sock.bind((host, port))
            else:
                self.peers[(socket.gethostbyname(host), port)] = 0.0
                self.sock.bind(("0.0.0.0", 0))
        except OSError:
            self.sock.close()
            raise
        self.sock.setblocking(False)
        self.mav = SigningMAVLink(self, sysid, COMPONENT_ID)
        self.mav.robust_parsing = True
        #: decodes an unsigned frame without pymavlink's per-field loop (the lockstep's ODOMETRY), else pymavlink
        self.frames = FrameDecoder(self.mav)
        self.send_errors = 0
        self.ignored = 0  # well-formed frames of messages this link does not act on
        #: Messages received but not handled yet (a receive() deadline came in the middle of a datagram).
        self.pending: collections.deque = collections.deque()
        self.signing = False
        #: Frames refused by the signature check, by reason (unsigned, bad, replayed, from the future).
        self.sig_rejects = {SIG_UNSIGNED: 0, SIG_BAD: 0, SIG_REPLAY: 0, SIG_FUTURE: 0}
        #: Called with a drop reason for undecodable data and rejected signatures.
        self.on_drop: Callable[[str], None] = lambda reason: None

    # pymavlink calls write() from MAVLink.send()
    def write(self, buf: bytes) -> None:
        for peer in self.peers:
            try:
                self.sock.sendto(buf, peer)
            except OSError:
                self.send_errors += 1

    def fileno(self) -> int:
        return self.sock.fileno()

    def learn_peer(self, addr: tuple[str, int]) -> None:
        """``addr`` was heard (a listening link sends to it from now on)."""
        if not self.listening:
            return
        peers, now = self.peers, self.clock()
        if peers.pop(addr, None) is None and len(peers) >= self.max_peers:
            del peers[next(iter(peers))]  # the one heard from longest ago
        peers[addr] = now
        oldest = next(iter(peers))
        while now - peers[oldest] > PEER_TIMEOUT_S:  # (never the one just heard)
            del peers[oldest]
            oldest = next(iter(peers))

    def decode(self, data: bytes) -> list:
        """The messages of one datagram this link acts on; the rest is counted, not returned."""
        frames, whole = split_datagram(data)
        if not whole:
            self.on_drop(MALFORMED)
        out = []
        accept = self.accept
        decode = self.frames.decode
        for start, end, msg_id in frames:
            if accept is not None and msg_id not in accept:
                self.ignored += 1
                continue
            try:
                msg = decode(data[start:end])
            except mavlink.MAVError as error:
                if "signature" in error.message:
                    signed = data[start] == 0xFD and data[start + 2] & 0x01
                    self.sig_rejects[self.mav.sig_failure if signed else SIG_UNSIGNED] += 1
                    self.on_drop(UNSIGNED)
                else:
                    self.on_drop(MALFORMED)
                continue
            except Exception:  # struct/Unicode errors in pymavlink's decoding of a corrupt frame
                self.on_drop(MALFORMED)
                continue
            if msg._header.msgId < 0:  # a message id unknown to the dialect (accept is None)
                self.ignored += 1
                continue
            out.append(msg)
        return out

    def receive(self, deadline: float | None = None,
                clock: Callable[[], float] = time.monotonic) -> Iterator[tuple[object, tuple[str, int]]]:
        """Every message waiting on the socket (non-blocking), with its sender address.

        With ``deadline`` (on ``clock``) it stops once that has passed, checked before each
        message, so the time taken also bounds the work the caller does per message (its
        replies, a parameter write): what a datagram holds beyond the deadline waits in
        ``pending`` and comes first the next time.
        """
        sock, decode, pending = self.sock, self.decode, self.pending
        while True:
            if deadline is not None and clock() >= deadline:
                return
            if pending:
                yield pending.popleft()
                continue
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. an ICMP error reported late; try again on the next poll
                return
            messages = decode(data)
            if len(messages) == 1:  # the usual datagram: one frame
                yield messages[0], addr
            else:
                pending.extend((msg, addr) for msg in messages)

    def enable_signing(self, key: bytes, allow_unsigned: Callable[[object, int], bool],
                       sign_outgoing: bool = True, streams: dict | None = None, timestamp: int = 0,
                       floor: int = 0) -> None:
        """Verify incoming signatures with ``key`` (``allow_unsigned(mav, msg_id)`` decides what
        may come without one), sign what we send, and resume from persisted signing state (``floor``:
        SigningMAVLink.replay_floor)."""
        self.mav.replay_floor = floor
        signing = self.mav.signing
        signing.secret_key = key
        signing.sign_outgoing = sign_outgoing
        signing.link_id = 0
        signing.timestamp = max(signing_now(), timestamp)
        signing.allow_unsigned_callback = allow_unsigned
        if streams:
            signing.stream_timestamps.update(streams)
        self.signing = True

    def signed(self, msg) -> bool:
        """Whether ``msg`` carried a valid signature for our key (False without signing)."""
        return self.signing and msg._signed

    def signed_command(self, msg) -> bool:
        """Whether ``msg`` is a command or write (one that must be signed) that was signed:
        accepting one moves the stream timestamps that must persist."""
        return msg._header.msgId in SIGNED_ONLY and self.signed(msg)

    def sign_output(self, sign: bool) -> None:
        """Sign what this link sends, or not (with signing enabled)."""
        self.mav.signing.sign_outgoing = sign

    def signature_rejects(self) -> dict[str, int]:
        """Frames refused by the signature check so far, by reason (unsigned, bad, replayed, future)."""
        return dict(self.sig_rejects)

    def tick_signing_clock(self, wall: float | None = None) -> None:
        """Keep our signing timestamp at least at the wall clock (new streams are judged by it)."""
        signing = self.mav.signing
        if self.signing:
            signing.timestamp = max(signing.timestamp, signing_now(wall))

    def signing_state(self) -> tuple[int, dict]:
        """(timestamp, {(link_id, sysid, compid): last timestamp}) to persist."""
        signing = self.mav.signing
        return signing.timestamp, dict(signing.stream_timestamps)

    def close(self) -> None:
        self.sock.close()
