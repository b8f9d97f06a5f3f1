"""Who the controller is on every link: its component id, the mode flags it reports
(HEARTBEAT.base_mode, HIL_ACTUATOR_CONTROLS.mode) and its HEARTBEAT."""

from __future__ import annotations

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


def mode_flags(armed: bool) -> int:
    """MAV_MODE_FLAG bits: custom mode enabled, and safety armed when armed."""
    return CUSTOM_MODE_FLAG | (ARMED_FLAG if armed else 0)


def send_heartbeat(mav, mode: Mode, armed: bool, status: str) -> None:
    """HEARTBEAT on ``mav`` (a link's MAVLink); ``status``: a MODE_STATUS name (see
    Controller.system_status)."""
    mav.heartbeat_send(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_GENERIC, mode_flags(armed), int(mode),
                       MAV_STATE[status])
