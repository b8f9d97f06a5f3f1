"""Who the controller is on every link: its component id, the mode flags it reports
(HEARTBEAT.base_mode, HIL_ACTUATOR_CONTROLS.mode), the number and standard mode of each
of its modes on the wire, and its HEARTBEAT.

Custom-mode numbers: stock ground stations read HEARTBEAT.custom_mode through a table of
their own, and for MAV_TYPE_SUBMARINE with MAV_AUTOPILOT_GENERIC none of them knows ours.
pymavlink and MAVProxy use ArduSub's table (0-4, 7, 9, 16, 19: 1 is ACRO, 2 ALT_HOLD ...);
MAVSDK reads the number in PX4's layout (main mode in bits 16-23, sub mode in bits 24-31);
QGroundControl shows the names of AVAILABLE_MODES (the standard modes protocol). So every
number is outside ArduSub's table, and in PX4's layout it is the nearest PX4 mode or one
that MAVSDK reports as UNKNOWN: STANDBY = AUTO/READY, HOMING = AUTO/RTL, HOLD = AUTO/LOITER,
NAV_FAILSAFE and FAULT = AUTO with sub modes PX4 does not define.
"""

from __future__ import annotations

import math

from firmware_py.mavlink.dialect import mavlink
from firmware_py.modes import Mode

COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1  # 1
CUSTOM_MODE_FLAG = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
#: MAV_STATE of each MODE_STATUS name (firmware_py.modes).
MAV_STATE = {
    "STANDBY": mavlink.MAV_STATE_STANDBY,
    "ACTIVE": mavlink.MAV_STATE_ACTIVE,
    "CRITICAL": mavlink.MAV_STATE_CRITICAL,
    "EMERGENCY": mavlink.MAV_STATE_EMERGENCY,
}

_PX4_AUTO = 4  # PX4_CUSTOM_MAIN_MODE_AUTO


def _px4_layout(main: int, sub: int) -> int:
    return (main << 16) | (sub << 24)


#: HEARTBEAT.custom_mode of each mode (see the module's text).
CUSTOM_MODE = {
    Mode.STANDBY: _px4_layout(_PX4_AUTO, 1),  # PX4 AUTO_READY: 17039360
    Mode.HOMING: _px4_layout(_PX4_AUTO, 5),  # PX4 AUTO_RTL: 84148224
    Mode.NAV_FAILSAFE: _px4_layout(_PX4_AUTO, 10),  # not a PX4 mode: 168034304
    Mode.HOLD: _px4_layout(_PX4_AUTO, 3),  # PX4 AUTO_LOITER: 50593792
    Mode.FAULT: _px4_layout(_PX4_AUTO, 11),  # not a PX4 mode: 184811520
}
MODE_OF_CUSTOM = {number: mode for mode, number in CUSTOM_MODE.items()}
#: MAV_STANDARD_MODE of each mode (CURRENT_MODE, AVAILABLE_MODES, MAV_CMD_DO_SET_STANDARD_MODE).
STANDARD_MODE = {mode: mavlink.MAV_STANDARD_MODE_NON_STANDARD for mode in Mode}
STANDARD_MODE[Mode.HOMING] = mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY
#: Modes an operator may select (the others are entered automatically only).
SELECTABLE = frozenset({Mode.STANDBY, Mode.HOMING})
#: AVAILABLE_MODES, in mode_index order (1-based on the wire).
AVAILABLE = tuple(Mode)


def for_us(sysid: int, target_system: int, target_component: int) -> bool:
    """Whether a message addressed to (target_system, target_component) is for us (0: broadcast)."""
    return target_system in (0, sysid) and target_component in (0, COMPONENT_ID)


def mode_flags(armed: bool) -> int:
    """MAV_MODE_FLAG bits: custom mode enabled, and safety armed when armed."""
    return CUSTOM_MODE_FLAG | (ARMED_FLAG if armed else 0)


def requested_mode(param2: float, param3: float) -> Mode | None:
    """The mode MAV_CMD_DO_SET_MODE asks for (param2 = custom mode), None if not one of ours.
    MAVSDK sends PX4's split form for a GENERIC autopilot (param2 = main, param3 = sub mode)."""
    if not (math.isfinite(param2) and 0 <= param2 < 2**32 and param2 == int(param2)):
        return None
    number = int(param2)
    if number < 1 << 16:  # main mode in param2, sub mode in param3
        sub = param3 if math.isfinite(param3) and 0 <= param3 < 256 and param3 == int(param3) else -1
        number = _px4_layout(number, int(sub)) if sub >= 0 else -1
    return MODE_OF_CUSTOM.get(number)


def send_heartbeat(mav, mode: Mode, armed: bool, status: str) -> None:
    """HEARTBEAT on ``mav`` (a link's MAVLink); ``status``: a MODE_STATUS name (see
    Controller.system_status)."""
    mav.heartbeat_send(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_GENERIC, mode_flags(armed),
                       CUSTOM_MODE[mode], MAV_STATE[status])
