"""Obstacles end to end over real UDP on loopback: homing-sitl --spawn-controller uploads them as the real
controller's fence (the mission protocol, before arming), judges every plant step against them, and
homing-eval --plan gives the same verdict in-process. With avoidance off (FTC_OA_EN = 0) the vehicle
flies the straight line into a zone and the controller says FENCE BREACH; with it on (the default) the
controller flies round a pier to the point. Short missions from close to the zone; every wait is bounded."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from repo import ROOT

from firmware_py.fence import Fence, PolygonZone
from firmware_py.geo import DEFAULT_ORIGIN, Origin, to_geodetic
from firmware_py.plan_file import Plan, RallyPoint, plan_to_json, to_geo_fence

pytestmark = pytest.mark.sitl

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
#: From 30 m north, heading south to the point at the origin: the law's loops stay within 3 m of the line.
MISSION = ("--x0", "30,0,3.14159265", "--duration", "150", "--lambda", "0.05")


def square(cx: float, cy: float, half: float) -> PolygonZone:
    return PolygonZone(((cx - half, cy - half), (cx - half, cy + half), (cx + half, cy + half),
                        (cx + half, cy - half)), False)


def write_plan(path: Path, fence: Fence, rally=()) -> str:
    plan = Plan(fence=to_geo_fence(fence, DEFAULT_ORIGIN),
                rally=tuple(RallyPoint(*to_geodetic(x, y, DEFAULT_ORIGIN)) for x, y in rally))
    path.write_text(json.dumps(plan_to_json(plan)))
    return str(path)


def run(module: str, *args, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=timeout,
                          env=ENV, cwd=ROOT)


def homing_sitl(*args) -> dict:
    proc = run("sim_bridge", "--spawn-controller", *MISSION, *args, "--json")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def homing_eval(*args) -> dict:
    proc = run("sim_bridge.cli.eval", *MISSION, *args, "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_a_zone_on_the_straight_line_is_a_collision_over_udp_and_in_process(tmp_path):
    plan = write_plan(tmp_path / "on.plan", Fence((square(20.0, 0.0, 3.0),)), rally=[(10.0, -20.0)])
    record = homing_sitl("--plan", plan, "--run-dir", str(tmp_path / "run"), "--param", "FTC_OA_EN=0")
    assert record["completed"] and record["steps"] == 1501 and record["unsafe_commands"] == 0
    assert record["fence_uploaded"] is True
    assert record["collisions"] >= 1 and record["min_clearance_m"] < 0
    assert record["first_collision_zone"] == "exclusion polygon 0" and 0 < record["first_collision_s"] < 150
    assert record["fence_breaches_reported"] >= 1  # the controller saw it too (FENCE BREACH)
    log = (Path(record["run_dir"]) / "controller.log").read_text()
    assert "1 polygon(s), 0 circle(s), 1 rally point(s) in force" in log  # the rally point uploaded too
    expected = homing_eval("--plan", plan, "--avoid", "off")
    assert record["collisions"] == expected["collisions"]
    assert record["first_collision_s"] == pytest.approx(expected["first_collision_s"], abs=0.5)
    assert record["min_clearance_m"] == pytest.approx(expected["min_clearance_m"], abs=0.05)


def test_a_plan_elsewhere_is_flown_in_the_frame_of_origin(tmp_path):
    """A .plan drawn round another harbour (Porto, ~270 km from the default origin): with --origin
    there, its zone is on the straight line, over UDP and in-process; without, it lies far away."""
    porto = Origin(41.1450, -8.6700, 0.0)
    plan = Plan(fence=to_geo_fence(Fence((square(20.0, 0.0, 3.0),)), porto))
    path = tmp_path / "porto.plan"
    path.write_text(json.dumps(plan_to_json(plan)))
    where = ("--origin", f"{porto.lat_deg},{porto.lon_deg}")
    record = homing_sitl("--plan", str(path), *where, "--run-dir", str(tmp_path / "run"), "--param", "FTC_OA_EN=0")
    assert record["completed"] and record["fence_uploaded"] is True and record["collisions"] >= 1
    expected = homing_eval("--plan", str(path), *where, "--avoid", "off")
    assert record["first_collision_s"] == pytest.approx(expected["first_collision_s"], abs=0.5)
    elsewhere = homing_eval("--plan", str(path), "--avoid", "off")  # the default origin: 270 km away
    assert elsewhere["collisions"] == 0 and elsewhere["min_clearance_m"] > 100_000.0


def test_a_zone_off_the_path_from_a_scenario_file_is_cleared(tmp_path):
    scenario = tmp_path / "off.yaml"
    scenario.write_text("obstacles:\n  frame: local\n  polygons:\n"
                        "    - vertices: [[17, 17], [17, 23], [23, 23], [23, 17]]\n")
    record = homing_sitl("--scenario", str(scenario), "--run-dir", str(tmp_path / "run"))
    assert record["completed"] and record["fence_uploaded"] is True
    assert record["collisions"] == 0 and record["first_collision_s"] is None
    assert record["min_clearance_m"] > 10.0
    assert record["fence_breaches_reported"] == 0
    open_water = homing_sitl("--run-dir", str(tmp_path / "open"))
    assert "collisions" not in open_water and "min_clearance_m" not in open_water
    assert open_water["j_ise"] == pytest.approx(record["j_ise"], rel=1e-6)


def test_a_fence_the_controller_refuses_is_a_setup_error_naming_the_result(tmp_path):
    plan = write_plan(tmp_path / "home.plan", Fence((square(0.0, 0.0, 3.0),)))  # the recovery point inside
    proc = run("sim_bridge", "--spawn-controller", *MISSION, "--plan", plan, "--run-dir", str(tmp_path / "run"),
               "--quiet")
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "refused the fence upload (MAV_MISSION_ERROR)" in lines[0], lines
    assert "recovery point" in lines[0]
    refused = run("sim_bridge.cli.eval", *MISSION, "--plan", plan)
    assert refused.returncode == 2 and "recovery point (x=0.0 m, y=0.0 m) is inside exclusion polygon 0" in refused.stderr


def test_the_controller_learns_a_pier_by_upload_and_flies_round_it_to_the_point(tmp_path):
    """A 40 m pier across the line, 14-18 m from the point: the straight line goes through it; the
    controller's route (2 corners, FTC_OA_MARGIN from the pier) does not, and arrives."""
    pier = PolygonZone(((14.0, -20.0), (18.0, -20.0), (18.0, 20.0), (14.0, 20.0)), False)
    plan = write_plan(tmp_path / "pier.plan", Fence((pier,)))
    mission = ("--x0", "40,0,3.14159265", "--duration", "1100")
    record = homing_sitl("--plan", plan, *mission, "--run-dir", str(tmp_path / "run"))
    assert record["completed"] and record["fence_uploaded"] is True and record["unsafe_commands"] == 0
    assert record["collisions"] == 0 and record["min_clearance_m"] > 0
    assert record["t_reach_s"] is not None and record["fence_breaches_reported"] == 0
    log = (Path(record["run_dir"]) / "controller.log").read_text()
    assert "Route to the recovery point: 2 corner(s)" in log
    expected = homing_eval("--plan", plan, *mission)  # the same avoidance in-process
    assert expected["collisions"] == 0 and expected["avoidance"]["said"][0][2] in log
    # the upload carries the pier in degE7 (about 1 cm), the .plan in full degrees: the corners move by
    # that much, and the loops' phase with them
    assert record["t_reach_s"] == pytest.approx(expected["t_reach_s"], rel=0.05)
    assert record["min_clearance_m"] == pytest.approx(expected["min_clearance_m"], abs=1.0)
    straight = homing_eval("--plan", plan, *mission, "--avoid", "off")
    assert straight["collisions"] >= 1  # the route is what kept it out


def test_the_battery_policy_takes_a_rally_point_as_its_pickup_over_udp_as_in_process(tmp_path):
    """chi0w on 25 kJ with T_f 300 s: the recovery point 99 m off is out of reach, a rally point 30 m
    off, uploaded, is not. The real controller's battery policy takes it as its pickup (STATUSTEXT,
    POSITION_TARGET_GLOBAL_INT), homes to it, and homing-eval --plan flies the same in-process."""
    rally = (70.0, 40.0)
    plan = write_plan(tmp_path / "rally.plan", Fence(), rally=[rally])
    mission = ("--x0", "chi0w", "--lambda", "auto", "--battery-energy", "25000", "--duration", "300",
               "--reach-radius", "3")
    proc = run("sim_bridge", "--spawn-controller", *mission, "--plan", plan, "--run-dir", str(tmp_path / "run"),
               "--json", "--no-plot")
    assert proc.returncode == 0, proc.stderr[-3000:]
    record = json.loads(proc.stdout)
    assert record["completed"] and record["unsafe_commands"] == 0
    log = (Path(record["run_dir"]) / "controller.log").read_text()
    said = [line for line in log.splitlines() if "Pickup: rally point 1, predicted" in line]
    assert len(said) == 1, log[-3000:]
    expected = json.loads(run("sim_bridge.cli.eval", *mission, "--plan", plan, "--json").stdout)
    assert expected["avoidance"]["pickup"] == pytest.approx(list(rally), abs=0.01)
    assert any("Pickup: rally point 1" in text for _, _, text in expected["avoidance"]["said"])
    # both head for the rally point, 99 m from the recovery point at the start and 81 m where it stands
    assert record["final_distance_m"] == pytest.approx(expected["final_distance_m"], abs=1.0)
    assert 75.0 < record["final_distance_m"] < 95.0
    straight = json.loads(run("sim_bridge.cli.eval", *mission, "--json").stdout)  # no rally point
    assert straight["final_distance_m"] < 75.0  # it would have headed for the recovery point
