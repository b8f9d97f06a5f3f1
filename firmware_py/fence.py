"""Keep-in and keep-out zones (the geofence) in the local frame, their validation, and an index that
answers "is this point breached, and how far is it from a boundary" in a few edge tests. Pure, stdlib only.

Local frame: x north, y east, metres (firmware_py.geo.to_local). The rules:

- A zone is a closed set: its boundary belongs to it. A point on an exclusion zone's boundary is
  breached; a point on an inclusion zone's boundary is allowed. "On the boundary" is decided exactly
  (rational arithmetic when floating point cannot tell).
- The vehicle must be outside every exclusion zone and inside every inclusion zone: with several
  inclusion zones, their intersection is the allowed area (ArduPilot's rule).
- No zone at all: never breached.

Every query counts its work on the index's ``WorkMeter`` (one unit: one point-edge or point-circle
distance, one edge of a ray cast, one zone looked at), so a caller that must bound its work per control
step (the route search, firmware_py.route) can; the count costs one addition per query.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from fractions import Fraction
from numbers import Real

#: The farthest a zone's point may be from the origin, and its largest radius (m: a quarter of the
#: Earth's circumference; beyond, no index could hold it: a NaN cell), and the shortest edge and the
#: smallest radius (m: a MAVLink fence item's resolution is about 1 cm; below, an edge's 1 / length^2
#: overflows).
MAX_DISTANCE_M = 1.0e7
MIN_SIZE_M = 1.0e-6
#: The most cells a side of a polygon's grid has (cell_m given): bounds the index's memory.
MAX_CELLS_PER_SIDE = 256
#: How far (relative to the coordinates' magnitude) the index's cell tests look beyond a cell, so
#: that rounding in a cell's bounds or in an edge test can never put a point in the wrong cell.
CELL_SLACK = 1e-9
#: Shewchuk's error bound for the floating-point orientation test (orient2dfast's ccwerrboundA).
_EPS = 2.0 ** -53
_ORIENTATION_BOUND = (3.0 + 16.0 * _EPS) * _EPS


class FenceError(ValueError):
    """A fence that cannot be accepted. ``result``: the MAV_MISSION_RESULT name without its prefix that a
    MISSION_ACK should carry ("ERROR", "INVALID_PARAM1", ...); str(e): one line naming the zone
    (by its index, e.g. 'polygon 2', 'circle 0') and what is wrong with the value."""

    def __init__(self, message: str, result: str = "ERROR"):
        super().__init__(message)
        self.result = result


class WorkMeter:
    """Units of geometric work done (a count that only grows): one point-edge or point-circle distance,
    one edge of a ray cast or of an exact on-edge test, one zone or grid cell looked at."""

    __slots__ = ("units",)

    def __init__(self) -> None:
        self.units = 0


@dataclass(frozen=True)
class PolygonZone:
    vertices: tuple[tuple[float, float], ...]  # (x, y) m, in order, not closed (last != first)
    inclusion: bool  # True: the vehicle must stay inside; False: keep out


@dataclass(frozen=True)
class CircleZone:
    centre: tuple[float, float]  # (x, y) m
    radius: float  # m, > 0
    inclusion: bool


@dataclass(frozen=True)
class Fence:
    polygons: tuple[PolygonZone, ...] = ()
    circles: tuple[CircleZone, ...] = ()

    @property
    def empty(self) -> bool:
        return not self.polygons and not self.circles

    @property
    def zone_count(self) -> int:
        return len(self.polygons) + len(self.circles)


# -- exact geometry ------------------------------------------------------------------------------


def _orientation(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> int:
    """The sign of (b - a) x (c - a), exactly: +1 c left of a->b, -1 right, 0 on the line. Floating
    point when its error bound allows, rational arithmetic otherwise (rare: nearly collinear points)."""
    left = (bx - ax) * (cy - ay)
    right = (by - ay) * (cx - ax)
    det = left - right
    bound = _ORIENTATION_BOUND * (abs(left) + abs(right))
    if det > bound:
        return 1
    if -det > bound:
        return -1
    exact = (Fraction(bx) - Fraction(ax)) * (Fraction(cy) - Fraction(ay)) \
        - (Fraction(by) - Fraction(ay)) * (Fraction(cx) - Fraction(ax))
    return (exact > 0) - (exact < 0)


def _on_segment(x: float, y: float, ax: float, ay: float, bx: float, by: float) -> bool:
    """Whether (x, y) lies exactly on the closed segment a-b."""
    return (min(ax, bx) <= x <= max(ax, bx) and min(ay, by) <= y <= max(ay, by)
            and _orientation(ax, ay, bx, by, x, y) == 0)


def _segments_meet(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float],
                   d: tuple[float, float]) -> bool:
    """Whether the closed segments a-b and c-d share a point (crossing or touching), exactly."""
    o1 = _orientation(*a, *b, *c)
    o2 = _orientation(*a, *b, *d)
    o3 = _orientation(*c, *d, *a)
    o4 = _orientation(*c, *d, *b)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and _on_segment(*c, *a, *b)) or (o2 == 0 and _on_segment(*d, *a, *b))
            or (o3 == 0 and _on_segment(*a, *c, *d)) or (o4 == 0 and _on_segment(*b, *c, *d)))


def point_in_polygon(x: float, y: float, vertices) -> bool:
    """Whether (x, y) is inside the polygon or on its boundary: an exact on-edge test, then plain ray
    casting (a ray towards +x). The reference FenceIndex is tested equal to."""
    xj, yj = vertices[-1]
    for xi, yi in vertices:
        if _on_segment(x, y, xi, yi, xj, yj):
            return True
        xj, yj = xi, yi
    inside = False
    xj, yj = vertices[-1]
    for xi, yi in vertices:
        if (yi > y) != (yj > y) and x < xi + (y - yi) * (xj - xi) / (yj - yi):
            inside = not inside
        xj, yj = xi, yi
    return inside


def polygon_is_simple(vertices) -> bool:
    """Whether the polygon (at least 3 distinct consecutive vertices) has no self-intersection."""
    return _first_self_intersection(vertices) is None


def _first_self_intersection(vertices) -> tuple[int, int] | None:
    """(i, j), i < j, of two edges that meet where they may not, or None. Edge k runs from vertex k
    to vertex k + 1. Non-adjacent edges may not share any point; adjacent ones only their common
    vertex (a collinear fold back is an overlap). A sweep over the edges sorted by their west end
    tests only pairs whose x extents overlap: O(n^2) at worst, far fewer pairs in practice."""
    n = len(vertices)
    ends = [(vertices[k], vertices[(k + 1) % n]) for k in range(n)]
    order = sorted(range(n), key=lambda k: min(ends[k][0][0], ends[k][1][0]))
    boxes = [(min(a[0], b[0]), max(a[0], b[0]), min(a[1], b[1]), max(a[1], b[1])) for a, b in ends]
    found: tuple[int, int] | None = None
    for position, first in enumerate(order):
        _, east, south, north = boxes[first]
        for second in order[position + 1:]:
            other_west, _, other_south, other_north = boxes[second]
            if other_west > east:
                break
            if other_south > north or other_north < south:
                continue
            i, j = min(first, second), max(first, second)
            if j == i + 1 or (i == 0 and j == n - 1):  # adjacent: they share a vertex
                (ax, ay), (bx, by) = ends[i] if j == i + 1 else ends[j]
                cx, cy = ends[j][1] if j == i + 1 else ends[i][1]
                folds_back = (_orientation(ax, ay, bx, by, cx, cy) == 0
                              and (bx - ax) * (cx - bx) + (by - ay) * (cy - by) < 0)
                if not folds_back:
                    continue
            elif not _segments_meet(*ends[i], *ends[j]):
                continue
            if found is None or (i, j) < found:
                found = (i, j)
    return found


# -- validation ----------------------------------------------------------------------------------


def _is_number(value) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def _check_point(point, label: str, what: str) -> None:
    """FenceError unless ``point`` is a pair of finite numbers; ``what`` names it in ``label``."""
    if not (isinstance(point, (tuple, list)) and len(point) == 2 and all(map(_is_number, point))):
        raise FenceError(f"{label}: {what} must be an (x, y) pair of numbers in m (got {point!r})", "INVALID")
    for axis, value, result in (("x", point[0], "INVALID_PARAM5_X"), ("y", point[1], "INVALID_PARAM6_Y")):
        if not math.isfinite(value):
            raise FenceError(f"{label}: {what} {axis} is not finite ({value!r})", result)
        if abs(value) > MAX_DISTANCE_M:
            raise FenceError(f"{label}: {what} {axis} is {value:g} m from the origin, more than {MAX_DISTANCE_M:g}",
                             result)


def _check_inclusion(zone, label: str) -> None:
    if not isinstance(zone.inclusion, bool):
        raise FenceError(f"{label}: inclusion must be True or False (got {zone.inclusion!r})", "INVALID")


def _validate_polygon(zone, label: str) -> None:
    if not isinstance(zone, PolygonZone):
        raise FenceError(f"{label}: not a PolygonZone (got {type(zone).__name__})", "INVALID")
    _check_inclusion(zone, label)
    vertices = zone.vertices
    if not isinstance(vertices, (tuple, list)):
        raise FenceError(f"{label}: vertices must be a sequence of (x, y) pairs (got {vertices!r:.60})", "INVALID")
    if len(vertices) < 3:
        raise FenceError(f"{label}: {len(vertices)} vertices, a polygon needs at least 3", "INVALID_PARAM1")
    for k, vertex in enumerate(vertices):
        _check_point(vertex, label, f"vertex {k}")
    n = len(vertices)
    for k in range(n):
        (ax, ay), (bx, by) = vertices[k], vertices[(k + 1) % n]
        if (ax, ay) == (bx, by):
            closing = " (the first vertex is not repeated at the end)" if k == n - 1 else ""
            raise FenceError(f"{label}: vertices {k} and {(k + 1) % n} are the same point "
                             f"({ax:g}, {ay:g}){closing}", "ERROR")
        if math.hypot(bx - ax, by - ay) < MIN_SIZE_M:
            raise FenceError(f"{label}: vertices {k} and {(k + 1) % n} are {math.hypot(bx - ax, by - ay):g} m apart, "
                             f"less than {MIN_SIZE_M:g}", "ERROR")
    crossing = _first_self_intersection([tuple(v) for v in vertices])
    if crossing is not None:
        i, j = crossing
        edge = (lambda k: f"edge {k} ({vertices[k][0]:g}, {vertices[k][1]:g})-"
                          f"({vertices[(k + 1) % n][0]:g}, {vertices[(k + 1) % n][1]:g})")
        raise FenceError(f"{label}: self-intersecting, {edge(i)} meets {edge(j)}", "ERROR")


def _validate_circle(zone, label: str) -> None:
    if not isinstance(zone, CircleZone):
        raise FenceError(f"{label}: not a CircleZone (got {type(zone).__name__})", "INVALID")
    _check_inclusion(zone, label)
    _check_point(zone.centre, label, "centre")
    if not (_is_number(zone.radius) and math.isfinite(zone.radius) and zone.radius > 0):
        raise FenceError(f"{label}: radius must be a finite number of m > 0 (got {zone.radius!r})", "INVALID_PARAM1")
    if not MIN_SIZE_M <= zone.radius <= MAX_DISTANCE_M:
        raise FenceError(f"{label}: radius must be from {MIN_SIZE_M:g} to {MAX_DISTANCE_M:g} m (got {zone.radius!r})",
                         "INVALID_PARAM1")


def validate_fence(fence: Fence) -> None:
    """FenceError (one line, with the MISSION_ACK result) for the first zone that cannot be accepted:
    a polygon of fewer than 3 vertices, a non-finite coordinate or one more than MAX_DISTANCE_M from the
    origin, two consecutive vertices equal (last == first included) or closer than MIN_SIZE_M, a
    self-intersecting polygon; a circle radius not finite, or outside [MIN_SIZE_M, MAX_DISTANCE_M]."""
    for k, zone in enumerate(fence.polygons):
        _validate_polygon(zone, f"polygon {k}")
    for k, zone in enumerate(fence.circles):
        _validate_circle(zone, f"circle {k}")


# -- the index -----------------------------------------------------------------------------------


def _point_segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def _segment_box_distance(ax: float, ay: float, bx: float, by: float,
                          x0: float, y0: float, x1: float, y1: float) -> float:
    """The distance between the segment a-b and the box [x0, x1] x [y0, y1] (0 when they meet)."""
    if max(ax, bx) >= x0 and min(ax, bx) <= x1 and max(ay, by) >= y0 and min(ay, by) <= y1:
        dx, dy = bx - ax, by - ay
        sides = [dx * (cy - ay) - dy * (cx - ax) for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1))]
        if min(sides) <= 0.0 <= max(sides):  # the segment's line separates no corner from the rest
            return 0.0
    # apart: the nearest pair of points has a box corner or a segment end in it
    corners = min(_point_segment_distance(cx, cy, ax, ay, bx, by)
                  for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)))
    ends = min(math.hypot(max(x0 - px, 0.0, px - x1), max(y0 - py, 0.0, py - y1)) for px, py in ((ax, ay), (bx, by)))
    return min(corners, ends)


class _DistanceGrid:
    """The edges nearest each cell of a uniform grid over a box: a cell keeps every edge whose lower
    bound on the distance from the cell is no more than an upper bound from one edge (the nearest-looking
    one's far corner), nearest bound first, so a query measures edges only until the next bound passes
    the best distance found. An edge is (ax, ay, bx, by, bx - ax, by - ay, 1 / length^2)."""

    __slots__ = ("cells", "nx", "ny", "x_scale", "xmax", "xmin", "y_scale", "ymax", "ymin")

    def __init__(self, edges, box: tuple[float, float, float, float], nx: int, ny: int, slack: float):
        self.xmin, self.ymin, self.xmax, self.ymax = box
        self.nx, self.ny = nx, ny
        cell_w, cell_h = (self.xmax - self.xmin) / nx, (self.ymax - self.ymin) / ny
        self.x_scale, self.y_scale = 1.0 / cell_w, 1.0 / cell_h
        boxes = [(min(e[0], e[2]), max(e[0], e[2]), min(e[1], e[3]), max(e[1], e[3])) for e in edges]
        # the squared gap between a cell's box and an edge's box, a column part plus a row part
        columns = [[max(west - (x0 + cell_w), x0 - east, 0.0) ** 2 for west, east, _, _ in boxes]
                   for x0 in (self.xmin + i * cell_w for i in range(nx))]
        rows = [[max(south - (y0 + cell_h), y0 - north, 0.0) ** 2 for _, _, south, north in boxes]
                for y0 in (self.ymin + j * cell_h for j in range(ny))]
        self.cells = []
        for j, row in enumerate(rows):
            y0, y1 = self.ymin + j * cell_h, self.ymin + (j + 1) * cell_h
            for i, column in enumerate(columns):
                x0, x1 = self.xmin + i * cell_w, self.xmin + (i + 1) * cell_w
                gaps = list(map(operator.add, column, row))
                edge = edges[gaps.index(min(gaps))]
                reach = max(_point_segment_distance(cx, cy, *edge[:4])
                            for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1))) + slack
                half_w, half_h = cell_w / 2, cell_h / 2
                centre_x, centre_y = x0 + half_w, y0 + half_h
                candidates = []
                for k in [k for k, gap in enumerate(gaps) if gap <= reach * reach]:
                    ax, ay, _, _, dx, dy, inverse = edges[k]
                    # the larger of two lower bounds: the boxes' gap, the gap to the edge's line
                    line = (abs((centre_x - ax) * dy - (centre_y - ay) * dx) - abs(dy) * half_w - abs(dx) * half_h) \
                        * math.sqrt(inverse)
                    bound = max(math.sqrt(gaps[k]), line) - slack
                    if bound <= reach:
                        candidates.append((max(bound, 0.0) ** 2, k))
                self.cells.append(tuple((bound, *edges[k]) for bound, k in sorted(candidates)))

    def nearest_squared(self, x: float, y: float, best: float, meter: WorkMeter) -> float | None:
        """min(best, the squared distance from (x, y) to the nearest edge), or None outside the box."""
        if not (self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax):
            return None
        i = int((x - self.xmin) * self.x_scale)
        j = int((y - self.ymin) * self.y_scale)
        nx = self.nx
        return _nearest_squared(x, y, self.cells[(j if j < self.ny else self.ny - 1) * nx + (i if i < nx else nx - 1)],
                                best, meter)


def _nearest_squared(x: float, y: float, edges, best: float, meter: WorkMeter) -> float:
    """min(best, the squared distance from (x, y) to the edges): (bound, *edge) tuples in order of
    their lower bounds, measured until the next bound reaches the best (each one measured a unit)."""
    measured = 1
    for bound, ax, ay, bx, by, dx, dy, inverse in edges:
        if bound >= best:
            break
        measured += 1
        t = ((x - ax) * dx + (y - ay) * dy) * inverse
        if t <= 0.0:
            ex, ey = x - ax, y - ay
        elif t >= 1.0:
            ex, ey = x - bx, y - by
        else:
            ex, ey = x - (ax + t * dx), y - (ay + t * dy)
        squared = ex * ex + ey * ey
        if squared < best:  # noqa: PLR1730 (min() is a call, dearer in this loop)
            best = squared
    meter.units += measured
    return best


class _PolygonIndex:
    """One polygon: a containment grid over its bounding box, about 2*sqrt(n) cells a side, and a
    distance grid of a quarter as many cells (the depth of a breach). A containment cell holds either a
    constant verdict (no edge comes within the slack of it) or (the edges crossing it, for the exact
    on-edge test; the edges a +x ray from the cell may cross, for ray casting done as in
    point_in_polygon, with the same arithmetic, so the answers are identical)."""

    __slots__ = (
        "_distance",
        "_meter",
        "_slack",
        "edges",
        "inclusion",
        "inside_cells",
        "nx",
        "ny",
        "unbounded_edges",
        "x_scale",
        "xmax",
        "xmin",
        "y_scale",
        "ymax",
        "ymin",
    )

    def __init__(self, zone: PolygonZone, cell_m: float | None, slack: float, meter: WorkMeter):
        vertices = [(float(x), float(y)) for x, y in zone.vertices]
        self._meter = meter
        n = len(vertices)
        self.inclusion = zone.inclusion
        xs, ys = [v[0] for v in vertices], [v[1] for v in vertices]
        self.xmin, self.xmax, self.ymin, self.ymax = min(xs), max(xs), min(ys), max(ys)
        width, height = self.xmax - self.xmin, self.ymax - self.ymin  # > 0: a simple polygon has area
        if cell_m is None:
            self.nx = self.ny = max(1, math.ceil(2.0 * math.sqrt(n)))
        else:
            self.nx = min(MAX_CELLS_PER_SIDE, max(1, math.ceil(width / cell_m)))
            self.ny = min(MAX_CELLS_PER_SIDE, max(1, math.ceil(height / cell_m)))
        self.x_scale, self.y_scale = self.nx / width, self.ny / height
        # edge k: vertex k-1 -> vertex k, the pairing (and arithmetic) of point_in_polygon's ray casting
        self.edges = tuple((xi, yi, xj, yj, xj - xi, yj - yi, 1.0 / ((xj - xi) ** 2 + (yj - yi) ** 2))
                           for (xi, yi), (xj, yj) in ((vertices[k], vertices[k - 1]) for k in range(n)))
        self.unbounded_edges = tuple((0.0, *edge) for edge in self.edges)
        self._build_containment(slack)
        self._slack = slack
        self._distance: _DistanceGrid | None = None  # built at the first distance asked, or prepared

    def _build_containment(self, slack: float) -> None:
        nx, ny, edges = self.nx, self.ny, self.edges
        cell_w, cell_h = (self.xmax - self.xmin) / nx, (self.ymax - self.ymin) / ny
        crossing: list[list] = [[] for _ in range(nx * ny)]
        for edge in edges:  # only the cells under the edge's bounding box can cross it
            xi, yi, xj, yj = edge[:4]
            i0, i1 = self._column(min(xi, xj) - slack), self._column(max(xi, xj) + slack)
            j0, j1 = self._row(min(yi, yj) - slack), self._row(max(yi, yj) + slack)
            for j in range(j0, j1 + 1):
                y0 = self.ymin + j * cell_h
                for i in range(i0, i1 + 1):
                    x0 = self.xmin + i * cell_w
                    if _segment_box_distance(xi, yi, xj, yj, x0, y0, x0 + cell_w, y0 + cell_h) <= slack:
                        crossing[j * nx + i].append(edge)
        self.inside_cells = []
        for j in range(ny):
            y0, y1 = self.ymin + j * cell_h, self.ymin + (j + 1) * cell_h
            row = [e for e in edges if max(e[1], e[3]) >= y0 - slack and min(e[1], e[3]) <= y1 + slack]
            for i in range(nx):
                x0, x1 = self.xmin + i * cell_w, self.xmin + (i + 1) * cell_w
                if crossing[j * nx + i]:
                    self.inside_cells.append((tuple(e[:4] for e in crossing[j * nx + i]),
                                              tuple(e[:6] for e in row if max(e[0], e[2]) >= x0 - slack)))
                else:  # nothing crosses the cell: its centre's verdict holds for all of it
                    x, y = (x0 + x1) / 2, (y0 + y1) / 2
                    inside = False
                    for xi, yi, xj, yj, dx, dy, _ in row:
                        if (yi > y) != (yj > y) and x < xi + (y - yi) * dx / dy:
                            inside = not inside
                    self.inside_cells.append(inside)

    def _column(self, x: float) -> int:
        return min(self.nx - 1, max(0, int((x - self.xmin) * self.x_scale)))

    def _row(self, y: float) -> int:
        return min(self.ny - 1, max(0, int((y - self.ymin) * self.y_scale)))

    def contains(self, x: float, y: float) -> bool:
        """point_in_polygon(x, y), from the grid."""
        if x < self.xmin or x > self.xmax or y < self.ymin or y > self.ymax:
            self._meter.units += 1
            return False
        i = int((x - self.xmin) * self.x_scale)
        j = int((y - self.ymin) * self.y_scale)
        nx = self.nx
        cell = self.inside_cells[(j if j < self.ny else self.ny - 1) * nx + (i if i < nx else nx - 1)]
        if cell is True or cell is False:
            self._meter.units += 1
            return cell
        crossing, ray = cell
        self._meter.units += 1 + len(crossing) + len(ray) // 4  # (an edge of a ray cast: a quarter of a distance)
        for ax, ay, bx, by in crossing:
            if ((ax <= x <= bx or bx <= x <= ax) and (ay <= y <= by or by <= y <= ay)
                    and _orientation(ax, ay, bx, by, x, y) == 0):
                return True
        inside = False
        for xi, yi, xj, yj, dx, dy in ray:
            if (yi > y) != (yj > y) and x < xi + (y - yi) * dx / dy:
                inside = not inside
        return inside

    def outside_squared(self, x: float, y: float) -> float:
        """The squared distance from (x, y) to the bounding box (0 inside it): a lower bound on the
        squared distance to the boundary."""
        ex = self.xmin - x if x < self.xmin else x - self.xmax if x > self.xmax else 0.0
        ey = self.ymin - y if y < self.ymin else y - self.ymax if y > self.ymax else 0.0
        return ex * ex + ey * ey

    def prepare_distance(self) -> None:
        if self._distance is None:  # coarser than the containment grid: it serves only the depth of a breach
            self._distance = _DistanceGrid(self.edges, (self.xmin, self.ymin, self.xmax, self.ymax),
                                           (self.nx + 1) // 2, (self.ny + 1) // 2, self._slack)

    def distance_squared(self, x: float, y: float) -> float:
        """The squared distance from (x, y) to the boundary: from the grid inside the bounding box,
        every edge outside it."""
        self.prepare_distance()
        found = self._distance.nearest_squared(x, y, math.inf, self._meter)
        return _nearest_squared(x, y, self.unbounded_edges, math.inf, self._meter) if found is None else found


#: Exclusion circles beyond this many are found through a grid (_CircleGrid) rather than a scan of all.
CIRCLE_SCAN_MAX = 8
#: The units a point query costs whatever the fence (the call, the checks, the lookups: measured, as the
#: rest of the counts are, by the us per unit of each kind of work; benchmarks/bench_route.py).
QUERY_UNITS = 4


class _CircleGrid:
    """The exclusion circles near each cell of a uniform grid over their bounding box padded by a quarter
    each way, about 4 cells a circle: per cell, ``cover``, the circles whose disk comes within the slack of
    the cell (in their order: a point's breach verdict), and ``near``, (lower bound, x, y, r) of each circle
    that may hold the nearest boundary from a point of the cell outside every circle, nearest bound first
    (a query measures them until the next bound passes the best, as _DistanceGrid does edges)."""

    __slots__ = ("cover", "near", "nx", "ny", "x_scale", "xmax", "xmin", "y_scale", "ymax", "ymin")

    def __init__(self, circles: tuple, slack: float):
        xmin, xmax = min(c[1] - c[3] for c in circles), max(c[1] + c[3] for c in circles)
        ymin, ymax = min(c[2] - c[3] for c in circles), max(c[2] + c[3] for c in circles)
        pad_x, pad_y = (xmax - xmin) / 4, (ymax - ymin) / 4
        self.xmin, self.xmax, self.ymin, self.ymax = xmin - pad_x, xmax + pad_x, ymin - pad_y, ymax + pad_y
        cell = math.sqrt((self.xmax - self.xmin) * (self.ymax - self.ymin) / (4 * len(circles)))
        self.nx = min(MAX_CELLS_PER_SIDE, max(1, math.ceil((self.xmax - self.xmin) / cell)))
        self.ny = min(MAX_CELLS_PER_SIDE, max(1, math.ceil((self.ymax - self.ymin) / cell)))
        cell_w, cell_h = (self.xmax - self.xmin) / self.nx, (self.ymax - self.ymin) / self.ny
        self.x_scale, self.y_scale = 1.0 / cell_w, 1.0 / cell_h
        # the squared gap between a cell's box and a centre, a column part plus a row part
        columns = [[max(cx - (x0 + cell_w), x0 - cx, 0.0) ** 2 for _, cx, _, _ in circles]
                   for x0 in (self.xmin + i * cell_w for i in range(self.nx))]
        rows = [[max(cy - (y0 + cell_h), y0 - cy, 0.0) ** 2 for _, _, cy, _ in circles]
                for y0 in (self.ymin + j * cell_h for j in range(self.ny))]
        self.cover, self.near = [], []
        for j, row in enumerate(rows):
            y0, y1 = self.ymin + j * cell_h, self.ymin + (j + 1) * cell_h
            for i, column in enumerate(columns):
                x0, x1 = self.xmin + i * cell_w, self.xmin + (i + 1) * cell_w
                gaps = [math.sqrt(g) - c[3] for g, c in zip(map(operator.add, column, row), circles)]
                self.cover.append(tuple(c for gap, c in zip(gaps, circles) if gap <= slack))
                _, cx, cy, r = circles[gaps.index(min(gaps))]
                reach = max(math.hypot(px - cx, py - cy) - r for px, py in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)))
                reach += slack
                self.near.append(tuple(sorted((max(gap - slack, 0.0), c[1], c[2], c[3])
                                              for gap, c in zip(gaps, circles) if gap - slack <= reach)))

    def cell(self, x: float, y: float) -> int | None:
        """The cell of (x, y), None outside the grid."""
        if not (self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax):
            return None
        i, j = int((x - self.xmin) * self.x_scale), int((y - self.ymin) * self.y_scale)
        return (j if j < self.ny else self.ny - 1) * self.nx + (i if i < self.nx else self.nx - 1)


class FenceIndex:
    """A precomputed index of a validated fence so that a point query costs a few edge tests, not one
    per edge (the control step asks it every 0.1 s; the simulator asks for the clearance every plant
    step). Per polygon, a containment grid over its bounding box, about 2*sqrt(n) cells a side (or
    ``cell_m`` m cells, at most MAX_CELLS_PER_SIDE a side), and a distance grid for the depth of a
    breach; over all the polygons, a distance grid of the nearest edges of any of them over their
    bounding box padded by a quarter each way; over the exclusion circles (more than CIRCLE_SCAN_MAX),
    a grid of those covering and those nearest each cell (_CircleGrid); the inclusion circles, a scan.
    Beyond the padding, the clearance measures the edges of the polygons whose bounding box is nearer
    than the best so far, and every exclusion circle. ``meter`` counts the work of every query."""

    def __init__(self, fence: Fence, cell_m: float | None = None):
        validate_fence(fence)
        if cell_m is not None and not (_is_number(cell_m) and math.isfinite(cell_m) and cell_m > 0):
            raise ValueError(f"cell_m must be a finite number of m > 0, got {cell_m!r}")
        self.fence = fence
        self.meter = WorkMeter()
        coordinates = [abs(float(c)) for zone in fence.polygons for vertex in zone.vertices for c in vertex]
        slack = CELL_SLACK * max(1.0, *coordinates) if coordinates else 0.0
        self._polygons = tuple(_PolygonIndex(zone, cell_m, slack, self.meter) for zone in fence.polygons)
        # (number, x, y, radius) of the circles of each kind, in their order
        circles = [(k, float(c.centre[0]), float(c.centre[1]), float(c.radius)) for k, c in enumerate(fence.circles)]
        self._inclusion_circles = tuple(c for c in circles if fence.circles[c[0]].inclusion)
        self._exclusion_circles = tuple(c for c in circles if not fence.circles[c[0]].inclusion)
        self._circle_grid: _CircleGrid | None = None
        if len(self._exclusion_circles) > CIRCLE_SCAN_MAX:
            magnitude = max(abs(c) for _, x, y, r in self._exclusion_circles for c in (x, y, r))
            self._circle_grid = _CircleGrid(self._exclusion_circles, CELL_SLACK * max(1.0, magnitude))
        self._polygon_names = tuple(f"{'inclusion' if p.inclusion else 'exclusion'} polygon {k}"
                                    for k, p in enumerate(fence.polygons))
        self._circle_names = tuple(f"{'inclusion' if c.inclusion else 'exclusion'} circle {k}"
                                   for k, c in enumerate(fence.circles))
        self._cell_m, self._slack = cell_m, slack
        # the distance grids serve only clearance(): built at its first call, or by prepare_clearance()
        # (the breach verdict needs the containment grids alone, a fraction of the build)
        self._nearest: _DistanceGrid | None = None
        self._nearest_built = False
        #: The route planner's segment test of this fence (firmware_py.route.zones_of), built once.
        self.zones = None

    def _build_nearest(self) -> None:
        self._nearest_built = True
        if self._polygons:
            edges = [edge for polygon in self._polygons for edge in polygon.edges]
            xmin, xmax = min(p.xmin for p in self._polygons), max(p.xmax for p in self._polygons)
            ymin, ymax = min(p.ymin for p in self._polygons), max(p.ymax for p in self._polygons)
            pad_x, pad_y = (xmax - xmin) / 4, (ymax - ymin) / 4
            box = (xmin - pad_x, ymin - pad_y, xmax + pad_x, ymax + pad_y)
            if self._cell_m is None:  # about 4 cells an edge, square
                cell = math.sqrt((box[2] - box[0]) * (box[3] - box[1]) / (4 * len(edges)))
            else:
                cell = self._cell_m
            nx = min(MAX_CELLS_PER_SIDE, max(1, math.ceil((box[2] - box[0]) / cell)))
            ny = min(MAX_CELLS_PER_SIDE, max(1, math.ceil((box[3] - box[1]) / cell)))
            self._nearest = _DistanceGrid(edges, box, nx, ny, self._slack)

    def prepare_clearance(self) -> None:
        """Build the distance grids now (``clearance`` builds them at its first call otherwise): where the
        index is made off the control loop, so that the loop's first route search does not build them."""
        if not self._nearest_built:
            self._build_nearest()
        for polygon in self._polygons:  # the depth of a breach (a way out of a zone, a refuge)
            polygon.prepare_distance()

    @staticmethod
    def _finite(x: float, y: float) -> None:
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"fence query point must be finite, got ({x!r}, {y!r})")

    def _covering(self, x: float, y: float) -> tuple:
        """The exclusion circles that may contain (x, y) (all of them beyond the grid, or without one)."""
        grid = self._circle_grid
        cell = None if grid is None else grid.cell(x, y)
        circles = self._exclusion_circles if cell is None else grid.cover[cell]
        self.meter.units += 1 + len(circles) // 3  # (a point-in-circle test: a third of a distance)
        return circles

    def breached(self, x: float, y: float) -> bool:
        """True when (x, y) m is inside (or on the boundary of) any exclusion zone, or outside any
        inclusion zone (on its boundary is inside). Never for an empty fence. ValueError for a
        non-finite point."""
        return self.breached_zone(x, y) is not None

    def breached_zone(self, x: float, y: float) -> str | None:
        """None, or the name of the first zone (polygons, then circles) that (x, y) m breaches, e.g.
        "exclusion polygon 1", "inclusion circle 0"."""
        self._finite(x, y)
        self.meter.units += QUERY_UNITS
        for polygon, name in zip(self._polygons, self._polygon_names):
            if polygon.contains(x, y) is not polygon.inclusion:
                return name
        first = None
        for k, cx, cy, radius in self._covering(x, y):
            if (x - cx) ** 2 + (y - cy) ** 2 <= radius * radius:
                first = k
                break
        self.meter.units += len(self._inclusion_circles)
        for k, cx, cy, radius in self._inclusion_circles:
            if first is not None and k > first:
                break
            if (x - cx) ** 2 + (y - cy) ** 2 > radius * radius:
                first = k
                break
        return None if first is None else self._circle_names[first]

    def clearance(self, x: float, y: float) -> float:
        """m from (x, y) to the nearest zone boundary, positive on the allowed side; when breached,
        minus the depth of the deepest breach (the distance back to the boundary of the zone breached
        furthest). 0 on a boundary (breached() says which side that is); +inf for an empty fence.
        Exact to float precision: the minimum over the zones of each one's signed distance."""
        self._finite(x, y)
        meter = self.meter
        meter.units += QUERY_UNITS
        depth = -1.0  # the deepest breach so far; < 0: none
        for polygon in self._polygons:
            if polygon.contains(x, y) is not polygon.inclusion:
                depth = max(depth, math.sqrt(polygon.distance_squared(x, y)))
        for _, cx, cy, radius in self._covering(x, y):
            if (x - cx) ** 2 + (y - cy) ** 2 <= radius * radius:
                depth = max(depth, abs(math.hypot(x - cx, y - cy) - radius))
        meter.units += len(self._inclusion_circles)
        for _, cx, cy, radius in self._inclusion_circles:
            if (x - cx) ** 2 + (y - cy) ** 2 > radius * radius:
                depth = max(depth, abs(math.hypot(x - cx, y - cy) - radius))
        if depth >= 0.0:
            return -depth
        best = math.inf
        for _, cx, cy, radius in self._inclusion_circles:
            best = min(best, abs(math.hypot(x - cx, y - cy) - radius))
        grid = self._circle_grid
        cell = None if grid is None else grid.cell(x, y)
        if cell is None:
            meter.units += len(self._exclusion_circles)
            for _, cx, cy, radius in self._exclusion_circles:
                best = min(best, abs(math.hypot(x - cx, y - cy) - radius))
        else:  # the cell's candidates, nearest lower bound first, until the next bound passes the best
            measured = 1
            for bound, cx, cy, radius in grid.near[cell]:
                if bound >= best:
                    break
                measured += 1
                best = min(best, abs(math.hypot(x - cx, y - cy) - radius))
            meter.units += measured
        best *= best
        if not self._nearest_built:
            self._build_nearest()
        if self._nearest is not None:
            found = self._nearest.nearest_squared(x, y, best, meter)
            if found is not None:
                return math.sqrt(found)
            # beyond the grid: the polygons whose bounding box is nearer than the best so far, nearest first
            meter.units += len(self._polygons)
            for outside, _, polygon in sorted((p.outside_squared(x, y), k, p) for k, p in enumerate(self._polygons)):
                if outside >= best:
                    break
                best = _nearest_squared(x, y, polygon.unbounded_edges, best, meter)
        return math.sqrt(best)
