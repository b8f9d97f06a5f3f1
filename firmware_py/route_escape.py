"""The way out of the zones a position is in, and the climb in clearance (pure; stdlib only; SI, local
frame: x north, y east, m): where a current or a poor fix carried the estimate into a zone, the route
search (firmware_py.route_search) begins with the shortest way out: to the nearest point past the zone's
boundary that keeps the margin (or, where none does, the nearest point out), by a leg that enters no other
zone; through a zone that touches it where every way out ends in one; else along a climb in clearance
(``escape_path``). The climb also finds where to keep station with no route (``Climb``). Each is sliced
work (firmware_py.sliced_work): a generator that yields between its pieces, with a plain call beside it.
"""

from __future__ import annotations

import math
from typing import Iterator

from firmware_py.fence import Fence, FenceIndex, WorkMeter, point_in_polygon
from firmware_py.route import Point
from firmware_py.route_zones import Zones
from firmware_py.sliced_work import SlicedWork, finish

#: Corners and ways out are placed this much beyond the margin (and at least MIN_CORNER_OFFSET m out), so
#: that rounding never makes one too close, nor puts one on a boundary at no margin.
CORNER_SLACK = 1.02
MIN_CORNER_OFFSET = 0.05


def corner_offset(margin: float) -> float:
    """How far past a boundary a corner or a way out is placed for ``margin`` (m)."""
    return max(margin * CORNER_SLACK, MIN_CORNER_OFFSET)


#: Breached first steps out (into a touching zone) that a way out is continued from, nearest first.
ESCAPE_CHAIN = 3


def _ways_out(fence: Fence, start: Point, meter: WorkMeter) -> list[tuple[Point, Point]]:
    """(a point on the boundary, the unit direction out of the zone there) for every edge of every zone
    that ``start`` breaches: the foot of the perpendicular from ``start``; per breached circle, along its
    radius."""
    sx, sy = start
    ways = []
    for zone in fence.polygons:
        vertices = [(float(x), float(y)) for x, y in zone.vertices]
        meter.units += 2 * len(vertices)
        if point_in_polygon(sx, sy, vertices) is zone.inclusion:
            continue
        n = len(vertices)
        for k in range(n):
            (ax, ay), (bx, by) = vertices[k], vertices[(k + 1) % n]
            ex, ey = bx - ax, by - ay
            length2 = ex * ex + ey * ey
            if length2 == 0.0:
                continue
            t = max(0.0, min(1.0, ((sx - ax) * ex + (sy - ay) * ey) / length2))
            fx, fy = ax + t * ex, ay + t * ey
            dx, dy = fx - sx, fy - sy
            d = math.hypot(dx, dy)
            if d == 0.0:  # on the boundary: across the edge, either way (the breach test keeps the right one)
                dx, dy, d = -ey, ex, math.sqrt(length2)
                ways.append(((fx, fy), (dx / d, dy / d)))
                dx, dy = ey, -ex
            ways.append(((fx, fy), (dx / d, dy / d)))
    meter.units += len(fence.circles)
    for c in fence.circles:
        cx, cy, radius = float(c.centre[0]), float(c.centre[1]), float(c.radius)
        r = math.hypot(sx - cx, sy - cy)
        if (r <= radius) is c.inclusion:
            continue
        ux, uy = ((sx - cx) / r, (sy - cy) / r) if r > 0.0 else (1.0, 0.0)
        sign = -1.0 if c.inclusion else 1.0  # outside an inclusion circle: in towards the centre
        ways.append(((cx + radius * ux, cy + radius * uy), (sign * ux, sign * uy)))
    return ways


def _others(fence: Fence, start: Point, meter: WorkMeter) -> Zones:
    """The zones that ``start`` does not breach (a way out may cross only the boundaries of those it does)."""
    sx, sy = start
    meter.units += sum(2 * len(z.vertices) for z in fence.polygons) + len(fence.circles)
    polygons = tuple(z for z in fence.polygons
                     if point_in_polygon(sx, sy, [(float(x), float(y)) for x, y in z.vertices]) is z.inclusion)
    circles = tuple(c for c in fence.circles
                    if (math.hypot(sx - float(c.centre[0]), sy - float(c.centre[1])) <= float(c.radius)) is c.inclusion)
    zones = Zones(Fence(polygons, circles), meter, buckets=False)  # a few segments: no buckets to build
    meter.units += zones.build_units
    return zones


#: The climb in clearance (``climb``): the first probe step (m), and the most steps taken.
CLIMB_STEP_M = 4.0
CLIMB_STEPS = 40
_PROBES = tuple((math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)) for k in range(8))


def climb_work(index: FenceIndex, start: Point, want_m: float) -> Iterator[None]:
    """``climb`` in slices: yields after each round of probes; returns the points."""
    x, y = start
    best, step = index.clearance(x, y), CLIMB_STEP_M
    path = []
    for _ in range(CLIMB_STEPS):
        if best >= want_m or step < 0.25:
            break
        probes = []
        for dx, dy in _PROBES:  # a piece a probe (one index query)
            yield
            probes.append((index.clearance(x + step * dx, y + step * dy), x + step * dx, y + step * dy))
        gain, px, py = max(probes)
        if gain > best + 1e-9:
            best, x, y = gain, px, py
            path.append((x, y))
        else:
            step /= 2.0
    return path


def climb(index: FenceIndex, start: Point, want_m: float) -> list[Point]:
    """The points of a climb in clearance from ``start`` (itself left out): 8 probes round the point,
    CLIMB_STEP_M apart, the best taken while it gains, the step halved when none does, CLIMB_STEPS at
    most, until the clearance is ``want_m``. From inside a zone the clearance (minus the depth) rises
    out of it, round what is in the way. At most 8 x CLIMB_STEPS point queries of the index."""
    return finish(climb_work(index, start, want_m))


def _escapes_work(fence: Fence, index: FenceIndex, start: Point, margin: float,
                  others: Zones | None = None) -> Iterator[None]:
    """(the points out of every zone, those that keep the margin first, nearest first; the first steps
    out that end in another zone, with the point just short of the boundary there, nearest first), in
    slices. ``others``: ``_others(fence, start)``, if the caller has it."""
    sx, sy = start
    meter = index.meter
    others = _others(fence, start, meter) if others is None else others
    free, blocked = [], []
    ways = _ways_out(fence, start, meter)
    yield
    for (fx, fy), (ux, uy) in ways:
        offset = corner_offset(margin)
        while True:
            point = (fx + offset * ux, fy + offset * uy)
            if not index.breached(*point):
                if others.segment_clear(start, point, 0.0):  # not through a zone it is not in
                    free.append(point)
                break
            if offset <= MIN_CORNER_OFFSET:
                # just past the boundary, in a zone that touches this one; and the point just short of the
                # boundary, which the leg to it must reach through no other zone
                blocked.append((point, (fx - MIN_CORNER_OFFSET * ux, fy - MIN_CORNER_OFFSET * uy)))
                break
            offset = max(offset / 2.0, MIN_CORNER_OFFSET)
        yield
    # those that keep the margin first (a way out into a gap narrower than it leads nowhere), nearest first
    keys = []
    for p in free:
        keys.append((index.clearance(*p) < margin * (1.0 - 1e-9), math.hypot(p[0] - sx, p[1] - sy)))
        yield
    free = [p for _, p in sorted(zip(keys, free), key=lambda pair: pair[0])]
    blocked.sort(key=lambda b: math.hypot(b[0][0] - sx, b[0][1] - sy))
    return free, blocked


def escape_points(fence: Fence, index: FenceIndex, start: Point, margin: float) -> list[Point]:
    """Points out of every zone that ``start`` breaches, nearest first: per edge of a breached polygon
    the foot of the perpendicular from ``start``, carried on past the boundary by the margin (or by
    half, a quarter, ... of it, down to MIN_CORNER_OFFSET, where the margin runs into another zone);
    per breached circle the same along its radius. Only points that breach no zone, reached by a leg
    that enters no zone ``start`` is not in; those that keep the margin from every zone first."""
    return finish(_escapes_work(fence, index, start, margin))[0]


def escape_path_work(fence: Fence, index: FenceIndex, start: Point, margin: float) -> Iterator[None]:
    """``escape_path`` in slices; returns the way out (or None)."""
    others = _others(fence, start, index.meter)
    free, blocked = yield from _escapes_work(fence, index, start, margin, others)
    if free:
        return (free[0],)
    best = None
    for step, short in blocked[:ESCAPE_CHAIN]:
        if not others.segment_clear(start, short, 0.0):
            continue  # the boundary is reached through another zone: not a zone touching this one
        onward = (yield from _escapes_work(fence, index, step, margin))[0]
        if onward:
            length = math.dist(start, step) + math.dist(step, onward[0])
            if best is None or length < best[0]:
                best = (length, (step, onward[0]))
    if best is not None:
        return best[1]
    # round what is in the way: a climb in clearance, which rises out of the zones it is in
    path = yield from climb_work(index, start, margin)
    if path and not index.breached(*path[-1]):
        return tuple(path)
    return None


def escape_path(fence: Fence, index: FenceIndex, start: Point, margin: float) -> tuple[Point, ...] | None:
    """The way out of the zones ``start`` breaches (the points after ``start``): the first of
    ``escape_points``; where every way out ends in a zone that touches this one, the shortest way on
    out of it, from the ESCAPE_CHAIN nearest such steps; else the points of a ``climb`` in clearance,
    if it ends out of every zone; None when there is none."""
    return finish(escape_path_work(fence, index, start, margin))


class Climb(SlicedWork):
    """``climb`` from ``start`` to ``want_m`` of clearance as sliced work; ``result``: the point it ends at
    (``start`` itself when nothing gains): where to keep station near ``start`` with no route."""

    def __init__(self, index: FenceIndex, start: Point, want_m: float):
        self.index, self.start, self.want_m = index, (float(start[0]), float(start[1])), want_m
        super().__init__(index.meter)

    def _run(self) -> Iterator[None]:
        path = yield from climb_work(self.index, self.start, self.want_m)
        self.result = path[-1] if path else self.start
