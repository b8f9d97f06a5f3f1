"""One control step over UDP: a lockstep flight of homing-sitl with the spawned controller (ideal
navigation, a pier uploaded as the fence before arming) commands, every step, to the bit, what the
controller core commands in-process when it is fed what the SITL sent, read back from the flight's tlog
(the parameters, the fence's items, the arming, every BATTERY_STATUS and ODOMETRY, as float32 on the
wire); and, the fence given to homing-eval in the degrees its upload carries, its J_ISE and J_E are
homing-eval's within 0.5 % (the wire's float32 moves the flight by that much, no more)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from helpers_core import TABLE
from pymavlink import mavutil
from repo import ROOT

from firmware_py import law_selector
from firmware_py.controller import Controller
from firmware_py.fence import Fence, PolygonZone
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.mission import FENCE, RALLY, fence_of, item_of, rally_of
from firmware_py.mavlink.plant import Plant
from firmware_py.mavlink.units import battery_report_si, deg_e7, from_deg_e7, odometry_si
from firmware_py.params import ParamStore
from firmware_py.plan_file import GeoFence, GeoPolygon, Plan, plan_to_json, to_geo_fence
from firmware_py.service.param_registry import registry

pytestmark = pytest.mark.sitl

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
#: A 40 m pier across the line, 14-18 m from the point: a route with two corners round it.
PIER = Fence((PolygonZone(((14.0, -20.0), (18.0, -20.0), (18.0, 20.0), (14.0, 20.0)), False),))
MISSION = ("--x0", "40,0,3.14159265", "--duration", "1100", "--lambda", "0.05")


class Capture:
    def __init__(self):
        self.frames: list[bytes] = []

    def write(self, buf) -> None:
        self.frames.append(bytes(buf))


def run(module: str, *args) -> dict:
    proc = subprocess.run([sys.executable, "-m", module, *MISSION, *args, "--json"], capture_output=True, text=True,
                          timeout=300, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def replay(tlog: Path) -> tuple[int, list[int]]:
    """The controller core fed, in the tlog's order, what the SITL and its ground station sent (PARAM_SET,
    the uploads, the arming, BATTERY_STATUS, ODOMETRY), its replies encoded by the MAVLink adapter: (the
    replies compared, the numbers of those that differ from the flight's HIL_ACTUATOR_CONTROLS)."""
    core = Controller(ParamStore(registry(), law_selector.param_fixups(TABLE)), TABLE, 0.05, DEFAULT_ORIGIN)
    wire = mavlink.MAVLink(Capture(), srcSystem=1, srcComponent=191)
    adapter = Plant(SimpleNamespace(mav=wire), core, vehicle_sysid=1)
    decoder = mavlink.MAVLink(None)
    uploads: dict[int, dict[int, object]] = {FENCE: {}, RALLY: {}}
    expected: list[tuple[int, list[float]]] = []  # (time_usec, controls) of the replies owed, in order
    compared, differing = 0, []
    log = mavutil.mavlink_connection(str(tlog))
    while (msg := log.recv_match()) is not None:
        kind = msg.get_type()
        if kind == "PARAM_SET":
            assert core.set_param(msg.param_id, msg.param_value)
        elif kind == "MISSION_ITEM_INT":
            uploads[msg.mission_type][msg.seq] = item_of(msg)
        elif kind == "MISSION_ACK" and msg.type == mavlink.MAV_MISSION_ACCEPTED and uploads.get(msg.mission_type):
            items = [item for _, item in sorted(uploads[msg.mission_type].items())]
            geofence = core.geofence
            core.replace_plan(geofence.with_fence(fence_of(items)) if msg.mission_type == FENCE
                              else geofence.with_rally(rally_of(items)))
            uploads[msg.mission_type] = {}
        elif kind == "COMMAND_LONG" and msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            now = core.clock or 0.0
            assert (core.arm(now) if msg.param1 == 1.0 else core.disarm(now)) == "ACCEPTED"
        elif kind == "BATTERY_STATUS":
            core.on_input(battery_report_si(msg), core.clock or 0.0)
        elif kind == "ODOMETRY":
            out = core.lockstep(odometry_si(msg))
            adapter.odometry_time_usec = msg.time_usec
            adapter.reply(out, core.modes.armed, core.params)
            sent = decoder.decode(bytearray(wire.file.frames.pop()))
            expected.append((sent.time_usec, list(sent.controls)))
        elif kind == "HIL_ACTUATOR_CONTROLS" and msg.flags & mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP:
            stamp, controls = expected.pop(0)
            assert stamp == msg.time_usec, f"reply {compared}: for {msg.time_usec} us, expected one for {stamp} us"
            if list(msg.controls) != controls:
                differing.append(compared)
            compared += 1
    return compared, differing


def test_a_lockstep_flight_over_udp_commands_what_the_controller_core_does_fed_what_the_sitl_sent(tmp_path):
    # the pier in the degrees its upload carries (degE7, read back the controller's way), so that
    # homing-eval's fence is the controller's to the bit
    def as_uploaded(lat_lon):
        return tuple(from_deg_e7(deg_e7(value)) for value in lat_lon)
    geo = to_geo_fence(PIER, DEFAULT_ORIGIN)
    uploaded = GeoFence(tuple(GeoPolygon(tuple(as_uploaded(v) for v in p.vertices), p.inclusion) for p in geo.polygons))
    plan = tmp_path / "pier.plan"
    plan.write_text(json.dumps(plan_to_json(Plan(fence=uploaded))))
    flight = run("sim_bridge", "--spawn-controller", "--plan", str(plan), "--run-dir", str(tmp_path / "run"),
                 "--no-plot")
    assert flight["completed"] and flight["fence_uploaded"] and flight["replies_missed"] == 0
    assert flight["collisions"] == 0 and flight["t_reach_s"] is not None  # round the pier to the point
    compared, differing = replay(Path(flight["tlog"]))
    assert compared >= flight["steps"] and not differing, \
        f"{len(differing)} of {compared} replies differ, the first the {differing[0]}th"
    expected = run("sim_bridge.cli.eval", "--plan", str(plan))
    assert flight["j_ise"] == pytest.approx(expected["j_ise"], rel=0.005)
    assert flight["j_e"] == pytest.approx(expected["j_e"], rel=0.005)
