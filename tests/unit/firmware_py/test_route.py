"""firmware_py.route: routes of known length round a square and a circle, the margin kept (checked
with the fence's own index along every segment), no route through a neck narrower than twice the
margin, A* equal to an exhaustive search over the same graph, the search in slices equal to the
search in one go, and the guidance along a route."""

from __future__ import annotations

import math
import random

import pytest
from route_checks import exhaustive, random_fence

from firmware_py.fence import CircleZone, Fence, FenceIndex, PolygonZone
from firmware_py.route import NoRoute, Route, RouteGuidance
from firmware_py.route_escape import CORNER_SLACK, MIN_CORNER_OFFSET, escape_points
from firmware_py.route_search import CIRCLE_SIDES, RouteSearch, plan_route
from firmware_py.route_zones import Zones
from firmware_py.sliced_work import PIECE_MAX_UNITS

SQUARE = Fence(polygons=(PolygonZone(((-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)), False),))


def clearance_along(route: Route, index: FenceIndex, step_m: float = 0.25) -> float:
    """The least clearance of points every ``step_m`` along the route (the fence's own index)."""
    least = math.inf
    for (ax, ay), (bx, by) in zip(route.points, route.points[1:]):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step_m))
        for k in range(n + 1):
            least = min(least, index.clearance(ax + (bx - ax) * k / n, ay + (by - ay) * k / n))
    return least


def test_a_clear_line_is_the_route():
    route = plan_route(SQUARE, (-50.0, 30.0), (50.0, 30.0), 5.0)
    assert route.points == ((-50.0, 30.0), (50.0, 30.0)) and route.length_m == pytest.approx(100.0)


def test_round_a_square_the_route_bends_at_two_corners_moved_out_by_the_margin():
    margin = 5.0
    route = plan_route(SQUARE, (-50.0, 0.0), (50.0, 0.0), margin)
    out = 10.0 + margin * CORNER_SLACK
    assert len(route.points) == 4
    assert [abs(p[1]) for p in route.points[1:3]] == pytest.approx([out, out])
    assert [abs(p[0]) for p in route.points[1:3]] == pytest.approx([out, out])
    assert route.length_m == pytest.approx(2 * math.hypot(50.0 - out, out) + 2 * out)
    assert clearance_along(route, FenceIndex(SQUARE)) >= margin - 1e-6


def test_round_a_circle_the_route_is_within_the_polygon_bound_of_the_true_shortest_path():
    radius, margin, d = 10.0, 5.0, 50.0
    fence = Fence(circles=(CircleZone((0.0, 0.0), radius, False),))
    route = plan_route(fence, (-d, 0.0), (d, 0.0), margin)
    r = radius + margin
    tangent = math.sqrt(d * d - r * r)
    shortest = 2 * tangent + r * (math.pi - 2 * math.acos(r / d))  # two tangents and the arc between
    assert shortest <= route.length_m <= shortest * CORNER_SLACK / math.cos(math.pi / CIRCLE_SIDES)
    assert clearance_along(route, FenceIndex(fence)) >= margin - 1e-6


def dumbbell(neck_m: float) -> Fence:
    """Two 40 m squares joined by a 20 m long neck ``neck_m`` wide: the allowed area (inclusion)."""
    h = neck_m / 2
    return Fence(polygons=(PolygonZone(((0, -20), (40, -20), (40, -h), (60, -h), (60, -20), (100, -20), (100, 20),
                                        (60, 20), (60, h), (40, h), (40, 20), (0, 20)), True),))


def test_no_route_through_a_neck_narrower_than_twice_the_margin_and_a_route_through_a_wider_one():
    fence = dumbbell(8.0)
    result = plan_route(fence, (10.0, 10.0), (90.0, -10.0), 5.0)
    assert isinstance(result, NoRoute) and "5.0 m" in result.reason
    route = plan_route(fence, (10.0, 10.0), (90.0, -10.0), 3.0)
    assert isinstance(route, Route) and clearance_along(route, FenceIndex(fence)) >= 3.0 - 1e-6


def test_a_goal_in_a_zone_has_no_route_and_one_within_the_margin_keeps_its_own_clearance():
    assert "recovery point" in plan_route(SQUARE, (-50.0, 0.0), (0.0, 5.0), 5.0).reason
    route = plan_route(SQUARE, (-50.0, 0.0), (12.0, 0.0), 5.0)  # the goal 2 m from the square
    assert isinstance(route, Route) and route.points[-1] == (12.0, 0.0)
    assert clearance_along(route, FenceIndex(SQUARE)) >= 2.0 - 1e-6


@pytest.mark.parametrize("seed", range(12))
def test_random_fences_the_route_keeps_the_margin_and_is_the_shortest_over_the_graph(seed):
    rng = random.Random(seed)
    fence = random_fence(rng)
    index = FenceIndex(fence)
    margin = rng.uniform(1.0, 6.0)
    while True:
        start = (rng.uniform(-120, -90), rng.uniform(-120, 120))  # across the field: the zones are in the way
        goal = (rng.uniform(90, 120), rng.uniform(-120, 120))
        if index.clearance(*start) > margin and index.clearance(*goal) > margin:
            break
    result = plan_route(fence, start, goal, margin, index)
    shortest = exhaustive(fence, start, goal, margin, index)
    if isinstance(result, NoRoute):
        assert shortest == math.inf
        return
    assert result.points[0] == start and result.points[-1] == goal
    assert result.length_m == pytest.approx(shortest, rel=1e-9)
    assert result.length_m >= math.dist(start, goal) - 1e-9
    assert clearance_along(result, index) >= margin - 1e-6


def test_the_search_in_slices_is_the_search_in_one_go_and_keeps_its_budget():
    rng = random.Random(5)
    fence = random_fence(rng, polygons=10, circles=0)
    index = FenceIndex(fence)
    whole = RouteSearch(fence, (-130.0, -130.0), (130.0, 130.0), 4.0, index)
    expected = whole.run()
    sliced = RouteSearch(fence, (-130.0, -130.0), (130.0, 130.0), 4.0, index)
    calls = 0
    while True:
        before = index.meter.units
        result = sliced.advance(300)
        assert index.meter.units - before <= 300 + PIECE_MAX_UNITS
        calls += 1
        if result is not None:
            break
    assert result == expected and sliced.work == whole.work and calls >= whole.work // (300 + PIECE_MAX_UNITS)
    assert calls > 5


def test_bad_margins_and_points_are_refused_with_one_line():
    with pytest.raises(ValueError, match="margin"):
        RouteSearch(SQUARE, (0.0, 50.0), (0.0, -50.0), math.nan)
    with pytest.raises(ValueError, match="start"):
        RouteSearch(SQUARE, (math.inf, 50.0), (0.0, -50.0), 1.0)


def test_the_guidance_homes_to_each_corner_then_to_the_goal():
    route = Route(((0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0)), 300.0, 5.0)
    guide = RouteGuidance(route, 4.0)
    assert guide.steer(1.0, 10.0) == (0.0, 100.0)
    assert guide.steer(2.0, 97.0) == (100.0, 100.0)  # within 4 m of the corner: the next one
    assert guide.leg == 1 and not guide.final
    assert guide.steer(101.0, 104.0) == (100.0, 0.0)  # beyond the corner along the leg (> 4 m off it)
    assert guide.final and guide.steer(50.0, 50.0) == (100.0, 0.0)  # the goal itself, however near
    assert guide.off_route(100.0, 50.0) == 0.0 and guide.off_route(90.0, 50.0) == pytest.approx(10.0)
    with pytest.raises(ValueError, match="switch"):
        RouteGuidance(route, 0.0)


def test_a_start_in_an_exclusion_zone_leaves_it_by_the_shortest_way_then_keeps_the_margin():
    margin = 5.0
    index = FenceIndex(SQUARE)
    route = plan_route(SQUARE, (7.0, 2.0), (50.0, 0.0), margin, index)  # 3 m from the square's x = 10 side
    assert isinstance(route, Route) and route.points[0] == (7.0, 2.0) and route.points[-1] == (50.0, 0.0)
    way_out = route.points[1]
    assert way_out == pytest.approx((10.0 + margin * CORNER_SLACK, 2.0))  # straight across the nearest side
    assert index.clearance(*way_out) >= margin
    rest = Route(route.points[1:], route.length_m - 3.0 - margin * CORNER_SLACK, margin)
    assert clearance_along(rest, index) >= margin - 1e-6  # from there on, the margin
    assert route.length_m == pytest.approx(sum(math.dist(a, b) for a, b in zip(route.points, route.points[1:])))
    # on the far side the shortest way out is the other side, and the route goes round from there
    other = plan_route(SQUARE, (-7.0, 2.0), (50.0, 0.0), margin, index)
    assert other.points[1] == pytest.approx((-10.0 - margin * CORNER_SLACK, 2.0))
    assert len(other.points) == 5  # out, two corners round the square, the goal


def test_a_start_outside_an_inclusion_zone_or_in_a_circle_is_brought_back_in_or_out():
    channel = Fence(polygons=(PolygonZone(((0.0, -20.0), (200.0, -20.0), (200.0, 20.0), (0.0, 20.0)), True),))
    index = FenceIndex(channel)
    route = plan_route(channel, (50.0, 26.0), (150.0, 0.0), 5.0, index)  # swept 6 m out of the channel
    assert route.points[1] == pytest.approx((50.0, 20.0 - 5.0 * CORNER_SLACK))
    assert not index.breached(*route.points[1])
    ring = Fence(circles=(CircleZone((0.0, 0.0), 10.0, False),))
    route = plan_route(ring, (0.0, 6.0), (0.0, 60.0), 3.0)
    assert route.points[1] == pytest.approx((0.0, 10.0 + 3.0 * CORNER_SLACK))
    # the nearest side opens on a 2 m gap to a neighbour, narrower than the margin: out by the next side,
    # which keeps it (a way out into the gap would lead nowhere)
    pair = Fence(polygons=(SQUARE.polygons[0],
                           PolygonZone(((12.0, -10.0), (30.0, -10.0), (30.0, 10.0), (12.0, 10.0)), False)))
    index = FenceIndex(pair)
    route = plan_route(pair, (9.0, 2.0), (0.0, 60.0), 5.0, index)
    assert isinstance(route, Route) and route.points[1] == pytest.approx((9.0, 10.0 + 5.0 * CORNER_SLACK))
    # with a neighbour on every side, the nearest way out that is out at all: into the gap, by less
    gaps = Fence(polygons=pair.polygons + tuple(PolygonZone(tuple((y, x) for x, y in zone.vertices), False)
                                                for zone in pair.polygons[1:]) + (
        PolygonZone(((-30.0, -10.0), (-12.0, -10.0), (-12.0, 10.0), (-30.0, 10.0)), False),
        PolygonZone(((-10.0, -30.0), (10.0, -30.0), (10.0, -12.0), (-10.0, -12.0)), False)))
    index = FenceIndex(gaps)
    out = escape_points(gaps, index, (9.0, 2.0), 5.0)[0]
    assert 10.0 < out[0] < 12.0 and out[1] == 2.0 and not index.breached(*out)


def test_a_start_in_a_zone_walled_in_by_touching_zones_goes_out_through_one_and_no_further():
    def box(x0, y0, x1, y1):
        return PolygonZone(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), False)
    # the square walled in on every side by zones that touch it: every first step out ends in one of them,
    # and the way out goes on through the nearest (the start is 2 m from the square's x = 10 side)
    ring = (box(-30, 10, 30, 30), box(-30, -30, 30, -10), box(10, -10, 30, 10), box(-30, -10, -10, 10))
    walled = Fence(polygons=(SQUARE.polygons[0], *ring))
    index = FenceIndex(walled)
    route = plan_route(walled, (8.0, 0.0), (100.0, 0.0), 2.0, index)
    assert isinstance(route, Route) and route.points[0] == (8.0, 0.0)
    step, out = route.points[1], route.points[2]
    assert index.breached(*step) and step[0] == pytest.approx(10.0 + MIN_CORNER_OFFSET)  # just into the wall
    assert not index.breached(*out) and out[0] == pytest.approx(30.0 + 2.0 * CORNER_SLACK)  # and out of it
    # a second ring round the first: no way out within two zones
    second = (box(-50, 30, 50, 50), box(-50, -50, 50, -30), box(30, -30, 50, 30), box(-50, -30, -30, 30))
    result = plan_route(Fence(polygons=(*walled.polygons, *second)), (8.0, 0.0), (100.0, 0.0), 2.0)
    assert isinstance(result, NoRoute) and "no way out" in result.reason


def test_the_way_out_never_crosses_a_zone_the_vehicle_is_not_in():
    # outside the keep-in area, a pier straddling its boundary between the vehicle and the nearest way in
    area = PolygonZone(((0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)), True)
    pier = PolygonZone(((-5.0, 45.0), (5.0, 45.0), (5.0, 55.0), (-5.0, 55.0)), False)
    fence = Fence(polygons=(area, pier))
    index = FenceIndex(fence)
    route = plan_route(fence, (-10.0, 50.0), (50.0, 50.0), 2.0, index)
    assert isinstance(route, Route)
    first = Route(route.points[:2], 0.0, 0.0)
    others = Zones(Fence(polygons=(pier,)))
    assert others.segment_clear(*first.points, 0.0)  # not through the pier
