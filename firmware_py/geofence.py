"""The fence in force and its breach monitor (pure; time injected).

The keep-out zones, the inclusion fence and the rally points an operator uploaded (or the
deployment's config gave) are held twice: as uploaded, in degrees (firmware_py.plan_file), so a
download gives back what was sent; and in the local frame as a precomputed index
(firmware_py.fence), so the checks cost a few edge tests. A new set is checked whole before it
replaces the old one: the zones themselves, the recovery point and every rally point outside
every exclusion zone and inside the inclusion fence.

A breach (the estimate inside an exclusion zone or outside the inclusion fence) is declared once
it has held FTC_FENCE_DEB seconds, so navigation noise at a boundary does not flicker it; a start
inside a zone is a breach like any other; a breach ends, said, when the estimate is back on the
allowed side, when the fence is cleared, or when it is no longer monitored. A breach is reported here,
not acted on: the route round the zones (firmware_py.avoidance) is what keeps the vehicle out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol, Sequence

from firmware_py.fence import Fence, FenceError, FenceIndex
from firmware_py.geo import Origin, to_geodetic, to_local
from firmware_py.params import FLOAT, INT, ParamDef
from firmware_py.plan_file import GeoFence, Plan, RallyPoint, to_geo_fence, to_local_fence
from firmware_py.route_zones import prepared

PARAMS = (
    ParamDef("FTC_FENCE_EN", INT, 1, 0, 1, "",
             "1: the fence is monitored (a breach is said at once, CRITICAL, and counted in FENCE_STATUS); "
             "0: not monitored. MAV_CMD_DO_FENCE_ENABLE sets it."),
    ParamDef("FTC_FENCE_DEB", FLOAT, 1.0, 0.0, 60.0, "s",
             "A breach, and its end, is declared once the estimate has stayed on that side of the boundary "
             "this long (navigation noise at a boundary)."),
)

#: The most polygon vertices and circles a fence may have (MISSION_COUNT beyond it: NO_SPACE).
MAX_FENCE_ITEMS = 250
#: The most rally points.
MAX_RALLY_POINTS = 100


@dataclass(frozen=True)
class FenceReport:
    """What the ground-station side says about the fence (FENCE_STATUS, SYS_STATUS)."""

    present: bool  # a fence with at least one zone is in force
    enabled: bool  # and it is monitored (FTC_FENCE_EN)
    breached: bool  # a breach is declared now
    breach_count: int  # breaches declared since the start
    breach_time: float | None  # s, controller clock: when the last one was declared
    zone: str | None  # the zone of the breach declared now, e.g. "exclusion polygon 1"


NO_FENCE = FenceReport(False, False, False, 0, None, None)


class CheckedPlan(NamedTuple):
    """A plan found fit to be put in force (Geofence.check, Geofence.check_local): as uploaded, and in the
    local frame (m): its zones, their index (None: no zone) and its rally points."""

    plan: Plan
    fence: Fence
    index: FenceIndex | None
    rally: tuple[tuple[float, float], ...]


class PlanInForce(Protocol):
    """What the avoidance and the pickup read of the plan in force (a Geofence): the local zones, their
    index (None: no zone) and the rally points (m)."""

    fence: Fence
    index: FenceIndex | None
    rally: tuple[tuple[float, float], ...]


def side_of(zone: str) -> str:
    """Where a point that breaches ``zone`` (a breached_zone name) is: outside a keep-in, inside a keep-out."""
    return "outside" if zone.startswith("inclusion") else "inside"


def check_point(index: FenceIndex | None, x: float, y: float, what: str) -> None:
    """FenceError if the point (x, y) m is not allowed by ``index``'s fence; ``what`` names it."""
    if index is None:
        return
    if not (math.isfinite(x) and math.isfinite(y)):  # (no zone can judge it; refused, never raised)
        raise FenceError(f"{what} ({x!r}, {y!r}) is not a finite point", "INVALID")
    zone = index.breached_zone(x, y)
    if zone is not None:
        raise FenceError(f"{what} (x={x:.1f} m, y={y:.1f} m) is {side_of(zone)} {zone}")


def check_size(fence: Fence) -> None:
    """FenceError (NO_SPACE) if ``fence`` has more than MAX_FENCE_ITEMS polygon vertices and circles."""
    if len(fence.circles) + sum(len(p.vertices) for p in fence.polygons) > MAX_FENCE_ITEMS:
        raise FenceError(f"more than {MAX_FENCE_ITEMS} fence items", "NO_SPACE")


class Geofence:
    """The fence and rally points in force, in ``origin``'s local frame, and the breach verdict."""

    def __init__(self, origin: Origin) -> None:
        self.origin = origin
        self.plan = Plan()
        self.fence = Fence()
        self.index: FenceIndex | None = None
        self.rally: tuple[tuple[float, float], ...] = ()  # (x, y) m of each rally point
        # the breach monitor
        self.breached = False
        self.zone: str | None = None
        self.breach_count = 0
        self.breach_time: float | None = None
        self._since: float | None = None  # when the estimate went to the other side of the verdict
        self._report: FenceReport = NO_FENCE  # the last report, built again only when it changes

    # -- what is in force ---------------------------------------------------------

    def check(self, plan: Plan, home: tuple[float, float]) -> CheckedPlan:
        """``plan`` in the local frame, if it may replace the one in force with the recovery point at
        ``home`` (m); FenceError (one line) if not."""
        if len(plan.rally) > MAX_RALLY_POINTS:
            raise FenceError(f"more than {MAX_RALLY_POINTS} rally points", "NO_SPACE")
        if plan.fence == self.plan.fence:  # the zones in force (a rally-point change): their index serves
            fence, index = self.fence, self.index
        else:
            fence = to_local_fence(plan.fence, self.origin)
            index = self._index(fence)
        rally = tuple(to_local(p.lat_deg, p.lon_deg, self.origin) for p in plan.rally)
        return self._checked(plan, fence, index, rally, home)

    def check_local(self, fence: Fence, rally: Sequence[tuple[float, float]], home: tuple[float, float],
                    index: FenceIndex | None = None) -> CheckedPlan:
        """A plan drawn in the local frame (the simulator's scenes, a rollout's fence), ``index`` its
        zones' if it is at hand: the same checks as :meth:`check`, the zones kept as they are (m), and the
        plan in degrees about the origin beside them."""
        if len(rally) > MAX_RALLY_POINTS:
            raise FenceError(f"more than {MAX_RALLY_POINTS} rally points", "NO_SPACE")
        check_size(fence)
        if index is None:
            index = self.index if fence == self.fence else self._index(fence)
        elif not fence.empty:
            prepared(index)  # (its grids and segment test, if the caller has not built them: here, not in a step)
        rally = tuple(rally)
        plan = Plan(to_geo_fence(fence, self.origin),
                    tuple(RallyPoint(*to_geodetic(x, y, self.origin)) for x, y in rally))
        return self._checked(plan, fence, None if fence.empty else index, rally, home)

    @staticmethod
    def _index(fence: Fence) -> FenceIndex | None:
        """The index of ``fence``'s zones (validating them), its clearance prepared; None without a zone."""
        check_size(fence)
        if fence.empty:
            return None
        # validates the zones; the distance grids and the segment test built here (the upload's check
        # thread), not in the avoidance's first step
        return prepared(FenceIndex(fence))

    @staticmethod
    def _checked(plan: Plan, fence: Fence, index: FenceIndex | None, rally: tuple, home: tuple[float, float]):
        check_point(index, home[0], home[1], "the recovery point")
        for number, (x, y) in enumerate(rally):
            check_point(index, x, y, f"rally point {number}")
        return CheckedPlan(plan, fence, index, rally)

    def replace(self, plan: Plan, home: tuple[float, float]) -> None:
        """Put ``plan`` in force (FenceError, and nothing changed, if it may not be). A breach declared
        holds: the next estimate is judged against the new zones, and the breach ends, or goes on, as
        any other would (never ended unsaid, never counted twice)."""
        self.install(self.check(plan, home))

    def install(self, checked: CheckedPlan) -> None:
        """Put in force the plan :meth:`check` (or :meth:`check_local`) found fit."""
        plan = checked.plan
        changed = plan.fence != self.plan.fence
        self.plan, self.fence, self.index, self.rally = checked
        if changed:  # a breach declared ends, if it does, at the next update (said, as any end)
            self._since = None

    def with_fence(self, fence: GeoFence) -> Plan:
        """The plan in force with its fence replaced by ``fence`` (rally points kept)."""
        return Plan(fence=fence, rally=self.plan.rally)

    def with_rally(self, rally: tuple[RallyPoint, ...]) -> Plan:
        """The plan in force with its rally points replaced by ``rally`` (fence kept)."""
        return Plan(fence=self.plan.fence, rally=tuple(rally))

    def check_home(self, x: float, y: float) -> None:
        """FenceError if the fence in force does not allow the recovery point at (x, y) m."""
        check_point(self.index, x, y, "the recovery point")

    @property
    def present(self) -> bool:
        return self.index is not None

    # -- the breach monitor -------------------------------------------------------

    def update(self, now: float, position: tuple[float, float] | None, enabled: bool,
               debounce_s: float) -> str | None:
        """Judge the estimate ``position`` (m; None while navigation is not valid: the verdict holds)
        at ``now``; returns the text of a breach declared or ended now, else None."""
        if not (enabled and self.index is not None):
            was = self.breached
            self.breached, self.zone, self._since = False, None, None
            if was:  # never ended unsaid
                return "Fence breach ended: " + ("no fence in force" if self.index is None else "fence not monitored")
            return None
        if position is None:  # the verdict holds; a change under way starts again after the gap
            self._since = None
            return None
        x, y = position
        zone = self.index.breached_zone(x, y)
        if (zone is not None) == self.breached:
            self._since = None
            if zone is not None:
                self.zone = zone
            return None
        if self._since is None or now < self._since:  # (a clock that went back starts it again)
            self._since = now
        if now - self._since < debounce_s:
            return None
        self._since = None
        if zone is not None:
            self.breached, self.zone = True, zone
            self.breach_count += 1
            self.breach_time = now
            return f"FENCE BREACH: {side_of(zone)} {zone} at x={x:.1f} m, y={y:.1f} m"
        self.breached, self.zone = False, None
        return "Fence breach ended"

    def report(self, enabled: bool) -> FenceReport:
        """The report now (the core publishes one at every step: the last one is kept while it holds)."""
        present = self.index is not None
        wanted = (present, enabled and present, self.breached, self.breach_count, self.breach_time, self.zone)
        last = self._report
        if (last.present, last.enabled, last.breached, last.breach_count, last.breach_time, last.zone) != wanted:
            self._report = FenceReport(*wanted)
        return self._report
