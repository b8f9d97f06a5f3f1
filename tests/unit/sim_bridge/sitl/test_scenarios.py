"""SITL scenario files and the command line over them (sim_bridge.sitl.scenarios, sim_bridge.cli.sitl)."""

from __future__ import annotations

import json
import math

import pytest
from repo import ROOT

from firmware_py.fence import CircleZone, Fence, PolygonZone
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
from firmware_py.model.paper import CHI_0W
from firmware_py.plan_file import GeoFence, Plan, plan_to_json
from firmware_py.side import Side
from sim_bridge.cli.common import obstacles_from_args
from sim_bridge.cli.sitl import make_run, parse_args
from sim_bridge.sitl.scenarios import (
    NAMED_SCENARIOS,
    ScenarioFileError,
    load_scenario_file,
    parse_scenario,
    resolve_scenario,
)

# --- scenarios -------------------------------------------------------------------

def test_named_scenarios_are_the_papers_initial_conditions():
    assert set(NAMED_SCENARIOS) == {"chi0w", "A", "B", "C"}
    assert NAMED_SCENARIOS["chi0w"].values["x0"] == CHI_0W
    assert NAMED_SCENARIOS["B"].values["x0"][:3] == (-60.0, -55.0, math.pi / 2)
    assert resolve_scenario("c").values["x0"][:2] == (-30.0, -75.0)


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.yaml")), ids=lambda p: p.name)
def test_example_scenario_files_load(path):
    spec = load_scenario_file(path)
    assert spec.name and spec.source == str(path)
    assert "x0" in spec.values


def test_scenario_file_values_and_relative_coeffs(tmp_path):
    (tmp_path / "tables").mkdir()
    path = tmp_path / "s.yaml"
    path.write_text("name: trial\nx0: [1, 2, 0.5]\ntarget: [3, 4]\nlambda: 0.95\nfailed_side: port\n"
                    "coeffs: tables/t.yaml\nnav_dropout: [100, 5]\nloss_up: 0.1\nseed: 4\n")
    spec = load_scenario_file(path)
    assert spec.name == "trial"
    assert spec.values["x0"] == (1.0, 2.0, 0.5, 0.0, 0.0, 0.0)
    assert spec.values["target"] == (3.0, 4.0) and spec.values["lam"] == 0.95
    assert spec.values["failed_side"] is Side.PORT and spec.values["nav_dropout"] == (100.0, 5.0)
    assert spec.values["coeffs"] == str((tmp_path / "tables" / "t.yaml").resolve())
    assert spec.values["seed"] == 4 and spec.values["loss_up"] == 0.1


@pytest.mark.parametrize("text, key", [
    ("x0: [1, 2]\n", "x0"),
    ("failed_side: left\n", "failed_side"),
    ("duration: -5\n", "duration"),
    ("loss_up: 1.5\n", "loss_up"),
    ("nav_dropout: [5]\n", "nav_dropout"),
    ("seed: 1.5\n", "seed"),
    ("lambda: true\n", "lambda"),
    ("integrater: rk4\n", "integrater"),
    ("schema: other/1\n", "schema"),
    ("- 1\n- 2\n", "top level"),
    ("x0: [1, 2, 3\n", "line"),
    ("obstacles: [1, 2]\n", "obstacles"),
    ("obstacles: {polygons: []}\n", "obstacles.frame"),
    ("obstacles: {frame: ned}\n", "obstacles.frame"),
    ("obstacles: {frame: local, walls: []}\n", "obstacles.walls"),
    ("obstacles: {frame: local, polygons: {vertices: []}}\n", "obstacles.polygons"),
    ("obstacles: {frame: local, polygons: [[1, 2]]}\n", "obstacles.polygons[0]"),
    ("obstacles: {frame: local, polygons: [{vertices: [[0, 0], [1, 0], [1, 1]], inclusion: no_way}]}\n",
     "obstacles.polygons[0].inclusion"),
    ("obstacles: {frame: local, polygons: [{points: [[0, 0], [1, 0], [1, 1]]}]}\n", "obstacles.polygons[0].points"),
    ("obstacles: {frame: local, polygons: [{vertices: 3}]}\n", "obstacles.polygons[0].vertices"),
    ("obstacles: {frame: local, polygons: [{vertices: [[0, 0], [1, 0], [1]]}]}\n",
     "obstacles.polygons[0].vertices[2]"),
    ("obstacles: {frame: local, polygons: [{vertices: [[0, 0], [1, 0]]}]}\n", "obstacles: polygon 0: 2 vertices"),
    ("obstacles: {frame: local, polygons: [{vertices: [[0, 0], [1, 1], [0, 1], [1, 0]]}]}\n",
     "obstacles: polygon 0: self-intersecting"),
    ("obstacles: {frame: local, circles: [{centre: [0, 0]}]}\n", "obstacles.circles[0].radius"),
    ("obstacles: {frame: local, circles: [{centre: [0, 0], radius: -2}]}\n", "obstacles.circles[0].radius"),
    ("obstacles: {frame: local, circles: [{centre: [0, .nan], radius: 2}]}\n", "obstacles.circles[0].centre"),
    ("obstacles: {frame: geodetic, circles: [{centre: [95, 0], radius: 2}]}\n", "obstacles.circles[0].centre"),
    ("plan: f.plan\nobstacles: {frame: local}\n", "plan"),
])
def test_scenario_file_errors_are_one_line_naming_file_and_key(tmp_path, text, key):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioFileError) as error:
        load_scenario_file(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"{path}: {key}")


def test_unknown_scenario_name():
    with pytest.raises(ScenarioFileError, match="named scenarios"):
        resolve_scenario("D")
    with pytest.raises(ScenarioFileError, match="cannot read"):
        resolve_scenario("/nonexistent/x.yaml")


def test_command_line_wins_over_the_scenario_file(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("x0: B\nlambda: 0.95\nduration: 300\nbattery_energy: 46000\n")
    args, _, name = parse_args(["--scenario", str(path), "--lambda", "0.05"])
    assert name == "s" and args.lam == 0.05 and args.duration == 300.0
    assert args.x0[:2] == (-60.0, -55.0) and args.battery_energy == 46000.0
    args, _, name = parse_args(["--x0", "A", "--lambda", "0.5"])
    assert name == "A"
    assert parse_args(["--x0", "1,2,3"])[2] == "custom"
    assert parse_args([])[2] == "chi0w"  # the default scenario


def test_usage_errors_are_one_line(capsys):
    for argv in (["--law", "reference"], ["--scenario", "nowhere"], ["--lambda", "0.33"],
                 ["--plant", "tcp:1:2"], ["--loss-up", "2"]):
        with pytest.raises(SystemExit) as stop:
            make_run(argv)
        assert stop.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "homing-sitl: error:" in err


@pytest.mark.parametrize("argv, field", [
    (["--dt", "4e-7"], "dt must be in [0.001"),  # time_usec rounded to 0: every sample stale, 60 % commanded
    (["--current", "1e300,1e300"], "--current"),
    (["--nav-noise", "1e300"], "--nav-noise"),
    (["--x0", "1e39,0,0"], "--x0"),
    (["--target", "0,-1e12"], "--target"),
    (["--duration", "1e300"], "--duration"),
    (["--battery-energy", "1e300"], "--battery-energy"),
])
def test_values_the_plant_cannot_fly_are_one_line_each(capsys, argv, field):
    """These ran (--dt 4e-7: 191,453 samples dropped as stale while the report
    said replies_missed 0) or ended in an OverflowError traceback."""
    with pytest.raises(SystemExit) as stop:
        make_run(["--x0", "10,0,0", *argv] if argv[0] != "--x0" else argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("homing-sitl: error:") and field in err, err


@pytest.mark.parametrize("text, field", [
    ("reach_radius: 1e300\n", "reach_radius"),
    ("x0: [1.0e+39, 0, 0]\n", "x0"),
    ("dt: 4.0e-7\n", "dt must be in"),
])
def test_a_scenario_file_the_plant_cannot_fly_is_one_line(tmp_path, capsys, text, field):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(SystemExit) as stop:
        make_run(["--scenario", str(path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and field in err, err


def test_a_scenario_file_that_is_not_utf8_names_the_file(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"name: Doca de Pedrou\xe7os\nx0: A\n")
    with pytest.raises(SystemExit) as stop:
        make_run(["--scenario", str(path)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "UTF-8" in err, err


def test_parse_scenario_in_memory():
    spec = parse_scenario({"x0": "A", "lambda": 0.95, "current": [0, -0.0596]})
    assert spec.name == "scenario" and spec.values["lam"] == 0.95
    assert spec.values["x0"][:2] == (-86.0, -19.0) and spec.values["current"] == (0.0, -0.0596)
    with pytest.raises(ScenarioFileError, match="<memory>: target"):
        parse_scenario({"target": "north"})


# --- obstacles ----------------------------------------------------------------------

LOCAL_OBSTACLES = """obstacles:
  frame: local
  polygons:
    - vertices: [[17, -3], [17, 3], [23, 3], [23, -3]]
    - {inclusion: true, vertices: [[-100, -100], [-100, 100], [100, 100], [100, -100]]}
  circles:
    - {centre: [5, 30], radius: 15}
"""


def test_scenario_obstacles_in_local_metres(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("x0: [30, 0, 3.14]\n" + LOCAL_OBSTACLES)
    fence = load_scenario_file(path).values["obstacles"]
    assert isinstance(fence, Fence)
    assert fence.polygons[0] == PolygonZone(((17.0, -3.0), (17.0, 3.0), (23.0, 3.0), (23.0, -3.0)), False)
    assert fence.polygons[1].inclusion and fence.circles == (CircleZone((5.0, 30.0), 15.0, False),)
    args, _, _ = parse_args(["--scenario", str(path)])
    obstacles = obstacles_from_args(args, DEFAULT_ORIGIN)
    assert obstacles.fence == fence  # the truth as written; the upload is its geodetic equivalent
    assert len(obstacles.plan.fence.polygons) == 2 and obstacles.plan.fence.circles[0].radius == 15.0


def test_scenario_obstacles_in_degrees_and_a_plan_file_relative_to_the_scenario(tmp_path):
    lat, lon = to_geodetic(20.0, 0.0, DEFAULT_ORIGIN)
    path = tmp_path / "g.yaml"
    path.write_text(f"obstacles:\n  frame: geodetic\n  circles:\n    - {{centre: [{lat!r}, {lon!r}], radius: 4}}\n")
    zones = load_scenario_file(path).values["obstacles"]
    assert isinstance(zones, GeoFence) and zones.circles[0].centre == (lat, lon)
    args, _, _ = parse_args(["--scenario", str(path)])
    local = obstacles_from_args(args, DEFAULT_ORIGIN).fence
    assert local.circles[0].centre == pytest.approx((20.0, 0.0), abs=1e-6)
    (tmp_path / "zones").mkdir()
    plan = tmp_path / "zones" / "f.plan"
    plan.write_text(json.dumps(plan_to_json(Plan(fence=zones))))
    with_plan = tmp_path / "p.yaml"
    with_plan.write_text("plan: zones/f.plan\n")
    assert load_scenario_file(with_plan).values["plan"] == str(plan.resolve())
    args, _, _ = parse_args(["--scenario", str(with_plan)])
    assert obstacles_from_args(args, DEFAULT_ORIGIN).plan == Plan(fence=zones)
    # --plan on the command line wins over the file's obstacles
    args, _, _ = parse_args(["--scenario", str(tmp_path / "g.yaml"), "--plan", str(plan)])
    assert obstacles_from_args(args, DEFAULT_ORIGIN).source == str(plan)
    assert obstacles_from_args(parse_args([])[0], DEFAULT_ORIGIN) is None  # open water


def test_a_plan_the_plant_cannot_use_is_one_line(tmp_path, capsys):
    plan = tmp_path / "bad.plan"
    plan.write_text('{"fileType": "Plan", "geoFence": {"version": 2, "circles": [{"inclusion": false, '
                    '"circle": {"center": [38.69, -9.22], "radius": 0}}]}}')
    for argv in (["--plan", str(plan)], ["--plan", str(tmp_path / "none.plan")]):
        with pytest.raises(SystemExit) as stop:
            make_run(argv)
        assert stop.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("homing-sitl: error:") and argv[1] in err, err
