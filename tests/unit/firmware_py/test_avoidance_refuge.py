"""Refuge (station keeping) state that outlives what it was computed for."""

from types import SimpleNamespace

from firmware_py import avoidance as A
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.route_zones import Zones
from firmware_py.sea_current_estimate import CurrentEstimate

PARAMS = {**{d.name: d.default for d in A.PARAMS}, "FTC_OA_MARGIN": 40.0, "FTC_HOME_X": 0.0, "FTC_HOME_Y": 0.0}
HOME = (0.0, 0.0)
WALL = PolygonZone(((30.0, -30.0), (34.0, -30.0), (34.0, 30.0), (30.0, 30.0)), False)
BOX = PolygonZone(((-50.0, -50.0), (100.0, -50.0), (100.0, 50.0), (-50.0, 50.0)), True)
BOXED = Fence(polygons=(BOX, WALL))
CURRENT = CurrentEstimate(0.03, 0.0, 0.003, 50, True)


def run(av, x, y, t0, limit=3000):
    out = None
    for k in range(limit):
        out = av.steer(t0 + 0.1 * k, x, y, HOME)
        if av.search is None:
            return out, t0 + 0.1 * k
    raise AssertionError("no result")


def keep_station_in_current():
    """The avoidance round BOXED in the current, keeping station; what it reads (the plan in force and the
    current estimate, which a test changes) and the time."""
    world = SimpleNamespace(fence=BOXED, index=FenceIndex(BOXED), rally=(), estimate=CURRENT)
    av = A.Avoidance(world, PARAMS, world, None)
    point, t = run(av, 60.0, 0.0, 0.0)
    assert av.no_route and point == av.refuge and point[0] > 62.0  # ~ (67, 0)
    return av, world, t


def test_a_new_fence_with_a_zone_over_the_old_refuge_is_not_steered_into():
    av, world, t = keep_station_in_current()
    old = av.refuge
    # the operator uploads a fence with a keep-out square over the old refuge (the vehicle, at (60, 0), is outside it)
    square = PolygonZone(((63.0, -6.0), (75.0, -6.0), (75.0, 6.0), (63.0, 6.0)), False)
    new = Fence(polygons=(BOX, WALL, square))
    index = FenceIndex(new)
    assert index.breached(*old) and not index.breached(60.0, 0.0)
    world.fence, world.index = new, index
    given = [av.steer(t + 1.0, 60.0, 0.0, HOME)]  # search under way
    point, _ = run(av, 60.0, 0.0, t + 1.1)  # and its end: still no route
    given.append(point)
    assert av.no_route
    for p in given:
        assert p is None or not index.breached(*p), f"steered to {p}, inside the new keep-out zone"


def test_in_still_water_a_failed_search_holds_even_after_a_refuge_in_a_current():
    av, world, t = keep_station_in_current()
    # the current estimate is gone (still water): the replan after REPLAN_NO_ROUTE_S fails too
    world.estimate = None
    point, _ = run(av, 60.0, 0.0, t + A.REPLAN_NO_ROUTE_S + 1.0)
    assert av.no_route
    assert point is None, f"still water, no route: should hold (thruster off), steers to {point}"


def test_the_line_to_the_refuge_is_never_through_a_zone():
    av, world, t = keep_station_in_current()
    # a fix moves the estimate to the far side of the wall (or: disarmed, carried there, armed again);
    # within REPLAN_NO_ROUTE_S the vehicle is sent straight to the old refuge, through the wall
    here = (10.0, 0.0)
    point = av.steer(t + 5.0, *here, HOME)
    assert point is None or Zones(BOXED).segment_clear(here, point, 0.0), \
        f"homes from {here} straight to {point}, across the wall x = 30..34"
