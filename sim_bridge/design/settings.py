"""homing-design's settings: everything that defines a run (a JSON record, kept in the
checkpoint), their checks, and what follows from them (scenario, samples, seeds, constraint)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from firmware_py.law import DEFAULT_RATE_SCALE, DEFAULT_SURGE_SCALE, LawShape
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import load_vehicle
from firmware_py.side import Side
from sim_bridge.design.optimisers import GA_POPULATION, MIN_GA_POPULATION, OPTIMISERS
from sim_bridge.design.problem import (
    feasibility_failures,
    monte_carlo_sample,
    validation_round_seed,
)

STARTS = ("reference", "zero")
#: Budget settings that may change on --resume; everything else comes from the checkpoint.
BUDGET_FIELDS = ("max_evals", "max_generations", "time_budget", "tol", "stall_generations", "restarts")


@dataclass
class DesignSettings:
    """Everything that defines a design run (JSON-serialisable; kept in the checkpoint)."""

    lambdas: list[float] = field(default_factory=lambda: [0.5])
    samples: int = 100
    seed: int = 1
    initial_radius: float = 100.0
    order: int = 5
    # the extended law (firmware_py.law.LawShape); the defaults are the paper's law
    rate_order: int = 0  # M of the yaw-rate series
    rate_scale: float = DEFAULT_RATE_SCALE  # rad/s
    surge_order: int = 0  # K of the surge series
    surge_scale: float = DEFAULT_SURGE_SCALE  # m/s
    hold_s: float = 0.0  # s; 0: the law is evaluated every control period
    lower: float = -60.0
    upper: float = 60.0
    duration: float = 1600.0
    dt: float = 0.1
    current: tuple[float, float] = (0.0, 0.0)
    failed_side: str = Side.STARBOARD.label  # a Side's label: the settings are a JSON record
    integrator: str = "euler"
    vehicle: str = "paper"  # a packaged vehicle's name or a vehicle file (firmware_py.model.vehicle)
    target: tuple[float, float] = (0.0, 0.0)
    arrival_radius: float = 3.0
    latest_arrival: float | None = None  # s, None: T_f
    final_radius: float | None = None  # m, None: not required
    penalty: float = 1.0
    optimiser: str = "cmaes"
    popsize: int | None = None
    sigma0: float | None = None  # None: 10 cold, 2 warm
    start: str = "reference"
    warm_start: str | None = None
    chain: bool = True
    max_evals: int | None = None  # per lambda, cost evaluations (each over the whole sample)
    max_generations: int | None = None  # per lambda
    time_budget: float | None = None  # per lambda, s of wall time
    tol: float = 1e-4
    stall_generations: int = 50
    restarts: int = 0  # CMA-ES: when cma stops on its own, restart from the best with twice the population
    max_coefficient: float | None = None  # box |theta_k| <= this; None: unbounded
    backend: str = "auto"
    validation: int = 0  # starts of each validation round (0: none); see validate_and_augment
    validation_seed: int | None = None  # None: seed + 2 (seed + 1 is the held-out default)
    augment: int = 5  # validation starts added to the design sample per round, at most
    validate_every: int = 20  # generations between validations

    def validate(self) -> None:
        if not self.lambdas or not all(0.0 < lam < 1.0 for lam in self.lambdas):
            raise ValueError(f"every lambda must be in (0, 1), got {self.lambdas}")
        if len(set(round(lam, 9) for lam in self.lambdas)) != len(self.lambdas):
            raise ValueError("duplicate lambda")
        if self.samples < 1 or self.order < 1:
            raise ValueError("samples and order must be >= 1")
        shape = self.law_shape()  # validates the extended law's options
        if shape.hold_s and abs(round(shape.hold_s / self.dt) * self.dt - shape.hold_s) > 1e-9:
            raise ValueError(f"--hold {shape.hold_s:g} is not a whole number of control periods (--dt {self.dt:g})")
        if not self.lower < self.upper:
            raise ValueError(f"need --sat-min < --sat-max, got {self.lower}, {self.upper}")
        if self.optimiser not in OPTIMISERS:
            raise ValueError(f"optimiser must be one of {OPTIMISERS}")
        if self.start not in STARTS:
            raise ValueError(f"start must be one of {STARTS}")
        if self.latest_arrival is not None and not 0 < self.latest_arrival <= self.duration:
            raise ValueError(f"--latest-arrival must be in (0, T_f = {self.duration:g}], got {self.latest_arrival}")
        if self.max_evals is None and self.max_generations is None and self.time_budget is None:
            raise ValueError("give a budget: --max-evals, --max-generations and/or --time-budget")
        population = self.population()
        if self.max_evals is not None and population is not None and self.max_evals < population + 1:
            raise ValueError(f"--max-evals {self.max_evals} is less than the start and one generation "
                             f"({population + 1} evaluations)")
        if self.validation < 0 or self.augment < 1 or self.validate_every < 1:
            raise ValueError(f"need --validation >= 0, --augment >= 1 and --validate-every >= 1, got "
                             f"{self.validation}, {self.augment}, {self.validate_every}")
        if self.validation and self.validation_seed_value() == self.seed:
            raise ValueError(f"--validation-seed must differ from --seed ({self.seed})")
        self.scenario()  # validates the plant options

    def law_shape(self) -> LawShape:
        return LawShape(self.rate_order, self.rate_scale, self.surge_order, self.surge_scale, self.hold_s)

    def population(self) -> int | None:
        """The population: --popsize; for the GA without one, 200 (the paper's) or, if --max-evals
        is smaller, what fits in it after the start's evaluation (a budget is never overrun by a
        first generation that cannot fit). None: cma's default."""
        if self.popsize or self.optimiser != "ga":
            return self.popsize
        if self.max_evals is not None:
            return max(MIN_GA_POPULATION, min(GA_POPULATION, self.max_evals - 1))
        return GA_POPULATION

    def scenario(self) -> Scenario:
        return Scenario.for_vehicle(load_vehicle(self.vehicle), x0=CHI_0W, target=tuple(self.target),
                                    duration=self.duration, dt=self.dt, current=tuple(self.current),
                                    failed_side=Side.parse(self.failed_side), reach_radius=self.arrival_radius,
                                    integrator=self.integrator)

    def scenario_record(self) -> dict:
        return {"failed_side": Side.parse(self.failed_side).label, "dt_s": self.dt, "horizon_s": self.duration,
                "initial_radius_m": self.initial_radius, "target": list(self.target),
                "current_mps": list(self.current), "integrator": self.integrator,
                "arrival_radius_m": self.arrival_radius, "latest_arrival_s": self.latest_arrival,
                "final_radius_m": self.final_radius, "max_coefficient": self.max_coefficient,
                "vehicle": self.vehicle}

    def constraint_text(self) -> str:
        text = f"within {self.arrival_radius:g} m of the point by t = {self.latest_arrival or self.duration:g} s"
        if self.final_radius is not None:
            text += f" and within {self.final_radius:g} m at T_f = {self.duration:g} s"
        text += ", from every sampled start"
        if self.max_coefficient is not None:
            text += f"; |theta_k| <= {self.max_coefficient:g}"
        return text

    def failures(self, t_reach: np.ndarray, final_distance: np.ndarray) -> int:
        return int(feasibility_failures(t_reach, final_distance, self.latest_arrival, self.final_radius).sum())

    def sample(self) -> np.ndarray:
        return monte_carlo_sample(self.samples, self.seed, self.initial_radius, self.target, self.current)

    def validation_seed_value(self) -> int:
        return self.seed + 2 if self.validation_seed is None else self.validation_seed

    def validation_sample(self, round_: int) -> np.ndarray:
        """Round ``round_``'s fresh starts (each validation draws new ones: more of Omega is seen)."""
        return monte_carlo_sample(self.validation, validation_round_seed(self.validation_seed_value(), round_),
                                  self.initial_radius, self.target, self.current)

    def optimiser_seed(self, lam: float) -> int:
        """Per lambda, independent of its position in the list."""
        return int(np.random.SeedSequence([self.seed, int(round(lam * 1e6))]).generate_state(1)[0])
