"""A route round the fence and the guidance along it (pure; stdlib only; SI, local frame: x north, y
east, m). firmware_py.route_search finds the route; firmware_py.avoidance flies it.

**The guidance** (``RouteGuidance``): the law homes to the route's next corner; the corner is passed
once the vehicle is within ``switch_m`` of it or beyond the line through it across the leg; on the last
leg it homes to the recovery point itself, so arrival and hold are the law's own. ``off_route`` is the
distance from the legs in use, which the controller compares with the margin to replan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_py.route_zones import point_segment_distance

Point = tuple[float, float]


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
        return point_segment_distance(x, y, *points[self.leg], *points[self.leg + 1])

    def off_route(self, x: float, y: float) -> float:
        """m from (x, y) to the leg flown (the next one too: a corner just passed is not "off")."""
        points = self.route.points
        last = min(self.leg + 2, len(points) - 1)
        return min(point_segment_distance(x, y, *points[k], *points[k + 1]) for k in range(self.leg, last))
