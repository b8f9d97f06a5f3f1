"""The route round the fence, and the guidance along it (pure; stdlib only; SI, local frame: x north,
y east, m).

**The route** is the shortest path in distance from the vehicle's position to the recovery point that
keeps ``margin`` m from every exclusion zone and ``margin`` m inside every inclusion zone: A* over a
visibility graph (as ArduPilot's AP_OADijkstra) whose nodes are the zones' corners moved out by the
margin (an exclusion polygon's convex corners, an inclusion polygon's reflex corners, a polygon
circumscribing each exclusion circle) and whose edges are the segments that keep the margin. A segment
is judged against the zones themselves (its distance to each, and which side it is on), so a route is
valid by construction whatever the corners are. Where the start or the goal is already closer to a zone
than the margin, the segments from it keep the clearance it has (never less). Where the start is in a
zone (a current or a poor fix carried the estimate there), the route begins with the shortest way out:
to the nearest point past the zone's boundary that keeps the margin (or, where none does, the nearest
point out), by a leg that enters no other zone; through a zone that touches it where every way out ends
in one; else along a climb in clearance (``escape_path``); and on from there.
Shortest in distance, not in time under the current: the law's speed through the water is the same on
every leg, and a route that is shortest in time would lean on a current estimate that may be wrong.

The search runs in slices (``RouteSearch.advance(budget)``, a budget of segment tests), so the control
step does a bounded amount of it each period and the result comes after the same number of steps in
lockstep, in-process and in real time.

**The guidance** (``RouteGuidance``): the law homes to the route's next corner; the corner is passed
once the vehicle is within ``switch_m`` of it or beyond the line through it across the leg; on the last
leg it homes to the recovery point itself, so arrival and hold are the law's own. ``off_route`` is the
distance from the legs in use, which the controller compares with the margin to replan.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Iterator

from firmware_py.fence import Fence, FenceIndex, point_in_polygon

Point = tuple[float, float]

#: Corners are placed this much beyond the margin (and at least MIN_CORNER_OFFSET m out), so that
#: rounding never makes one too close, nor puts one on a boundary at no margin.
CORNER_SLACK = 1.02
MIN_CORNER_OFFSET = 0.05
#: Sides of the polygon that stands for an exclusion circle (it circumscribes the circle + margin).
CIRCLE_SIDES = 16
#: The longest a corner moved out along its bisector may be, in margins (a very sharp corner is cut).
MAX_MITER = 4.0


@dataclass(frozen=True)
class Route:
    """A route: its points from the start to the goal (m), its length (m) and the margin it keeps (m)."""

    points: tuple[Point, ...]
    length_m: float
    margin_m: float
    #: The clearance each leg was judged to keep (m; 0 for the legs out of a zone); () where not known.
    clearances: tuple[float, ...] = ()


@dataclass(frozen=True)
class NoRoute:
    """No route keeps the margin; ``reason`` says why, in one line."""

    reason: str


def _seg_seg_distance(ax, ay, bx, by, cx, cy, dx, dy) -> float:
    """The distance between segments a-b and c-d (0 when they meet)."""
    d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)  # a and b against the line c-d
    d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)  # c and d against the line a-b
    d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    if ((d1 > 0.0 > d2) or (d1 < 0.0 < d2)) and ((d3 > 0.0 > d4) or (d3 < 0.0 < d4)):
        return 0.0  # a proper crossing; a touch is an end's distance of 0 below
    return min(_point_seg(ax, ay, cx, cy, dx, dy), _point_seg(bx, by, cx, cy, dx, dy),
               _point_seg(cx, cy, ax, ay, bx, by), _point_seg(dx, dy, ax, ay, bx, by))


def _point_seg(px, py, ax, ay, bx, by) -> float:
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / length2))
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


class Zones:
    """The fence as the segment test needs it: per polygon its edges and bounding box; per circle its
    centre and radius."""

    def __init__(self, fence: Fence):
        self.polygons = []
        for zone in fence.polygons:
            vertices = tuple((float(x), float(y)) for x, y in zone.vertices)
            edges = tuple((*vertices[k], *vertices[(k + 1) % len(vertices)]) for k in range(len(vertices)))
            xs, ys = [v[0] for v in vertices], [v[1] for v in vertices]
            box = (min(xs), min(ys), max(xs), max(ys))
            mid_x, mid_y = 0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])
            reach = max(math.hypot(x - mid_x, y - mid_y) for x, y in vertices)  # a circle round the polygon
            self.polygons.append((vertices, edges, box, mid_x, mid_y, reach, zone.inclusion))
        self.circles = tuple((float(c.centre[0]), float(c.centre[1]), float(c.radius), c.inclusion)
                             for c in fence.circles)

    def segment_clear(self, a: Point, b: Point, clearance: float) -> bool:
        """Whether the segment a-b keeps ``clearance`` m from every zone's boundary, on its allowed side."""
        ax, ay = a
        bx, by = b
        lo_x, hi_x = min(ax, bx) - clearance, max(ax, bx) + clearance
        lo_y, hi_y = min(ay, by) - clearance, max(ay, by) + clearance
        for vertices, edges, (x0, y0, x1, y1), mid_x, mid_y, reach, inclusion in self.polygons:
            near = (not (hi_x < x0 or lo_x > x1 or hi_y < y0 or lo_y > y1)
                    and _point_seg(mid_x, mid_y, ax, ay, bx, by) <= reach + clearance)
            if near:
                for cx, cy, dx, dy in edges:
                    if max(cx, dx) >= lo_x and min(cx, dx) <= hi_x and max(cy, dy) >= lo_y and min(cy, dy) <= hi_y:
                        distance = _seg_seg_distance(ax, ay, bx, by, cx, cy, dx, dy)
                        if distance < clearance or distance == 0.0:  # never onto a boundary, even at no margin
                            return False
            # clear of every edge: the whole segment is on one side; the midpoint says which
            inside = near and point_in_polygon(0.5 * (ax + bx), 0.5 * (ay + by), vertices)
            if inside is not inclusion:
                return False
        for cx, cy, radius, inclusion in self.circles:
            if inclusion:  # convex: both ends far enough inside
                inner = radius - clearance
                if math.hypot(ax - cx, ay - cy) > inner or math.hypot(bx - cx, by - cy) > inner:
                    return False
            elif _point_seg(cx, cy, ax, ay, bx, by) < radius + clearance:
                return False
        return True


def _corners(fence: Fence, margin: float) -> list[Point]:
    """Candidate route corners: the polygons' corners that a shortest path can bend round, moved out
    (into the allowed side) by the margin; a circumscribing polygon of each exclusion circle."""
    out = []
    offset = max(margin * CORNER_SLACK, MIN_CORNER_OFFSET)
    for zone in fence.polygons:
        vertices = [(float(x), float(y)) for x, y in zone.vertices]
        n = len(vertices)
        area2 = sum(vertices[k][0] * vertices[(k + 1) % n][1] - vertices[(k + 1) % n][0] * vertices[k][1]
                    for k in range(n))
        ccw = area2 > 0.0
        for k in range(n):
            (px, py), (vx, vy), (nx, ny) = vertices[k - 1], vertices[k], vertices[(k + 1) % n]
            turn = (vx - px) * (ny - vy) - (vy - py) * (nx - vx)
            convex = (turn > 0.0) == ccw  # convex as seen from the polygon's inside
            if convex == zone.inclusion:  # exclusion: bend round convex corners; inclusion: round reflex ones
                continue
            # the two edges' normals towards the allowed side; the corner moved to `offset` from both lines
            normals = []
            for (sx, sy), (ex, ey) in (((px, py), (vx, vy)), ((vx, vy), (nx, ny))):
                length = math.hypot(ex - sx, ey - sy)
                if length == 0.0:
                    break
                tx, ty = (ex - sx) / length, (ey - sy) / length
                out_x, out_y = (ty, -tx) if ccw else (-ty, tx)  # outward of the polygon
                if zone.inclusion:
                    out_x, out_y = -out_x, -out_y
                normals.append((out_x, out_y))
            if len(normals) < 2:
                continue
            (n1x, n1y), (n2x, n2y) = normals
            dot = n1x * n2x + n1y * n2y
            miter = min(1.0 / max(1.0 + dot, 1e-12), MAX_MITER * MAX_MITER / 2.0)
            mx, my = (n1x + n2x) * miter, (n1y + n2y) * miter
            scale = math.hypot(mx, my)
            if scale > MAX_MITER:  # a sharp corner: the miter point capped, and one beside each edge
                mx, my = mx / scale * MAX_MITER, my / scale * MAX_MITER
                out.append((vx + offset * n1x * 1.5, vy + offset * n1y * 1.5))
                out.append((vx + offset * n2x * 1.5, vy + offset * n2y * 1.5))
            out.append((vx + offset * mx, vy + offset * my))
    for c in fence.circles:
        if c.inclusion:
            continue
        radius = (float(c.radius) + offset) / math.cos(math.pi / CIRCLE_SIDES)
        for k in range(CIRCLE_SIDES):
            angle = 2.0 * math.pi * k / CIRCLE_SIDES
            out.append((float(c.centre[0]) + radius * math.cos(angle), float(c.centre[1]) + radius * math.sin(angle)))
    return out


#: Breached first steps out (into a touching zone) that a way out is continued from, nearest first.
ESCAPE_CHAIN = 3


def _ways_out(fence: Fence, start: Point) -> list[tuple[Point, Point]]:
    """(a point on the boundary, the unit direction out of the zone there) for every edge of every zone
    that ``start`` breaches: the foot of the perpendicular from ``start``; per breached circle, along its
    radius."""
    sx, sy = start
    ways = []
    for zone in fence.polygons:
        vertices = [(float(x), float(y)) for x, y in zone.vertices]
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
    for c in fence.circles:
        cx, cy, radius = float(c.centre[0]), float(c.centre[1]), float(c.radius)
        r = math.hypot(sx - cx, sy - cy)
        if (r <= radius) is c.inclusion:
            continue
        ux, uy = ((sx - cx) / r, (sy - cy) / r) if r > 0.0 else (1.0, 0.0)
        sign = -1.0 if c.inclusion else 1.0  # outside an inclusion circle: in towards the centre
        ways.append(((cx + radius * ux, cy + radius * uy), (sign * ux, sign * uy)))
    return ways


def _others(fence: Fence, start: Point) -> Zones:
    """The zones that ``start`` does not breach (a way out may cross only the boundaries of those it does)."""
    sx, sy = start
    polygons = tuple(z for z in fence.polygons
                     if point_in_polygon(sx, sy, [(float(x), float(y)) for x, y in z.vertices]) is z.inclusion)
    circles = tuple(c for c in fence.circles
                    if (math.hypot(sx - float(c.centre[0]), sy - float(c.centre[1])) <= float(c.radius)) is c.inclusion)
    return Zones(Fence(polygons, circles))


#: The climb in clearance (``climb``): the first probe step (m), and the most steps taken.
CLIMB_STEP_M = 4.0
CLIMB_STEPS = 40
_PROBES = tuple((math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)) for k in range(8))


def climb(index: FenceIndex, start: Point, want_m: float) -> list[Point]:
    """The points of a climb in clearance from ``start`` (itself left out): 8 probes round the point,
    CLIMB_STEP_M apart, the best taken while it gains, the step halved when none does, CLIMB_STEPS at
    most, until the clearance is ``want_m``. From inside a zone the clearance (minus the depth) rises
    out of it, round what is in the way. At most 8 x CLIMB_STEPS point queries of the index."""
    x, y = start
    best, step = index.clearance(x, y), CLIMB_STEP_M
    path = []
    for _ in range(CLIMB_STEPS):
        if best >= want_m or step < 0.25:
            break
        gain, px, py = max((index.clearance(x + step * dx, y + step * dy), x + step * dx, y + step * dy)
                           for dx, dy in _PROBES)
        if gain > best + 1e-9:
            best, x, y = gain, px, py
            path.append((x, y))
        else:
            step /= 2.0
    return path


def _escapes(fence: Fence, index: FenceIndex, start: Point, margin: float,
             others: Zones | None = None) -> tuple[list[Point], list]:
    """(the points out of every zone, those that keep the margin first, nearest first; the first steps
    out that end in another zone, with the point just short of the boundary there, nearest first).
    ``others``: ``_others(fence, start)``, if the caller has it."""
    sx, sy = start
    others = _others(fence, start) if others is None else others
    free, blocked = [], []
    for (fx, fy), (ux, uy) in _ways_out(fence, start):
        offset = max(margin * CORNER_SLACK, MIN_CORNER_OFFSET)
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
    # those that keep the margin first (a way out into a gap narrower than it leads nowhere), nearest first
    free.sort(key=lambda p: (index.clearance(*p) < margin * (1.0 - 1e-9), math.hypot(p[0] - sx, p[1] - sy)))
    blocked.sort(key=lambda b: math.hypot(b[0][0] - sx, b[0][1] - sy))
    return free, blocked


def escape_points(fence: Fence, index: FenceIndex, start: Point, margin: float) -> list[Point]:
    """Points out of every zone that ``start`` breaches, nearest first: per edge of a breached polygon
    the foot of the perpendicular from ``start``, carried on past the boundary by the margin (or by
    half, a quarter, ... of it, down to MIN_CORNER_OFFSET, where the margin runs into another zone);
    per breached circle the same along its radius. Only points that breach no zone, reached by a leg
    that enters no zone ``start`` is not in; those that keep the margin from every zone first."""
    return _escapes(fence, index, start, margin)[0]


def escape_path(fence: Fence, index: FenceIndex, start: Point, margin: float) -> tuple[Point, ...] | None:
    """The way out of the zones ``start`` breaches (the points after ``start``): the first of
    ``escape_points``; where every way out ends in a zone that touches this one, the shortest way on
    out of it, from the ESCAPE_CHAIN nearest such steps; else the points of a ``climb`` in clearance,
    if it ends out of every zone; None when there is none."""
    others = _others(fence, start)
    free, blocked = _escapes(fence, index, start, margin, others)
    if free:
        return (free[0],)
    best = None
    for step, short in blocked[:ESCAPE_CHAIN]:
        if not others.segment_clear(start, short, 0.0):
            continue  # the boundary is reached through another zone: not a zone touching this one
        onward = escape_points(fence, index, step, margin)
        if onward:
            length = math.dist(start, step) + math.dist(step, onward[0])
            if best is None or length < best[0]:
                best = (length, (step, onward[0]))
    if best is not None:
        return best[1]
    # round what is in the way: a climb in clearance, which rises out of the zones it is in
    path = climb(index, start, margin)
    if path and not index.breached(*path[-1]):
        return tuple(path)
    return None


class RouteSearch:
    """A* from ``start`` to ``goal`` over the visibility graph of ``fence`` with ``margin`` m, run in
    slices: ``advance(budget)`` does at most ``budget`` segment tests and returns the Route or NoRoute
    once found, None while it is still searching. ``tests`` counts the segment tests done."""

    def __init__(self, fence: Fence, start: Point, goal: Point, margin: float, index: FenceIndex | None = None):
        if not (math.isfinite(margin) and margin >= 0.0):
            raise ValueError(f"route margin must be a finite number of m >= 0, got {margin!r}")
        for name, (x, y) in (("start", start), ("goal", goal)):
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"route {name} must be finite, got ({x!r}, {y!r})")
        self.fence, self.margin = fence, margin
        self.start, self.goal = (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))
        self.index = index if index is not None else FenceIndex(fence)
        self.tests = 0
        self.result: Route | NoRoute | None = None
        self._work: Iterator[None] = self._search()

    def advance(self, budget: int) -> Route | NoRoute | None:
        """At most ``budget`` (>= 1) more segment tests; the result once there is one."""
        if self.result is None:
            stop = self.tests + max(1, budget)
            for _ in self._work:
                if self.tests >= stop:
                    break
        return self.result

    def run(self) -> Route | NoRoute:
        """The search to its end (tests, benchmarks, offline tools)."""
        while self.result is None:
            self.advance(1 << 30)
        return self.result

    def _clear(self, a: Point, b: Point, clearance: float) -> bool:
        self.tests += 1
        return self._zones.segment_clear(a, b, clearance)

    def _search(self) -> Iterator[None]:
        margin, goal, index = self.margin, self.goal, self.index
        goal_clear = index.clearance(*goal)
        if goal_clear < 0.0 or index.breached(*goal):
            self.result = NoRoute(f"the recovery point ({goal[0]:.1f}, {goal[1]:.1f}) m is in a fence zone")
            return
        # in a zone: out of it by the shortest way first, and the search from there
        lead: tuple[Point, ...] = ()
        start = self.start
        if index.breached(*start):
            path = escape_path(self.fence, index, start, margin)
            if path is None:
                self.result = NoRoute(f"the vehicle ({start[0]:.1f}, {start[1]:.1f}) m is in a fence zone "
                                      "with no way out")
                return
            lead, start = (start, *path[:-1]), path[-1]
        lead_m = sum(math.dist(a, b) for a, b in zip((*lead, start), (*lead, start)[1:]))
        start_clear = index.clearance(*start)
        self._zones = Zones(self.fence)
        yield
        start_need, goal_need = min(margin, start_clear), min(margin, goal_clear)
        corners = [c for c in _corners(self.fence, margin)
                   if not index.breached(*c) and index.clearance(*c) >= margin * (1.0 - 1e-9)]
        nodes = [start, goal, *corners]  # 0: start, 1: goal
        need = [start_need, goal_need] + [margin] * len(corners)
        yield
        best = {0: 0.0}
        came: dict[int, int] = {}
        done = set()
        gx, gy = goal
        queue = [(math.hypot(start[0] - gx, start[1] - gy), 0.0, 0)]
        while queue:
            _, cost, k = heapq.heappop(queue)
            if k in done:
                continue
            if k == 1:
                path = [1]
                while path[-1] != 0:
                    path.append(came[path[-1]])
                order = tuple(reversed(path))
                points = lead + tuple(nodes[j] for j in order)
                clearances = (0.0,) * len(lead) + tuple(min(need[a], need[b]) for a, b in zip(order, order[1:]))
                self.result = Route(points, lead_m + cost, margin, clearances)
                return
            done.add(k)
            here = nodes[k]
            for j, there in enumerate(nodes):
                if j in done or j == k:
                    continue
                step = math.hypot(there[0] - here[0], there[1] - here[1])
                if cost + step >= best.get(j, math.inf):
                    continue
                ok = self._clear(here, there, min(need[k], need[j]))
                yield
                if ok:
                    best[j] = cost + step
                    came[j] = k
                    heapq.heappush(queue, (cost + step + math.hypot(there[0] - gx, there[1] - gy), cost + step, j))
        self.result = NoRoute(f"no route keeps {margin:.1f} m from the fence zones")


def plan_route(fence: Fence, start: Point, goal: Point, margin: float,
               index: FenceIndex | None = None) -> Route | NoRoute:
    """The route from ``start`` to ``goal`` keeping ``margin`` m from the zones, in one call."""
    return RouteSearch(fence, start, goal, margin, index).run()


class RouteGuidance:
    """Where the law homes to along a route: the next corner, then the goal itself (the last leg)."""

    def __init__(self, route: Route, switch_m: float):
        if not (math.isfinite(switch_m) and switch_m > 0.0):
            raise ValueError(f"route switch radius must be a finite number of m > 0, got {switch_m!r}")
        self.route, self.switch_m = route, switch_m
        self.leg = 0  # the leg flown: from points[leg] to points[leg + 1]

    @property
    def final(self) -> bool:
        return self.leg >= len(self.route.points) - 2

    def steer(self, x: float, y: float) -> Point:
        """The point the law homes to from (x, y); passes corners as the vehicle reaches them."""
        points = self.route.points
        while not self.final:
            (ax, ay), (bx, by) = points[self.leg], points[self.leg + 1]
            ex, ey = bx - ax, by - ay
            passed = (x - bx) * ex + (y - by) * ey >= 0.0  # beyond the line through the corner across the leg
            if passed or math.hypot(x - bx, y - by) <= self.switch_m:
                self.leg += 1
                continue
            return bx, by
        return points[-1]

    def remaining_m(self, x: float, y: float) -> float:
        """m still to fly from (x, y): to the point homed to, then along the legs after it."""
        points = self.route.points
        here = self.leg + 1  # the point homed to (the goal on the last leg)
        way = math.hypot(points[here][0] - x, points[here][1] - y)
        for k in range(here, len(points) - 1):
            way += math.hypot(points[k + 1][0] - points[k][0], points[k + 1][1] - points[k][1])
        return way

    def leg_clearance(self) -> float:
        """The clearance the leg flown was judged to keep (m; 0 when not known)."""
        clearances = self.route.clearances
        return clearances[self.leg] if self.leg < len(clearances) else 0.0

    def off_leg(self, x: float, y: float) -> float:
        """m from (x, y) to the leg flown."""
        points = self.route.points
        return _point_seg(x, y, *points[self.leg], *points[self.leg + 1])

    def off_route(self, x: float, y: float) -> float:
        """m from (x, y) to the leg flown (the next one too: a corner just passed is not "off")."""
        points = self.route.points
        last = min(self.leg + 2, len(points) - 1)
        return min(_point_seg(x, y, *points[k], *points[k + 1]) for k in range(self.leg, last))
