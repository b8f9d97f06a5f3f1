"""The route search's work (firmware_py.route): bounded per slice on the costliest legal fences
(sim_bridge.world.costly_fences), bounded in total, an enclosure proof that ends hopeless searches at
once and never claims a way is closed that is open, and the circle buckets' segment test equal to a scan."""

from __future__ import annotations

import math
import random

import pytest
from route_checks import AVOIDANCE_DEFAULTS, InForce, exhaustive, point_segment_distance

from firmware_py import avoidance as A
from firmware_py.fence import CircleZone, Fence, FenceIndex, PolygonZone
from firmware_py.geofence import MAX_FENCE_ITEMS
from firmware_py.route import Route
from firmware_py.route_search import RouteSearch, walled_in
from firmware_py.route_zones import Zones, zones_of
from firmware_py.sliced_work import PIECE_MAX_UNITS
from sim_bridge.world import costly_fences as C

PARAMS = AVOIDANCE_DEFAULTS
HOME = (0.0, 0.0)


def items(fence: Fence) -> int:
    return len(fence.circles) + sum(len(p.vertices) for p in fence.polygons)


@pytest.mark.parametrize("name", sorted(C.COSTLY))
def test_no_slice_of_a_search_on_the_costliest_fences_passes_its_budget_by_more_than_one_piece(name):
    fence = C.COSTLY[name]()
    assert items(fence) <= MAX_FENCE_ITEMS
    for margin in (2.0, 8.0, 16.0):
        index = FenceIndex(fence)
        bound = 300_000  # a short bound keeps the test quick; the slices are what is judged
        search = RouteSearch(fence, C.START, HOME, margin, index, bound)
        slices = 0
        while True:
            before = index.meter.units
            result = search.advance(A.ROUTE_WORK_PER_STEP)
            spent = index.meter.units - before
            assert spent <= A.ROUTE_WORK_PER_STEP + PIECE_MAX_UNITS, (name, margin, slices, spent)
            slices += 1
            if result is not None:
                break
        assert search.work <= bound + PIECE_MAX_UNITS
        assert slices <= bound // A.ROUTE_WORK_PER_STEP + 2


def steps_to_an_end(fence: Fence, start, params=PARAMS, current=None, limit: int = 100_000):
    """Control steps at 0.1 s of the avoidance from ``start`` until its first search ends (a route, or no
    route said); (steps, what was said, the avoidance)."""
    said = []
    world = InForce(fence, params=params, current=current)
    av = A.Avoidance(world, world.params, world, lambda *line: said.append(line))
    for k in range(limit):
        av.steer(0.1 * k, *start, HOME)
        if av.search is None and av.climb is None:
            return k + 1, said, av
    raise AssertionError("the search did not end")


@pytest.mark.parametrize("fence", [C.buoy_ring(), C.narrow_harbour(12.0)], ids=["ring of buoys", "narrow harbour"])
def test_a_recovery_point_walled_in_by_gaps_narrower_than_the_margin_is_no_route_within_seconds(fence):
    """Both searched for minutes before: the ring of 48 buoys and 40 more, the harbour whose 12 m mouth is
    under twice the 8 m margin with 100 buoys about it. The enclosure test proves them closed."""
    steps, said, av = steps_to_an_end(fence, C.START)
    bound_steps = PARAMS["FTC_OA_SRCH"] * A.SEARCH_BOUND_RATE_HZ
    assert av.no_route and steps < bound_steps / 5, steps
    assert said == [("CRITICAL", "No route: no route keeps 8.0 m from the fence zones: the recovery point is walled "
                                 "in; holding (thruster off)")]


def test_a_search_that_proves_nothing_ends_as_no_route_at_its_bound_and_says_so():
    """The buoy grid at a 2 m margin: thousands of corners between the buoys, and a way through (today's
    search took 25 minutes at 10 Hz to find it). At FTC_OA_SRCH = 5 s it ends after 50 steps' work."""
    params = {**PARAMS, "FTC_OA_MARGIN": 2.0, "FTC_OA_SRCH": 5.0}
    steps, said, av = steps_to_an_end(C.buoy_grid(), C.START, params)
    assert av.no_route and 50 <= steps <= 52, steps
    assert said == [("CRITICAL", "No route: none found within FTC_OA_SRCH (5 s); holding (thruster off)")]
    assert av.work <= A.search_work_bound(params) + 2 * PIECE_MAX_UNITS


def test_a_long_search_in_a_current_keeps_station_at_a_refuge_found_in_slices():
    """No route in a current: the refuge's climb is sliced work too, and the station is said once it is known."""
    from firmware_py.sea_current_estimate import CurrentEstimate
    current = CurrentEstimate(0.03, 0.0, 0.003, 50, True)
    fence = C.buoy_ring()
    start = (75.0, 0.0)  # outside the ring, 14 m from it: under the margin that the current needs
    steps, said, av = steps_to_an_end(fence, start, current=current)
    assert av.no_route and av.refuge is not None and len(said) == 1
    assert said[0][0] == "CRITICAL" and "walled in; keeping station at" in said[0][1]
    assert FenceIndex(fence).clearance(*av.refuge) > FenceIndex(fence).clearance(*start)


def ring(rng: random.Random, gap: float) -> Fence:
    """Buoys round the origin at a random radius, ``gap`` m apart (edge to edge), some strewn outside."""
    radius = rng.uniform(0.5, 3.0)
    r = rng.uniform(25.0, 60.0)
    count = max(6, int(2 * math.pi * r / (gap + 2 * radius)))
    buoys = [CircleZone((r * math.cos(2 * math.pi * k / count), r * math.sin(2 * math.pi * k / count)), radius, False)
             for k in range(count)]
    buoys += [CircleZone((rng.uniform(-150, 150), rng.uniform(-150, 150)), rng.uniform(0.5, 3.0), False)
              for _ in range(rng.randrange(0, 6))]
    return Fence(circles=tuple(b for b in buoys if math.hypot(*b.centre) > b.radius + 3.0))


@pytest.mark.parametrize("seed", range(16))
def test_the_enclosure_proof_never_closes_a_way_the_exhaustive_search_finds(seed):
    """Rings whose gaps are 1.4-2.4 x the margin: where walled_in says so, Dijkstra over every edge of the
    search's graph finds no route; a ring whose every gap is over twice the margin is never said closed."""
    rng = random.Random(seed)
    margin = rng.uniform(2.0, 6.0)
    factor = rng.uniform(1.4, 2.4)
    fence = ring(rng, factor * margin)
    index = FenceIndex(fence)
    start = (rng.uniform(100.0, 140.0), rng.uniform(-60.0, 60.0))
    closed = walled_in(index, start, HOME, margin)
    if closed is not None:
        assert exhaustive(fence, start, HOME, margin, index) == math.inf, closed
    if factor > 2.05:
        assert closed is None


def test_the_enclosure_proof_closes_the_rings_it_should():
    """Rings of 25-60 m whose gaps are 1.5 x margins of 4-8 m: each is proved closed (a proof that never
    closes anything would pass the test above)."""
    for seed in range(12):
        rng = random.Random(seed)
        margin = rng.uniform(4.0, 8.0)
        fence = ring(rng, 1.5 * margin)
        assert walled_in(FenceIndex(fence), (130.0, 0.0), HOME, margin) == "the recovery point is walled in", seed


def scanned_segment_clear(fence: Fence, a, b, clearance: float) -> bool:
    """Zones.segment_clear's circle test by a scan of every circle (the reference the buckets must equal)."""
    return all(point_segment_distance(c.centre, a, b) >= c.radius + clearance for c in fence.circles)


def test_the_circle_buckets_give_every_segment_the_verdict_of_a_scan():
    rng = random.Random(4)
    fences = [C.buoy_grid(), Fence(circles=tuple(CircleZone((rng.uniform(-300, 300), rng.uniform(-300, 300)),
                                                            rng.uniform(0.3, 30.0), False) for _ in range(120)))]
    for fence in fences:
        zones = Zones(fence)
        for _ in range(3000):
            a = (rng.uniform(-350, 350), rng.uniform(-350, 350))
            length = rng.choice((1.0, 10.0, 100.0, 600.0))
            angle = rng.uniform(0, 2 * math.pi)
            b = (a[0] + length * math.cos(angle), a[1] + length * math.sin(angle))
            if rng.random() < 0.1:
                b = (a[0], b[1])  # along the grid's columns too
            clearance = rng.choice((0.0, 0.5, 2.0, 8.0, 25.0))
            assert zones.segment_clear(a, b, clearance) == scanned_segment_clear(fence, a, b, clearance), (a, b)


def test_the_work_of_a_search_is_the_same_in_slices_and_in_one_go_and_whoever_used_the_index_first():
    """The work is counted within the search's own slices: a fresh index or one another search used
    (its grids and segment test built) give the same count, so lockstep and in-process flights agree."""
    fence = C.mixed()
    fresh = RouteSearch(fence, C.START, HOME, 16.0, FenceIndex(fence), 400_000)
    whole = fresh.run()
    used = FenceIndex(fence)
    used.prepare_clearance()
    zones_of(used)
    RouteSearch(fence, (200.0, -80.0), HOME, 8.0, used, 50_000).run()
    sliced = RouteSearch(fence, C.START, HOME, 16.0, used, 400_000)
    while sliced.advance(777) is None:
        used.breached(10.0, 10.0)  # someone else asks the index between the slices
    assert sliced.result == whole and sliced.work == fresh.work


def test_a_polygon_fence_too_is_searched_within_the_bound():
    """A keep-in star and three stars inside it (the mixed fence without its buoys): a route, well within
    the bound (the search took 150 s at 10 Hz with them, and over 200 s before the work was counted)."""
    keep_in, *stars = C.mixed().polygons
    fence = Fence(polygons=(keep_in, *stars))
    search = RouteSearch(fence, C.START, HOME, 8.0, FenceIndex(fence), A.search_work_bound(PARAMS))
    assert isinstance(search.run(), Route)
    assert search.work < A.search_work_bound(PARAMS) / 4


def box(x0, y0, x1, y1):
    return PolygonZone(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), False)


#: A hostile review's fences (2026-12-25): a start in a circle beside 249 circles of 1 km; a start in a
#: square walled in by four touching boxes, 230 circles of 1 km beyond; the buoy grid at margins where the
#: A*'s set-up fell inside a slice.
HOSTILE = {
    "in a circle beside big circles": (Fence(circles=(CircleZone((0.0, 0.0), 1.0, False), *(
        CircleZone((1100.0 + 0.04 * k, 0.04 * k), 1000.0, False) for k in range(249)))), (0.0, 0.0), (-200.0, 0.0), 8.0),
    "walled in beside big circles": (Fence(polygons=(box(-5, -5, 5, 5), box(5, -5, 9, 5), box(-9, -5, -5, 5),
                                                     box(-5, 5, 5, 9), box(-5, -9, 5, -5)),
                                           circles=tuple(CircleZone((0.0, 1100.0 + 0.01 * k), 1000.0, False)
                                                         for k in range(230))), (1.0, 0.5), (0.0, -60.0), 2.0),
    "buoy grid, margin 1.5": (C.buoy_grid(), C.START, HOME, 1.5),
    "buoy grid, margin 2.55": (C.buoy_grid(), C.START, HOME, 2.55),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
@pytest.mark.parametrize("budget", [777, 3333, A.ROUTE_WORK_PER_STEP])
def test_no_slice_passes_its_budget_by_more_than_one_piece_from_a_zone_or_at_any_budget(name, budget):
    """Each once did 7,950 to 64,000 units in one slice of 4,000: the way out built buckets for 230 circles
    of 1 km in one piece; the A*'s heuristic for 4,000 nodes was one piece."""
    fence, start, goal, margin = HOSTILE[name]
    index = FenceIndex(fence)
    search = RouteSearch(fence, start, goal, margin, index, 200_000)
    while True:
        before = index.meter.units
        result = search.advance(budget)
        assert index.meter.units - before <= budget + PIECE_MAX_UNITS
        if result is not None:
            break
    assert search.work <= 200_000 + PIECE_MAX_UNITS  # the bound too, overshot by one piece at most


def test_a_decision_with_a_hundred_rally_points_ends_within_its_one_bound():
    """Each rally point had a whole FTC_OA_SRCH of its own, one after the other: 101 minutes of silence at
    the defaults with 100 rally points. Now the decision shares one bound, and is said within it."""
    from firmware_py.sea_current_estimate import CurrentEstimate
    params = {**PARAMS, "FTC_OA_MARGIN": 2.0, "FTC_OA_SRCH": 5.0}
    current = CurrentEstimate(0.02, 0.0, 0.002, 50, True)
    rally = tuple((-5.0 - 3.0 * k, 10.0) for k in range(100))
    said = []
    world = InForce(C.buoy_grid(), rally=rally, params=params, current=current)
    av = A.Avoidance(world, world.params, world, lambda *line: said.append(line))
    for step in range(200):
        av.steer(0.1 * step, *C.START, HOME)
        if said:
            break
    bound_steps = params["FTC_OA_SRCH"] * A.SEARCH_BOUND_RATE_HZ
    assert step < bound_steps + 5, step
    assert said[0][0] == "CRITICAL" and said[0][1].startswith("No route: none found within FTC_OA_SRCH (5 s)")


def test_a_clear_straight_line_home_is_taken_at_once_beside_a_costly_fence():
    """250 coincident circles off to the side, the line home clear: 50 s of searching (the corners' filter
    first); the straight line is tested first now."""
    fence = Fence(circles=tuple(CircleZone((300.0 + 0.001 * k, 300.0), 200.0, False) for k in range(250)))
    search = RouteSearch(fence, (0.0, 50.0), (-200.0, 0.0), 8.0, FenceIndex(fence))
    assert search.advance(A.ROUTE_WORK_PER_STEP) == Route(((0.0, 50.0), (-200.0, 0.0)), math.dist((0.0, 50.0),
                                                                                                  (-200.0, 0.0)),
                                                           8.0, (8.0,))
