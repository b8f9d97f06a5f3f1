"""The segment test of the route search (pure; stdlib only; SI, local frame: x north, y east, m): whether
a segment keeps a clearance from every zone of a fence, on the allowed side, in floating point (the fence's
own predicates, firmware_py.fence, are exact; a route keeps its margin with room to spare). Exclusion
circles beyond firmware_py.fence.CIRCLE_SCAN_MAX are put in buckets, so a segment meets the circles near
it, not every one; every test counts its work on a WorkMeter.
"""

from __future__ import annotations

import math

from firmware_py.fence import CIRCLE_SCAN_MAX, Fence, FenceIndex, WorkMeter, point_in_polygon

Point = tuple[float, float]

#: The units a segment test costs whatever the fence (the call, its box), beside its edges and circles.
SEGMENT_UNITS = 4


def _seg_seg_distance(ax, ay, bx, by, cx, cy, dx, dy) -> float:
    """The distance between segments a-b and c-d (0 when they meet)."""
    d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)  # a and b against the line c-d
    d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)  # c and d against the line a-b
    d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0  # a proper crossing; a touch is an end's distance of 0 below
    return min(point_segment_distance(ax, ay, cx, cy, dx, dy), point_segment_distance(bx, by, cx, cy, dx, dy),
               point_segment_distance(cx, cy, ax, ay, bx, by), point_segment_distance(dx, dy, ax, ay, bx, by))


def point_segment_distance(px, py, ax, ay, bx, by) -> float:
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / length2))
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


class Zones:
    """The fence as the segment test needs it: per polygon its edges and bounding box; the inclusion
    circles; the exclusion circles, in a grid of buckets once there are more than CIRCLE_SCAN_MAX of them
    (a segment is tested against those in the cells it passes within its clearance of, not every one).
    ``meter`` counts the work of the tests (firmware_py.fence.WorkMeter: the index's, so that a search counts
    in one place); ``build_units``: the work of building them (one unit a vertex, a circle and a bucket
    entry), which whoever builds them counts (those of a fence in force are built off the loop: zones_of).
    ``buckets`` False: the circles scanned, for a test built for a few segments (no build to speak of)."""

    def __init__(self, fence: Fence, meter: WorkMeter | None = None, buckets: bool = True):
        self.meter = meter = WorkMeter() if meter is None else meter
        self.polygons = []
        for zone in fence.polygons:
            vertices = tuple((float(x), float(y)) for x, y in zone.vertices)
            edges = tuple((*vertices[k], *vertices[(k + 1) % len(vertices)]) for k in range(len(vertices)))
            xs, ys = [v[0] for v in vertices], [v[1] for v in vertices]
            box = (min(xs), min(ys), max(xs), max(ys))
            mid_x, mid_y = 0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])
            reach = max(math.hypot(x - mid_x, y - mid_y) for x, y in vertices)  # a circle round the polygon
            self.polygons.append((vertices, edges, box, mid_x, mid_y, reach, zone.inclusion))
        circles = tuple((float(c.centre[0]), float(c.centre[1]), float(c.radius), c.inclusion) for c in fence.circles)
        self.build_units = sum(len(zone.vertices) for zone in fence.polygons) + len(circles)
        self.inclusion_circles = tuple(c[:3] for c in circles if c[3])
        self.exclusion_circles = tuple(c[:3] for c in circles if not c[3])
        self._buckets: _CircleBuckets | None = None
        if buckets and len(self.exclusion_circles) > CIRCLE_SCAN_MAX:
            self._buckets = _CircleBuckets(self.exclusion_circles)
            self.build_units += self._buckets.registered

    def segment_clear(self, a: Point, b: Point, clearance: float) -> bool:
        """Whether the segment a-b keeps ``clearance`` m from every zone's boundary, on its allowed side."""
        ax, ay = a
        bx, by = b
        lo_x, hi_x = min(ax, bx) - clearance, max(ax, bx) + clearance
        lo_y, hi_y = min(ay, by) - clearance, max(ay, by) + clearance
        meter = self.meter
        meter.units += SEGMENT_UNITS
        for vertices, edges, (x0, y0, x1, y1), mid_x, mid_y, reach, inclusion in self.polygons:
            near = (not (hi_x < x0 or lo_x > x1 or hi_y < y0 or lo_y > y1)
                    and point_segment_distance(mid_x, mid_y, ax, ay, bx, by) <= reach + clearance)
            if near:
                # measured: an edge's box test costs about a quarter of a point-edge distance, the midpoint's
                # ray cast about half a unit an edge, a segment-segment distance four (four point-edge
                # distances; benchmarks/bench_route.py gives the us a unit)
                measured = 1 + (3 * len(edges)) // 4
                for cx, cy, dx, dy in edges:
                    if max(cx, dx) >= lo_x and min(cx, dx) <= hi_x and max(cy, dy) >= lo_y and min(cy, dy) <= hi_y:
                        measured += 4
                        distance = _seg_seg_distance(ax, ay, bx, by, cx, cy, dx, dy)
                        if distance < clearance or distance == 0.0:  # never onto a boundary, even at no margin
                            meter.units += measured
                            return False
                meter.units += measured
            else:
                meter.units += 1
            # clear of every edge: the whole segment is on one side; the midpoint says which
            inside = near and point_in_polygon(0.5 * (ax + bx), 0.5 * (ay + by), vertices)
            if inside is not inclusion:
                return False
        meter.units += len(self.inclusion_circles)
        for cx, cy, radius in self.inclusion_circles:  # convex: both ends far enough inside
            inner = radius - clearance
            if math.hypot(ax - cx, ay - cy) > inner or math.hypot(bx - cx, by - cy) > inner:
                return False
        circles = self.exclusion_circles
        if self._buckets is None:
            near = range(len(circles))
        else:
            near, looked = self._buckets.near(ax, ay, bx, by, clearance)
            meter.units += looked
        tested = 0
        for k in near:
            tested += 1
            cx, cy, radius = circles[k]
            if point_segment_distance(cx, cy, ax, ay, bx, by) < radius + clearance:
                meter.units += tested
                return False
        meter.units += tested
        return True


def zones_of(index: FenceIndex) -> Zones:
    """The segment test of ``index``'s fence, counting on its meter: built once and kept on the index
    (``FenceIndex.zones``), where the fence is checked off the control loop (firmware_py.geofence), so a
    control step never builds it."""
    if index.zones is None:
        index.zones = Zones(index.fence, index.meter)
    return index.zones


def prepared(index: FenceIndex) -> FenceIndex:
    """``index`` with its distance grids and its segment test built (what a route search would otherwise
    build, uncounted, in its first slice): where an index is made outside the control step."""
    index.prepare_clearance()
    zones_of(index)
    return index


#: A circle's bucket entries at most (beyond, it is met by every segment: _CircleBuckets.large).
LARGE_CELLS = 64


class _CircleBuckets:
    """Exclusion circles in a uniform grid of buckets, each circle in every cell its bounding box meets,
    cells about the circles' mean spacing; a circle that would fill more than LARGE_CELLS cells is kept
    apart, in ``large``, and every segment meets it (so the entries stay under LARGE_CELLS a circle):
    ``near`` gives those in the cells within a distance of a segment and the large ones, each once.
    ``registered``: the entries made (the build's work)."""

    def __init__(self, circles: tuple):
        xmin, xmax = min(x - r for x, _, r in circles), max(x + r for x, _, r in circles)
        ymin, ymax = min(y - r for _, y, r in circles), max(y + r for _, y, r in circles)
        magnitude = max(1.0, *(abs(v) for v in (xmin, xmax, ymin, ymax)))
        self.slack = 1e-9 * magnitude  # rounding in a cell's bounds never leaves a circle out
        cell = max(math.sqrt((xmax - xmin) * (ymax - ymin) / len(circles)), (xmax - xmin + ymax - ymin) / 512)
        self.x0, self.y0, self.cell = xmin, ymin, cell
        self.nx, self.ny = math.floor((xmax - xmin) / cell) + 1, math.floor((ymax - ymin) / cell) + 1
        self.cells: dict[int, list[int]] = {}
        self.large: list[int] = []
        self.registered = 0
        for k, (x, y, r) in enumerate(circles):
            rows = range(self._row(y - r - self.slack), self._row(y + r + self.slack) + 1)
            columns = range(self._column(x - r - self.slack), self._column(x + r + self.slack) + 1)
            self.registered += 1
            if len(rows) * len(columns) > LARGE_CELLS:
                self.large.append(k)
                continue
            for j in rows:
                for i in columns:
                    self.cells.setdefault(j * self.nx + i, []).append(k)
            self.registered += len(rows) * len(columns)

    def _column(self, x: float) -> int:
        return min(self.nx - 1, max(0, math.floor((x - self.x0) / self.cell)))

    def _row(self, y: float) -> int:
        return min(self.ny - 1, max(0, math.floor((y - self.y0) / self.cell)))

    def near(self, ax: float, ay: float, bx: float, by: float, distance: float) -> tuple[set, int]:
        """(the numbers of the circles registered in the cells that come within ``distance`` (per axis) of the
        segment a-b, each once: every circle whose disk comes within ``distance`` of it among them; the work
        of finding them, units)."""
        w = distance + self.slack
        cell, x0, y0, nx, ny, cells = self.cell, self.x0, self.y0, self.nx, self.ny, self.cells
        found: set[int] = set(self.large)
        lo_x, hi_x = min(ax, bx) - w, max(ax, bx) + w
        first = min(nx - 1, max(0, math.floor((lo_x - x0) / cell)))
        last = min(nx - 1, max(0, math.floor((hi_x - x0) / cell)))
        dx, dy = bx - ax, by - ay
        low, high = min(ay, by), max(ay, by)  # a segment along the columns: all of it in each
        looked = 0
        for i in range(first, last + 1):
            if dx != 0.0:  # the segment's points over the column (widened by w), their y extent
                t0 = (max(lo_x, x0 + i * cell - w) - ax) / dx
                t1 = (min(hi_x, x0 + (i + 1) * cell + w) - ax) / dx
                if t0 > t1:
                    t0, t1 = t1, t0
                t0, t1 = max(t0, 0.0), min(t1, 1.0)
                if t0 > t1:
                    continue
                low, high = ay + t0 * dy, ay + t1 * dy
                if low > high:
                    low, high = high, low
            row0 = min(ny - 1, max(0, math.floor((low - w - y0) / cell)))
            row1 = min(ny - 1, max(0, math.floor((high + w - y0) / cell)))
            looked += 2 * (row1 - row0) + 3  # (a cell looked at: about two distances)
            for key in range(row0 * nx + i, row1 * nx + i + 1, nx):
                bucket = cells.get(key)
                if bucket is not None:
                    found.update(bucket)
                    looked += len(bucket) // 8  # (an entry gathered: an eighth)
        return found, looked
