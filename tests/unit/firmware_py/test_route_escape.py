"""The way out of a zone (firmware_py.route: escape_points, RouteSearch start-in-a-zone)."""
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.route import Route
from firmware_py.route_search import plan_route
from firmware_py.route_zones import Zones


def test_the_way_back_into_the_operating_area_does_not_cross_a_keep_out_zone():
    """Drifted 10 m outside the operating area (inclusion square), a pier straddles its boundary between
    the vehicle and the nearest way in: the first leg (never tested against the zones) runs through it."""
    area = PolygonZone(((0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)), True)
    pier = PolygonZone(((-8.0, 45.0), (5.0, 45.0), (5.0, 55.0), (-8.0, 55.0)), False)  # x north, y east
    fence = Fence(polygons=(area, pier))
    index = FenceIndex(fence)
    start = (-10.0, 50.0)  # south of the area, 2 m south of the pier's end; not in the pier
    assert index.breached_zone(*start) == "inclusion polygon 0"  # outside the area, not in the pier
    route = plan_route(fence, start, (50.0, 50.0), 7.0, index)
    assert isinstance(route, Route)
    pier_only = Zones(Fence(polygons=(pier,)))
    first_leg = route.points[0], route.points[1]
    assert pier_only.segment_clear(*first_leg, 0.0), f"first leg {first_leg} runs through the pier"


def test_touching_zones_a_vehicle_in_one_of_them_still_has_a_way_out():
    """Nine touching 10 m keep-out squares (a zone drawn as tiles); the estimate in the middle one:
    the way out crosses the neighbouring tile, but escape_points only looks past the middle one's edges."""
    tiles = tuple(PolygonZone(((x, y), (x + 10.0, y), (x + 10.0, y + 10.0), (x, y + 10.0)), False)
                  for x in (0.0, 10.0, 20.0) for y in (0.0, 10.0, 20.0))
    fence = Fence(polygons=tiles)
    index = FenceIndex(fence)
    result = plan_route(fence, (15.0, 15.0), (100.0, 15.0), 5.0, index)
    assert isinstance(result, Route), f"{result}"
