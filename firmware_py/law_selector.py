"""The law in use (pure; SI units): the control parameters (lambda, failed side, recovery
point, saturation) and their cross-checks, and :class:`LawSelector`, which builds the law they call
for (a table's row, or the battery policy's automatic law) and carries the policy's state over
when a parameter rebuilds it; :class:`GivenLaw` serves a law given whole (the evaluators') the same
way. The step that flies either is firmware_py.control_step's.
"""

from __future__ import annotations

from typing import Callable, Mapping

from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import CoefficientTable
from firmware_py.inputs import POSITION_LIMIT
from firmware_py.law import FourierLaw, SampledLaw
from firmware_py.modes import hold_fixup
from firmware_py.params import FLOAT, INT, ParamDef, ParamError, ParamStore
from firmware_py.planner import (
    MODEL_PARAMS,
    PlannerSettings,
    RolloutModel,
    RolloutPlanner,
)
from firmware_py.policy import PolicySettings
from firmware_py.side import Side

#: FTC_LAMBDA value meaning "chosen by the battery policy" (firmware_py.adaptive); a table
#: without predictions flies the configured default_lambda instead.
AUTO_LAMBDA = -1.0
#: A float32 lambda from a ground station matches a table row within this.
LAMBDA_MATCH = 1e-6

PARAMS = (
    ParamDef("FTC_LAMBDA", FLOAT, AUTO_LAMBDA, -1.0, 1.0, "",
             "Energy weight lambda: a row of the coefficient table, or -1 = automatic: the battery "
             "policy picks the row (the configured default_lambda if the table has no predictions)."),
    ParamDef("FTC_FAIL_SIDE", INT, 1, 1, 2, "",
             "Failed stern thruster: 1 = starboard (drive port), 2 = port (drive starboard with h(-alpha)).",
             enum=Side),
    ParamDef("FTC_HOME_X", FLOAT, 0.0, -POSITION_LIMIT, POSITION_LIMIT, "m",
             "Recovery point, north (local NED)."),
    ParamDef("FTC_HOME_Y", FLOAT, 0.0, -POSITION_LIMIT, POSITION_LIMIT, "m",
             "Recovery point, east (local NED)."),
    ParamDef("FTC_SAT_MIN", FLOAT, -60.0, -100.0, 100.0, "%",
             "Lower saturation of the thruster command (must be < FTC_SAT_MAX)."),
    ParamDef("FTC_SAT_MAX", FLOAT, 60.0, -100.0, 100.0, "%",
             "Upper saturation of the thruster command (must be > FTC_SAT_MIN)."),
)


def home_of(params: Mapping[str, float]) -> tuple[float, float]:
    """The recovery point of the parameters (FTC_HOME_X, FTC_HOME_Y; m, local NED)."""
    return params["FTC_HOME_X"], params["FTC_HOME_Y"]


def table_lambda(table: CoefficientTable, value: float) -> float | None:
    """The table's own lambda nearest ``value`` if within LAMBDA_MATCH, else None."""
    best = min(table.lambdas, key=lambda lam: abs(lam - value))
    return best if abs(best - value) <= LAMBDA_MATCH else None


def param_fixups(table: CoefficientTable):
    """FTC_LAMBDA is a row of the coefficient table (a float32 lambda is snapped to it) or -1, and
    FTC_SAT_MIN < FTC_SAT_MAX (the ParamStore's cross-checks of this module)."""

    def fixup(values: dict[str, float]) -> dict[str, float]:
        lam = values["FTC_LAMBDA"]
        if lam != AUTO_LAMBDA:
            row = table_lambda(table, lam)
            if row is None:
                have = ", ".join(f"{x:g}" for x in table.lambdas)
                raise ParamError(f"FTC_LAMBDA: {lam:g} is not a row of {table.name} ({have}) nor -1")
            values["FTC_LAMBDA"] = row
        if not values["FTC_SAT_MIN"] < values["FTC_SAT_MAX"]:
            raise ParamError(f"FTC_SAT_MIN ({values['FTC_SAT_MIN']:g}) must be below "
                             f"FTC_SAT_MAX ({values['FTC_SAT_MAX']:g})")
        return values

    return [fixup, hold_fixup]


# --- the law and the control step -------------------------------------------

class LawSelector:
    """The law for the current parameters, rebuilt only when they change: the table's law
    for a fixed lambda (a FourierLaw, or a SampledLaw for a schema-3 table with a hold), the
    battery-driven AdaptiveFourierLaw for FTC_LAMBDA = -1 (with rollouts when ``rollouts`` makes their model: it is called with the parameters and the
    saturation limits, and the law is rebuilt when a parameter the model reads changes)."""

    def __init__(self, table: CoefficientTable, default_lambda: float,
                 rollouts: Callable[[Mapping[str, float], float, float], RolloutModel] | None = None,
                 planners: Callable[..., RolloutPlanner] = RolloutPlanner) -> None:
        lam = table_lambda(table, default_lambda)
        if lam is None:
            raise ValueError(f"default_lambda {default_lambda!r} is not a row of {table.path}")
        self.table = table
        self.default_lambda = lam
        self.rollouts = rollouts
        self.planners = planners  # (model, thetas, settings) -> the planner: in the step, or a helper process's
        self.key: tuple | None = None
        self.law: FourierLaw | SampledLaw | AdaptiveFourierLaw | None = None
        self.changed = False  # set when the law is rebuilt; cleared by take_change()

    def automatic(self, params: Mapping[str, float]) -> bool:
        """FTC_LAMBDA = -1 and the table carries the predictions the policy needs."""
        return params["FTC_LAMBDA"] == AUTO_LAMBDA and bool(self.table.predictions)

    def effective_lambda(self, params: Mapping[str, float]) -> float:
        lam = params["FTC_LAMBDA"]
        if lam != AUTO_LAMBDA:
            return lam
        if isinstance(self.law, AdaptiveFourierLaw) and self.automatic(params):
            return self.law.lam
        return self.default_lambda

    def get(self, params: ParamStore) -> FourierLaw | SampledLaw | AdaptiveFourierLaw:
        """The law; KeyError if the lambda has no row, ValueError for bad limits."""
        side, lower, upper = params.enum("FTC_FAIL_SIDE"), params["FTC_SAT_MIN"], params["FTC_SAT_MAX"]
        if self.automatic(params):
            planning = PlannerSettings.from_params(params) if self.rollouts is not None else None
            key = ("auto", lower, upper, side, PolicySettings.from_params(params), planning,
                   tuple(params[name] for name in MODEL_PARAMS) if planning is not None else None)
        else:
            key = (self.effective_lambda(params), lower, upper, side, params["FTC_RATE_HZ"])  # the rate: a held law's
        if key == self.key and self.law is not None:
            return self.law
        if key[0] == "auto":
            # a policy rebuilt mid-mission carries on from the old one's state (firmware_py.adaptive)
            previous = self.law if isinstance(self.law, AdaptiveFourierLaw) else None
            start = previous.lam if previous is not None else self.default_lambda
            planning = key[5]
            same_model = previous is not None and self.key is not None and self.key[0] == "auto" \
                and self.key[1:4] == key[1:4] and self.key[6] == key[6]  # limits, side, model parameters
            planner = None
            if planning is not None and planning.period_s > 0:
                if same_model and self.key[5] == planning and previous.planner is not None:
                    planner = previous.planner  # its round in progress goes on
                else:
                    planner = self.planners(self.rollouts(params, lower, upper),
                                            {row.lam: row.theta for row in self.table.rows}, planning)
            law = AdaptiveFourierLaw(self.table, side, key[4], initial_lambda=start, lower=lower, upper=upper,
                                     planner=planner)
            if previous is not None:
                if planner is previous.planner:
                    previous.planner = None  # handed over as it is
                law.take_over(previous, same_model)
        else:
            law = self.table.law(key[0], lower, upper, side, 1.0 / params["FTC_RATE_HZ"])
        self.key, self.law, self.changed = key, law, True
        return law

    def clock_reset(self, now: float, jump: float) -> None:
        """The controller clock went back by ``-jump`` to ``now``: the law's timers (firmware_py.adaptive)."""
        reset = getattr(self.law, "clock_reset", None)
        if reset is not None:
            reset(now, jump)

    def take_change(self) -> bool:
        changed, self.changed = self.changed, False
        return changed

    def describe(self) -> str:
        lam, lower, upper = self.key[:3]
        law = self.law
        which = "automatic (battery policy)" if lam == "auto" else f"{lam:g}"
        return (f"Coefficients: lambda={which} ({self.table.name}), saturation [{lower:g}, {upper:g}], "
                f"{law.failed_side} failed, driving {law.failed_side.other}")


class GivenLaw:
    """A law given whole (homing-eval's row of a table, the reference law, an MPC, a rollout's law) as a
    step's law source, in LawSelector's place: the same law whatever the parameters, never rebuilt."""

    def __init__(self, law) -> None:
        self.law = law
        self._has_lambda = hasattr(law, "lam")

    def get(self, params: Mapping[str, float]):
        return self.law

    def take_change(self) -> bool:
        return False  # never rebuilt: nothing to say

    def describe(self) -> str:
        return f"Law: {type(self.law).__name__}, {self.law.failed_side} failed, driving {self.law.failed_side.other}"

    def effective_lambda(self, params: Mapping[str, float]) -> float | None:
        """The lambda the law flies, if it has one (the battery policy's; a row's law does not say)."""
        return self.law.lam if self._has_lambda else None

    def clock_reset(self, now: float, jump: float) -> None:
        reset = getattr(self.law, "clock_reset", None)
        if reset is not None:
            reset(now, jump)
