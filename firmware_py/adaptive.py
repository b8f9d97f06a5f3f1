"""The Fourier law with its coefficient set chosen by the battery policy.

This is what the service flies with FTC_LAMBDA = -1 and what homing-eval and
homing-sitl run with ``--lambda auto``: the policy (firmware_py.policy) is
consulted about once a period, and theta is blended to the chosen set so the
command has no step. With a planner (firmware_py.planner) it also steps the rollouts of
every set a slice per call and hands their latest outlook to the policy. Pure: time,
battery readings and where the vehicle stands are passed in; the rollouts' model is
injected.
"""

from __future__ import annotations

from typing import Callable

from firmware_py.coefficients import CoefficientTable
from firmware_py.law import saturated_command
from firmware_py.planner import Outlook, RolloutPlanner, Standing
from firmware_py.policy import (
    CoefficientBlend,
    CoefficientPolicy,
    Decision,
    PolicySettings,
)
from firmware_py.side import Side


class AdaptiveFourierLaw:
    def __init__(self, table: CoefficientTable, failed_side: Side | str, settings: PolicySettings = PolicySettings(),
                 initial_lambda: float | None = None, lower: float | None = None, upper: float | None = None,
                 planner: RolloutPlanner | None = None):
        if table.shape.extended:
            # the policy's blend and rollouts carry theta alone: the rest of the law would be dropped
            raise ValueError(f"{table.path}: automatic lambda flies the paper's law only; this table's law is "
                             "extended (schema 3): fly a fixed lambda")
        predictions = table.predictions
        if not predictions:
            raise ValueError(f"{table.path}: automatic lambda needs a prediction in every row "
                             "(homing-predictions)")
        self.table = table
        self.failed_side = Side.parse(failed_side)
        self.lower = table.lower if lower is None else lower
        self.upper = table.upper if upper is None else upper
        self.settings = settings
        self.policy = CoefficientPolicy(predictions, settings, initial_lambda)
        self.blend = CoefficientBlend(table.row(self.policy.current.lam).theta, settings.blend_s)
        self.theta = self.blend.theta(0.0)
        self.last_decision: Decision | None = None
        self.changes: list[tuple[float, float]] = []  # (time s, lambda) of every change
        self.coasting = False  # the policy's verdict: thruster off, the current carries it closest
        self.planner = planner
        self.outlook: Outlook | None = None  # the rollouts' latest finished round
        self.planner_error: str | None = None  # why the last round was abandoned (bad state, overflow)
        self.planner_notices: list[tuple[str, str]] = []  # (severity, text) of the planner itself, to be said
        self._next_decision_s = float("-inf")

    @property
    def lam(self) -> float:
        return self.policy.current.lam

    def observe(self, now_s: float, energy_left_j: float | None, distance_m: float, time_left_s: float,
                hold: bool = False, current: tuple[float, float] | None = None,
                standing: Callable[[], Standing | None] | None = None, fenced: bool = False) -> Decision | None:
        """Feed the latest readings (``current``: the estimate along and across the line of sight,
        firmware_py.sea_current_estimate.in_line_of_sight; None: unknown; ``standing``: says where
        the vehicle is, for the rollouts, called only when a round starts (a Standing is built
        once a round, not every step); None, or it returns None: unknown, no round starts);
        ``fenced``: a fence is in force and the vehicle homes round it (CoefficientPolicy.allowed);
        returns the policy's decision when one was taken now."""
        if self.planner is not None:
            self._plan(now_s, energy_left_j, standing)
        decision = None
        if now_s >= self._next_decision_s:
            self._next_decision_s = now_s + self.settings.period_s
            decision = self.policy.update(now_s, energy_left_j, distance_m, time_left_s, hold, current,
                                          self.outlook, fenced)
            self.coasting = self.policy.coasting
            if decision.changed:
                theta = self.table.row(decision.lam).theta
                if self.last_decision is None:  # nothing flown yet: start on the chosen set
                    self.blend = CoefficientBlend(theta, self.settings.blend_s)
                else:
                    self.blend.retarget(now_s, theta, self.settings.blend_s)
                self.changes.append((now_s, decision.lam))
            self.last_decision = decision
        self.theta = self.blend.theta(now_s)
        return decision

    def take_over(self, old: "AdaptiveFourierLaw", same_model: bool) -> None:
        """Carry ``old``'s state into this law (the battery policy rebuilt because a setting changed):
        the set in force and the blend towards it, the policy's dwell and verdicts, the decisions'
        schedule and the rollouts' (the outlook too, unless the rollouts' model changed), so a
        PARAM_SET never throws the policy's decision away nor steps the command."""
        self.policy.take_over(old.policy)
        self.blend, self.theta = old.blend, old.theta
        self.last_decision, self.changes, self.coasting = old.last_decision, old.changes, old.coasting
        self._next_decision_s = old._next_decision_s
        self.outlook = old.outlook if same_model else None
        if self.planner is not None and old.planner is not None:
            self.planner.take_over(old.planner)
        elif old.planner is not None:
            old.planner.cancel()

    def clock_reset(self, now_s: float, jump_s: float) -> None:
        """The clock went back by ``-jump_s`` to ``now_s`` (a simulator restarted, a source whose time
        jumped ahead and back): what was stamped on the clock before the jump moves with it (the
        blend goes on from where it was, the dwell runs on), the next decision is now, and the
        rollouts start afresh, as after arming (the estimators restarted too)."""
        self.policy.clock_reset(now_s, jump_s)
        self.blend.clock_reset(now_s, jump_s)
        self._next_decision_s = now_s
        self.changes = [(t + jump_s if t > now_s else t, lam) for t, lam in self.changes]
        self.outlook = None
        if self.planner is not None:
            self.planner.restart()

    def suspend(self) -> None:
        """Not flying (disarmed): a round in progress and the last outlook are from a flight that
        stopped, so both are dropped; the rounds resume on their schedule."""
        if self.planner is not None:
            self.planner.cancel()
        self.outlook = None

    def _plan(self, now_s: float, energy_left_j: float | None, standing: Callable[[], Standing | None] | None) -> None:
        """Start a round of rollouts when one is due (energy and state known), step the one running."""
        planner = self.planner
        try:
            if planner.due(now_s) and standing is not None and energy_left_j is not None:
                where = standing()
                if where is not None:
                    planner.begin(where, None if self.coasting else self.blend.theta(now_s), self.settings.blend_s)
            outlook = planner.advance()
        except Exception as error:  # noqa: BLE001 -- a state the model cannot start from, or anything else:
            # the rounds are advice; whatever goes wrong in them must never cost the control step its command
            planner.cancel()
            self.planner_error = f"rollouts abandoned: {error or type(error).__name__}"
            outlook = None
        notice = planner.take_notice()
        if notice is not None:
            self.planner_notices.append(notice)
        if outlook is not None:
            self.outlook = outlook

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float:
        if self.coasting:
            return 0.0
        return saturated_command(x, y, psi, x_r, y_r, self.theta, self.lower, self.upper, self.failed_side)
