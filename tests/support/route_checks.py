"""What the route tests share (firmware_py.route_search, firmware_py.avoidance): random fences, the
exhaustive shortest way over the search's graph (Dijkstra over every edge, no heuristic, no pruning), a
plain point-segment distance, and what an Avoidance reads as a test sets it (InForce)."""

from __future__ import annotations

import heapq
import math
import random

from firmware_py.avoidance import PARAMS
from firmware_py.fence import CircleZone, Fence, FenceIndex, PolygonZone
from firmware_py.route_search import candidate_corners
from firmware_py.route_zones import Zones


def random_fence(rng: random.Random, polygons: int = 6, circles: int = 3) -> Fence:
    zones = []
    for _ in range(polygons):
        cx, cy, n = rng.uniform(-80, 80), rng.uniform(-80, 80), rng.randrange(3, 12)
        radii = [rng.uniform(4, 14) for _ in range(n)]
        zones.append(PolygonZone(tuple((cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n))
                                       for k, r in enumerate(radii)), False))
    return Fence(polygons=tuple(zones), circles=tuple(CircleZone((rng.uniform(-80, 80), rng.uniform(-80, 80)),
                                                                 rng.uniform(2, 8), False) for _ in range(circles)))


def exhaustive(fence: Fence, start, goal, margin: float, index: FenceIndex) -> float:
    """Dijkstra over every edge of the same graph (no heuristic, no pruning): the shortest length."""
    zones = Zones(fence)
    need_s, need_g = min(margin, index.clearance(*start)), min(margin, index.clearance(*goal))
    corners = [c for c in candidate_corners(fence, margin)
               if not index.breached(*c) and index.clearance(*c) >= margin * (1 - 1e-9)]
    nodes, need = [start, goal, *corners], [need_s, need_g] + [margin] * len(corners)
    best, queue = {0: 0.0}, [(0.0, 0)]
    while queue:
        cost, k = heapq.heappop(queue)
        if k == 1:
            return cost
        if cost > best[k]:
            continue
        for j in range(len(nodes)):
            if j != k and zones.segment_clear(nodes[k], nodes[j], min(need[k], need[j])):
                c = cost + math.dist(nodes[k], nodes[j])
                if c < best.get(j, math.inf):
                    best[j] = c
                    heapq.heappush(queue, (c, j))
    return math.inf


def point_segment_distance(p, a, b) -> float:
    """m from p to the segment a-b."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / length2))
    return math.hypot(p[0] - a[0] - t * ex, p[1] - a[1] - t * ey)


#: The avoidance's parameters at their defaults, the recovery point at the origin.
AVOIDANCE_DEFAULTS = {**{d.name: d.default for d in PARAMS}, "FTC_HOME_X": 0.0, "FTC_HOME_Y": 0.0}


class InForce:
    """What an Avoidance reads, as a test sets it between steps: the plan in force (``put``: the zones, their
    index, the rally points), the parameters and the current estimate (a Navigation's ``estimate``)."""

    def __init__(self, fence: Fence | None = None, index: FenceIndex | None = None, rally=(), params=None,
                 current=None):
        self.put(fence, index, rally)
        self.params, self.estimate = dict(AVOIDANCE_DEFAULTS if params is None else params), current

    def put(self, fence: Fence | None, index: FenceIndex | None = None, rally=()) -> None:
        self.fence = Fence() if fence is None else fence
        self.index = None if fence is None else index if index is not None else FenceIndex(fence)
        self.rally = tuple(rally)
