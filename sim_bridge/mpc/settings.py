"""The MPC baseline's settings and its two pinned configurations, validated; no casadi here,
so homing-eval can check its options before the optional extra is imported.

The paper (Section 4.3) runs its MPC with a 60 s sliding window, a 1 s sampling time
(one thruster command per second) and a re-solve every 10 s that applies the first
10 s of the plan. Those are the defaults. What the paper does not print, and what the
MPC needs to reach at all (the feasibility notes, measured again here): a
terminal cost-to-go (the base law's cost from the window's end, sim_bridge.mpc.cost_to_go)
and a multistart that includes a fresh rollout of a base law at every solve.

* ``paper``: the paper's timing, the reference law (35)-(36) as the base law (seed,
  cost-to-go and fallback): as close to the paper as makes it reach.
* ``best``: the same timing with the Fourier law of the coefficient table's row for
  lambda as the base law.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

#: Laws a plan can be seeded with or fall back on (the base law is one of the first two).
BASE_LAWS = ("fourier", "reference")
#: Seeds of the multistart: a fresh rollout of a law from the state now, the last good
#: plan shifted to now, or zero thrust.
SEEDS = (*BASE_LAWS, "shifted", "idle")


@dataclass(frozen=True)
class MpcSettings:
    """One MPC configuration. Times in s."""

    name: str = "custom"
    window_s: float = 60.0  # prediction window
    sampling_s: float = 1.0  # one command per sampling interval (the multiple-shooting nodes)
    period_s: float = 10.0  # re-solve period: this much of each plan is applied
    base_law: str = "reference"  # cost-to-go, the fresh seed and the fallback after a failed solve
    seeds: tuple[str, ...] = ("reference", "shifted")  # the multistart, in order
    terminal_cost: bool = True  # the base law's cost-to-go at the window's end
    max_iter: int = 300  # IPOPT iterations per start (0 makes every solve fail: the tests force failures so)
    tol: float = 1e-8  # IPOPT's convergence tolerance (on the objective scaled by OBJECTIVE_SCALE)

    def __post_init__(self) -> None:
        for name in ("window_s", "sampling_s", "period_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"MPC {name.removesuffix('_s')} must be a positive number of s, got {value!r}")
        if not _multiple(self.window_s, self.sampling_s):
            raise ValueError(f"MPC window {self.window_s:g} s must be a whole number of samplings "
                             f"({self.sampling_s:g} s)")
        if not _multiple(self.period_s, self.sampling_s) or self.period_s > self.window_s + 1e-9:
            raise ValueError(f"MPC re-solve period {self.period_s:g} s must be a whole number of samplings "
                             f"({self.sampling_s:g} s) and at most the window ({self.window_s:g} s)")
        if self.base_law not in BASE_LAWS:
            raise ValueError(f"MPC base law must be one of {', '.join(BASE_LAWS)}, got {self.base_law!r}")
        if not self.seeds or any(seed not in SEEDS for seed in self.seeds) or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"MPC seeds must be distinct names of {', '.join(SEEDS)}, got {self.seeds!r}")
        if not (isinstance(self.max_iter, int) and not isinstance(self.max_iter, bool) and self.max_iter >= 0):
            raise ValueError(f"MPC max_iter must be an integer >= 0, got {self.max_iter!r}")
        if not (isinstance(self.tol, (int, float)) and math.isfinite(self.tol) and self.tol > 0):
            raise ValueError(f"MPC tol must be > 0, got {self.tol!r}")

    @property
    def nodes(self) -> int:
        """Commands in a plan (window / sampling)."""
        return int(round(self.window_s / self.sampling_s))

    @property
    def nodes_per_period(self) -> int:
        return int(round(self.period_s / self.sampling_s))

    def steps_per_node(self, dt: float) -> int:
        """Plant steps per sampling interval; ValueError unless the sampling is a whole number of them."""
        if not _multiple(self.sampling_s, dt):
            raise ValueError(f"MPC sampling {self.sampling_s:g} s must be a whole number of control periods "
                             f"dt = {dt:g} s")
        return int(round(self.sampling_s / dt))

    def record(self) -> dict:
        return dataclasses.asdict(self) | {"seeds": list(self.seeds)}


def _multiple(value: float, unit: float) -> bool:
    ratio = value / unit
    return round(ratio) >= 1 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)


CONFIGURATIONS = {
    "paper": MpcSettings(name="paper", base_law="reference", seeds=("reference", "shifted")),
    "best": MpcSettings(name="best", base_law="fourier", seeds=("fourier", "shifted")),
}


def configuration(name: str, window_s: float | None = None, sampling_s: float | None = None,
                  period_s: float | None = None) -> MpcSettings:
    """A pinned configuration, its timing optionally changed; ValueError (one line) for a bad one."""
    if name not in CONFIGURATIONS:
        raise ValueError(f"MPC configuration must be one of {', '.join(CONFIGURATIONS)}, got {name!r}")
    changes = {key: value for key, value in (("window_s", window_s), ("sampling_s", sampling_s),
                                             ("period_s", period_s)) if value is not None}
    return dataclasses.replace(CONFIGURATIONS[name], **changes) if changes else CONFIGURATIONS[name]
