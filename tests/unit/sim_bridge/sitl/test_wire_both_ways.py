"""The two sides of the wire, kept apart on purpose: what the SITL plant encodes
(sim_bridge.sitl.mavlink_io) the flight code decodes to the same SI values
(firmware_py.mavlink.units), and the other way round, to the wire's precision."""

from __future__ import annotations

import math
import random
import struct

import pytest

from firmware_py.mavlink import units
from firmware_py.mavlink.dialect import mavlink as fw_mavlink
from firmware_py.model.battery import BatteryStatus, ChargeState
from firmware_py.side import Side
from firmware_py.step import thrust_fraction
from sim_bridge.sitl import mavlink_io as sitl


def f32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", value))[0]


def decoded(frame: bytes):
    parser = fw_mavlink.MAVLink(None)
    return parser.decode(bytearray(frame))


@pytest.mark.parametrize("seed", range(5))
def test_the_plants_odometry_is_the_controllers_navigation_sample(seed):
    rng = random.Random(seed)
    encoder = sitl.OdometryEncoder(sitl.new_mavlink(1, sitl.PLANT_COMPONENT))
    for _ in range(200):
        t_us = rng.randrange(0, 2**40)
        x, y = rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4)
        psi, u, v, r = rng.uniform(-20, 20), rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1)
        odo = units.odometry_si(decoded(encoder.pack(t_us, x, y, psi, u, v, r)))
        assert odo.t == units.from_usec(t_us) == sitl.from_usec(t_us)
        assert (odo.frame, odo.child_frame) == ("LOCAL_NED", "BODY_FRD")
        assert (odo.x, odo.y, odo.u, odo.v, odo.r) == (f32(x), f32(y), f32(u), f32(v), f32(r))
        assert math.remainder(odo.psi - psi, 2 * math.pi) == pytest.approx(0.0, abs=2e-7)


def test_the_plants_battery_status_is_the_controllers_battery():
    mav = sitl.new_mavlink(1, sitl.PLANT_COMPONENT)
    for voltage, current, charge, energy, fraction in ((16.8, 2.5, 0.0, 0.0, 1.0), (15.93, 1.84, 3600.0, 12345.0, 0.62),
                                                       (15.2, 0.0, 7200.0, 46000.0, 0.0)):
        status = BatteryStatus(voltage, current, charge, energy, fraction, 100.0, ChargeState.OK, False)
        b = units.battery_report_si(decoded(sitl.battery_status(mav, status)))
        assert b.voltage == pytest.approx(voltage, abs=0.0005)  # mV
        assert b.current == pytest.approx(current, abs=0.005)  # cA
        assert b.charge_consumed == pytest.approx(charge, abs=1.8)  # mAh
        assert b.energy_consumed == pytest.approx(energy, abs=50.0)  # hJ
        assert b.remaining == pytest.approx(fraction, abs=0.005)  # %


@pytest.mark.parametrize("side", list(Side))
def test_the_controllers_thruster_command_is_what_the_plants_driver_takes(side):
    """The controller's HIL_ACTUATOR_CONTROLS (the step's actuator command, firmware_py.step.thrust_fraction,
    as firmware_py.mavlink.plant encodes it) read back by the SITL's driver (sitl.from_control and its fast
    decoder) is the command."""
    mav = fw_mavlink.MAVLink(None, 1, 1)
    for command in (-60.0, -12.5, 0.0, 0.3, 37.25, 60.0):
        controls = [0.0] * 16
        controls[side.working_channel] = thrust_fraction(command, -60.0, 60.0)
        frame = bytes(fw_mavlink.MAVLink_hil_actuator_controls_message(123456, controls, 129, 1).pack(mav))
        sysid, stamp, port, stbd, mode, flags = sitl.fast_actuators(frame)
        assert (sysid, stamp, mode, flags) == (1, 123456, 129, 1)
        working = port if side.working_channel == 0 else stbd
        assert sitl.from_control(working) == pytest.approx(command, abs=1e-5)
        assert sitl.from_control(stbd if side.working_channel == 0 else port) == 0.0
