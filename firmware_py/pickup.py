"""Rally points as pickups: which point the vehicle homes to, the recovery point or a rally point
(pure; time injected; SI, local frame).

With rally points and the battery policy (FTC_LAMBDA = -1, firmware_py.adaptive), every SURVEY_PERIOD_S
the candidates (the recovery point and each rally point) are judged by the policy's own predictions:
where would the vehicle be at T_f, flying the best set (or coasting) along the way to each, with the
energy and time it has left (``CoefficientPolicy.closest_at_horizon``)? The way is the route round the
fence (firmware_py.route_search, searched in the step's slice of work left by the avoidance, one candidate
after the other, all of them within one bound, FTC_OA_SRCH, in equal shares) or, with no fence, the straight
line. The pickup in force changes only to a point predicted FTC_PU_HYST closer at T_f, and at most once
every FTC_PU_DWELL, so the choice does not flip; each change is said (NOTICE). The recovery point stays
the operator's home (HOME_POSITION, FTC_HOME_X/Y): a ground station sees the pickup in the STATUSTEXT
and as POSITION_TARGET_GLOBAL_INT (the point homed to).

With a fixed set (FTC_LAMBDA >= 0) there are no predictions to judge by: the pickup is the recovery
point, and rally points are only the avoidance's fallback when it has no route (firmware_py.avoidance).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Sequence

from firmware_py.avoidance import search_work_bound
from firmware_py.law_selector import home_of
from firmware_py.params import FLOAT, INT, ParamDef
from firmware_py.route import Point, Route
from firmware_py.route_search import RouteSearch
from firmware_py.sea_current_estimate import in_line_of_sight

if TYPE_CHECKING:
    from firmware_py.avoidance import RouteFence
    from firmware_py.geofence import PlanInForce

PARAMS = (
    ParamDef("FTC_PU_EN", INT, 1, 0, 1, "",
             "1: with rally points and the battery policy (FTC_LAMBDA = -1), home to the pickup point (the "
             "recovery point or a rally point) where the vehicle is predicted closest at T_f; 0: the recovery point."),
    ParamDef("FTC_PU_HYST", FLOAT, 10.0, 0.0, 10000.0, "m",
             "Another pickup point is taken only when it is predicted this much closer at T_f than the one in force."),
    ParamDef("FTC_PU_DWELL", FLOAT, 60.0, 0.0, 3600.0, "s",
             "At least this long between two changes of the pickup point."),
)

#: How often (s) the candidates are judged afresh from where the vehicle is.
SURVEY_PERIOD_S = 30.0


def pickup_predictor(policy, energy_left_j: float | None, time_left_s: float, hold: bool, estimate,
                     x: float, y: float, fenced: bool = False) -> Callable[[Point, float], float | None]:
    """``predict(point, way_m)`` for PickupChoice.update from the battery policy (a CoefficientPolicy):
    m from ``point`` at T_f over ``way_m``, with the current's components along the line from (x, y)
    to it, by the sets the policy may take (``fenced``: round a fence; the controller core and the
    closed loop both judge with this)."""
    def predict(point: Point, way_m: float) -> float | None:
        if energy_left_j is None or not math.isfinite(energy_left_j):
            return None
        current = None if estimate is None else in_line_of_sight(estimate, x, y, point[0], point[1])
        return policy.closest_at_horizon(way_m, time_left_s, energy_left_j, hold, current, fenced)
    return predict


def describe(point: Point, home: Point, rally: Sequence[Point]) -> str:
    if point == home:
        return "the recovery point"
    return f"rally point {list(rally).index(point) + 1}" if point in rally else f"({point[0]:.0f}, {point[1]:.0f}) m"


class PickupChoice:
    """The pickup point in force (``point``: None until a choice is made, i.e. the recovery point). It
    reads the rally points in force (``plan``: firmware_py.geofence.Geofence), the parameters (FTC_PU_*,
    the recovery point) and tells ``say(severity, text)`` (None: nobody) each change."""

    def __init__(self, plan: PlanInForce, params, say: Callable[[str, str], None] | None) -> None:
        self._plan, self._params, self._say = plan, params, say
        self._clear()

    def _clear(self) -> None:
        self.point: Point | None = None
        self.predicted: dict[Point, float] = {}  # the last judgement: point -> m from it at T_f
        self.changes = 0
        self.surveys = 0
        self.work = 0  # units of work of the surveys' route searches (firmware_py.fence.WorkMeter)
        self._key = None
        self._last_change_s: float | None = None
        self._next_survey_s = -math.inf
        self._pending: list[Point] = []  # candidates still to be measured in the survey under way
        self._lengths: dict[Point, float] = {}
        self._search: RouteSearch | None = None
        self._from: Point | None = None

    def reset(self) -> None:
        self._clear()

    def clock_reset(self, now: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s`` to ``now``: the next survey is now, and the dwell runs on as
        it would have."""
        self._next_survey_s = min(self._next_survey_s, now)
        if self._last_change_s is not None and self._last_change_s > now:
            self._last_change_s += jump_s

    @property
    def active(self) -> bool:
        """Whether a choice is kept (rally points judged since the last reset)."""
        return self._key is not None

    def target(self, home: Point) -> Point:
        return home if self.point is None else self.point

    def update(self, now: float, x: float, y: float, predict: Callable[[Point, float], float | None] | None,
               route_fence: RouteFence | None, budget: int) -> Point:
        """The point to home to from (x, y) at ``now``. ``predict(point, way_m)``: m from ``point`` at
        T_f over a way of ``way_m`` (None: unknown, e.g. the energy); None: no battery policy.
        ``route_fence``: the fence the way keeps clear of (firmware_py.avoidance.route_fence), None for
        the straight line; ``budget``: the units of work this step may spend on the survey's routes."""
        params, rally, say = self._params, self._plan.rally, self._say
        home = home_of(params)
        if not rally or predict is None or not params["FTC_PU_EN"]:
            if self.point is not None or self._key is not None:
                self.reset()
            return home
        key = (home, tuple(rally), None if route_fence is None else route_fence.fence)
        if key != self._key:  # a new set of candidates: judged afresh at once, the recovery point meanwhile
            was = self.point
            self.reset()
            self._key = key
            if was is not None and was != home and say is not None:
                say("NOTICE", "Pickup: the recovery point (the rally points or the fence changed)")
        if self._search is None and not self._pending and now >= self._next_survey_s:
            self._next_survey_s = now + SURVEY_PERIOD_S
            self._pending, self._lengths, self._from = [home, *rally], {}, (x, y)
            self.surveys += 1
        if self._pending or self._search is not None:
            if not self._measure(route_fence, budget):
                return self.target(home)
            self._judge(now, home, rally, params, predict, say)
        return self.target(home)

    def _measure(self, route_fence: RouteFence | None, budget: int) -> bool:
        """Measure the way to the candidates, within ``budget`` units of work; whether all are measured."""
        sx, sy = self._from
        if route_fence is None:
            for point in self._pending:
                self._lengths[point] = math.hypot(point[0] - sx, point[1] - sy)
            self._pending = []
            return True
        fence, margin, index = route_fence
        while budget > 0 and (self._pending or self._search is not None):
            if self._search is None:  # the survey's candidates share one search's bound, equally
                share = search_work_bound(self._params) // (len(self._lengths) + len(self._pending))
                self._search = RouteSearch(fence, self._from, self._pending.pop(0), margin, index, share)
            before = index.meter.units
            result = self._search.advance(budget)
            spent = index.meter.units - before
            self.work += spent
            budget -= max(spent, 1)
            if result is not None:
                self._lengths[self._search.goal] = result.length_m if isinstance(result, Route) else math.inf
                self._search = None
        return not self._pending and self._search is None

    def _judge(self, now: float, home: Point, rally: Sequence[Point], params, predict, say) -> None:
        predicted = {}
        for point, way in self._lengths.items():
            final = predict(point, way) if math.isfinite(way) else math.inf
            if final is None:
                return  # the energy is not known: the pickup in force stays
            predicted[point] = final
        self.predicted = predicted
        current = self.target(home)
        best = min(predicted, key=lambda p: (predicted[p], p != home))  # ties: the recovery point
        if best == current or not math.isfinite(predicted[best]):
            return
        if predicted[best] + params["FTC_PU_HYST"] > predicted.get(current, math.inf):
            return
        if self._last_change_s is not None and now - self._last_change_s < params["FTC_PU_DWELL"]:
            return
        self.point = None if best == home else best
        self._last_change_s = now
        self.changes += 1
        if say is not None:
            name, was = describe(best, home, rally), describe(current, home, rally)
            before = predicted.get(current, math.inf)
            said_before = "no way there" if not math.isfinite(before) else f"{before:.0f} m"
            say("NOTICE", f"Pickup: {name}, predicted {predicted[best]:.0f} m from it at T_f "
                          f"({was}: {said_before})")
