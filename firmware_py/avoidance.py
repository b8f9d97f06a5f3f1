"""Obstacle avoidance: which point the law homes to while a fence is in force (pure; time injected; SI).

With no fence, or FTC_OA_EN = 0, the law homes to the recovery point, exactly as without this
module. With a fence, ``Avoidance.steer`` (built with what it reads: the fence and rally points in
force, the parameters, the current estimate, and whom to tell) keeps a route (firmware_py.route) from the vehicle to the
recovery point that keeps FTC_OA_MARGIN from every zone, and gives the route's next point. It plans
afresh when the fence, the recovery point, the margin or the switch radius change, when the vehicle has
been off its route by more than the margin (or FTC_OA_SWITCH, if that is more: the law's own loops are
no reason to replan) for OFF_ROUTE_S, when the line from it to the point it homes to enters a zone
(tested every LEG_CHECK_S, twice running), and (while there is no route) every REPLAN_NO_ROUTE_S. A search
does ROUTE_WORK_PER_STEP units of work per control step (firmware_py.route_search.RouteSearch: one unit
a point-edge distance, every part of the search counted, the leg check's work taken from the step's
share first), so a step never waits for a whole plan, whatever the fence; meanwhile the vehicle flies
the last valid route, or holds (thruster off) if it has none. A decision (the recovery point, then the
rally points) that has not ended after FTC_OA_SRCH s of this work ends as no route: the first goal may
take half of it where fallbacks follow, each fallback an equal share of the rest. A vehicle whose
estimate is in a zone is routed out of it by the shortest way first (firmware_py.route_escape). When no route reaches the recovery point it tries the rally points, nearest
first, always at the margin needed. With none reachable it says so (CRITICAL; ``no_route`` raises the
system status) and, in still water, holds (thruster off: nothing carries it anywhere); in a current,
where a vehicle that holds drifts into whatever lies down-current, it keeps station at its ``refuge``
(firmware_py.route_escape.Climb: from where it was when the search failed, uphill in clearance until it has the
margin, or as much as there is near; done in the same slices of work). It searches again every
REPLAN_NO_ROUTE_S from where it is, and takes the first route found.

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
from firmware_py.route import NoRoute, Point, Route, RouteGuidance
from firmware_py.route_escape import Climb
from firmware_py.route_search import RouteSearch
from firmware_py.route_zones import zones_of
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
    ParamDef("FTC_OA_SRCH", FLOAT, 60.0, 5.0, 600.0, "s",
             "A route decision (the recovery point, then the rally points) not ended after this long at 10 Hz (its "
             "work: this x 10 x ROUTE_WORK_PER_STEP units; at another FTC_RATE_HZ the time scales) ends as no "
             "route, said as any other; a pickup survey's searches share the same bound."),
)

#: A route is planned afresh when the margin needed (the current estimate has grown) exceeds what it was
#: planned for by this (m).
MARGIN_STEP_M = 1.0
#: Units of a route search's work per control step (firmware_py.fence.WorkMeter; benchmarks/bench_route.py
#: measures the slice it makes on the costliest legal fences against a tenth of a period).
ROUTE_WORK_PER_STEP = 4000
#: The control rate FTC_OA_SRCH is stated at (its work bound: FTC_OA_SRCH x this x ROUTE_WORK_PER_STEP).
SEARCH_BOUND_RATE_HZ = 10.0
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
        self._work_left = 0  # of the bound on the decision under way (FTC_OA_SRCH), units
        self._bound_s = 0.0  # FTC_OA_SRCH when it was taken
        self._still = 0.0  # the same in still water (less than _needed: in a current)
        self.no_route = False  # the last search found no route to any goal
        self.refuge: Point | None = None  # with no route in a current: the point the vehicle keeps station at
        self._label = "recovery point"  # what the goal is, for what is said
        self._recovery: Point | None = None  # the recovery point (not the goal when the goal is a pickup point)
        self._no_route_since: float | None = None
        self.replans = 0  # searches started
        self.work = 0  # units of work done (firmware_py.fence.WorkMeter): searches, climbs, leg checks
        self.step_work_max = 0  # the most done in one step
        self.leg_checks = 0  # segment tests of the line to the point homed to (LEG_CHECK_S)
        self.climb: Climb | None = None  # the refuge being found (after no route, or afresh)
        self._off_since: float | None = None  # since when the vehicle has been off its route
        self._next_leg_check = -math.inf
        self._crossings = 0  # leg checks running that found the line to the point homed to entering a zone
        self._no_route_reason = ""  # of the search that ended in no route, while its refuge is found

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
        meter = index.meter
        entry = meter.units
        current = self._navigation.estimate
        margin, switch = margin_for(params, current), params["FTC_OA_SWITCH"]
        fallbacks = tuple(plan.rally) if recovery == home else (recovery, *plan.rally)
        key = (fence, home, params["FTC_OA_MARGIN"], params["FTC_OA_CUR_K"], params["FTC_OA_NAV"], switch,
               fallbacks, params["FTC_OA_SRCH"])
        changed = key != self._key  # the same fence object, as a rule: compared by identity first
        self._key = key  # an equal new fence: compared by identity from now on
        self._recovery = recovery
        if changed:
            self.refuge = None  # of the zones before: it may be in one now
            self.climb = None
            self._start(fence, index, (x, y), home, fallbacks, margin, params)
        elif self.search is None and self.climb is None:
            if self.guidance is not None and (self._astray(now, index, x, y, max(margin, switch))
                                              or margin > self._needed + MARGIN_STEP_M):
                self._start(fence, index, (x, y), home, fallbacks, margin, params)
            elif self.no_route and now - self._no_route_since >= REPLAN_NO_ROUTE_S:
                self._start(fence, index, (x, y), home, fallbacks, margin, params)
        # the step's share of work, less what the leg check took
        budget = ROUTE_WORK_PER_STEP - (meter.units - entry)
        if self.search is not None:
            self._advance(now, fence, index, switch, self._say, budget)
        elif self.climb is not None:
            self._advance_climb(budget, self._say)
        if self.guidance is None:
            target = self._to_refuge(index, x, y)  # None: hold
        else:
            target = self.guidance.steer(x, y)
        spent = meter.units - entry
        self.work += spent
        self.step_work_max = max(self.step_work_max, spent)
        return target

    def _to_refuge(self, index: FenceIndex, x: float, y: float) -> Point | None:
        """The refuge, if the line to it keeps out of every zone (tested every step while it is flown: the
        vehicle may be far from it, after a jump of the estimate); else None (hold) this step, and after two
        steps running a refuge found afresh from here (a Climb, in the steps' slices of work)."""
        refuge = self.refuge
        if refuge is None:
            return None
        self.leg_checks += 1
        if index.breached(x, y) or zones_of(index).segment_clear((x, y), refuge, 0.0):
            self._crossings = 0
            return refuge
        self._crossings += 1
        if self._crossings >= 2 and self.climb is None:
            self.climb, self._crossings = Climb(index, (x, y), self._needed), 0
        return None

    def clock_reset(self, now: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s`` to ``now``: the timers stamped on the clock before move with it."""
        if self._no_route_since is not None and self._no_route_since > now:
            self._no_route_since += jump_s
        if self._off_since is not None and self._off_since > now:
            self._off_since += jump_s
        self._next_leg_check = min(self._next_leg_check, now)

    def _astray(self, now: float, index: FenceIndex, x: float, y: float, tolerance: float) -> bool:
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
                self.leg_checks += 1
                crossing = not zones_of(index).segment_clear((x, y), target, 0.0)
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
        # one bound for the whole decision: the first goal up to half of it where fallbacks follow, each
        # fallback an equal share of what is left (a hundred rally points may not hold the vehicle longer)
        self._work_left, self._bound_s = search_work_bound(params), params["FTC_OA_SRCH"]
        first_margin, first_goal = self._goals.pop(0)
        self.search = RouteSearch(fence, start, first_goal, first_margin, index, self._share(first=True))
        self.climb = None
        self.replans += 1
        self._off_since, self._crossings = None, 0

    def _advance(self, now: float, fence: Fence, index: FenceIndex, switch: float, say, budget: int) -> None:
        """The search's slice of ``budget`` units; the next goal's search goes on in the same slice, with
        what is left of it, when one ends in no route (a hundred rally points take their work, not a step
        each)."""
        while True:
            search = self.search
            before = index.meter.units
            result = search.advance(budget)
            if result is None:
                return
            budget -= index.meter.units - before
            self.search = None
            if isinstance(result, Route):
                break
            self._work_left -= search.work
            if not (self._goals and self._work_left > 0):
                break
            next_margin, goal = self._goals.pop(0)  # the next rally point
            self.search = RouteSearch(fence, search.start, goal, next_margin, index, self._share(first=False))
            if budget <= 0:
                return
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
        if search.exhausted or (self._goals and self._work_left <= 0):  # the decision's bound, not a verdict
            result = NoRoute(f"none found within FTC_OA_SRCH ({self._bound_s:g} s)")
        first = not self.no_route
        self.no_route, self._no_route_since = True, now
        self.guidance = self.goal = None
        if self._still < self._needed - 1e-9:  # in a current: keep station, as clear of the zones as it can
            if self.refuge is None:  # found in the steps' slices of work, then said
                self.climb = Climb(index, search.start, self._needed)
                self._no_route_reason = result.reason if first else ""
                self._advance_climb(budget, say)
            elif first and say is not None:
                say("CRITICAL", f"No route: {result.reason}; keeping station at ({self.refuge[0]:.0f}, "
                                f"{self.refuge[1]:.0f}) m (the current would carry a holding vehicle)")
        else:
            self.refuge = None  # still water: holding does not drift
            if first and say is not None:
                say("CRITICAL", f"No route: {result.reason}; holding (thruster off)")

    def _share(self, first: bool) -> int:
        """The work the search of the goal just taken may do: all that is left for the last goal, half of it
        for the first of several, else an equal share among it and the goals after it."""
        left, after = self._work_left, len(self._goals)
        if after == 0:
            return left
        return left // 2 if first else left // (after + 1)

    def _advance_climb(self, budget: int, say) -> None:
        """The refuge's climb, a slice; once it ends, the refuge (and, after a search that found no route,
        what is said of it)."""
        refuge = self.climb.advance(budget)
        if refuge is None:
            return
        self.climb, self.refuge = None, refuge
        if self._no_route_reason and say is not None:
            say("CRITICAL", f"No route: {self._no_route_reason}; keeping station at ({refuge[0]:.0f}, "
                            f"{refuge[1]:.0f}) m (the current would carry a holding vehicle)")
        self._no_route_reason = ""


def search_work_bound(params) -> int:
    """The most work a route search may do (units): FTC_OA_SRCH s of ROUTE_WORK_PER_STEP at SEARCH_BOUND_RATE_HZ."""
    return int(params["FTC_OA_SRCH"] * SEARCH_BOUND_RATE_HZ * ROUTE_WORK_PER_STEP)
