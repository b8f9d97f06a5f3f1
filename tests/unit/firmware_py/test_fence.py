"""The fence (firmware_py.fence): validation and its MISSION_ACK results, and the index tested equal to
plain ray casting and brute-force distances on random simple polygons, circles and their combinations."""

import itertools
import math
import random
import time

import pytest

from firmware_py.fence import (
    CircleZone,
    Fence,
    FenceError,
    FenceIndex,
    PolygonZone,
    point_in_polygon,
    polygon_is_simple,
    validate_fence,
)

SQUARE = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))


def star(rng, cx, cy, radius, n, wobble):
    """A random star-shaped (so simple) polygon: vertices at sorted angles no more than pi apart."""
    while True:
        angles = sorted(rng.uniform(0.0, 2.0 * math.pi) for _ in range(n))
        gaps = [b - a for a, b in itertools.pairwise(angles)] + [angles[0] + 2.0 * math.pi - angles[-1]]
        if max(gaps) < math.pi * 0.9:
            break
    radii = [radius * (1.0 - wobble * rng.random()) for _ in angles]
    return tuple((cx + r * math.cos(a), cy + r * math.sin(a)) for a, r in zip(angles, radii))


def segment_distance(px, py, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = max(0.0, min(1.0, ((px - a[0]) * dx + (py - a[1]) * dy) / (dx * dx + dy * dy)))
    return math.hypot(px - a[0] - t * dx, py - a[1] - t * dy)


def boundary_distance(x, y, vertices):
    return min(segment_distance(x, y, vertices[k - 1], vertices[k]) for k in range(len(vertices)))


def brute_breached(fence, x, y):
    return (any(point_in_polygon(x, y, p.vertices) is not p.inclusion for p in fence.polygons)
            or any((math.hypot(x - c.centre[0], y - c.centre[1]) <= c.radius) is not c.inclusion for c in fence.circles))


def brute_clearance(fence, x, y):
    signed = []
    for p in fence.polygons:
        d = boundary_distance(x, y, p.vertices)
        signed.append(d if point_in_polygon(x, y, p.vertices) is p.inclusion else -d)
    for c in fence.circles:
        r = math.hypot(x - c.centre[0], y - c.centre[1])
        d = abs(r - c.radius)
        signed.append(d if (r <= c.radius) is c.inclusion else -d)
    return min(signed, default=math.inf)


def probes(rng, vertices, count):
    """Random points around the polygon, near its edges (both sides), and exactly on its vertices."""
    xs, ys = [v[0] for v in vertices], [v[1] for v in vertices]
    span = max(max(xs) - min(xs), max(ys) - min(ys))
    points = [(rng.uniform(min(xs) - span / 4, max(xs) + span / 4), rng.uniform(min(ys) - span / 4, max(ys) + span / 4))
              for _ in range(count)]
    for _ in range(count):
        k = rng.randrange(len(vertices))
        (ax, ay), (bx, by) = vertices[k - 1], vertices[k]
        t, offset = rng.random(), rng.choice((1e-9, 1e-6, 1e-3, 0.1)) * span * rng.choice((-1, 1))
        length = math.hypot(bx - ax, by - ay)
        points.append((ax + t * (bx - ax) - offset * (by - ay) / length, ay + t * (by - ay) + offset * (bx - ax) / length))
    points.extend(vertices)
    points.extend((x + 1e-12 * span, y) for x, y in vertices)
    return points


# -- validation ------------------------------------------------------------------------------------


@pytest.mark.parametrize("fence, result, words", [
    (Fence((PolygonZone(((0.0, 0.0), (1.0, 0.0)), True),)), "INVALID_PARAM1", ("polygon 0", "2 vertices")),
    (Fence((PolygonZone(SQUARE, False), PolygonZone(((0.0, 0.0), (math.nan, 0.0), (1.0, 1.0)), False))),
     "INVALID_PARAM5_X", ("polygon 1", "vertex 1 x", "nan")),
    (Fence((PolygonZone(((0.0, 0.0), (1.0, 0.0), (1.0, math.inf)), True),)),
     "INVALID_PARAM6_Y", ("polygon 0", "vertex 2 y", "inf")),
    (Fence((PolygonZone(((0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 1.0)), True),)),
     "ERROR", ("polygon 0", "vertices 1 and 2", "(1, 0)")),
    (Fence((PolygonZone((*SQUARE, (0.0, 0.0)), True),)), "ERROR", ("polygon 0", "vertices 4 and 0", "not repeated")),
    (Fence((PolygonZone(((0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)), True),)),  # a bow tie
     "ERROR", ("polygon 0", "self-intersecting", "edge 0 (0, 0)-(10, 10)", "edge 2 (10, 0)-(0, 10)")),
    (Fence((PolygonZone(((0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (2.0, 0.0), (0.0, 4.0)), True),)),  # a vertex on an edge
     "ERROR", ("polygon 0", "self-intersecting")),
    (Fence((PolygonZone(((0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 3.0)), True),)),  # adjacent edges fold back
     "ERROR", ("polygon 0", "self-intersecting", "edge 0", "edge 1")),
    (Fence((PolygonZone(((0.0, 0.0), (1.0, 0.0), (2.0, 0.0)), True),)), "ERROR", ("polygon 0", "self-intersecting")),
    (Fence((PolygonZone(SQUARE, 1),)), "INVALID", ("polygon 0", "inclusion", "1")),
    (Fence((PolygonZone(((0.0, 0.0), (1.0,), (0.0, 1.0)), True),)), "INVALID", ("polygon 0", "vertex 1", "(1.0,)")),
    (Fence(circles=(CircleZone((0.0, 0.0), 5.0, True), CircleZone((0.0, 0.0), 0.0, False))),
     "INVALID_PARAM1", ("circle 1", "radius", "0.0")),
    (Fence(circles=(CircleZone((0.0, 0.0), -2.0, False),)), "INVALID_PARAM1", ("circle 0", "radius", "-2.0")),
    (Fence(circles=(CircleZone((0.0, 0.0), math.nan, False),)), "INVALID_PARAM1", ("circle 0", "radius", "nan")),
    (Fence(circles=(CircleZone((math.inf, 0.0), 1.0, False),)), "INVALID_PARAM5_X", ("circle 0", "centre x", "inf")),
    (Fence(circles=(CircleZone((0.0, math.nan), 1.0, False),)), "INVALID_PARAM6_Y", ("circle 0", "centre y", "nan")),
])
def test_each_bad_zone_is_refused_with_its_result_and_a_line_naming_it(fence, result, words):
    with pytest.raises(FenceError) as caught:
        validate_fence(fence)
    assert caught.value.result == result
    message = str(caught.value)
    assert "\n" not in message and all(word in message for word in words), message
    with pytest.raises(FenceError):
        FenceIndex(fence)  # the index validates first


def test_good_fences_pass_and_the_default_result_is_error():
    validate_fence(Fence())
    validate_fence(Fence((PolygonZone(SQUARE, True), PolygonZone(((0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 1.0)), False)),
                         (CircleZone((3.0, 4.0), 0.5, False),)))  # collinear consecutive edges are fine
    assert FenceError("x").result == "ERROR" and isinstance(FenceError("x"), ValueError)
    assert Fence().empty and Fence().zone_count == 0
    assert Fence((PolygonZone(SQUARE, True),), (CircleZone((0.0, 0.0), 1.0, True),) * 2).zone_count == 3


def test_self_intersection_is_exact_and_ends_for_200_vertices():
    rng = random.Random(4)
    vertices = star(rng, 0.0, 0.0, 1000.0, 200, 0.6)
    started = time.perf_counter()
    validate_fence(Fence((PolygonZone(vertices, True),)))
    # a hang detector only (50x the 50 ms target): the speed is benchmarks/bench_fence.py's
    assert time.perf_counter() - started < 2.5
    assert polygon_is_simple(vertices)
    # two touching edges, the touch exactly representable only as rationals: (0.1, 0.1) on (0, 0)-(0.3, 0.3)
    assert not polygon_is_simple(((0.0, 0.0), (0.3, 0.3), (0.3, 0.0), (0.1, 0.1), (0.0, 0.3)))
    # swap two vertices of a star: it folds over itself
    folded = list(vertices)
    folded[10], folded[100] = folded[100], folded[10]
    assert not polygon_is_simple(folded)


# -- the index equals brute force --------------------------------------------------------------------


@pytest.mark.parametrize("seed, n, wobble, inclusion", [(1, 3, 0.0, True), (2, 4, 0.0, False), (3, 12, 0.0, True),
                                                         (4, 20, 0.7, False), (5, 60, 0.9, True), (6, 7, 0.95, False)])
def test_the_index_equals_ray_casting_and_brute_force_distance(seed, n, wobble, inclusion):
    rng = random.Random(seed)
    vertices = star(rng, rng.uniform(-500, 500), rng.uniform(-500, 500), rng.uniform(5, 300), n, wobble)
    fence = Fence((PolygonZone(vertices, inclusion),))
    index = FenceIndex(fence)
    for x, y in probes(rng, vertices, 300):
        assert index.breached(x, y) == brute_breached(fence, x, y), (x, y)
        assert index.clearance(x, y) == pytest.approx(brute_clearance(fence, x, y), rel=1e-9, abs=1e-9), (x, y)


def test_ray_casting_itself_is_right_on_a_star_against_its_radius_at_each_angle():
    rng = random.Random(11)
    n = 16
    angles = [2.0 * math.pi * (k + rng.uniform(0.1, 0.9)) / n for k in range(n)]
    radii = [rng.uniform(3.0, 10.0) for _ in range(n)]
    vertices = tuple((r * math.cos(a), r * math.sin(a)) for a, r in zip(angles, radii))

    def boundary_radius(theta):  # where the ray from the centre at theta meets the boundary
        for k in range(n):
            (ax, ay), (bx, by) = vertices[k - 1], vertices[k]
            denominator = math.cos(theta) * (by - ay) - math.sin(theta) * (bx - ax)
            if denominator == 0.0:
                continue
            s = (ax * (by - ay) - ay * (bx - ax)) / denominator
            t = (ax * math.sin(theta) - ay * math.cos(theta)) / denominator
            if s > 0 and -1e-12 <= t <= 1 + 1e-12:
                return s
        raise AssertionError(theta)

    index = FenceIndex(Fence((PolygonZone(vertices, False),)))
    for _ in range(2000):
        theta, rho = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(0.0, 12.0)
        edge = boundary_radius(theta)
        if abs(rho - edge) < 1e-6:
            continue
        x, y = rho * math.cos(theta), rho * math.sin(theta)
        assert point_in_polygon(x, y, vertices) == (rho < edge) == index.breached(x, y)


def test_points_on_a_boundary_are_in_the_zone_breached_for_exclusion_allowed_for_inclusion():
    keep_out = FenceIndex(Fence((PolygonZone(SQUARE, False),), (CircleZone((30.0, 0.0), 5.0, False),)))
    keep_in = FenceIndex(Fence((PolygonZone(SQUARE, True),)))
    on_boundary = [(0.0, 0.0), (10.0, 10.0), (5.0, 0.0), (10.0, 3.25), (0.0, 9.999), (7.5, 10.0)]
    for x, y in on_boundary:
        assert point_in_polygon(x, y, SQUARE)
        assert keep_out.breached(x, y) and keep_out.breached_zone(x, y) == "exclusion polygon 0"
        assert not keep_in.breached(x, y) and keep_in.breached_zone(x, y) is None
        assert keep_out.clearance(x, y) == 0.0 and keep_in.clearance(x, y) == 0.0
    assert keep_out.breached(35.0, 0.0) and keep_out.breached_zone(30.0, -5.0) == "exclusion circle 0"
    assert not keep_out.breached(35.0 + 1e-9, 0.0)
    # a diagonal edge: exactly on it (rationally) is on it, a float's step off is off
    triangle = ((0.0, 0.0), (3.0, 0.0), (0.0, 3.0))
    index = FenceIndex(Fence((PolygonZone(triangle, False),)))
    assert index.breached(1.5, 1.5) and index.breached(1.0, 2.0)
    assert not index.breached(math.nextafter(1.5, 2.0), math.nextafter(1.5, 2.0))


def test_inclusion_exclusion_and_circles_together_equal_brute_force():
    rng = random.Random(7)
    polygons = [PolygonZone(star(rng, 0.0, 0.0, 400.0, 20, 0.3), True)]
    polygons += [PolygonZone(star(rng, rng.uniform(-250, 250), rng.uniform(-250, 250), rng.uniform(10, 60), 20, 0.8), False)
                 for _ in range(5)]
    circles = (CircleZone((0.0, 0.0), 450.0, True), CircleZone((100.0, -80.0), 20.0, False),
               CircleZone((-120.0, 60.0), 35.0, False))
    fence = Fence(tuple(polygons), circles)
    index = FenceIndex(fence)
    points = [(rng.uniform(-600, 600), rng.uniform(-600, 600)) for _ in range(400)]
    points += [(rng.uniform(-3000, 3000), rng.uniform(-3000, 3000)) for _ in range(100)]  # beyond every grid
    for zone in polygons:
        points += probes(rng, zone.vertices, 30)
    for x, y in points:
        assert index.breached(x, y) == brute_breached(fence, x, y), (x, y)
        assert index.clearance(x, y) == pytest.approx(brute_clearance(fence, x, y), rel=1e-9, abs=1e-9), (x, y)
        assert (index.breached_zone(x, y) is None) == (not index.breached(x, y))
        assert index.clearance(x, y) <= 0.0 if index.breached(x, y) else index.clearance(x, y) >= 0.0


def test_several_inclusion_zones_allow_only_their_intersection():
    left = PolygonZone(((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)), True)
    right = PolygonZone(((5.0, 0.0), (15.0, 0.0), (15.0, 10.0), (5.0, 10.0)), True)
    index = FenceIndex(Fence((left, right), (CircleZone((7.5, 5.0), 4.0, True),)))
    assert not index.breached(7.5, 5.0) and index.clearance(7.5, 5.0) == pytest.approx(2.5)
    assert index.breached_zone(2.0, 5.0) == "inclusion polygon 1" and index.clearance(2.0, 5.0) == pytest.approx(-3.0)
    assert index.breached_zone(12.0, 5.0) == "inclusion polygon 0" and index.clearance(12.0, 5.0) == pytest.approx(-2.0)
    assert index.breached_zone(7.5, 0.5) == "inclusion circle 0" and index.clearance(7.5, 0.5) == pytest.approx(-0.5)
    # the deepest breach counts: outside both the second square (by 3) and the circle (by 3.5)
    assert index.clearance(2.0, 5.0) == pytest.approx(-3.0)
    assert index.clearance(2.0, 9.5) == pytest.approx(-(math.hypot(5.5, 4.5) - 4.0))


def test_an_empty_fence_is_never_breached_and_a_bad_point_is_refused():
    index = FenceIndex(Fence())
    assert not index.breached(1e9, -1e9) and index.breached_zone(0.0, 0.0) is None
    assert index.clearance(0.0, 0.0) == math.inf
    square = FenceIndex(Fence((PolygonZone(SQUARE, True),)))
    for bad in ((math.nan, 0.0), (0.0, math.inf)):
        with pytest.raises(ValueError, match="fence query point must be finite"):
            square.breached(*bad)
        with pytest.raises(ValueError, match="fence query point must be finite"):
            square.clearance(*bad)
    with pytest.raises(ValueError, match="cell_m"):
        FenceIndex(Fence((PolygonZone(SQUARE, True),)), cell_m=0.0)


def test_a_chosen_cell_size_gives_the_same_answers():
    rng = random.Random(9)
    vertices = star(rng, 0.0, 0.0, 100.0, 30, 0.8)
    fence = Fence((PolygonZone(vertices, False),))
    fine, coarse = FenceIndex(fence, cell_m=8.0), FenceIndex(fence, cell_m=500.0)
    for x, y in probes(rng, vertices, 200):
        assert fine.breached(x, y) == coarse.breached(x, y) == point_in_polygon(x, y, vertices)
        assert fine.clearance(x, y) == pytest.approx(coarse.clearance(x, y), rel=1e-9, abs=1e-9)


def test_queries_on_ten_polygons_of_twenty_vertices_are_cheap():
    rng = random.Random(3)
    polygons = [PolygonZone(star(rng, 500.0, 500.0, 700.0, 20, 0.2), True)]
    polygons += [PolygonZone(star(rng, rng.uniform(100, 900), rng.uniform(100, 900), rng.uniform(20, 80), 20, 0.5), False)
                 for _ in range(9)]
    index = FenceIndex(Fence(tuple(polygons)))
    points = [(rng.uniform(-300, 1300), rng.uniform(-300, 1300)) for _ in range(2000)]
    started = time.process_time()
    for x, y in points:
        index.breached(x, y)
    breached = (time.process_time() - started) / len(points)
    started = time.process_time()
    for x, y in points:
        index.clearance(x, y)
    clearance = (time.process_time() - started) / len(points)
    # targets 10 us and 50 us; the bounds are for a machine five times slower than the one they were met on
    assert breached < 50e-6 and clearance < 250e-6, (breached, clearance)


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # hypothesis comes with the test extra; the checks above do not need it
    pass
else:
    @settings(max_examples=25, deadline=None)
    @given(st.integers(3, 25), st.floats(0.0, 0.95), st.integers(0, 2 ** 32),
           st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)), min_size=1, max_size=30))
    def test_property_the_index_agrees_with_brute_force(n, wobble, seed, unit_points):
        rng = random.Random(seed)
        vertices = star(rng, 0.0, 0.0, 1.0, n, wobble)
        fence = Fence((PolygonZone(vertices, rng.random() < 0.5),), (CircleZone((0.5, 0.5), 0.3, False),))
        index = FenceIndex(fence)
        for x, y in [*unit_points, *vertices]:
            assert index.breached(x, y) == brute_breached(fence, x, y)
            assert index.clearance(x, y) == pytest.approx(brute_clearance(fence, x, y), rel=1e-9, abs=1e-12)


def scanned_circles(fence, x, y):
    """(clearance, first breached zone) of a fence of circles by a scan of every circle, in the index's
    own arithmetic: what the circle grid must give to the bit."""
    depth, best, first = -1.0, math.inf, None
    for k, c in enumerate(fence.circles):
        cx, cy, radius = c.centre[0], c.centre[1], c.radius
        if ((x - cx) ** 2 + (y - cy) ** 2 <= radius * radius) is not c.inclusion:
            depth = max(depth, abs(math.hypot(x - cx, y - cy) - radius))
            first = k if first is None else first
        best = min(best, abs(math.hypot(x - cx, y - cy) - radius))
    name = None if first is None else f"{'inclusion' if fence.circles[first].inclusion else 'exclusion'} circle {first}"
    return (-depth if depth >= 0.0 else math.sqrt(best * best)), name


def test_many_circles_through_their_grid_equal_a_scan_of_every_circle_to_the_bit():
    rng = random.Random(11)
    grid = [CircleZone((20.0 + 10.0 * i, -50.0 + 10.0 * j), 1.0, False) for i in range(25) for j in range(10)]
    strewn = [CircleZone((rng.uniform(-300, 300), rng.uniform(-300, 300)), rng.uniform(0.5, 40.0), False)
              for _ in range(60)]
    for circles in (grid, strewn, [CircleZone((0.0, 0.0), 500.0, True), *strewn[:30],
                                   CircleZone((10.0, 10.0), 420.0, True)]):
        fence = Fence(circles=tuple(circles))
        index = FenceIndex(fence)
        points = [(rng.uniform(-400, 400), rng.uniform(-400, 400)) for _ in range(1500)]
        points += [(rng.uniform(-5000, 5000), rng.uniform(-5000, 5000)) for _ in range(100)]  # beyond the grid
        for c in circles[:40]:  # on, just inside and just outside each boundary
            a = rng.uniform(0.0, 2.0 * math.pi)
            for r in (c.radius, c.radius * (1 - 1e-12), c.radius * (1 + 1e-12), c.radius + 0.3):
                points.append((c.centre[0] + r * math.cos(a), c.centre[1] + r * math.sin(a)))
        for x, y in points:
            clearance, zone = scanned_circles(fence, x, y)
            assert index.clearance(x, y) == clearance, (x, y)
            assert index.breached_zone(x, y) == zone, (x, y)


def test_a_query_among_many_circles_costs_the_circles_near_it_not_all():
    circles = tuple(CircleZone((20.0 + 10.0 * i, -50.0 + 10.0 * j), 1.0, False) for i in range(25) for j in range(10))
    index = FenceIndex(Fence(circles=circles))
    rng = random.Random(3)
    before = index.meter.units
    for _ in range(1000):
        x, y = rng.uniform(20, 260), rng.uniform(-50, 40)
        index.clearance(x, y)
        index.breached(x, y)
    per_query = (index.meter.units - before) / 2000
    assert 1 <= per_query < 25, per_query  # a scan would be 250 a query


@pytest.mark.parametrize("fence, fragment", [
    (Fence(circles=(*(CircleZone((10.0 * k, 0.0), 1.0, False) for k in range(8)), CircleZone((0.0, 0.0), 1e308, False))),
     "circle 8: radius must be from 1e-06 to 1e+07 m"),
    (Fence(polygons=(PolygonZone(((0.0, 0.0), (1e-200, 0.0), (1.0, 1.0)), False),)),
     "polygon 0: vertices 0 and 1 are 1e-200 m apart, less than 1e-06"),
    (Fence(polygons=(PolygonZone(((0.0, 0.0), (1e8, 0.0), (1.0, 1.0)), False),)),
     "polygon 0: vertex 1 x is 1e+08 m from the origin, more than 1e+07"),
])
def test_a_fence_no_index_could_hold_is_refused_with_one_line(fence, fragment):
    """A radius of 1e308 gave the circle grid a NaN cell (ValueError), an edge of 1e-200 m a division by
    zero: both passed the validation, and a config's fence then stopped the service with a traceback."""
    with pytest.raises(FenceError) as refused:
        FenceIndex(fence)
    assert fragment in str(refused.value) and "\n" not in str(refused.value)
