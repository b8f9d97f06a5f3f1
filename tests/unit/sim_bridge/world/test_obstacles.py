"""The obstacles and the collision judge (sim_bridge.world.obstacles), and homing-eval flying with them."""

from __future__ import annotations

import json
import math

import pytest

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.fence import CircleZone, Fence, FenceError, PolygonZone
from firmware_py.geo import DEFAULT_ORIGIN, Origin
from firmware_py.model.plant import Scenario
from firmware_py.plan_file import (
    GeoFence,
    Plan,
    RallyPoint,
    plan_to_json,
    to_geo_fence,
    to_local_fence,
)
from sim_bridge.cli import eval as eval_cli
from sim_bridge.eval.evaluator import simulate
from sim_bridge.world.obstacles import CollisionJudge, obstacles_of


def square(cx: float, cy: float, half: float, inclusion: bool = False) -> PolygonZone:
    return PolygonZone(((cx - half, cy - half), (cx - half, cy + half), (cx + half, cy + half),
                        (cx + half, cy - half)), inclusion)


KEEP_OUT = Fence((square(20.0, 0.0, 3.0),))  # 17..23 m north, -3..3 m east


# --- the judge -------------------------------------------------------------------------------------

def test_each_entry_into_a_keep_out_zone_is_one_collision_and_the_first_is_timed():
    judge = CollisionJudge(KEEP_OUT)
    path = [(0.0, 30.0), (1.0, 24.0), (2.0, 22.0), (3.0, 20.0), (4.0, 25.0), (5.0, 21.0), (6.0, 10.0)]
    seen = [judge.observe(t, x, 0.0) for t, x in path]
    assert seen == [False, False, True, True, False, True, False]
    record = judge.record()
    assert record["collisions"] == 2  # in at 2 s, out at 4 s, in again at 5 s
    assert record["first_collision_s"] == 2.0 and record["first_collision_zone"] == "exclusion polygon 0"
    assert record["collision_samples"] == 3
    assert record["min_clearance_m"] == pytest.approx(-3.0)  # at the centre, 3 m from every side
    assert record["obstacle_zones"] == 1


def test_clearance_is_the_least_distance_to_a_boundary_over_the_run():
    judge = CollisionJudge(KEEP_OUT)
    for t, (x, y) in enumerate([(30.0, 0.0), (20.0, 10.0), (26.0, 7.0), (0.0, 0.0)]):
        judge.observe(float(t), x, y)
    record = judge.record()
    assert record["collisions"] == 0 and record["first_collision_s"] is None
    assert record["first_collision_zone"] is None
    assert record["min_clearance_m"] == pytest.approx(5.0)  # (26, 7) is 3 m north, 4 m east of a corner


def test_a_keep_out_boundary_is_a_collision_a_keep_in_boundary_is_not():
    out = CollisionJudge(KEEP_OUT)
    assert out.observe(0.0, 17.0, 1.0)  # on the south side of the keep-out square
    keep_in = CollisionJudge(Fence(circles=(CircleZone((0.0, 0.0), 10.0, True),)))
    assert not keep_in.observe(0.0, 10.0, 0.0)  # on the keep-in circle
    assert keep_in.record()["min_clearance_m"] == 0.0
    assert keep_in.observe(1.0, 12.0, 0.0)  # outside it
    record = keep_in.record()
    assert record["collisions"] == 1 and record["first_collision_zone"] == "inclusion circle 0"
    assert record["min_clearance_m"] == pytest.approx(-2.0)


def test_a_start_inside_a_zone_is_a_collision_at_once():
    judge = CollisionJudge(KEEP_OUT)
    judge.observe(0.0, 20.0, 0.0)
    judge.observe(0.1, 20.5, 0.0)
    assert judge.record()["collisions"] == 1 and judge.record()["first_collision_s"] == 0.0


def test_a_plan_without_zones_never_collides_and_has_no_clearance():
    judge = CollisionJudge(Fence())
    assert not judge.observe(0.0, 1e6, -1e6)
    assert judge.record()["min_clearance_m"] is None and judge.record()["obstacle_zones"] == 0


def test_zones_the_flight_code_would_refuse_are_refused():
    with pytest.raises(FenceError, match="polygon 0"):
        CollisionJudge(Fence((PolygonZone(((0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)), False),)))


# --- the obstacles in both frames ------------------------------------------------------------------

def test_local_obstacles_are_the_truth_and_their_plan_is_the_same_zones_in_degrees():
    origin = Origin(38.0, -9.0)
    fence = Fence((square(20.0, 0.0, 3.0),), (CircleZone((-40.0, 15.0), 6.0, True),))
    obstacles = obstacles_of(fence, origin, "test")
    assert obstacles.fence is fence and obstacles.plan.rally == ()
    back = to_local_fence(obstacles.plan.fence, origin)
    for (x, y), (bx, by) in zip(fence.polygons[0].vertices, back.polygons[0].vertices):
        assert (bx, by) == pytest.approx((x, y), abs=1e-6)
    assert back.circles[0].centre == pytest.approx((-40.0, 15.0), abs=1e-6)
    assert back.circles[0].inclusion and back.circles[0].radius == 6.0


def test_a_plan_is_judged_in_the_local_frame_at_the_origin_and_keeps_its_rally_points():
    geo = to_geo_fence(KEEP_OUT, DEFAULT_ORIGIN)
    plan = Plan(fence=geo, rally=(RallyPoint(38.7, -9.2, 0.0),))
    obstacles = obstacles_of(plan, DEFAULT_ORIGIN, "plan")
    assert obstacles.plan is plan
    judge = obstacles.judge()
    assert judge.observe(0.0, 20.0, 0.0) and not judge.observe(1.0, 16.9, 0.0)
    assert obstacles_of(geo, DEFAULT_ORIGIN, "geo").plan == Plan(fence=geo)
    assert isinstance(obstacles_of(geo, DEFAULT_ORIGIN, "geo").plan.fence, GeoFence)


# --- homing-eval with the judge --------------------------------------------------------------------

SCENARIO = Scenario(x0=(30.0, 0.0, math.pi, 0.0, 0.0, 0.0), duration=150.0)


def law():
    return load_table(default_table_path()).law(0.05, failed_side=SCENARIO.failed_side)


def test_the_judge_sees_every_sample_and_leaves_the_run_as_it_was():
    judge = CollisionJudge(KEEP_OUT)
    judged = simulate(law(), SCENARIO, 0.05, record=True, collisions=judge)
    plain = simulate(law(), SCENARIO, 0.05, record=True)
    assert judged.summary() == plain.summary()
    assert judge.samples == SCENARIO.steps + 1 == len(plain.trajectory)
    # the verdicts are the samples' own: the judge's count is the trajectory's entries into the square
    inside = [17.0 <= s.x_m <= 23.0 and -3.0 <= s.y_m <= 3.0 for s in plain.trajectory]
    entries = sum(now and not before for before, now in zip([False, *inside], inside))
    assert entries >= 1 and judge.collisions == entries
    first = next(s.t_s for s, now in zip(plain.trajectory, inside) if now)
    assert judge.first_collision_s == first


def write_plan(path, fence: Fence, rally=()) -> str:
    path.write_text(json.dumps(plan_to_json(Plan(fence=to_geo_fence(fence, DEFAULT_ORIGIN), rally=rally))))
    return str(path)


ARGS = ["--x0", "30,0,3.14159265", "--duration", "150", "--lambda", "0.05", "--json"]


def test_homing_eval_reports_collisions_only_with_a_plan(tmp_path, capsys):
    """With avoidance off (the straight line): the judge's verdicts, the flight itself unchanged."""
    assert eval_cli.main(ARGS) == 0
    open_water = json.loads(capsys.readouterr().out)
    assert not {"collisions", "min_clearance_m", "first_collision_s"} & set(open_water)
    assert eval_cli.main([*ARGS, "--avoid", "off", "--plan", write_plan(tmp_path / "on.plan", KEEP_OUT)]) == 0
    on_path = json.loads(capsys.readouterr().out)
    assert on_path["collisions"] >= 1 and on_path["min_clearance_m"] < 0
    assert 0 < on_path["first_collision_s"] < 150 and on_path["first_collision_zone"] == "exclusion polygon 0"
    off_plan = write_plan(tmp_path / "off.plan", Fence((square(20.0, 20.0, 3.0),)))
    assert eval_cli.main([*ARGS, "--avoid", "off", "--plan", off_plan]) == 0
    off_path = json.loads(capsys.readouterr().out)
    assert off_path["collisions"] == 0 and off_path["min_clearance_m"] > 10.0
    costs = ("j_ise", "j_e", "t_reach_s", "final_distance_m")
    assert all(open_water[k] == on_path[k] == off_path[k] for k in costs)  # the straight line, judged
    assert eval_cli.main([*ARGS, "--plan", str(tmp_path / "on.plan")]) == 0  # avoidance on (the default)
    avoided = json.loads(capsys.readouterr().out)
    assert avoided["collisions"] == 0 and avoided["avoidance"]["replans"] >= 1
    assert eval_cli.main(ARGS[:-1] + ["--plan", str(tmp_path / "on.plan")]) == 0
    assert "obstacles" in capsys.readouterr().out


@pytest.mark.parametrize("fence, rally, fragment", [
    (Fence((square(0.0, 0.0, 3.0),)), (),
     "fence refused: the recovery point (x=0.0 m, y=0.0 m) is inside exclusion polygon 0"),
    (Fence((square(20.0, 0.0, 3.0),)), ((20.0, 0.0),), "fence refused: rally point 0"),
    (Fence(circles=(CircleZone((100.0, 100.0), 5.0, True),)), (), "outside inclusion circle 0"),
])
def test_homing_eval_refuses_a_fence_as_the_service_does_in_one_line(tmp_path, capsys, fence, rally, fragment):
    from firmware_py.geo import to_geodetic
    points = tuple(RallyPoint(*to_geodetic(x, y, DEFAULT_ORIGIN)) for x, y in rally)
    path = write_plan(tmp_path / "bad.plan", fence, points)
    with pytest.raises(SystemExit) as stop:
        eval_cli.main([*ARGS, "--plan", path])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"homing-eval: error: {path}: ") and fragment in err, err


def test_homing_eval_names_a_plan_file_it_cannot_use(tmp_path, capsys):
    path = tmp_path / "broken.plan"
    path.write_text('{"fileType": "Plan", "geoFence": {"version": 2, "polygons": [{"inclusion": false, '
                    '"polygon": [[38.69, -9.22], [38.70, -9.22]]}]}}')
    with pytest.raises(SystemExit):
        eval_cli.main([*ARGS, "--plan", str(path)])
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "polygon 0" in err and "3" in err, err
    with pytest.raises(SystemExit):
        eval_cli.main([*ARGS, "--plan", str(tmp_path / "missing.plan")])
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.plan" in err and "cannot read" in err, err
