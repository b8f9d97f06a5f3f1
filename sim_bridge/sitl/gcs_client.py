"""The bridge's ground-station client: it configures and arms the controller over
its GCS link as an operator's ground station would (PARAM_SET, COMMAND_LONG, the
mission protocol's upload of the fence and rally points), watches it (HEARTBEAT,
PARAM_VALUE, COMMAND_ACK, NAMED_VALUE_FLOAT, STATUSTEXT) and can relay the link
both ways to a real ground station."""

from __future__ import annotations

import collections
import time

from pymavlink.dialects.v20 import common as mavlink

from firmware_py.mavlink.mission import Item
from firmware_py.mavlink.units import deg_e7
from sim_bridge.sitl.mavlink_io import (
    ARMED_FLAG,
    UdpLink,
    heartbeat,
    message_id,
    split_frames,
)

#: How often (simulated s) the run record keeps the controller's current estimate.
CURRENT_RECORD_PERIOD_S = 10.0
#: The mission types the client uploads, by name.
MISSION_TYPE_NAMES = {mavlink.MAV_MISSION_TYPE_FENCE: "fence", mavlink.MAV_MISSION_TYPE_RALLY: "rally points"}


class SetupError(RuntimeError):
    """The controller could not be started, configured or armed; one line."""


class GcsClient:
    """What a ground station does for a run: heartbeat, PARAM_SET, COMMAND_LONG arm/disarm,
    and watching HEARTBEAT / NAMED_VALUE_FLOAT / STATUSTEXT. Optionally relays
    the controller's GCS traffic both ways to another URL (QGroundControl, MAVProxy)."""

    INTEREST = frozenset({mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_PARAM_VALUE,
                          mavlink.MAVLINK_MSG_ID_COMMAND_ACK, mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
                          mavlink.MAVLINK_MSG_ID_STATUSTEXT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
                          mavlink.MAVLINK_MSG_ID_MISSION_REQUEST, mavlink.MAVLINK_MSG_ID_MISSION_ACK})
    GLOBAL_POSITION_INT = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    NAMED_VALUE_FLOAT = mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT

    def __init__(self, link: UdpLink, vehicle_sysid: int, forward: UdpLink | None = None, echo=None):
        self.link = link
        self.mav = link.mav
        self.sysid = vehicle_sysid
        self.forward = forward
        self.echo = echo  # callable(str) for STATUSTEXT lines, or None
        self.vehicle_heartbeats = 0
        self.armed: bool | None = None
        self.custom_mode: int | None = None
        self.params: dict[str, float] = {}
        self.param_updates: collections.Counter = collections.Counter()
        self.acks: dict[int, tuple[int, int]] = {}  # command -> (result, count)
        self.named: dict[str, float] = {}
        self.lambda_changes: list[tuple[float, float]] = []  # (simulated s, FTC_LAMBDA) as reported
        self.clock = lambda: 0.0  # the bridge's simulated time, for lambda_changes
        #: The controller's current estimate as it reports it: (simulated s, north, east, sigma m/s),
        #: one every CURRENT_RECORD_PERIOD_S.
        self.current_estimates: list[tuple[float, float, float, float]] = []
        self.texts: list[str] = []
        #: The upload under way: (mission type, its items); the controller asks for them one by one.
        self._upload: tuple[int, list[Item]] | None = None
        self.mission_acks: dict[int, int] = {}  # mission type -> the MISSION_ACK result of its upload
        self._chunks: dict[int, list[str]] = {}
        self.positions = 0
        self._next_heartbeat = 0.0
        self._hb = heartbeat(self.mav, mavlink.MAV_TYPE_GCS)

    def heartbeat(self, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        if now >= self._next_heartbeat:
            self.link.send(heartbeat(self.mav, mavlink.MAV_TYPE_GCS))
            self._next_heartbeat = now + 1.0

    def poll(self, timeout: float = 0.0) -> int:
        """Handle what is waiting (block up to ``timeout`` s for the first datagram)."""
        count = 0
        data = self.link.recv_datagram(timeout) if timeout > 0 else self.link.recv_datagram(0)
        while data is not None:
            count += 1
            self._datagram(data)
            data = self.link.recv_datagram(0)
        if self.forward is not None:
            self.forward.drain(self.link.send_datagram)
        return count

    def _datagram(self, data: bytes) -> None:
        if self.forward is not None:
            self.forward.send_datagram(data, log=False)
        self.link.tlog.write_datagram(data)
        interest = self.INTEREST
        for frame in split_frames(data):
            kind = message_id(frame)
            if kind == self.GLOBAL_POSITION_INT:
                self.positions += 1
            elif kind == self.NAMED_VALUE_FLOAT and frame[18:28] != b"FTC_LAMBDA" and frame[18:25] != b"FTC_CUR":
                continue  # only the lambda in use and the current estimate (name at payload offset 8, MAVLink 2)
            elif kind in interest:
                try:
                    messages = self.mav.parse_buffer(frame) or []
                except Exception:
                    continue
                for msg in messages:
                    self._handle(msg)

    def _handle(self, msg) -> None:
        if msg.get_srcSystem() != self.sysid:
            return
        kind = msg.get_msgId()
        if kind == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            if msg.get_srcComponent() == 1:
                self.vehicle_heartbeats += 1
                self.armed = bool(msg.base_mode & ARMED_FLAG)
                self.custom_mode = msg.custom_mode
        elif kind == mavlink.MAVLINK_MSG_ID_PARAM_VALUE:
            self.params[msg.param_id] = msg.param_value
            self.param_updates[msg.param_id] += 1
        elif kind == mavlink.MAVLINK_MSG_ID_COMMAND_ACK:
            _, count = self.acks.get(msg.command, (None, 0))
            self.acks[msg.command] = (msg.result, count + 1)
        elif kind == mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT:
            if msg.name == "FTC_LAMBDA" and self.named.get("FTC_LAMBDA") != msg.value:
                self.lambda_changes.append((self.clock(), msg.value))
            self.named[msg.name] = msg.value
            if msg.name == "FTC_CUR_SD" and "FTC_CUR_N" in self.named and "FTC_CUR_E" in self.named:
                now = self.clock()  # the three go out together, the sigma last
                if not self.current_estimates or now >= self.current_estimates[-1][0] + CURRENT_RECORD_PERIOD_S:
                    self.current_estimates.append((now, self.named["FTC_CUR_N"], self.named["FTC_CUR_E"], msg.value))
        elif kind in (mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST):
            self._send_item(msg)
        elif kind == mavlink.MAVLINK_MSG_ID_MISSION_ACK:
            if self._upload is not None and msg.mission_type == self._upload[0] and self._for_us(msg):
                self.mission_acks[msg.mission_type] = msg.type
        elif kind == mavlink.MAVLINK_MSG_ID_STATUSTEXT:
            text = self._statustext(msg)
            if text is not None:
                self.texts.append(text)
                if self.echo is not None:
                    self.echo(text)

    def _for_us(self, msg) -> bool:
        return msg.target_system == self.mav.srcSystem and msg.target_component in (0, self.mav.srcComponent)

    def _send_item(self, msg) -> None:
        """Answer the controller's MISSION_REQUEST_INT (or MISSION_REQUEST) of the upload under way."""
        if self._upload is None or msg.mission_type != self._upload[0] or not self._for_us(msg):
            return
        mission_type, items = self._upload
        if not 0 <= msg.seq < len(items):
            return
        item = items[msg.seq]
        self.link.send(mavlink.MAVLink_mission_item_int_message(
            self.sysid, 1, msg.seq, item.frame, item.command, 0, 1, item.param1, 0.0, 0.0, 0.0,
            deg_e7(item.lat_deg), deg_e7(item.lon_deg), item.alt_m, mission_type).pack(self.mav))

    def upload(self, mission_type: int, items: list[Item], attempts: int = 3, timeout: float = 5.0) -> None:
        """The mission protocol's upload of ``items`` (firmware_py.mavlink.mission.items_of: the items the
        controller itself gives on download) (MISSION_COUNT, then each MISSION_ITEM_INT as the
        controller asks for it, until its MISSION_ACK); SetupError naming the result if it refuses, or
        if it never answers."""
        name = MISSION_TYPE_NAMES[mission_type]
        start = len(self.texts)
        self._upload = (mission_type, list(items))
        try:
            for _ in range(attempts):
                self.mission_acks.pop(mission_type, None)
                self.link.send(mavlink.MAVLink_mission_count_message(
                    self.sysid, 1, len(items), mission_type).pack(self.mav))
                if self._wait(lambda: mission_type in self.mission_acks, timeout):
                    break
            else:
                raise SetupError(f"no MISSION_ACK for the {name} upload ({len(items)} items) after "
                                 f"{attempts} MISSION_COUNT")
        finally:
            self._upload = None
        result = self.mission_acks[mission_type]
        if result != mavlink.MAV_MISSION_ACCEPTED:
            results = mavlink.enums["MAV_MISSION_RESULT"]
            label = results[result].name if result in results else f"MAV_MISSION_RESULT {result}"
            raise SetupError(f"the controller refused the {name} upload ({label}){self._said_since(start, 'refused')}")

    def _statustext(self, msg) -> str | None:
        """The whole text once complete: MAVLink 2 splits long ones in 50-byte chunks
        sharing an id (chunk_seq 0, 1, ...; the last one is shorter than 50)."""
        text = msg.text
        chunk_id = getattr(msg, "id", 0)
        if chunk_id == 0:
            return text
        parts = self._chunks.setdefault(chunk_id, [])
        parts.append(text)
        if len(text) < 50 or len(parts) > 40:
            del self._chunks[chunk_id]
            return "".join(parts)
        return None

    def _wait(self, done, timeout: float, alive=None) -> bool:
        deadline = time.perf_counter() + timeout
        while True:
            if done():
                return True
            now = time.perf_counter()
            if now >= deadline:
                return False
            if alive is not None and not alive():
                return False
            self.heartbeat(now)
            self.poll(min(0.05, deadline - now))

    def wait_heartbeat(self, timeout: float, alive=None, after: int = 0) -> bool:
        """Whether a vehicle HEARTBEAT (more than ``after`` of them in all) came within ``timeout`` s."""
        return self._wait(lambda: self.vehicle_heartbeats > after, timeout, alive)

    def _said_since(self, start: int, about: str | None = None, wait: float = 0.5) -> str:
        """"; it said: <text>" for the latest STATUSTEXT since ``texts[start]`` (mentioning ``about``),
        waiting up to ``wait`` s for it (it follows the reply it explains); "" if there is none."""
        def said() -> list[str]:
            return [text for text in self.texts[start:] if about is None or about in text]

        self._wait(lambda: bool(said()), wait)
        return f"; it said: {said()[-1]}" if said() else ""

    def set_param(self, name: str, value: float, param_type: int, attempts: int = 4,
                  timeout: float = 1.0) -> float:
        """PARAM_SET and wait for the PARAM_VALUE echo; SetupError if refused or unanswered."""
        start = len(self.texts)
        for attempt in range(attempts):
            seen = self.param_updates[name]
            self.link.send(mavlink.MAVLink_param_set_message(
                self.sysid, 1, name.encode("ascii"), float(value), param_type).pack(self.mav))
            if self._wait(lambda: self.param_updates[name] > seen, timeout):
                got = self.params[name]
                if abs(got - value) <= 1e-6 * max(1.0, abs(value)):
                    return got
                raise SetupError(f"the controller kept {name} = {got:g} instead of {value:g}"
                                 f"{self._said_since(start, name)}")
        raise SetupError(f"no PARAM_VALUE for {name} after {attempts} PARAM_SET")

    def command(self, command: int, params: tuple, attempts: int = 4, timeout: float = 1.0) -> int:
        """COMMAND_LONG to the controller; returns the COMMAND_ACK result."""
        for confirmation in range(attempts):
            _, seen = self.acks.get(command, (None, 0))
            p = list(params) + [0.0] * (7 - len(params))
            self.link.send(mavlink.MAVLink_command_long_message(
                self.sysid, 1, command, confirmation, *p).pack(self.mav))
            if self._wait(lambda: self.acks.get(command, (None, 0))[1] > seen, timeout):
                return self.acks[command][0]
        raise SetupError(f"no COMMAND_ACK for command {command} after {attempts} tries")

    def stop_streams(self, msg_ids) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL -1 (off) for each stream in ``msg_ids``."""
        for msg_id in msg_ids:
            result = self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (float(msg_id), -1.0))
            if result != mavlink.MAV_RESULT_ACCEPTED:
                raise SetupError(f"the controller refused to stop stream {msg_id} (MAV_RESULT {result})")

    def request_params(self) -> None:
        """PARAM_REQUEST_LIST: every PARAM_VALUE lands in ``params`` (cleared first)."""
        self.params.clear()
        self.link.send(mavlink.MAVLink_param_request_list_message(self.sysid, 1).pack(self.mav))

    def arm(self, arm: bool = True) -> None:
        start = len(self.texts)
        result = self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1.0 if arm else 0.0,))
        if result != mavlink.MAV_RESULT_ACCEPTED:
            name = mavlink.enums["MAV_RESULT"][result].name if result in mavlink.enums["MAV_RESULT"] else result
            raise SetupError(f"the controller refused to {'arm' if arm else 'disarm'} ({name})"
                             f"{self._said_since(start)}")
