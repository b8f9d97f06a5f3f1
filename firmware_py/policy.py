"""Battery-aware choice of the coefficient set (pure; time injected; no numpy).

Section 5 of the paper asks for "a function ... based on the amount of energy
available in the batteries" that picks the weighting factor lambda and its
coefficients. This module is that function. It never runs the plant model: each
coefficient set carries an offline prediction (``SetPrediction``) of how long it
takes and what it draws to reach the arrival radius from a given distance, in
still water or (tables of schema 2) under a current given by its components along
and across the line of sight, and what it draws while waiting.

The objective is the pickup: be at the point at T_f. With energy enough, the
fastest set whose predicted need -- reach the point, then wait there until T_f --
fits in the usable energy less a reserve: the set designed with the least weight
on energy (smallest lambda) among those predicted to arrive by T_f (the predicted
reach times of neighbouring rows differ by a few seconds either way, and ranking
by them would swap sets for no real gain), else the quickest to arrive. When no
set fits, the policy does not give up: it predicts where each set leaves the
vehicle at T_f with the energy there is (home, then hold until the battery is
empty and drift; or run dry on the way and drift) and where coasting (thruster off
from now, carried by the current) leaves it, and takes the closest, flagged as not
fitting. Hysteresis (a faster set must fit with a margin; a switch to or from
coasting must gain a margin of distance) and a minimum dwell keep it from flapping.
The predictions cannot tell apart sets that end metres apart when the energy is tight,
so when the planner (firmware_py.planner) has flown every set from where the vehicle
stands to T_f in the vehicle model, its ``Outlook`` has the last word: the set in force
stays if its rollout ends within ROLLOUT_MARGIN_M of the closest (the rollouts
assumed it is kept), else the predictions' choice if it does, else the closest (which may
be coasting).
``CoefficientBlend`` moves theta linearly from the old set to the new one over a
few seconds, so a change never puts a step into the thruster command (the
unsaturated law is linear in theta). The policy's parameters are declared here
(``PARAMS``); their defaults are the defaults of ``PolicySettings``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from firmware_py.params import FLOAT, ParamDef
from firmware_py.planner import COAST, Outlook
from firmware_py.sea_current_prediction import CurrentEnvelope

PARAMS = (
    ParamDef("FTC_BATT_J", FLOAT, 0.0, 0.0, 1.0e9, "J",
             "Usable battery energy when full (the policy's capacity); 0 = unknown: automatic lambda "
             "then keeps the default set."),
    ParamDef("FTC_RESERVE_J", FLOAT, 2000.0, 0.0, 1.0e9, "J",
             "Energy the battery policy keeps in reserve at the pickup horizon."),
    ParamDef("FTC_POL_HYST", FLOAT, 500.0, 0.0, 1.0e9, "J",
             "Margin a faster coefficient set needs over its predicted need before the policy takes it."),
    ParamDef("FTC_POL_DWELL", FLOAT, 30.0, 0.0, 3600.0, "s",
             "Minimum time between two changes of the coefficient set."),
    ParamDef("FTC_BLEND_S", FLOAT, 5.0, 0.0, 120.0, "s",
             "Time over which the coefficients move from one set to the next (no step in the command)."),
    ParamDef("FTC_POL_XCUR_K", FLOAT, 2.0, 0.0, 10.0, "",
             "With a fence in force, the policy takes only sets predicted to hold their line across a "
             "current this many times the estimate's speed (the strongest sets, if none); 0: any set."),
)
_DEFAULTS = {d.name: d.default for d in PARAMS}


@dataclass(frozen=True)
class PolicySettings:
    """How the policy decides and blends; the defaults are its parameters' (PARAMS), the one source."""

    reserve_j: float = _DEFAULTS["FTC_RESERVE_J"]  # J kept in the battery at T_f
    hysteresis_j: float = _DEFAULTS["FTC_POL_HYST"]  # J of margin a faster set needs before it is taken
    min_dwell_s: float = _DEFAULTS["FTC_POL_DWELL"]  # s between two changes
    blend_s: float = _DEFAULTS["FTC_BLEND_S"]  # s to move theta from one set to the next
    period_s: float = 1.0  # s between two policy decisions (not a parameter)
    cross_current_k: float = _DEFAULTS["FTC_POL_XCUR_K"]  # with a fence: sets must hold across k x the current

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> "PolicySettings":
        return cls(reserve_j=params["FTC_RESERVE_J"], hysteresis_j=params["FTC_POL_HYST"],
                   min_dwell_s=params["FTC_POL_DWELL"], blend_s=params["FTC_BLEND_S"],
                   cross_current_k=params["FTC_POL_XCUR_K"])


@dataclass(frozen=True)
class SetPrediction:
    """Offline prediction for one coefficient set (SI units)."""

    lam: float
    distances_m: tuple[float, ...]  # increasing grid of starting distances
    reach_time_s: tuple[float, ...]  # worst-case time to the arrival radius from each distance
    homing_power_w: float  # mean electrical power while homing, hotel load included
    wait_power_w: float  # mean power while waiting at the point with the law running (circling)
    hold_power_w: float  # mean power while waiting in hold mode (thruster off, re-homing on drift)
    current: CurrentEnvelope | None = None  # the same under a current (tables of schema 2); None: still water only

    def __post_init__(self) -> None:
        d, t = self.distances_m, self.reach_time_s
        if len(d) < 2 or len(d) != len(t):
            raise ValueError(f"lambda {self.lam:g}: need >= 2 distances and as many reach times")
        if any(not math.isfinite(v) or v < 0 for v in (*d, *t)):
            raise ValueError(f"lambda {self.lam:g}: distances and reach times must be finite and >= 0")
        if any(b <= a for a, b in zip(d, d[1:])):
            raise ValueError(f"lambda {self.lam:g}: distances must increase")
        for name in ("homing_power_w", "wait_power_w", "hold_power_w"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"lambda {self.lam:g}: {name} must be finite and >= 0, got {value!r}")

    def time_to_reach(self, distance_m: float) -> float:
        """Predicted time (s) to the arrival radius in still water: linear in the grid, extended
        beyond its end with the slope of its last segment."""
        d, t = self.distances_m, self.reach_time_s
        if distance_m <= d[0]:
            return t[0] * max(distance_m, 0.0) / d[0] if d[0] > 0 else t[0]
        k = min(bisect.bisect_right(d, distance_m), len(d) - 1)
        slope = (t[k] - t[k - 1]) / (d[k] - d[k - 1])
        return t[k - 1] + slope * (distance_m - d[k - 1])

    def reach(self, distance_m: float, current: tuple[float, float] | None = None) -> tuple[float, float]:
        """(time in s, energy in J) to reach the arrival radius; ``current``: (along, across) the
        line of sight in m/s, used when the set has predictions under current. inf: never."""
        if current is not None and self.current is not None:
            return self.current.reach(distance_m, *current)
        time = self.time_to_reach(distance_m)
        return time, time * self.homing_power_w

    def waiting_power(self, hold: bool, current: tuple[float, float] | None = None) -> float:
        """Mean power (W) while waiting at the point: in hold mode (under a current if known) or circling."""
        if not hold:
            return self.wait_power_w
        if current is not None and self.current is not None:
            return self.current.hold_power(math.hypot(*current))
        return self.hold_power_w

    def energy_needed(self, distance_m: float, time_left_s: float, hold: bool,
                      current: tuple[float, float] | None = None) -> tuple[float, float]:
        """(time to reach, energy in J to reach and then wait until T_f; if it cannot arrive
        by T_f, the part of the way there is time for)."""
        reach, energy = self.reach(distance_m, current)
        time_left_s = max(time_left_s, 0.0)
        if reach == math.inf:
            return reach, math.inf
        if reach >= time_left_s:
            return reach, energy * time_left_s / reach if reach > 0 else 0.0
        return reach, energy + (time_left_s - reach) * self.waiting_power(hold, current)

    def distance_at_horizon(self, distance_m: float, time_left_s: float, energy_j: float, hold: bool,
                            current: tuple[float, float] | None = None) -> float:
        """Where flying this set leaves the vehicle at T_f (m from the point) with ``energy_j``:
        homing at its predicted pace until it arrives, runs dry or T_f comes; then waiting at the
        point until the battery is empty; from then on carried by the current."""
        along, across = current or (0.0, 0.0)
        reach, energy = self.reach(distance_m, current)
        time_left_s = max(time_left_s, 0.0)
        if reach == math.inf or energy == math.inf:  # it makes no headway: as good as coasting
            return coasting_distance(distance_m, time_left_s, current)
        rate = energy / reach if reach > 0 else 0.0
        homing = min(reach, time_left_s, energy_j / rate if rate > 0 else math.inf)
        if homing >= reach:  # there, with energy_j - energy left to wait on
            power = self.waiting_power(hold, current)
            empty_at = reach + max(energy_j - energy, 0.0) / power if power > 0 else math.inf
            drift = max(time_left_s - empty_at, 0.0)
            return math.hypot(along * drift, across * drift)
        remaining = distance_m * (1.0 - homing / reach)
        drift = time_left_s - homing
        return math.hypot(remaining - along * drift, across * drift)


def fence_reason(coasting: bool) -> str:
    """Why a fence forced the policy off what was in force: coasting, or a set that drifts."""
    return ("fence: no coasting round a fence" if coasting
            else "fence: the set in force cannot hold its line across the current")


def known_current(current: tuple[float, float] | None) -> tuple[float, float] | None:
    """The current's components, or None (unknown: still-water predictions) where one is not finite."""
    if current is None or not all(math.isfinite(c) for c in current):
        return None
    return current


def coasting_distance(distance_m: float, time_left_s: float, current: tuple[float, float] | None) -> float:
    """Where the current carries a vehicle with its thruster off from now, at T_f (m from the point)."""
    along, across = current or (0.0, 0.0)
    time_left_s = max(time_left_s, 0.0)
    return math.hypot(distance_m - along * time_left_s, across * time_left_s)


def usable_energy(remaining_fraction: float | None, energy_consumed_j: float | None,
                  capacity_j: float) -> float | None:
    """Energy left (J) from a battery report, or None when it is unknown.

    remaining_fraction in [0, 1] (MAVLink's battery_remaining / 100) wins; else
    capacity less energy_consumed. Nonsense (NaN, negative, -1 for unknown,
    more consumed than the capacity allows is fine: it means empty) gives None.
    """
    if remaining_fraction is not None and math.isfinite(remaining_fraction) and 0.0 <= remaining_fraction <= 1.0:
        if math.isfinite(capacity_j) and capacity_j > 0:
            return remaining_fraction * capacity_j
    if energy_consumed_j is not None and math.isfinite(energy_consumed_j) and energy_consumed_j >= 0:
        if math.isfinite(capacity_j) and capacity_j > 0:
            return max(capacity_j - energy_consumed_j, 0.0)
    return None


@dataclass(frozen=True)
class Decision:
    lam: float
    fits: bool | None  # None: energy unknown, the choice is the held/default one
    predicted_need_j: float | None
    predicted_reach_s: float | None  # from now (inf: never)
    changed: bool
    reason: str
    coast: bool = False  # thruster off: the current carries the vehicle closer than any set would
    predicted_final_m: float | None = None  # predicted distance to the point at T_f (0: there)
    arrival_energy_j: float | None = None  # predicted energy left on arrival (None: does not arrive)


#: A switch to or from coasting must bring the predicted distance at T_f this much (m) closer.
COAST_MARGIN_M = 2.0
#: A rollout must end this much (m) closer at T_f than the choice's, or the set in force's, to overrule it.
ROLLOUT_MARGIN_M = 2.0
#: Round a fence, a set barred for the current is taken again only once it holds this many times what is
#: needed (so an estimate that hovers at the threshold does not make the policy flap).
REALLOW_FACTOR = 1.25


class CoefficientPolicy:
    """Chooses lambda (or coasting) from energy, distance, time left and the current; call about once
    a second. ``current``: the estimate's components (along, across) the line of sight in m/s, or None
    (unknown: still-water predictions)."""

    def __init__(self, predictions: Sequence[SetPrediction], settings: PolicySettings = PolicySettings(),
                 initial_lambda: float | None = None):
        if not predictions:
            raise ValueError("the policy needs at least one coefficient set with predictions")
        reserve_j, hysteresis_j, min_dwell_s = settings.reserve_j, settings.hysteresis_j, settings.min_dwell_s
        if not all(math.isfinite(v) and v >= 0 for v in (reserve_j, hysteresis_j, min_dwell_s)):
            raise ValueError("reserve, hysteresis and dwell must be finite and >= 0")
        self.predictions = tuple(predictions)
        self.reserve_j = reserve_j
        self.hysteresis_j = hysteresis_j
        self.min_dwell_s = min_dwell_s
        if not (math.isfinite(settings.cross_current_k) and settings.cross_current_k >= 0):
            raise ValueError(f"cross_current_k must be finite and >= 0, got {settings.cross_current_k!r}")
        self.cross_current_k = settings.cross_current_k
        # how hard a cross current each set holds its line against; 0 for a row without predictions under
        # a current: never preferred to a row predicted to hold (all rows alike in a still-water table)
        self._holds = {p.lam: (p.current.holds_across_mps() if p.current is not None else 0.0)
                       for p in self.predictions}
        self._barred: frozenset[float] = frozenset()  # the sets barred round a fence at the last update
        economical = min(self.predictions, key=lambda p: (p.homing_power_w, -p.lam))
        start = initial_lambda if initial_lambda is not None else economical.lam
        self.current = self._by_lambda(start)
        self.coasting = False
        self.last_change_s: float | None = None
        self.short = False  # the last verdict was "no set fits"

    def take_over(self, old: "CoefficientPolicy") -> None:
        """Carry ``old``'s state into this policy (the same law's, rebuilt with other settings): the
        set in force, coasting, the last change (the dwell), the "nothing fits" verdict and the sets
        barred round a fence (so a rebuild does not cut the way back short of REALLOW_FACTOR)."""
        self.current = self._by_lambda(old.current.lam)
        self.coasting, self.last_change_s, self.short = old.coasting, old.last_change_s, old.short
        self._barred = frozenset(lam for lam in old._barred if lam in self._holds)

    def clock_reset(self, now_s: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s`` to ``now_s``: a last change stamped on the clock before
        the jump moves with it, so the dwell runs on as it would have."""
        if self.last_change_s is not None and self.last_change_s > now_s:
            self.last_change_s += jump_s

    def allowed(self, current: tuple[float, float] | None, fenced: bool) -> tuple[SetPrediction, ...]:
        """The sets the policy may take. Round a fence (``fenced``), only those predicted to hold their
        line across a current FTC_POL_XCUR_K times the estimate's speed, or, where none is, the ones
        that hold the strongest: a set that drifts sideways off its route leaves the margin the route
        keeps (benchmarks/route_margin.py: the dsor vehicle's lambda 0.9 and 0.95 reach the pier at
        0.5 v_f with 20 m of margin). A set barred at the last update must hold REALLOW_FACTOR times
        as much to be taken again; with the current unknown, the sets barred stay barred. Any set in
        open water."""
        if not fenced or self.cross_current_k <= 0.0:
            return self.predictions
        strongest = max(self._holds.values())
        speed = None if current is None else math.hypot(*current)
        if speed is None or not math.isfinite(speed):  # unknown: what was barred stays barred
            return tuple(p for p in self.predictions if p.lam not in self._barred) or self.predictions
        need = min(self.cross_current_k * speed, strongest)
        return tuple(p for p in self.predictions
                     if self._holds[p.lam] >= (min(need * REALLOW_FACTOR, strongest) if p.lam in self._barred
                                               else need))

    def closest_at_horizon(self, distance_m: float, time_left_s: float, energy_left_j: float, hold: bool,
                           current: tuple[float, float] | None = None, fenced: bool = False) -> float:
        """The least distance (m) from a point ``distance_m`` away (along the way the vehicle would fly)
        that any set, or coasting, is predicted to leave the vehicle at T_f with ``energy_left_j``: 0
        where a set gets there and waits. What the pickup choice (firmware_py.pickup) ranks points by."""
        current = known_current(current)
        budget = max(energy_left_j - self.reserve_j, 0.0)
        best = math.inf if fenced else coasting_distance(distance_m, time_left_s, current)
        for p in self.allowed(current, fenced):
            reach, need = p.energy_needed(distance_m, time_left_s, hold, current)
            if need <= budget and reach <= time_left_s:
                return 0.0
            best = min(best, p.distance_at_horizon(distance_m, time_left_s, energy_left_j, hold, current))
        return best

    def _by_lambda(self, lam: float) -> SetPrediction:
        for p in self.predictions:
            if abs(p.lam - lam) <= 1e-9:
                return p
        raise KeyError(f"no prediction for lambda={lam:g}")

    def update(self, now_s: float, energy_left_j: float | None, distance_m: float, time_left_s: float,
               hold: bool = False, current: tuple[float, float] | None = None,
               outlook: Outlook | None = None, fenced: bool = False) -> Decision:
        """The set to fly now (``fenced``: a fence is in force and the vehicle homes round it: only
        ``allowed`` sets are taken, a set in force that is not allowed is left at once, dwell or no,
        and there is no coasting: with the thruster off the current carries the vehicle across the
        zones the route goes round, which the predictions do not know of)."""
        chosen = self.current
        current = known_current(current)
        candidates = self.allowed(current, fenced)
        self._barred = frozenset(p.lam for p in self.predictions if p not in candidates)
        # what is in force cannot be flown round the fence: a set that cannot hold its line, or coasting
        was_coasting = self.coasting
        barred = (fenced and was_coasting) or chosen not in candidates
        if energy_left_j is None or not math.isfinite(energy_left_j) or energy_left_j < 0 \
                or not math.isfinite(distance_m) or not math.isfinite(time_left_s):
            if not barred:
                return Decision(chosen.lam, None, None, None, False, "energy unknown: keeping the current set",
                                self.coasting)
            # the fence's rule needs no energy: the nearest set that may be flown, with the thruster on
            choice = chosen if chosen in candidates else min(candidates, key=lambda p: (abs(p.lam - chosen.lam), p.lam))
            self.current, self.coasting, self.last_change_s = choice, False, now_s
            return Decision(choice.lam, None, None, None, True,
                            f"{fence_reason(was_coasting and choice is chosen)} (energy unknown)", False)
        budget = energy_left_j - self.reserve_j
        needs = {p.lam: p.energy_needed(distance_m, time_left_s, hold, current) for p in self.predictions}

        # The current set fits as it is, another must fit with the hysteresis margin; after a
        # "nothing fits" even the current one needs the margin, so the verdict does not flap
        # while the battery figure steps down and the predicted need slides under it.
        # A change forced by the fence is no choice to hedge: its replacement needs no margin either.
        def margin(p: SetPrediction) -> float:
            if barred:
                return 0.0
            return self.hysteresis_j if (p is not chosen or self.short or self.coasting) else 0.0

        fitting = [p for p in candidates if needs[p.lam][1] + margin(p) <= budget]
        coast = False
        if fitting:
            fits = True
            on_time = [p for p in fitting if needs[p.lam][0] <= time_left_s]
            choice = min(on_time, key=lambda p: p.lam) if on_time else min(fitting, key=lambda p: (needs[p.lam][0], p.lam))
        else:  # nothing fits: where does each set, or coasting, leave it at T_f?
            fits = False
            final = {p.lam: p.distance_at_horizon(distance_m, time_left_s, energy_left_j, hold, current)
                     for p in candidates}
            # Within COAST_MARGIN_M of the closest, the one that needs least (the most margin on a
            # prediction that may be wrong); ties (identical rows) go to the larger lambda.
            best = min(final.values())
            close = [p for p in candidates if final[p.lam] <= best + COAST_MARGIN_M]
            choice = min(close, key=lambda p: (needs[p.lam][1], -p.lam))
            drifting = coasting_distance(distance_m, time_left_s, current)
            coast = not fenced and (drifting + (0.0 if self.coasting else COAST_MARGIN_M)
                                    < best + (COAST_MARGIN_M if self.coasting else 0.0))
        overruled = None  # the rollout's distance at T_f when the outlook overrules the predictions
        if outlook is not None:
            choice, coast, overruled = self._by_outlook(outlook, choice, coast, candidates, fenced)

        in_dwell = (self.last_change_s is not None and now_s - self.last_change_s < self.min_dwell_s
                    and not barred)
        changed = choice is not chosen or coast != self.coasting
        if changed and in_dwell:
            reach, need = needs[chosen.lam]
            return Decision(chosen.lam, need + margin(chosen) <= budget, need, reach, False, "dwell: change deferred",
                            self.coasting)
        self.short = not fits
        if changed:
            self.current, self.coasting = choice, coast
            self.last_change_s = now_s
        reach, need = needs[choice.lam]
        arrival = None  # energy left on arrival, if it is predicted to arrive by T_f
        if reach <= time_left_s and math.isfinite(reach) and choice.reach(distance_m, current)[1] <= energy_left_j:
            arrival = energy_left_j - choice.reach(distance_m, current)[1]
        if overruled is not None:
            final_m = overruled
            reason = "rollouts: " + ("coasting" if coast else f"lambda {choice.lam:g}") + " ends closest at T_f"
        elif barred and changed and not coast:
            final_m = 0.0 if fits and reach <= time_left_s else choice.distance_at_horizon(
                distance_m, time_left_s, energy_left_j, hold, current)
            reason = fence_reason(was_coasting)
        elif coast:
            final_m = coasting_distance(distance_m, time_left_s, current)
            reason = "no set fits the energy left: coasting, the current carries it closest"
        elif not fits:
            final_m = choice.distance_at_horizon(distance_m, time_left_s, energy_left_j, hold, current)
            reason = "no set fits the energy left: the set that ends closest at T_f"
        else:
            final_m = 0.0 if reach <= time_left_s else choice.distance_at_horizon(
                distance_m, time_left_s, energy_left_j, hold, current)
            reason = ("faster set fits" if reach < needs[chosen.lam][0] else "current set no longer fits") \
                if changed else "keeping the current set"
        return Decision(choice.lam, fits, need, reach, changed, reason, coast, final_m, arrival)

    def _by_outlook(self, outlook: Outlook, choice: SetPrediction, coast: bool,
                    candidates: Sequence[SetPrediction], fenced: bool) -> tuple[SetPrediction, bool, float | None]:
        """The set in force (or coasting) if its rollout ends within ROLLOUT_MARGIN_M of the closest
        (the rollouts assumed it is kept), else the predictions' choice if that does, else the
        closest; only ``candidates`` (and coasting, but not round a fence) are taken. The third item is the rollout's
        distance at T_f when the outlook decided (None when it is the predictions' choice)."""
        known = {p.lam for p in candidates}
        final = {k: v for k, v in outlook.final_m.items() if (k == COAST and not fenced) or k in known}
        if not final:
            return choice, coast, None
        limit = min(final.values()) + ROLLOUT_MARGIN_M
        proposed = COAST if coast else choice.lam
        in_force = COAST if self.coasting else self.current.lam
        if final.get(in_force, math.inf) <= limit:  # the rollouts flew it unchanged: keep it so
            key = in_force
        elif final.get(proposed, math.inf) <= limit:
            return choice, coast, None
        else:
            key = min(final, key=final.__getitem__)
        if key == COAST:
            return self.current, True, final[key]
        return self._by_lambda(key), False, final[key]


class CoefficientBlend:
    """Linear blend of theta from one set to another over ``duration_s``."""

    def __init__(self, theta: Sequence[float], duration_s: float):
        if not (math.isfinite(duration_s) and duration_s >= 0):
            raise ValueError(f"blend duration must be finite and >= 0, got {duration_s!r}")
        self.duration_s = duration_s
        self._from = self._to = tuple(float(c) for c in theta)
        self._start_s = -math.inf

    def retarget(self, now_s: float, theta: Sequence[float], duration_s: float | None = None) -> None:
        """Start moving from the theta in force at ``now_s`` towards ``theta`` (over ``duration_s``, if
        given: from now on the blends take that long)."""
        theta = tuple(float(c) for c in theta)
        if len(theta) != len(self._to):
            raise ValueError(f"theta has {len(theta)} numbers, the blend has {len(self._to)}")
        self._from, self._to = self.theta(now_s), theta
        if duration_s is not None:
            if not (math.isfinite(duration_s) and duration_s >= 0):
                raise ValueError(f"blend duration must be finite and >= 0, got {duration_s!r}")
            self.duration_s = duration_s
        self._start_s = now_s

    def clock_reset(self, now_s: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s``: a blend started on the clock before the jump moves with
        it, so theta goes on from where it was (no step in the command)."""
        if self._start_s > now_s:
            self._start_s += jump_s

    def theta(self, now_s: float) -> tuple[float, ...]:
        if self.duration_s == 0 or now_s - self._start_s >= self.duration_s:
            return self._to
        w = max(0.0, (now_s - self._start_s) / self.duration_s)
        return tuple(a + w * (b - a) for a, b in zip(self._from, self._to))
