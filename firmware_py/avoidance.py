"""Obstacle avoidance: which point the law homes to while a fence is in force (pure; time injected; SI).

With no fence, or FTC_OA_EN = 0, the law homes to the recovery point, exactly as without this
module. With a fence, ``Avoidance.steer`` (built with what it reads: the fence and rally points in
force, the parameters, the current estimate, and whom to tell) keeps a route (firmware_py.route) from the vehicle to the
recovery point that keeps FTC_OA_MARGIN from every zone, and gives the route's next point. It plans
afresh when the fence, the recovery point, the margin or the switch radius change, when the vehicle has
been off its route by more than the margin (or FTC_OA_SWITCH, if that is more: the law's own loops are
no reason to replan) for OFF_ROUTE_S, when the line from it to the point it homes to enters a zone
(tested every LEG_CHECK_S, twice running), and (while there is no route) every REPLAN_NO_ROUTE_S. A search
runs ROUTE_TESTS_PER_STEP segment tests per control step (firmware_py.route.RouteSearch), so a step
never waits for a whole plan; meanwhile the vehicle flies the last valid route, or holds (thruster
off) if it has none. A vehicle whose estimate is in a zone is routed out of it by the shortest way
first (firmware_py.route). When no route reaches the recovery point it tries the rally points, nearest
first, always at the margin needed. With none reachable it says so (CRITICAL; ``no_route`` raises the
system status) and, in still water, holds (thruster off: nothing carries it anywhere); in a current,
where a vehicle that holds drifts into whatever lies down-current, it keeps station at its ``refuge``
(``refuge_near``: from where it was when the search failed, uphill in clearance until it has the
margin, or as much as there is near). It searches again every REPLAN_NO_ROUTE_S from where it is, and
takes the first route found.

The margin is the law's measured excursion from its route, not a guess: FTC_OA_MARGIN in still water
on exact navigation, FTC_OA_CUR_K s more per m/s of the estimated current, FTC_OA_NAV more for the
navigation's error (``margin_for``). ``benchmarks/route_margin.py`` flies every row of the coefficient
table round a pier in the closed loop, in still water and in currents, on exact and acoustic
navigation, and derives the three; docs/avoidance.md gives the figures. A route keeps the margin of
when it was planned; one that has grown by MARGIN_STEP_M since is planned afresh.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, NamedTuple, Sequence

from firmware_py.fence import Fence, FenceIndex
from firmware_py.law_selector import home_of
from firmware_py.params import FLOAT, INT, ParamDef
from firmware_py.route import Point, Route, RouteGuidance, RouteSearch, Zones, climb
from firmware_py.sea_current_estimate import MAX_USABLE_SIGMA_MPS, CurrentEstimate

if TYPE_CHECKING:
    from firmware_py.geofence import PlanInForce
    from firmware_py.step import Navigation

PARAMS = (
    ParamDef("FTC_OA_EN", INT, 1, 0, 1, "",
             "1: with a fence in force, home along a route that keeps FTC_OA_MARGIN from every zone; "
             "0: the straight line to the recovery point (as with no fence)."),
    ParamDef("FTC_OA_MARGIN", FLOAT, 8.0, 0.0, 500.0, "m",
             "The clearance a route keeps from every fence zone in still water on exact navigation: the law's "
             "measured excursion from its route, loops and corners (docs/avoidance.md); the current and the "
             "navigation add FTC_OA_CUR_K and FTC_OA_NAV."),
    ParamDef("FTC_OA_CUR_K", FLOAT, 240.0, 0.0, 10000.0, "s",
             "The margin grows by this many m per m/s of the estimated current (its speed plus one sigma): "
             "the measured drift across the route (docs/avoidance.md)."),
    ParamDef("FTC_OA_NAV", FLOAT, 0.0, 0.0, 500.0, "m",
             "The margin grows by this allowance for the navigation's position error (0: exact; the acoustic "
             "sensor preset needs 6 m, docs/avoidance.md)."),
    ParamDef("FTC_OA_SWITCH", FLOAT, 4.0, 0.5, 100.0, "m",
             "A route corner is passed once the vehicle is this close to it (or beyond it along the leg)."),
)

#: A route is planned afresh when the margin needed (the current estimate has grown) exceeds what it was
#: planned for by this (m).
MARGIN_STEP_M = 1.0
#: Segment tests of a route search per control step (benchmarks/bench_route.py: well under a tenth of a period).
ROUTE_TESTS_PER_STEP = 40
#: While no route is found, a new search from where the vehicle has drifted to, this often (s).
REPLAN_NO_ROUTE_S = 30.0
#: Off the route for this long (s) before a replan: one outlying fix moves the estimate for a fix
#: period, and a route planned from there would start where the vehicle is not.
OFF_ROUTE_S = 3.0
#: How often (s) the line from the vehicle to the point it homes to is tested against the zones; one
#: that enters a zone (the vehicle pushed across its route, a route from a poor fix) is replanned at once.
LEG_CHECK_S = 1.0


def margin_for(params, current: CurrentEstimate | None) -> float:
    """The margin a route keeps now (m): FTC_OA_MARGIN, plus FTC_OA_CUR_K s per m/s of the current
    estimate's speed and sigma once it is usable, plus FTC_OA_NAV."""
    margin = params["FTC_OA_MARGIN"] + params["FTC_OA_NAV"]
    if current is not None and current.sigma_mps <= MAX_USABLE_SIGMA_MPS:
        speed = math.hypot(current.north_mps, current.east_mps) + current.sigma_mps
        if math.isfinite(speed):
            margin += params["FTC_OA_CUR_K"] * speed
    return margin


class RouteFence(NamedTuple):
    """The fence routes keep clear of now: its zones, the margin (m, margin_for) and their index (None:
    to be built where it is used: a helper process's rollouts, firmware_py.model.rollout.index_of)."""

    fence: Fence
    margin_m: float
    index: FenceIndex | None


def route_fence(plan: PlanInForce, params, current: CurrentEstimate | None) -> RouteFence | None:
    """The fence routes keep clear of now, at the margin of ``current`` (the battery policy's rollouts and
    the pickup's survey home round it); None without a fence in force or with FTC_OA_EN = 0."""
    index = plan.index
    if index is None or not params["FTC_OA_EN"]:
        return None
    return RouteFence(plan.fence, margin_for(params, current), index)


def refuge_near(index: FenceIndex, start: Point, want_m: float) -> Point:
    """Where to keep station near ``start`` with no route: the end of a climb in clearance from it
    (firmware_py.route.climb) until the clearance is ``want_m`` or no probe gains; from inside a zone,
    out of it. At most 8 x CLIMB_STEPS point queries of the fence's index (a few ms: once, when the
    search fails)."""
    path = climb(index, start, want_m)
    return path[-1] if path else start


class Avoidance:
    """The route in force, the search under way and what to say about them. It reads the fence and rally
    points in force (``plan``: firmware_py.geofence.Geofence), the parameters (FTC_OA_*, and the
    recovery point), the current estimate (``navigation.estimate``: firmware_py.step.Navigation) and
    tells ``say(severity, text)`` (None: nobody) what an operator must hear: a route taken, no route."""

    def __init__(self, plan: PlanInForce, params, navigation: Navigation,
                 say: Callable[[str, str], None] | None) -> None:
        self._plan, self._params, self._navigation, self._say = plan, params, navigation, say
        self._clear()

    def _clear(self) -> None:
        self.guidance: RouteGuidance | None = None  # the route flown
        self.goal: Point | None = None  # the goal of the route flown (the recovery point or a rally point)
        self.search: RouteSearch | None = None
        self._key = None  # what the route flown (or searched for) was planned for
        self._goals: list[tuple[float, Point]] = []  # (margin, goal) still to try in the search under way, in order
        self._needed = 0.0  # the margin needed when the route flown (or searched for) was planned
        self._still = 0.0  # the same in still water (less than _needed: in a current)
        self.no_route = False  # the last search found no route to any goal
        self.refuge: Point | None = None  # with no route in a current: the point the vehicle keeps station at
        self._label = "recovery point"  # what the goal is, for what is said
        self._recovery: Point | None = None  # the recovery point (not the goal when the goal is a pickup point)
        self._no_route_since: float | None = None
        self.replans = 0  # searches started
        self.tests = 0  # segment tests done, all searches
        self.leg_checks = 0  # segment tests of the line to the point homed to (LEG_CHECK_S)
        self._off_since: float | None = None  # since when the vehicle has been off its route
        self._next_leg_check = -math.inf
        self._zones = None  # the fence's segment test, for the leg check (firmware_py.route)
        self._crossings = 0  # leg checks running that found the line to the point homed to entering a zone

    def reset(self) -> None:
        self._clear()

    @property
    def active(self) -> bool:
        """Whether a route is kept (a fence in force, FTC_OA_EN = 1, since the last step)."""
        return self._key is not None

    @property
    def route(self) -> Route | None:
        return None if self.guidance is None else self.guidance.route

    def way(self, x: float, y: float) -> tuple[float, Point] | None:
        """(m along the route flown from (x, y) to its goal, the point homed to); None without a route
        (the battery policy then judges the straight line: firmware_py.step.feed_policy)."""
        guidance = self.guidance
        if guidance is None:
            return None
        return guidance.remaining_m(x, y), guidance.route.points[guidance.leg + 1]

    def steer(self, now: float, x: float, y: float, home: Point) -> Point | None:
        """The point the law homes to from (x, y) at ``now``: ``home`` (the recovery point, or the pickup
        point the battery policy chose) without a fence or with FTC_OA_EN = 0; else the route's next point,
        its refuge, or None to hold (no route yet, or none at all). When ``home`` is a pickup point, the
        recovery point is the first fallback if the pickup has no route, then the rally points."""
        plan, params = self._plan, self._params
        fence, index = plan.fence, plan.index
        recovery = home_of(params)
        self._label = "recovery point" if home == recovery else "pickup point"
        if index is None or not params["FTC_OA_EN"]:
            if self._key is not None:
                self.reset()
            return home
        current = self._navigation.estimate
        margin, switch = margin_for(params, current), params["FTC_OA_SWITCH"]
        fallbacks = tuple(plan.rally) if recovery == home else (recovery, *plan.rally)
        key = (fence, home, params["FTC_OA_MARGIN"], params["FTC_OA_CUR_K"], params["FTC_OA_NAV"], switch,
               fallbacks)
        changed = key != self._key  # the same fence object, as a rule: compared by identity first
        self._key = key  # an equal new fence: compared by identity from now on
        self._recovery = recovery
        if changed:
            self.refuge = None  # of the zones before: it may be in one now
            self._start(fence, index, (x, y), home, fallbacks, margin, params)
        elif self.search is None:
            if self.guidance is not None and (self._astray(now, fence, index, x, y, max(margin, switch))
                                              or margin > self._needed + MARGIN_STEP_M):
                self._start(fence, index, (x, y), home, fallbacks, margin, params)
            elif self.no_route and now - self._no_route_since >= REPLAN_NO_ROUTE_S:
                self._start(fence, index, (x, y), home, fallbacks, margin, params)
        if self.search is not None:
            self._advance(now, fence, index, switch, self._say)
        if self.guidance is None:
            return self._to_refuge(fence, index, x, y)  # None: hold
        return self.guidance.steer(x, y)

    def _to_refuge(self, fence: Fence, index: FenceIndex, x: float, y: float) -> Point | None:
        """The refuge, if the line to it keeps out of every zone (tested every step while it is flown: the
        vehicle may be far from it, after a jump of the estimate); else None (hold) this step, and after two
        steps running a refuge found afresh from here."""
        refuge = self.refuge
        if refuge is None:
            return None
        if self._zones is None or self._zones[0] is not fence:
            self._zones = (fence, Zones(fence))
        self.leg_checks += 1
        if index.breached(x, y) or self._zones[1].segment_clear((x, y), refuge, 0.0):
            self._crossings = 0
            return refuge
        self._crossings += 1
        if self._crossings >= 2:
            self.refuge, self._crossings = refuge_near(index, (x, y), self._needed), 0
        return None

    def clock_reset(self, now: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s`` to ``now``: the timers stamped on the clock before move with it."""
        if self._no_route_since is not None and self._no_route_since > now:
            self._no_route_since += jump_s
        if self._off_since is not None and self._off_since > now:
            self._off_since += jump_s
        self._next_leg_check = min(self._next_leg_check, now)

    def _astray(self, now: float, fence: Fence, index: FenceIndex, x: float, y: float, tolerance: float) -> bool:
        """Whether to plan afresh from (x, y): off the route by more than ``tolerance`` for OFF_ROUTE_S, or
        (tested every LEG_CHECK_S) the line to the point homed to enters a zone."""
        guidance = self.guidance
        if guidance.off_leg(x, y) > tolerance and guidance.off_route(x, y) > tolerance:  # the next leg too
            if self._off_since is None:
                self._off_since = now
            if now - self._off_since >= OFF_ROUTE_S:
                return True
        else:
            self._off_since = None
        if now >= self._next_leg_check:
            self._next_leg_check = now + LEG_CHECK_S
            target = guidance.steer(x, y)
            # within the leg's clearance of the leg, the line to its end cannot enter a zone (the distance to a
            # segment is convex along a segment): no test needed; the way out of a zone the vehicle is in
            # crosses its boundary: that leg is the route itself
            if guidance.off_leg(x, y) < guidance.leg_clearance() or index.breached(x, y):
                crossing = False
            else:
                if self._zones is None or self._zones[0] is not fence:
                    self._zones = (fence, Zones(fence))
                self.leg_checks += 1
                crossing = not self._zones[1].segment_clear((x, y), target, 0.0)
            self._crossings = self._crossings + 1 if crossing else 0
            if self._crossings >= 2:  # two tests running (an outlying fix lasts one fix period)
                return True
        return False

    def _start(self, fence: Fence, index: FenceIndex, start: Point, home: Point, fallbacks: Sequence[Point],
               margin: float, params) -> None:
        still = margin_for(params, None)  # the margin in still water (the current's share left out)
        recovery = self._recovery
        # the recovery point first (when the goal is a pickup point), then the rally points nearest first
        by_distance = sorted(fallbacks, key=lambda p: (p != recovery, math.hypot(p[0] - start[0], p[1] - start[1])))
        # always the margin needed: a route with less, in a current, is one the vehicle is known to be
        # swept off (the study: such routes collided where keeping station clear of the zones did not)
        self._goals = [(margin, goal) for goal in (home, *(p for p in by_distance if p != home))]
        self._needed, self._still = margin, still
        first_margin, first_goal = self._goals.pop(0)
        self.search = RouteSearch(fence, start, first_goal, first_margin, index)
        self.replans += 1
        self._off_since, self._crossings = None, 0

    def _advance(self, now: float, fence: Fence, index: FenceIndex, switch: float, say) -> None:
        search = self.search
        before = search.tests
        result = search.advance(ROUTE_TESTS_PER_STEP)
        self.tests += search.tests - before
        if result is None:
            return
        self.search = None
        if isinstance(result, Route):
            goal = result.points[-1]
            fallback = goal != self._key[1]
            self.guidance, self.goal, self.refuge = RouteGuidance(result, switch), goal, None
            if (self.no_route or fallback or len(result.points) > 2) and say is not None:
                name = "recovery point" if goal == self._recovery else "rally point" if fallback else self._label
                say("CRITICAL" if fallback else "INFO",
                    f"Route to the {name}: {len(result.points) - 2} corner(s), "
                    f"{result.length_m:.0f} m, {result.margin_m:.1f} m from the fence")
            self.no_route = False
            return
        if self._goals:  # the next rally point
            next_margin, goal = self._goals.pop(0)
            self.search = RouteSearch(fence, search.start, goal, next_margin, index)
            return
        first = not self.no_route
        self.no_route, self._no_route_since = True, now
        self.guidance = self.goal = None
        if self._still < self._needed - 1e-9:  # in a current: keep station, as clear of the zones as it can
            if self.refuge is None:
                self.refuge = refuge_near(index, search.start, self._needed)
            if first and say is not None:
                say("CRITICAL", f"No route: {result.reason}; keeping station at ({self.refuge[0]:.0f}, "
                                f"{self.refuge[1]:.0f}) m (the current would carry a holding vehicle)")
        else:
            self.refuge = None  # still water: holding does not drift
            if first and say is not None:
                say("CRITICAL", f"No route: {result.reason}; holding (thruster off)")
