"""The obstacles in the simulated sea and the collision judge the SITL plant and homing-eval share.

The obstacles are keep-out (exclusion) and keep-in (inclusion) zones, the plant's truth: held in the
local frame at the controller's origin (x north, y east, m) for the judge, and in degrees as a
QGroundControl plan (firmware_py.plan_file) for what a ground station uploads to the controller.
The judge asks the flight code's own index (firmware_py.fence.FenceIndex) at every plant sample:
a vehicle inside an exclusion zone (its boundary included) or outside an inclusion zone is in
collision; ``collisions`` counts the entries into that state (a start inside a zone is one), and
``min_clearance_m`` is the least clearance over the run (negative: it went in that deep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_py.fence import Fence, FenceIndex
from firmware_py.geo import Origin
from firmware_py.plan_file import GeoFence, Plan, to_geo_fence, to_local_fence


@dataclass(frozen=True)
class Obstacles:
    """The zones of a run: ``fence`` in the local frame at ``origin`` (the truth the judge uses) and
    ``plan`` in degrees (what the ground station uploads, with its rally points); ``source`` names
    where they came from (a file, a scenario's key) for messages."""

    fence: Fence
    plan: Plan
    origin: Origin
    source: str

    def judge(self) -> CollisionJudge:
        return CollisionJudge(self.fence)


def obstacles_of(zones: Fence | GeoFence | Plan, origin: Origin, source: str) -> Obstacles:
    """The Obstacles of zones in the local frame (a Fence: the truth as given, uploaded as its
    geodetic equivalent), or in degrees (a GeoFence, or a Plan with its rally points)."""
    if isinstance(zones, Fence):
        return Obstacles(zones, Plan(fence=to_geo_fence(zones, origin)), origin, source)
    plan = zones if isinstance(zones, Plan) else Plan(fence=zones)
    return Obstacles(to_local_fence(plan.fence, origin), plan, origin, source)


class CollisionJudge:
    """Judges the vehicle's true position at every plant sample against the zones
    (firmware_py.fence.FenceIndex; FenceError for zones that cannot be accepted)."""

    def __init__(self, fence: Fence):
        self.index = FenceIndex(fence)
        self.empty = fence.empty
        self.samples = 0
        self.collisions = 0  # entries into a zone
        self.first_collision_s: float | None = None
        self.first_collision_zone: str | None = None  # e.g. "exclusion polygon 0"
        self.collision_samples = 0  # samples spent in collision
        self.min_clearance_m = math.inf
        self.inside = False  # in collision at the last sample

    def observe(self, t_s: float, x: float, y: float) -> bool:
        """Judge the vehicle at (x, y) m at t_s; True when it is in collision."""
        self.samples += 1
        self.min_clearance_m = min(self.min_clearance_m, self.index.clearance(x, y))
        zone = self.index.breached_zone(x, y)
        inside = zone is not None
        if inside:
            self.collision_samples += 1
            if not self.inside:
                self.collisions += 1
                if self.first_collision_s is None:
                    self.first_collision_s, self.first_collision_zone = t_s, zone
        self.inside = inside
        return inside

    def record(self) -> dict:
        """The run record's keys (homing-eval --json, homing-sitl --json): ``min_clearance_m`` is
        None for a plan without zones (or before any sample)."""
        return {
            "collisions": self.collisions,
            "first_collision_s": self.first_collision_s,
            "first_collision_zone": self.first_collision_zone,
            "collision_samples": self.collision_samples,
            "min_clearance_m": None if math.isinf(self.min_clearance_m) else self.min_clearance_m,
            "obstacle_zones": self.index.fence.zone_count,
        }
