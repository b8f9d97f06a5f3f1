"""Refuge (station keeping) state that outlives what it was computed for."""

from firmware_py import avoidance as A
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.route_zones import Zones
from firmware_py.sea_current_estimate import CurrentEstimate

PARAMS = {**{d.name: d.default for d in A.PARAMS}, "FTC_OA_MARGIN": 40.0}
HOME = (0.0, 0.0)
WALL = PolygonZone(((30.0, -30.0), (34.0, -30.0), (34.0, 30.0), (30.0, 30.0)), False)
BOX = PolygonZone(((-50.0, -50.0), (100.0, -50.0), (100.0, 50.0), (-50.0, 50.0)), True)
BOXED = Fence(polygons=(BOX, WALL))
CURRENT = CurrentEstimate(0.03, 0.0, 0.003, 50, True)


def run(av, fence, index, x, y, t0, current, limit=3000):
    out = None
    for k in range(limit):
        out = av.steer(t0 + 0.1 * k, fence, index, x, y, HOME, (), PARAMS, None, current)
        if av.search is None:
            return out, t0 + 0.1 * k
    raise AssertionError("no result")


def keep_station_in_current():
    av, index = A.Avoidance(), FenceIndex(BOXED)
    point, t = run(av, BOXED, index, 60.0, 0.0, 0.0, CURRENT)
    assert av.no_route and point == av.refuge and point[0] > 62.0  # ~ (67, 0)
    return av, t


def test_a_new_fence_with_a_zone_over_the_old_refuge_is_not_steered_into():
    av, t = keep_station_in_current()
    old = av.refuge
    # the operator uploads a fence with a keep-out square over the old refuge (the vehicle, at (60, 0), is outside it)
    square = PolygonZone(((63.0, -6.0), (75.0, -6.0), (75.0, 6.0), (63.0, 6.0)), False)
    new = Fence(polygons=(BOX, WALL, square))
    index = FenceIndex(new)
    assert index.breached(*old) and not index.breached(60.0, 0.0)
    given = [av.steer(t + 1.0, new, index, 60.0, 0.0, HOME, (), PARAMS, None, CURRENT)]  # search under way
    point, _ = run(av, new, index, 60.0, 0.0, t + 1.1, CURRENT)  # and its end: still no route
    given.append(point)
    assert av.no_route
    for p in given:
        assert p is None or not index.breached(*p), f"steered to {p}, inside the new keep-out zone"


def test_in_still_water_a_failed_search_holds_even_after_a_refuge_in_a_current():
    av, t = keep_station_in_current()
    # the current estimate is gone (still water): the replan after REPLAN_NO_ROUTE_S fails too
    point, _ = run(av, BOXED, FenceIndex(BOXED), 60.0, 0.0, t + A.REPLAN_NO_ROUTE_S + 1.0, None)
    assert av.no_route
    assert point is None, f"still water, no route: should hold (thruster off), steers to {point}"


def test_the_line_to_the_refuge_is_never_through_a_zone():
    av, t = keep_station_in_current()
    # a fix moves the estimate to the far side of the wall (or: disarmed, carried there, armed again);
    # within REPLAN_NO_ROUTE_S the vehicle is sent straight to the old refuge, through the wall
    index = FenceIndex(BOXED)
    here = (10.0, 0.0)
    point = av.steer(t + 5.0, BOXED, index, *here, HOME, (), PARAMS, None, CURRENT)
    assert point is None or Zones(BOXED).segment_clear(here, point, 0.0), \
        f"homes from {here} straight to {point}, across the wall x = 30..34"
