"""What the battery policy tells the operator (the texts are composed here, once): a change of the
coefficient set with what it expects, "no set fits the energy left" once that verdict has held
ENERGY_VERDICT_S (and its end), each finished round of rollouts, and the planner's own notices
(a round abandoned, the helper process unavailable or back). Pure: ``emit(severity, text, audit)``
is injected, time is passed in."""

from __future__ import annotations

from typing import Callable

from firmware_py.planner import COAST
from firmware_py.timing import Persistent

#: s a "no set fits the energy left" verdict (and its end) must hold before it is said and shown.
ENERGY_VERDICT_S = 5.0


def outlook_text(decision) -> str:
    """What the policy expects: arrival (time, energy left) or where it ends at T_f."""
    if decision.arrival_energy_j is not None and decision.predicted_reach_s is not None:
        return (f"arrival in {decision.predicted_reach_s:.0f} s with {decision.arrival_energy_j / 1000:.1f} kJ "
                f"left, need {decision.predicted_need_j / 1000:.1f} kJ to T_f")
    final = decision.predicted_final_m
    return "no prediction" if final is None else f"{final:.0f} m from the point at T_f"


class PolicyReport:
    def __init__(self, emit: Callable[..., None]) -> None:
        self.emit = emit
        self.energy_critical = False  # no set fits the energy left, and that has held ENERGY_VERDICT_S
        self._short = Persistent(ENERGY_VERDICT_S)
        self._short_told = None  # the last "nothing fits" decision with a prediction, for the text
        self._rollouts_seen = None  # the last outlook of the rollouts reported

    def reset(self) -> None:
        """Disarmed: no verdict stands."""
        self.energy_critical = False
        self._short.reset()

    def clock_reset(self) -> None:
        """The clock went back: the verdict stands, its timer starts afresh."""
        self._short.reset(self.energy_critical)

    def decision(self, now: float, law, before: float, was_coasting: bool, decision) -> None:
        """What a decision of the policy (firmware_py.policy.Decision) changed, said."""
        if decision.changed and (law.lam != before or law.coasting != was_coasting):
            what = "coasting (thruster off)" if law.coasting else f"lambda {law.lam:g}"
            was = "coasting" if was_coasting else f"lambda {before:g}"
            self.emit("INFO", f"Battery policy: {was} -> {what} ({decision.reason}; {outlook_text(decision)})", True)
        if decision.fits is None:
            return
        if decision.fits is False and (decision.predicted_final_m is not None or self._short_told is None):
            self._short_told = decision
        short = self._short.update(now, decision.fits is False)
        if short and not self.energy_critical:
            self.emit("CRITICAL", f"Battery policy: no coefficient set fits the energy left; "
                                  f"{'coasting' if law.coasting else f'flying lambda {law.lam:g}'}: "
                                  f"{outlook_text(self._short_told)}")
        elif not short and self.energy_critical:
            self.emit("NOTICE", f"Battery policy: lambda {law.lam:g} fits the energy left again", True)
        self.energy_critical = short

    def rollouts(self, law) -> None:
        """Say once what each finished round of rollouts found, why a round was abandoned, and what the
        planner itself has to say."""
        outlook = getattr(law, "outlook", None)
        if outlook is not None and outlook is not self._rollouts_seen:
            self._rollouts_seen = outlook
            final = outlook.final_m
            sets = {k: v for k, v in final.items() if k != COAST}
            best = min(sets, key=sets.__getitem__)
            self.emit("INFO", f"Rollouts from t={outlook.t_s:.0f} s ({outlook.steps} model steps): at T_f lambda "
                              f"{best:g} ends {sets[best]:.1f} m from the point, lambda {law.lam:g} (in force) "
                              f"{sets[law.lam]:.1f} m, coasting {final[COAST]:.1f} m", True)
        error = getattr(law, "planner_error", None)
        if error is not None:
            law.planner_error = None
            self.emit("WARNING", f"Battery policy: {error}", True)
        notices = getattr(law, "planner_notices", None)
        while notices:
            severity, text = notices.pop(0)
            self.emit(severity, text, True)
