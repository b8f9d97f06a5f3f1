"""The ground-station link's commands and modes: COMMAND_LONG and COMMAND_INT (every one addressed
to us gets a COMMAND_ACK; arming, the custom and standard modes, the recovery point, message
requests and intervals, the fence's switch), SET_POSITION_TARGET_LOCAL_NED (the recovery point).
The mission protocol (fence and rally points) is firmware_py.mavlink.mission's."""

from __future__ import annotations

import math
from typing import Callable

from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.identity import (
    AVAILABLE,
    CUSTOM_MODE,
    CUSTOM_MODE_FLAG,
    SELECTABLE,
    STANDARD_MODE,
    for_us,
    requested_mode,
)
from firmware_py.mavlink.telemetry import HEARTBEAT_INTERVAL, Telemetry
from firmware_py.mavlink.units import (
    INT32_MAX,
    clamp_int,
    from_deg_e7,
    from_usec,
    interval_usec,
)
from firmware_py.modes import Mode

GLOBAL_FRAMES = frozenset({
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
#: What a command handler returns: the MAV_RESULT name (without the prefix) for the COMMAND_ACK,
#: and what to send right after the ACK (None: nothing).
CommandOutcome = tuple[str, Callable[[], None] | None]


def message_id(value: float) -> int | None:
    """A command's message-id parameter (a float): the id if it is a whole number in
    [0, 2^24), else None (33.5 is no message, not 33 nor 34)."""
    if not (math.isfinite(value) and value == int(value) and 0 <= value < 1 << 24):
        return None
    return int(value)


class Commands:
    """The commands of ``core`` on ``mav``; message requests and intervals are ``telemetry``'s."""

    def __init__(self, mav, core, sysid: int, telemetry: Telemetry) -> None:
        self.mav, self.core, self.sysid, self.telemetry = mav, core, sysid, telemetry
        self.now = 0.0  # the controller clock when the message being handled came

    def _ack(self, msg, result: str) -> None:
        header = msg._header
        self.mav.command_ack_send(msg.command, getattr(mavlink, f"MAV_RESULT_{result}"), 0, 0,
                                  header.srcSystem, header.srcComponent)

    def on_command_long(self, msg) -> None:
        if for_us(self.sysid, msg.target_system, msg.target_component):
            self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                                msg.param7), None)

    def on_command_int(self, msg) -> None:
        if for_us(self.sysid, msg.target_system, msg.target_component):
            self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z),
                          msg.frame)

    def _command(self, msg, p, frame: int | None) -> None:
        """COMMAND_LONG/INT (``p``: param1..7, ``frame``: COMMAND_INT's, None for COMMAND_LONG):
        the handler's result is acknowledged, then what it asked to send goes out."""
        handler = self.commands.get(msg.command)
        result, after = ("UNSUPPORTED", None) if handler is None else handler(self, p, frame)
        self._ack(msg, result)
        if after is not None:
            after()

    # Command handlers: (params, frame) -> (MAV_RESULT name, what to send after the ACK or None).

    def cmd_arm_disarm(self, p, frame: int | None) -> CommandOutcome:
        core, now = self.core, self.now
        return (core.arm(now) if p[0] == 1.0 else core.disarm(now) if p[0] == 0.0 else "DENIED"), None

    def cmd_set_mode(self, p, frame: int | None) -> CommandOutcome:
        if not clamp_int(p[0], 0, 255) & CUSTOM_MODE_FLAG:
            self.core.emit("WARNING", f"DO_SET_MODE: only custom modes ({CUSTOM_MODE[Mode.STANDBY]} STANDBY, "
                                      f"{CUSTOM_MODE[Mode.HOMING]} HOMING)")
            return "DENIED", None
        mode = requested_mode(p[1], p[2])
        if mode is None:
            self.core.emit("WARNING", f"DO_SET_MODE: unknown custom mode {p[1]:g}")
            return "DENIED", None
        return self.core.set_mode(int(mode), self.now), None

    def cmd_set_standard_mode(self, p, frame: int | None) -> CommandOutcome:
        """MAV_CMD_DO_SET_STANDARD_MODE: SAFE_RECOVERY is HOMING; no other standard mode is ours."""
        wanted = clamp_int(p[0], -1, 255, -1)
        for mode in SELECTABLE:
            if STANDARD_MODE[mode] == wanted and wanted != mavlink.MAV_STANDARD_MODE_NON_STANDARD:
                return self.core.set_mode(int(mode), self.now), None
        self.core.emit("WARNING", f"DO_SET_STANDARD_MODE: standard mode {p[0]:g} is not supported "
                                  f"({mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY} SAFE_RECOVERY = HOMING)")
        return "DENIED", None

    def cmd_set_home(self, p, frame: int | None) -> CommandOutcome:
        core = self.core
        if p[0] == 1.0:
            return core.set_home_here(self.now), None
        if frame is None:
            return core.set_home_global(p[4], p[5]), None
        if frame in GLOBAL_FRAMES:
            return core.set_home_global(from_deg_e7(p[4]), from_deg_e7(p[5])), None
        core.emit("WARNING", f"DO_SET_HOME: frame {frame} is not a global frame")
        return "DENIED", None

    def cmd_request_message(self, p, frame: int | None) -> CommandOutcome:
        msg_id = message_id(p[0])
        if msg_id == mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES:  # param2: the mode index, 0 = all
            index = clamp_int(p[1], -1, INT32_MAX, -1) if math.isfinite(p[1]) else 0
            if not 0 <= index <= len(AVAILABLE):
                return "DENIED", None
            return "ACCEPTED", lambda: self.telemetry.send_available_modes(index)
        return self._send_on_request(msg_id)

    def cmd_request_protocol_version(self, p, frame: int | None) -> CommandOutcome:
        return "ACCEPTED", self.telemetry.send_protocol_version

    def cmd_request_capabilities(self, p, frame: int | None) -> CommandOutcome:
        return self._send_on_request(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)

    def _send_on_request(self, msg_id: int | None) -> CommandOutcome:
        sender = self.telemetry.senders.get(msg_id)
        return ("ACCEPTED" if sender is not None else "DENIED"), sender

    def cmd_set_message_interval(self, p, frame: int | None) -> CommandOutcome:
        return self._set_interval(p[0], p[1]), None

    def cmd_get_message_interval(self, p, frame: int | None) -> CommandOutcome:
        msg_id = message_id(p[0])
        every = self.telemetry.streams.get(msg_id)
        if every is None and msg_id != mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            return "DENIED", None
        interval = interval_usec(HEARTBEAT_INTERVAL if every is None else every.period)
        return "ACCEPTED", lambda: self.mav.message_interval_send(msg_id, interval)

    def _set_interval(self, msg_id: float, interval_us: float) -> str:
        """p1 = a message id, p2 = -1 (off), 0 (default) or a whole number of us (MESSAGE_INTERVAL's
        int32); anything else (-0.5, 33.5) is DENIED, not rounded into something."""
        stream = message_id(msg_id)
        every = self.telemetry.streams.get(stream)
        if every is None or not (math.isfinite(interval_us) and interval_us == int(interval_us)
                                 and -1 <= interval_us <= INT32_MAX):
            return "DENIED"
        if interval_us == -1:
            every.period = 0.0
        elif interval_us == 0:
            every.period = self.telemetry.DEFAULT_INTERVALS[stream]
        else:
            every.period = from_usec(interval_us)
        every.reset()
        return "ACCEPTED"

    def cmd_fence_enable(self, p, frame: int | None) -> CommandOutcome:
        """MAV_CMD_DO_FENCE_ENABLE: param1 1 on, 0 off (FTC_FENCE_EN); 2 (the floor only) is not ours."""
        if p[0] not in (0.0, 1.0):
            self.core.emit("WARNING", f"DO_FENCE_ENABLE: param1 {p[0]:g} (0 off, 1 on; there is no floor)")
            return "DENIED", None
        return self.core.set_fence_enabled(p[0] == 1.0), None

    def on_set_position_target_local_ned(self, msg) -> None:
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        if msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
            self.core.emit("WARNING", f"SET_POSITION_TARGET_LOCAL_NED: frame {msg.coordinate_frame} is not LOCAL_NED")
            return
        if msg.type_mask & (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE):
            self.core.emit("WARNING", "SET_POSITION_TARGET_LOCAL_NED: x/y ignored by type_mask")
            return
        self.core.set_home(msg.x, msg.y)

    #: COMMAND_LONG/INT handlers by MAV_CMD; any other command is UNSUPPORTED.
    commands = {
        mavlink.MAV_CMD_COMPONENT_ARM_DISARM: cmd_arm_disarm,
        mavlink.MAV_CMD_DO_SET_MODE: cmd_set_mode,
        mavlink.MAV_CMD_DO_SET_STANDARD_MODE: cmd_set_standard_mode,
        mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION: cmd_request_protocol_version,
        mavlink.MAV_CMD_DO_SET_HOME: cmd_set_home,
        mavlink.MAV_CMD_REQUEST_MESSAGE: cmd_request_message,
        mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: cmd_request_capabilities,
        mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: cmd_set_message_interval,
        mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: cmd_get_message_interval,
        mavlink.MAV_CMD_DO_FENCE_ENABLE: cmd_fence_enable,
    }
    handlers = {
        mavlink.MAVLINK_MSG_ID_COMMAND_LONG: on_command_long,
        mavlink.MAVLINK_MSG_ID_COMMAND_INT: on_command_int,
        mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: on_set_position_target_local_ned,
    }
