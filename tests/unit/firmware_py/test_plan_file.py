"""QGroundControl .plan files (firmware_py.plan_file): reading the fence and rally points, the errors
naming file, field and value, writing them back, and the fence between degrees and the local frame."""

import copy
import json
import math

import pytest

from firmware_py.fence import CircleZone, Fence, PolygonZone
from firmware_py.geo import DEFAULT_ORIGIN, Origin
from firmware_py.plan_file import (
    GeoCircle,
    GeoFence,
    GeoPolygon,
    Plan,
    PlanError,
    RallyPoint,
    load_plan,
    parse_plan,
    plan_to_json,
    to_geo_fence,
    to_local_fence,
)

EXAMPLE = {
    "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
    "mission": {"version": 2, "firmwareType": 0, "vehicleType": 12, "cruiseSpeed": 1.5, "hoverSpeed": 1.0,
                "plannedHomePosition": [-35.3630, 149.1650, 0],
                "items": [{"type": "SimpleItem", "command": 16, "frame": 3,
                           "params": [0, 0, 0, None, -35.3631, 149.1651, -2]}]},
    "geoFence": {
        "version": 2,
        "polygons": [
            {"version": 1, "inclusion": True,
             "polygon": [[-35.3620, 149.1640], [-35.3620, 149.1660], [-35.3640, 149.1660], [-35.3640, 149.1640]]},
            {"version": 1, "inclusion": False,
             "polygon": [[-35.3628, 149.1648], [-35.3628, 149.1652], [-35.3632, 149.1650]]}],
        "circles": [{"version": 1, "inclusion": False, "circle": {"center": [-35.3635, 149.1645], "radius": 15.0}}],
        "breachReturn": [-35.3625, 149.1650, 5.0]},
    "rallyPoints": {"version": 2, "points": [[-35.3625, 149.1645, 0.0], [-35.3635, 149.1655, 0.0]]},
}
EXPECTED = Plan(
    GeoFence((GeoPolygon(((-35.3620, 149.1640), (-35.3620, 149.1660), (-35.3640, 149.1660), (-35.3640, 149.1640)), True),
              GeoPolygon(((-35.3628, 149.1648), (-35.3628, 149.1652), (-35.3632, 149.1650)), False)),
             (GeoCircle((-35.3635, 149.1645), 15.0, False),)),
    (RallyPoint(-35.3625, 149.1645, 0.0), RallyPoint(-35.3635, 149.1655, 0.0)))


def test_the_example_file_gives_its_zones_and_rally_points(tmp_path):
    path = tmp_path / "example.plan"
    path.write_text(json.dumps(EXAMPLE, indent=2), encoding="utf-8")
    assert load_plan(path) == EXPECTED == parse_plan(EXAMPLE)
    assert isinstance(load_plan(str(path)).fence.circles[0].radius, float)


def test_rally_points_version_3_and_missing_sections():
    v3 = copy.deepcopy(EXAMPLE)
    v3["rallyPoints"] = {"version": 3, "points": [{"coordinate": [-35.3625, 149.1645, 0.0], "frame": 3},
                                                  {"coordinate": [-35.3635, 149.1655, 12.5], "frame": 3}]}
    assert parse_plan(v3).rally == (RallyPoint(-35.3625, 149.1645, 0.0), RallyPoint(-35.3635, 149.1655, 12.5))
    assert parse_plan({"fileType": "Plan", "version": 1}) == Plan()
    assert parse_plan({"fileType": "Plan", "geoFence": {"version": 2}, "rallyPoints": {"version": 2}}) == Plan()
    # fewer than 3 vertices is validate_fence's to refuse, not the file reader's
    short = {"fileType": "Plan", "geoFence": {"version": 2, "polygons": [{"inclusion": True, "polygon": [[1, 2]]}]}}
    assert parse_plan(short).fence.polygons == (GeoPolygon(((1.0, 2.0),), True),)


def mutated(path, value):
    """EXAMPLE with the field at ``path`` (keys and indices) set to ``value``."""
    data = copy.deepcopy(EXAMPLE)
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return data


@pytest.mark.parametrize("path, value, field, what, shown", [
    (("fileType",), "Mission", "fileType", "not a QGroundControl plan", None),
    (("geoFence",), [1], "geoFence", "must be a JSON object", None),
    (("geoFence", "version"), 1, "geoFence.version", "unsupported", None),
    (("geoFence", "polygons"), {"a": 1}, "geoFence.polygons", "must be a JSON array", None),
    (("geoFence", "polygons", 1), "x", "geoFence.polygons[1]", "must be a JSON object", None),
    (("geoFence", "polygons", 1, "inclusion"), "yes", "geoFence.polygons[1].inclusion", "true or false", None),
    (("geoFence", "polygons", 1, "polygon"), None, "geoFence.polygons[1].polygon", "JSON array", None),
    (("geoFence", "polygons", 1, "polygon", 2), [1.0, 2.0, 3.0], "geoFence.polygons[1].polygon[2]", "[lat, lon]", None),
    (("geoFence", "polygons", 1, "polygon", 2, 0), 91.0, "geoFence.polygons[1].polygon[2]", "latitude must be in", '91.0'),
    (("geoFence", "polygons", 0, "polygon", 3, 1), -180.5, "geoFence.polygons[0].polygon[3]", "longitude must be in", '-180.5'),
    (("geoFence", "polygons", 0, "polygon", 3, 1), "149", "geoFence.polygons[0].polygon[3]", "longitude must be a finite", "'149'"),
    (("geoFence", "polygons", 0, "polygon", 0, 0), math.nan, "geoFence.polygons[0].polygon[0]", "latitude must be a finite", 'nan'),
    (("geoFence", "polygons", 0, "polygon", 0, 0), True, "geoFence.polygons[0].polygon[0]", "latitude must be a finite", 'True'),
    (("geoFence", "circles", 0, "circle"), [1, 2], "geoFence.circles[0].circle", "JSON object", None),
    (("geoFence", "circles", 0, "circle", "radius"), "15", "geoFence.circles[0].circle.radius", "finite number", None),
    (("geoFence", "circles", 0, "circle", "radius"), math.inf, "geoFence.circles[0].circle.radius", "finite number", None),
    (("geoFence", "circles", 0, "circle", "center"), [0.0], "geoFence.circles[0].circle.center", "[lat, lon]", None),
    (("geoFence", "circles", 0, "inclusion"), 0, "geoFence.circles[0].inclusion", "true or false", None),
    (("rallyPoints", "version"), 7, "rallyPoints.version", "unsupported", None),
    (("rallyPoints", "points", 1), [-35.0, 149.0, "deep"], "rallyPoints.points[1]", "altitude", "'deep'"),
    (("rallyPoints", "points", 0), {"coordinate": [95.0, 0.0, 0.0]}, "rallyPoints.points[0].coordinate", "latitude", '95.0'),
])
def test_each_error_names_the_file_the_field_path_and_the_value(path, value, field, what, shown):
    """``shown``: the value the message quotes, when it is not the whole field's (None)."""
    with pytest.raises(PlanError) as caught:
        parse_plan(mutated(path, value), "ops/site.plan")
    message = str(caught.value)
    assert message.startswith(f"ops/site.plan: {field}: ") and what in message, message
    assert "\n" not in message and message.endswith(f"({repr(value) if shown is None else shown})"), message


def test_a_value_quoted_in_an_error_is_kept_short():
    with pytest.raises(PlanError) as caught:
        parse_plan(mutated(("geoFence", "polygons", 0, "polygon"), "x" * 500), "a.plan")
    assert len(str(caught.value)) < 140 and str(caught.value).endswith("...)")


def test_a_missing_unreadable_or_non_json_file_is_named(tmp_path):
    with pytest.raises(PlanError, match=r"nowhere\.plan: cannot read"):
        load_plan(tmp_path / "nowhere.plan")
    with pytest.raises(PlanError, match=r"plans: cannot read: not a regular file \(a directory\)"):
        load_plan(_mkdir(tmp_path / "plans"))
    bad = tmp_path / "bad.plan"
    bad.write_text('{"fileType": "Plan",\n "geoFence": [}', encoding="utf-8")
    with pytest.raises(PlanError, match=r"bad\.plan: line 2: not valid JSON"):
        load_plan(bad)
    binary = tmp_path / "binary.plan"
    binary.write_bytes(b'{"a": "\xff"}')
    with pytest.raises(PlanError, match=r"binary\.plan: not UTF-8"):
        load_plan(binary)
    listed = tmp_path / "list.plan"
    listed.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(PlanError, match=r"list\.plan: document: must be a JSON object"):
        load_plan(listed)
    mission = tmp_path / "mission.plan"
    mission.write_text('{"fileType": "Mission"}', encoding="utf-8")
    with pytest.raises(PlanError, match=r"mission\.plan: fileType: not a QGroundControl plan, fileType must be \"Plan\" \('Mission'\)"):
        load_plan(mission)


def _mkdir(path):
    path.mkdir()
    return path


def test_written_plans_are_qgc_plans_that_read_back_the_same(tmp_path):
    document = plan_to_json(EXPECTED)
    assert (document["fileType"], document["version"], document["groundStation"]) == ("Plan", 1, "auv-ftc-homing")
    assert document["mission"] == {"version": 2, "firmwareType": 0, "vehicleType": 12, "cruiseSpeed": 1,
                                   "hoverSpeed": 1, "items": [], "plannedHomePosition": [-35.3620, 149.1640, 0]}
    assert document["geoFence"]["version"] == 2 and document["rallyPoints"]["version"] == 2
    assert document["geoFence"]["circles"] == [{"version": 1, "inclusion": False,
                                                "circle": {"center": [-35.3635, 149.1645], "radius": 15.0}}]
    text = json.dumps(document, allow_nan=False)
    assert parse_plan(json.loads(text)) == EXPECTED
    path = tmp_path / "out.plan"
    path.write_text(text, encoding="utf-8")
    assert load_plan(path) == EXPECTED
    assert plan_to_json(Plan())["mission"]["plannedHomePosition"] == [0, 0, 0]
    assert parse_plan(plan_to_json(Plan())) == Plan()
    circles_only = Plan(GeoFence(circles=(GeoCircle((10.0, 20.0), 3, True),)), (RallyPoint(1.0, 2.0),))
    assert plan_to_json(circles_only)["mission"]["plannedHomePosition"] == [10.0, 20.0, 0]
    assert parse_plan(plan_to_json(circles_only)) == circles_only


@pytest.mark.parametrize("origin", [DEFAULT_ORIGIN, Origin(-35.3630, 149.1650), Origin(60.0, 179.9995)])
def test_the_fence_goes_to_the_local_frame_and_back_within_a_millimetre(origin):
    local = Fence((PolygonZone(((0.0, 0.0), (120.0, -40.0), (250.0, 300.0), (-80.0, 220.0)), True),),
                  (CircleZone((30.0, -60.0), 15.0, False),))
    there = to_geo_fence(local, origin)
    assert there.polygons[0].inclusion and not there.circles[0].inclusion and there.circles[0].radius == 15.0
    back = to_local_fence(there, origin)
    pairs = [*zip(local.polygons[0].vertices, back.polygons[0].vertices), (local.circles[0].centre, back.circles[0].centre)]
    assert all(math.hypot(a[0] - b[0], a[1] - b[1]) < 1e-3 for a, b in pairs), pairs
    # north is latitude, east is longitude
    north_east = to_geo_fence(Fence(circles=(CircleZone((100.0, 100.0), 1.0, True),)), origin).circles[0].centre
    assert north_east[0] > origin.lat_deg
    assert ((north_east[1] - origin.lon_deg + 180.0) % 360.0 - 180.0) > 0.0


def test_the_example_fence_in_the_local_frame_is_accepted_by_the_index():
    from firmware_py.fence import FenceIndex
    origin = Origin(-35.3630, 149.1650)
    index = FenceIndex(to_local_fence(EXPECTED.fence, origin))
    assert index.breached_zone(0.0, 0.0) == "exclusion polygon 1"  # the origin is in the small triangle
    assert index.breached_zone(-1000.0, 0.0) == "inclusion polygon 0"
    assert index.breached(0.0, -80.0) is False


def test_a_json_integer_no_float_can_hold_is_a_plan_error_naming_the_field(tmp_path):
    path = tmp_path / "huge.plan"
    path.write_text('{"fileType": "Plan", "geoFence": {"version": 2, "circles": [{"version": 1, "inclusion": false, '
                    '"circle": {"center": [38.69, -9.22], "radius": 1' + "0" * 400 + '}}]}}')
    with pytest.raises(PlanError, match=r"huge\.plan: geoFence\.circles\[0\]\.circle\.radius"):
        load_plan(path)


@pytest.mark.parametrize("where, field", [
    ('"radius": {n}', r"geoFence\.circles\[0\]\.circle\.radius: must be a finite number of m \(an integer of 5000"),
    ('"radius": 5, "extra": {n}', None),  # a field nobody reads: the plan is read as it is
    ('"radius": -{n}', r"geoFence\.circles\[0\]\.circle\.radius: .*an integer of 5000 digits"),
])
def test_an_integer_of_thousands_of_digits_is_a_plan_error_naming_the_file_and_the_field(tmp_path, where, field):
    """Python refuses to make an int of over 4300 digits, with a bare "Exceeds the limit" that named
    neither the file nor the field."""
    path = tmp_path / "long.plan"
    circle = '{"center": [38.69, -9.22], ' + where.format(n="7" * 5000) + "}"
    path.write_text('{"fileType": "Plan", "geoFence": {"version": 2, "circles": [{"version": 1, "inclusion": false, '
                    f'"circle": {circle}}}]}}}}')
    if field is None:
        assert load_plan(path).fence.circles[0].radius == 5.0
        return
    with pytest.raises(PlanError, match=r"long\.plan: " + field):
        load_plan(path)
    version = tmp_path / "version.plan"
    version.write_text('{"fileType": "Plan", "geoFence": {"version": ' + "2" * 5000 + "}}")
    with pytest.raises(PlanError, match=r"version\.plan: geoFence\.version: unsupported.*integer of 5000 digits"):
        load_plan(version)
