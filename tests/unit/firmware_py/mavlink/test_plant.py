"""firmware_py.mavlink.plant's HIL_ACTUATOR_CONTROLS: the step's actuator command encoded as it is, behind
the adapter's own interlock: the failed thruster's channel (as FTC_FAIL_SIDE names it) is 0, and both are
0 unless armed in a driving mode, whatever the command says."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.plant import Plant
from firmware_py.modes import Mode
from firmware_py.side import Side
from firmware_py.step import ControlOutput


class Capture:
    def __init__(self):
        self.frames: list[bytes] = []

    def write(self, buf) -> None:
        self.frames.append(bytes(buf))


class Params(dict):
    def enum(self, name):
        assert name == "FTC_FAIL_SIDE"
        return Side(self[name])


def sent(out: ControlOutput, armed: bool, failed: Side) -> list[float]:
    """The controls of the one HIL_ACTUATOR_CONTROLS the adapter sends for ``out``."""
    mav = mavlink.MAVLink(Capture(), srcSystem=1, srcComponent=191)
    plant = Plant(SimpleNamespace(mav=mav), core=None, vehicle_sysid=1)
    plant.reply(out, armed, Params(FTC_FAIL_SIDE=int(failed), FTC_SAT_MIN=-60.0, FTC_SAT_MAX=60.0))
    (frame,) = mav.file.frames
    decoder = mavlink.MAVLink(None)
    return list(decoder.decode(bytearray(frame)).controls)


def command(mode: Mode, a_port: float, a_stbd: float, channel: int) -> ControlOutput:
    return ControlOutput(12.3, mode, a_port, a_stbd, 0.5, 0.1, 40.0, channel, (-60.0, 60.0))


@pytest.mark.parametrize("failed", list(Side))
def test_the_working_thruster_s_command_is_encoded_as_it_is(failed):
    working = failed.working_channel
    out = command(Mode.HOMING, 37.5 if working == 0 else 0.0, 37.5 if working == 1 else 0.0, working)
    assert out.actuator == (working, 0.375)
    controls = sent(out, True, failed)
    assert controls[working] == pytest.approx(0.375) and controls[1 - working] == 0.0 and not any(controls[2:])


@pytest.mark.parametrize("failed", list(Side))
def test_a_command_on_the_failed_channel_or_outside_a_driving_mode_is_sent_as_zero(failed):
    working = failed.working_channel
    # on the failed thruster's channel, in HOMING, armed: the failed channel stays 0, and so does the other
    wrong_channel = command(Mode.HOMING, 50.0, 50.0, 1 - working)
    assert wrong_channel.actuator.fraction == 0.5
    assert sent(wrong_channel, True, failed)[:2] == [0.0, 0.0]
    # on the working channel, but in a mode that does not drive, or disarmed: 0
    for mode in (Mode.STANDBY, Mode.NAV_FAILSAFE, Mode.HOLD, Mode.FAULT):
        assert sent(command(mode, 50.0, 50.0, working), True, failed)[:2] == [0.0, 0.0], mode
    assert sent(command(Mode.HOMING, 50.0, 50.0, working), False, failed)[:2] == [0.0, 0.0]
    # both rules broken at once
    assert sent(command(Mode.NAV_FAILSAFE, 60.0, 60.0, 1 - working), True, failed)[:2] == [0.0, 0.0]
