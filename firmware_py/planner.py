"""Rollouts: where each coefficient set, or coasting, would leave the vehicle at T_f,
found by flying each one in a model of the vehicle from where it stands now (pure; time
injected; no numpy).

The battery policy's offline predictions (firmware_py.policy) are worst cases over the
headings and smooth over the current, so when the energy is tight they cannot tell sets
apart that end metres apart: whether the battery runs dry on the way or while circling,
and where, depends on the case. A rollout is the case itself. Every ``period_s`` (the
first ``first_s`` after the policy starts, once the current estimate has had time to
settle) the planner takes the vehicle's state, the hold state, the estimated current, the
energy left and the time to T_f, and flies every set (and the thruster off) in the model
until T_f. The model is injected (``RolloutModel``: firmware_py.model.rollout wraps the one
plant model and closed loop, pure Python), and it is stepped at most ``steps_per_tick``
control periods per call of ``advance``, so the control loop keeps its rate and the
result comes after the same number of control steps in lockstep, in-process and in real
time. The finished ``Outlook`` is what the policy ranks the sets by
(``CoefficientPolicy.update``). The planner's parameters are declared here (``PARAMS``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Mapping, Protocol, Sequence

from firmware_py.params import FLOAT, INT, ParamDef

if TYPE_CHECKING:
    from firmware_py.avoidance import RouteFence

PARAMS = (
    ParamDef("FTC_ROLL_PER", FLOAT, 300.0, 0.0, 3600.0, "s",
             "Period of the battery policy's rollouts (every set flown in the vehicle model to T_f); 0 = off."),
    ParamDef("FTC_ROLL_STEPS", INT, 1000, 10, 100000, "",
             "Model steps of the rollouts per control step: a round's outcome is taken after its model "
             "steps over this many (in the control step: bounds their CPU per step)."),
)
_DEFAULTS = {d.name: d.default for d in PARAMS}

#: The parameters a service's rollout model is built from (firmware_py.model.rollout.ServiceRollouts): a change
#: of any rebuilds the automatic law.
MODEL_PARAMS = ("FTC_HOME_X", "FTC_HOME_Y", "FTC_RATE_HZ", "FTC_FAIL_SIDE", "FTC_HOLD_EN", "FTC_ARRIVE_R",
                "FTC_HOLD_REL")

#: The key of the thruster-off rollout in an Outlook (the sets' keys are their lambdas).
COAST = "coast"


@dataclass(frozen=True)
class PlannerSettings:
    period_s: float = _DEFAULTS["FTC_ROLL_PER"]  # s between two rollouts' starts; 0: no rollouts
    steps_per_tick: int = int(_DEFAULTS["FTC_ROLL_STEPS"])  # model steps per advance()
    first_s: float = 120.0  # s after the policy starts: the current estimate settles in about 2 min

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> "PlannerSettings":
        return cls(period_s=params["FTC_ROLL_PER"], steps_per_tick=int(params["FTC_ROLL_STEPS"]))


@dataclass(frozen=True)
class Standing:
    """Where the vehicle stands, what the control step knows of it (SI): the start of a rollout."""

    t_s: float
    state: tuple[float, float, float, float, float, float]  # x, y (m, local NED), psi (rad), u, v (m/s), r (rad/s)
    holding: bool  # inside the hold gate: thruster off until it drifts past the release radius
    current_ne: tuple[float, float] | None  # the estimated current, m/s north and east (None: unknown)
    energy_left_j: float | None
    time_left_s: float  # to T_f
    #: The point homed to (the recovery point, or the pickup point chosen: firmware_py.pickup); None: the
    #: rollout model's own (the recovery point of its parameters).
    target: tuple[float, float] | None = None
    #: The fence to home round (firmware_py.avoidance.RouteFence: the zones, the margin of now, held for the
    #: whole rollout, and the index); None: no fence, the straight line. The index is the controller's (a
    #: rollout in the step builds none); a helper process gets the fence without it (``portable``) and
    #: builds its own once a fence (firmware_py.model.rollout.index_of).
    route: RouteFence | None = None

    def portable(self) -> "Standing":
        """This standing without the fence's index (what a helper process is sent)."""
        if self.route is None or self.route.index is None:
            return self
        return replace(self, route=self.route._replace(index=None))


@dataclass(frozen=True)
class LeadIn:
    """What the vehicle flies while the round is computed: the coefficients in force (None: the
    thruster off, coasting) for ``steps`` control periods, after which the candidate is blended in
    over ``blend_s`` as the policy would switch to it."""

    theta: tuple[float, ...] | None
    steps: int
    blend_s: float


class Rollout(Protocol):
    def advance(self, steps: int) -> int: ...  # runs up to ``steps`` control periods; returns how many

    @property
    def done(self) -> bool: ...

    @property
    def final_distance_m(self) -> float: ...  # m from the point at T_f (where it stands when done)


class RolloutModel(Protocol):
    """Builds the rollout of ``theta`` (None: thruster off) from a Standing after a LeadIn (None:
    from the first step); the current None means still water."""

    def steps(self, standing: Standing) -> int: ...  # control periods a rollout from there runs

    def __call__(self, standing: Standing, theta: Sequence[float] | None, lead: LeadIn | None) -> Rollout: ...


@dataclass(frozen=True)
class Outlook:
    """A finished round of rollouts: from the state at ``t_s``, the distance (m) to the point at
    T_f of every set (by lambda) and of coasting (COAST)."""

    t_s: float
    final_m: Mapping[float | str, float]
    steps: int  # model steps it took

    def best(self) -> float:
        return min(self.final_m.values())


class RolloutPlanner:
    """Starts a round of rollouts when one is due and steps it a slice per ``advance``."""

    def __init__(self, model: RolloutModel, thetas: Mapping[float, Sequence[float]],
                 settings: PlannerSettings = PlannerSettings()):
        if not (math.isfinite(settings.period_s) and settings.period_s >= 0):
            raise ValueError(f"rollout period must be finite and >= 0, got {settings.period_s!r}")
        if settings.steps_per_tick < 1:
            raise ValueError(f"rollout steps per tick must be >= 1, got {settings.steps_per_tick!r}")
        self.model, self.settings = model, settings
        self.thetas = {lam: tuple(theta) for lam, theta in thetas.items()}
        self.started_s: float | None = None  # when the policy started (the first call)
        self.next_s = math.inf
        self.last_begin_s: float | None = None  # when the last round began
        self._round: list[tuple[float | str, Rollout]] | None = None
        self._round_t = 0.0
        self._round_steps = 0
        self.rounds = 0  # rounds finished
        self.paced = False  # lockstep (set by the controller); the rounds here run in the step either way

    @property
    def enabled(self) -> bool:
        return self.settings.period_s > 0

    @property
    def running(self) -> bool:
        return self._round is not None

    @property
    def round_progress(self) -> int:
        """Model steps done of the round running."""
        return self._round_steps

    def due(self, now_s: float) -> bool:
        if self.started_s is None:
            self.started_s = now_s
            self.next_s = now_s + self.settings.first_s
        return self.enabled and self._round is None and now_s >= self.next_s

    def begin(self, standing: Standing, in_force: Sequence[float] | None = None, blend_s: float = 0.0) -> None:
        """Start a round from ``standing`` (every set and coasting). ``in_force``: the coefficients
        flown now (None: coasting): each rollout flies them for as many control periods as the
        round will take (its model steps over steps_per_tick), then switches, as the vehicle will."""
        self.start(standing, self.lead_in(standing, in_force, blend_s))

    def lead_in(self, standing: Standing, in_force: Sequence[float] | None, blend_s: float) -> LeadIn:
        """Schedule the next round after the one starting at ``standing`` (first: a start that fails
        is not retried at once) and say what the vehicle flies while this one is computed: the
        coefficients in force for as many control periods as the round's model steps take."""
        self.last_begin_s = standing.t_s
        self.next_s = standing.t_s + self.settings.period_s
        return LeadIn(None if in_force is None else tuple(in_force), -(-self.round_steps(standing) //
                                                                       self.settings.steps_per_tick), blend_s)

    def round_steps(self, standing: Standing) -> int:
        """Model steps of a round from ``standing``: every set and coasting, to T_f."""
        return self.model.steps(standing) * (len(self.thetas) + 1)

    def start(self, standing: Standing, lead: LeadIn) -> None:
        """Start the round from ``standing`` after ``lead`` (lead_in's)."""
        model = self.model
        rollouts = [(lam, model(standing, theta, lead)) for lam, theta in self.thetas.items()]
        rollouts.append((COAST, model(standing, None, lead)))
        self._round, self._round_t, self._round_steps = rollouts, standing.t_s, 0

    def cancel(self) -> None:
        self._round = None

    def take_over(self, old: "RolloutPlanner") -> None:
        """Carry ``old``'s schedule into this planner (the same law's, rebuilt because its settings or
        model changed): the first round still comes first_s after the policy started, and later ones
        a period after the last began. A round in progress is the old model's or settings': it is
        dropped, and a new one is due at once."""
        schedule = getattr(old, "schedule", old)  # a helper process's planner keeps its schedule in one of these
        self.started_s, self.rounds, self.last_begin_s = schedule.started_s, old.rounds, schedule.last_begin_s
        if old.running:
            old.cancel()
            self.next_s = -math.inf
        elif schedule.last_begin_s is None:
            self.next_s = schedule.next_s
        else:
            self.next_s = schedule.last_begin_s + self.settings.period_s

    def restart(self) -> None:
        """Start the schedule afresh (the clock went back: the estimators restarted too): a round in
        progress is dropped, the first round comes first_s after the next call."""
        self.cancel()
        self.started_s, self.next_s, self.last_begin_s = None, math.inf, None

    def take_notice(self) -> tuple[str, str] | None:
        """(severity, text) of what the operator should hear about the planner itself: nothing here
        (a helper process's planner says when it cannot start, firmware_py.service.rollout_helper)."""
        return None

    def advance(self) -> Outlook | None:
        """Step the round by up to steps_per_tick model steps; the Outlook once it is finished."""
        if self._round is None:
            return None
        budget = self.settings.steps_per_tick
        for _, rollout in self._round:
            if budget <= 0:
                break
            if not rollout.done:
                used = rollout.advance(budget)
                budget -= used
                self._round_steps += used
        if not all(rollout.done for _, rollout in self._round):
            return None
        outlook = Outlook(self._round_t, {key: rollout.final_distance_m for key, rollout in self._round},
                          self._round_steps)
        self._round = None
        self.rounds += 1
        return outlook
