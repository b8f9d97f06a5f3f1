"""The plant link's protocol: navigation and battery input from the vehicle's system
(converted to SI), HIL_ACTUATOR_CONTROLS out: the step's actuator command encoded, behind an
interlock of its own (the failed thruster's channel 0, and 0 unless armed in a driving mode)."""

from __future__ import annotations

from firmware_py.inputs import (
    UNEXPECTED_SYSTEM,
    Attitude,
    Battery,
    LocalPosition,
    Odometry,
)
from firmware_py.mavlink import fast_encode
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.identity import COMPONENT_ID, mode_flags, send_heartbeat
from firmware_py.mavlink.link import UdpLink
from firmware_py.mavlink.units import (
    attitude_si,
    battery_report_si,
    local_position_si,
    odometry_si,
    to_usec,
)
from firmware_py.modes import DRIVING_MODES

#: The conversion of each input message to its one SI input (firmware_py.inputs).
PLANT_INPUTS = {
    mavlink.MAVLINK_MSG_ID_ODOMETRY: odometry_si,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_si,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: attitude_si,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: battery_report_si,
}
#: Messages the plant link acts on (the inputs and the vehicle's HEARTBEAT); every other
#: message id is skipped before it is decoded.
PLANT_MESSAGES = frozenset(PLANT_INPUTS) | {mavlink.MAVLINK_MSG_ID_HEARTBEAT}
_HIL_ACTUATOR_CONTROLS = mavlink.MAVLink_hil_actuator_controls_message


class Plant:
    """Plant side: navigation/battery in, HIL_ACTUATOR_CONTROLS out."""

    def __init__(self, link: UdpLink, core, vehicle_sysid: int) -> None:
        self.link = link
        self.core = core
        self.sysid = vehicle_sysid
        self._controls = [0.0] * 16
        self.odometry_time_usec = 0  # time_usec of the last accepted ODOMETRY

    def accept(self, msg, addr) -> bool:
        """Plant input only from the vehicle's system (not from our own component). With
        FTC_SIGN_PLANT = 1 nothing unsigned gets this far (UdpLink.decode): then only a
        signed message can move the thruster commands' address."""
        header = msg._header
        if header.srcSystem != self.sysid or header.srcComponent == COMPONENT_ID:
            self.core.drop(UNEXPECTED_SYSTEM)
            return False
        self.link.learn_peer(addr)
        return True

    def on_message(self, msg, addr) -> Odometry | LocalPosition | Attitude | Battery | None:
        """The SI input of one message, if it is accepted (None for a HEARTBEAT, which only
        teaches the peer address, and for what is not accepted)."""
        msg_id = msg._header.msgId
        to_si = PLANT_INPUTS.get(msg_id)
        if to_si is None:
            if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
                self.accept(msg, addr)
            return None
        if not self.accept(msg, addr):
            return None
        if msg_id == mavlink.MAVLINK_MSG_ID_ODOMETRY:
            self.odometry_time_usec = msg.time_usec  # echoed by the lockstep reply
        return to_si(msg)

    def send_heartbeat(self) -> None:
        core = self.core
        send_heartbeat(self.link.mav, core.modes.mode, core.modes.armed, core.system_status)

    def send_controls(self, out, armed: bool, now: float, params) -> None:
        """The real-time command of a step at ``now`` (s, controller clock)."""
        self._send_controls(out, armed, to_usec(now), 0, params)

    def reply(self, out, armed: bool, params) -> None:
        """Lockstep: the one reply to the last accepted ODOMETRY (its time_usec echoed as it came)."""
        self._send_controls(out, armed, self.odometry_time_usec, mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
                            params)

    def _send_controls(self, out, armed: bool, time_usec: int, flags: int, params) -> None:
        """``out.actuator`` (firmware_py.step.ActuatorCommand) as it is, on the working channel that
        FTC_FAIL_SIDE names; 0 on the failed one, and 0 on both unless armed in a driving mode, whatever
        the command says."""
        controls = self._controls
        working = params.enum("FTC_FAIL_SIDE").working_channel  # the interlock's own reading
        command = out.actuator
        driving = armed and out.mode in DRIVING_MODES and command.channel == working
        controls[working], controls[1 - working] = command.fraction if driving else 0.0, 0.0
        mav = self.link.mav
        if fast_encode.can_send_fast(mav):  # every step in lockstep: the same bytes, without the message object
            fast_encode.send(mav, _HIL_ACTUATOR_CONTROLS, (time_usec, flags, *controls, mode_flags(armed)))
        else:
            mav.send(_HIL_ACTUATOR_CONTROLS(time_usec, controls, mode_flags(armed), flags))

    def send_zero(self, now: float) -> None:
        """The final command at ``now`` (s): all zero, disarmed flags, not a lockstep reply."""
        self.link.mav.send(_HIL_ACTUATOR_CONTROLS(to_usec(now), [0.0] * 16, mode_flags(False), 0))
