"""The route search: the route round the fence (pure; stdlib only; SI, local frame: x north, y east, m).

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

The search runs in slices of work (``SlicedWork.advance(budget)``), so the control step does a bounded
amount of it each period, whatever the fence, and the result comes after the same number of steps in
lockstep, in-process and in real time. Every part counts on the fence index's WorkMeter (one unit: one
point-edge distance; firmware_py.fence): the corners and their filter, each index query and segment
test (exclusion circles in buckets: a segment meets the circles near it, not all of them), each node
the A* looks at. The A* tests a segment only when it takes a node from its queue (lazily), so a route
costs a test a node taken, not one a node reached. Past ENCLOSURE_AFTER units it shares its slices with
a flood fill that can prove the goal or the start walled in by gaps narrower than the route needs
(``walled_in``: no route at once, where the A* would have searched the whole graph). A search that has
done ``max_work`` units ends as no route.
"""

from __future__ import annotations

import heapq
import math
from typing import Iterator

from firmware_py.fence import Fence, FenceIndex
from firmware_py.route import NoRoute, Point, Route
from firmware_py.route_escape import corner_offset, escape_path_work
from firmware_py.route_zones import Zones, zones_of
from firmware_py.sliced_work import SlicedWork, finish

#: Sides of the polygon that stands for an exclusion circle (it circumscribes the circle + margin).
CIRCLE_SIDES = 16
#: The longest a corner moved out along its bisector may be, in margins (a very sharp corner is cut).
MAX_MITER = 4.0


def _polygon_corners(zone, offset: float) -> list[Point]:
    """The corners of a polygon zone that a shortest path can bend round, moved out (into the allowed side)
    by ``offset``: an exclusion polygon's convex corners, an inclusion polygon's reflex ones."""
    out = []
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
    return out


def _circle_corners(circle, offset: float) -> list[Point]:
    """The corners of a polygon of CIRCLE_SIDES sides circumscribing an exclusion circle grown by ``offset``."""
    radius = (float(circle.radius) + offset) / math.cos(math.pi / CIRCLE_SIDES)
    cx, cy = float(circle.centre[0]), float(circle.centre[1])
    return [(cx + radius * math.cos(2.0 * math.pi * k / CIRCLE_SIDES), cy + radius * math.sin(2.0 * math.pi * k / CIRCLE_SIDES))
            for k in range(CIRCLE_SIDES)]


def candidate_corners(fence: Fence, margin: float) -> list[Point]:
    """Candidate route corners: the polygons' corners that a shortest path can bend round, moved out
    (into the allowed side) by the margin; a circumscribing polygon of each exclusion circle."""
    offset = corner_offset(margin)
    out = [corner for zone in fence.polygons for corner in _polygon_corners(zone, offset)]
    return out + [corner for c in fence.circles if not c.inclusion for corner in _circle_corners(c, offset)]


#: The enclosure test (``RouteSearch``): its passes' cells per margin (a coarse pass, then a fine one that
#: proves gaps up to 1.88 x the margin closed), and the most cells a pass judges before it gives up.
ENCLOSURE_CELLS_PER_MARGIN = (4, 12)
ENCLOSURE_MAX_CELLS = 20_000
#: The A* works alone for this many units before the enclosure test shares the search with it, a slice of
#: ENCLOSURE_SLICE units each in turn (most routes are found before it starts: no later than without it).
ENCLOSURE_AFTER = 40_000
ENCLOSURE_SLICE = 2_000
_NEIGHBOURS = tuple((di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj)
#: Nodes of the A* looked at between two yields (each one unit: a distance and a comparison).
NODE_CHUNK = 64


class RouteSearch(SlicedWork):
    """A* from ``start`` to ``goal`` over the visibility graph of ``fence`` with ``margin`` m, run in
    slices of work (SlicedWork: every part counted, the corners and their filter, each segment test and
    index query, each node looked at); ``result``: the Route or NoRoute once found. From ENCLOSURE_AFTER
    units on it shares its slices with an enclosure test that can prove there is no route (NoRoute at
    once: the goal or the start walled in by gaps narrower than the route needs). ``max_work``: a search
    that has done this many units ends as NoRoute (found within the bound)."""

    def __init__(self, fence: Fence, start: Point, goal: Point, margin: float, index: FenceIndex | None = None,
                 max_work: int | None = None):
        if not (math.isfinite(margin) and margin >= 0.0):
            raise ValueError(f"route margin must be a finite number of m >= 0, got {margin!r}")
        for name, (x, y) in (("start", start), ("goal", goal)):
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"route {name} must be finite, got ({x!r}, {y!r})")
        self.fence, self.margin = fence, margin
        self.start, self.goal = (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))
        self.index = index if index is not None else FenceIndex(fence)
        self._zones: Zones | None = None
        super().__init__(self.index.meter, max_work)

    def too_long(self) -> NoRoute:
        return NoRoute(f"no route found within the search's bound ({self.max_work} units of work)")

    def _run(self) -> Iterator[None]:
        margin, goal, index, meter = self.margin, self.goal, self.index, self.meter
        goal_clear = index.clearance(*goal)
        if goal_clear < 0.0 or index.breached(*goal):
            self.result = NoRoute(f"the recovery point ({goal[0]:.1f}, {goal[1]:.1f}) m is in a fence zone")
            return
        # in a zone: out of it by the shortest way first, and the search from there
        lead: tuple[Point, ...] = ()
        start = self.start
        if index.breached(*start):
            path = yield from escape_path_work(self.fence, index, start, margin)
            if path is None:
                self.result = NoRoute(f"the vehicle ({start[0]:.1f}, {start[1]:.1f}) m is in a fence zone "
                                      "with no way out")
                return
            lead, start = (start, *path[:-1]), path[-1]
        lead_m = sum(math.dist(a, b) for a, b in zip((*lead, start), (*lead, start)[1:]))
        start_clear = index.clearance(*start)
        self._zones = zones_of(index)
        yield
        start_need, goal_need = min(margin, start_clear), min(margin, goal_clear)
        direct = min(start_need, goal_need)
        if self._clear(start, goal, direct):  # the straight line, the shortest of all: no graph needed
            self.result = Route((*lead, start, goal), lead_m + math.dist(start, goal), margin,
                                (0.0,) * len(lead) + (direct,))
            return
        yield
        offset = corner_offset(margin)
        corners = []
        keep = margin * (1.0 - 1e-9)
        zones = [(zone, _polygon_corners) for zone in self.fence.polygons]
        zones += [(c, _circle_corners) for c in self.fence.circles if not c.inclusion]
        for zone, corners_of in zones:
            candidates = corners_of(zone, offset)
            meter.units += len(getattr(zone, "vertices", candidates)) + len(candidates)
            for corner in candidates:
                # at a margin over 0 a clearance of at least it is outside every zone (a breached point's
                # clearance is at most 0): one query; at 0 a point on a keep-out boundary has 0 too
                if index.clearance(*corner) >= keep and (keep > 0.0 or not index.breached(*corner)):
                    corners.append(corner)
                yield
        nodes = [start, goal, *corners]  # 0: start, 1: goal
        need = [start_need, goal_need] + [margin] * len(corners)
        yield
        found = self._astar(nodes, need, lead, lead_m)
        enclosure = None
        threshold = min(start_need, goal_need)
        if threshold >= margin / 4.0 and threshold > 0.0:  # (less: the cells so small the test is not worth it)
            enclosure = enclosure_work(index, start, goal, threshold)
        share_from = self.spent() + ENCLOSURE_AFTER
        turn, turn_ends = found, None
        while True:
            try:
                next(turn)
            except StopIteration as stop:
                if turn is found:
                    self.result = stop.value
                    return
                enclosure = None  # it could not prove there is none: the A* alone from here
                if stop.value is not None:
                    self.result = NoRoute(f"no route keeps {margin:.1f} m from the fence zones: {stop.value}")
                    return
                turn = found
            yield
            if enclosure is not None and self.spent() >= share_from:
                if turn_ends is None or self.spent() >= turn_ends:
                    turn = enclosure if turn is found else found
                    turn_ends = self.spent() + ENCLOSURE_SLICE

    def _clear(self, a: Point, b: Point, clearance: float) -> bool:
        return self._zones.segment_clear(a, b, clearance)

    def _astar(self, nodes: list, need: list, lead: tuple, lead_m: float) -> Iterator[None]:
        """The shortest way over the visibility graph of ``nodes`` (0: the start, 1: the goal), in slices: A*
        with the segments tested lazily, when a node is taken from the queue rather than when it is reached
        (its tentative cost is a lower bound; the one segment to its parent is tested then, and where it is
        blocked the node takes the best of the nodes already done that it can see). Every node is done at
        its least cost over the graph, as by a plain A* (the heuristic, the distance to the goal, is
        consistent): the same shortest route, for a test per node taken instead of one per node reached.
        Returns the Route or NoRoute."""
        meter, margin = self.meter, self.margin
        gx, gy = self.goal
        count = len(nodes)
        heuristic = []
        for chunk in range(0, count, NODE_CHUNK):
            heuristic += [math.hypot(x - gx, y - gy) for x, y in nodes[chunk:chunk + NODE_CHUNK]]
            meter.units += min(count, chunk + NODE_CHUNK) - chunk
            yield
        best = {0: 0.0}  # the least cost known of each node (tentative until it is done)
        came: dict[int, int] = {}
        done: dict[int, float] = {}  # the nodes done, and their cost: final
        blocked: dict[int, set] = {}  # per node, the done nodes it was found not to see
        queue = [(heuristic[0], 0.0, 0, -1)]  # (f, cost, node, its parent: -1 when the segment was tested)
        while queue:
            _, cost, j, parent = heapq.heappop(queue)
            meter.units += 1
            if j in done or cost > best.get(j, math.inf):
                continue  # done already, or a stale entry
            here = nodes[j]
            if parent >= 0:  # the segment from the parent, tested now
                ok = self._clear(nodes[parent], here, min(need[parent], need[j]))
                yield
                if not ok:
                    seen = blocked.setdefault(j, set())
                    seen.add(parent)
                    # the best done node that sees it: in order of cost, tested until one does
                    options = []
                    for chunk, k in enumerate(done):
                        if k not in seen:
                            options.append((done[k] + math.hypot(nodes[k][0] - here[0], nodes[k][1] - here[1]), k))
                        if chunk % NODE_CHUNK == NODE_CHUNK - 1:
                            meter.units += NODE_CHUNK
                            yield
                    heapq.heapify(options)
                    meter.units += len(done) % NODE_CHUNK + 1
                    yield
                    best[j] = math.inf
                    while options:
                        via, k = heapq.heappop(options)
                        meter.units += 1
                        ok = self._clear(nodes[k], here, min(need[k], need[j]))
                        yield
                        if ok:
                            best[j], came[j] = via, k
                            heapq.heappush(queue, (via + heuristic[j], via, j, -1))
                            break
                        seen.add(k)
                    continue
            if j == 1:
                path = [1]
                while path[-1] != 0:
                    path.append(came[path[-1]])
                order = tuple(reversed(path))
                points = lead + tuple(nodes[k] for k in order)
                clearances = (0.0,) * len(lead) + tuple(min(need[a], need[b]) for a, b in zip(order, order[1:]))
                return Route(points, lead_m + cost, margin, clearances)
            done[j] = cost
            hx, hy = here
            for chunk in range(0, count, NODE_CHUNK):
                for k in range(chunk, min(count, chunk + NODE_CHUNK)):
                    if k in done:
                        continue
                    there = nodes[k]
                    reach = cost + math.hypot(there[0] - hx, there[1] - hy)
                    if reach < best.get(k, math.inf):
                        best[k], came[k] = reach, j
                        heapq.heappush(queue, (reach + heuristic[k], reach, k, j))
                meter.units += min(count, chunk + NODE_CHUNK) - chunk
                yield
        return NoRoute(f"no route keeps {margin:.1f} m from the fence zones")

def enclosure_work(index: FenceIndex, start: Point, goal: Point, clearance: float) -> Iterator[None]:
    """``walled_in`` in slices (yields between cells); returns why, or None."""
    for cells in ENCLOSURE_CELLS_PER_MARGIN:
        reason = yield from _enclosure(index, start, goal, clearance, clearance / cells)
        if reason is not None:
            return reason
    return None


def walled_in(index: FenceIndex, start: Point, goal: Point, clearance: float) -> str | None:
    """Why no way from ``start`` to ``goal`` keeps ``clearance`` m from ``index``'s zones, if a flood fill
    proves it ("the recovery point is walled in", "the vehicle is walled in"); None when it cannot (there
    may be a way, or the fill gave up). Sound, not complete: the coarse pass proves a gap under 1.65 x the
    clearance closed round an enclosure of up to ENCLOSURE_MAX_CELLS cells of a quarter of it (about 120 m
    across at 8 m), the fine pass one under 1.88 x round an enclosure a ninth of that area; a wider gap
    never."""
    return finish(enclosure_work(index, start, goal, clearance))


def _enclosure(index: FenceIndex, start: Point, goal: Point, clearance: float, size: float) -> Iterator[None]:
    """One pass of ``walled_in`` in slices: a flood fill over square cells of ``size``, 8-connected, of the
    cells whose centre has at least ``clearance`` less half a diagonal (the clearance changes by at most the
    distance moved, so every point a way may pass lies in such a cell). If the goal's cells, or the start's,
    close on themselves without reaching the other, no way reaches it: returns why, in words; None when
    they meet, reach open water beyond every zone, or ENCLOSURE_MAX_CELLS are judged first."""
    meter = index.meter
    low = clearance * (1.0 - 1e-9) - size * math.sqrt(0.5) * (1.0 + 1e-9)
    gx, gy = goal
    # beyond the zones' box (grown by the clearance and two cells) every point keeps the clearance; with
    # no inclusion zone it is all open water, one piece: a fill that gets there is open
    fence = index.fence
    xs = [float(x) for z in fence.polygons for x, _ in z.vertices]
    ys = [float(y) for z in fence.polygons for _, y in z.vertices]
    for c in fence.circles:
        xs += [float(c.centre[0]) - float(c.radius), float(c.centre[0]) + float(c.radius)]
        ys += [float(c.centre[1]) - float(c.radius), float(c.centre[1]) + float(c.radius)]
    grow = clearance + 2.0 * size
    x0, x1, y0, y1 = min(xs) - grow, max(xs) + grow, min(ys) - grow, max(ys) + grow
    open_water = not any(z.inclusion for z in fence.polygons) and not any(c.inclusion for c in fence.circles)
    meter.units += len(xs)

    def cell(point: Point) -> tuple[int, int]:
        return round((point[0] - gx) / size), round((point[1] - gy) / size)

    def beyond(i: int, j: int) -> bool:
        x, y = gx + i * size, gy + j * size
        return x + size < x0 or x - size > x1 or y + size < y0 or y - size > y1

    judged = 0

    def fill(seed: tuple[int, int], other: tuple[int, int], met: set, filled: set) -> Iterator[None]:
        """-> 'met' (reached ``other`` or a cell of ``met``), 'open', 'closed' or 'gave up', in slices;
        the cells filled go into ``filled``."""
        nonlocal judged
        frontier, seen = [seed], {seed}
        filled.add(seed)
        while frontier:
            i, j = frontier.pop()
            for di, dj in _NEIGHBOURS:
                c = (i + di, j + dj)
                if c in seen:
                    continue
                seen.add(c)
                if c == other or c in met:
                    return "met"
                if open_water and beyond(*c):
                    return "open"
                judged += 1
                if judged > ENCLOSURE_MAX_CELLS:
                    return "gave up"
                if index.clearance(gx + c[0] * size, gy + c[1] * size) >= low:
                    filled.add(c)
                    frontier.append(c)
                yield
        return "closed"

    goal_cell, start_cell = cell(goal), cell(start)
    if goal_cell == start_cell:
        return None
    goal_cells: set = set()
    verdict = yield from fill(goal_cell, start_cell, set(), goal_cells)
    if verdict == "closed":
        return "the recovery point is walled in"
    if verdict != "open":
        return None
    verdict = yield from fill(start_cell, goal_cell, goal_cells, set())
    return "the vehicle is walled in" if verdict == "closed" else None


def plan_route(fence: Fence, start: Point, goal: Point, margin: float,
               index: FenceIndex | None = None) -> Route | NoRoute:
    """The route from ``start`` to ``goal`` keeping ``margin`` m from the zones, in one call."""
    return RouteSearch(fence, start, goal, margin, index).run()
