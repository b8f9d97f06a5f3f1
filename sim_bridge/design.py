"""homing-design: offline min-max design of the Fourier law's coefficients (Sections 2.2, 4.1).

For each weighting factor lambda it solves problem (22) on a Monte Carlo
sample of Omega,

    theta* = argmin_theta  max_{chi0 in sample}  J_Tot(std)(theta, chi0),
    J_Tot(std) = (1 - lambda) J_ISE / 5.1006e6 + lambda J_E / 5.3712e4

(REPRODUCTION.md: the paper's standardised sum with Table 2's denominators),
J_ISE and J_E the sums (20)-(21) over i = 0..n of sim_bridge.batch, with the
saturation (17)/(26) applied by the batch evaluator. The sample is Section
4.1's chi0 = [R0 rand1, 0, 2 pi rand2, 0, 0, 0] around the recovery point,
from numpy's PCG64(seed) (with a constant current the problem is no longer
invariant under rotation, and the bearing of the start is sampled too).

Constraint (15): a theta that does not bring the vehicle within the arrival
radius (--arrival-radius, default 3 m; the paper does not give R_f) before
T_f from every sampled start is infeasible: the optimiser sees its worst-case
cost plus ``penalty * (1 + failures / M)``, and it is never returned as the
best (the best is the lowest worst case among feasible candidates). Two
optional margins tighten it: --latest-arrival S (arrive by t = S < T_f) and
--final-radius M (be within M of the point at T_f, a necessary condition for
(15)'s "remain there until T_f": the batch evaluator reports the final
distance, not the largest distance after arrival).

Optimisers: CMA-ES (package ``cma``, the default: it reached lower worst
cases per CPU-second than an elitist GA in benchmarks/bench_design.py) or the
elitist GA of the paper (``--optimiser ga``, population 200 by default). Both
are seeded; with a budget in evaluations or generations the result is a
function of the seed only. A time budget (--time-budget) makes the stopping
point, hence the result, depend on the machine's speed.

Start: cold from the Fourier projection of the reference law (35)-(36) with
Table 2's a0, Delta a, Delta psi (``--start reference``, the default) or from
zeros; warm from a row of an existing table (``--warm-start FILE``: the row
with the same lambda, else the nearest). In a sweep each lambda after the
first starts from the previous lambda's result (Section 4.1), unless
--no-chain.

Validation (--validation N, off by default): the worst case over 100 starts
understates the worst case over Omega. Every --validate-every generations, and
before a lambda ends, the incumbent is evaluated on N fresh starts (round k of
a validation sample seeded by --validation-seed and k); those where it breaks
the constraint, then those costlier than the sample's worst case, join the
design sample (--augment at a time), and the optimisation goes on over the
grown sample: a cutting-plane (scenario generation) treatment of the min-max.
The held-out starts of --heldout stay out of it.

Checkpoint: after every generation the whole state (sample, settings,
optimiser, finished lambdas) is written atomically to --checkpoint;
``--resume FILE`` continues where it stopped and ends with the same result as
an uninterrupted run with the same budget in evaluations.

Output: a homing-coefficients/1 YAML (the service loads it unchanged) whose
rows carry their provenance, a JSON report, and with --plots DIR the Pareto
front and improvement factors (Fig. 5) and the control action against alpha
(Fig. 6) as PNG files (matplotlib, extra ``plot``).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import datetime
import io
import json
import math
import os
import pickle
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from firmware_py.coefficients import ANGLE_CONVENTION, SCHEMA, load_table
from firmware_py.law import ReferenceLaw, fourier_series, saturate
from firmware_py.params import write_atomic, write_atomic_bytes
from firmware_py.side import Side
from sim_bridge.cli_common import OneLineParser, add_plant_arguments, finite, non_negative, positive, positive_int
from sim_bridge.costs import j_tot_std, standardised
from sim_bridge.design_executors import CostArrays, Executor, make_executor, resolve_backend
from sim_bridge.evaluator import Scenario
from sim_bridge.paper import CHI_0W
from sim_bridge.table_writer import write_table

PAPER_SWEEP = tuple(round(0.05 * k, 2) for k in range(1, 20))  # 0.05 ... 0.95
OPTIMISERS = ("cmaes", "ga")
STARTS = ("reference", "zero")
CHECKPOINT_FORMAT = "homing-design-checkpoint/1"
REPORT_FORMAT = "homing-design-report/1"
#: Budget settings that may change on --resume; everything else comes from the checkpoint.
BUDGET_FIELDS = ("max_evals", "max_generations", "time_budget", "tol", "stall_generations", "restarts")


# --------------------------------------------------------------------------- the problem

def monte_carlo_sample(count: int, seed: int, radius: float = 100.0, target: Sequence[float] = (0.0, 0.0),
                       current: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """(count, 6) initial states of Section 4.1 around ``target``, from PCG64(seed).

    Row k uses the k-th pair of uniforms: x = x_r + R0 rand1, y = y_r, psi = 2 pi rand2,
    at rest. With a non-zero current a third uniform rotates the start about the
    target (bearing 2 pi rand3): the problem is then not rotation invariant.
    """
    if count < 1:
        raise ValueError(f"sample size must be >= 1, got {count}")
    rng = np.random.Generator(np.random.PCG64(seed))
    draws = rng.random((count, 3 if any(current) else 2))
    states = np.zeros((count, 6))
    distance = radius * draws[:, 0]
    bearing = 2.0 * math.pi * draws[:, 2] if draws.shape[1] == 3 else np.zeros(count)
    states[:, 0] = target[0] + distance * np.cos(bearing)
    states[:, 1] = target[1] + distance * np.sin(bearing)
    states[:, 2] = 2.0 * math.pi * draws[:, 1]
    return states


def validation_round_seed(seed: int, round_: int) -> int:
    """The PCG64 seed of validation round ``round_`` (sim_bridge.design's validation)."""
    return int(np.random.SeedSequence([seed, round_]).generate_state(1)[0])


def reference_start(order: int, points: int = 4096) -> np.ndarray:
    """theta of the reference law (35)-(36) (Table 2: a0 = 45, Delta a = 15,
    Delta psi = -63 deg) projected on N harmonics of alpha: a cold start that
    owes nothing to Table B.8. The law is sampled through firmware_py.law."""
    law = ReferenceLaw()
    alpha = 2.0 * math.pi * (np.arange(points) + 0.5) / points
    # vehicle at (1, 0) from a point at the origin: alpha = psi (our convention)
    values = np.array([law.command(1.0, 0.0, a, 0.0, 0.0) for a in alpha])
    theta = np.zeros(2 * order + 1)
    theta[0] = 2.0 * values.mean()
    for j in range(1, order + 1):
        theta[2 * j - 1] = 2.0 * np.mean(values * np.cos(j * alpha))
        theta[2 * j] = 2.0 * np.mean(values * np.sin(j * alpha))
    return np.round(theta, 10) + 0.0  # exact zeros where the projection vanishes


@dataclass(frozen=True)
class Problem:
    """One lambda's min-max problem on a fixed sample."""

    lam: float
    x0: np.ndarray  # (M, 6)
    scenario: Scenario  # reach_radius = the arrival radius
    lower: float = -60.0
    upper: float = 60.0
    penalty: float = 1.0
    latest_arrival: float | None = None  # s; None: any time up to T_f
    final_radius: float | None = None  # m; None: not required


def feasibility_failures(t_reach: np.ndarray, final_distance: np.ndarray, latest_arrival: float | None = None,
                         final_radius: float | None = None) -> np.ndarray:
    """Per start: True where the constraint is broken (never within the arrival
    radius, or later than latest_arrival, or outside final_radius at T_f)."""
    bad = np.isnan(t_reach)
    if latest_arrival is not None:
        bad |= ~(t_reach <= latest_arrival)
    if final_radius is not None:
        bad |= ~(final_distance < final_radius)
    return bad


@dataclass(frozen=True)
class Costs:
    """A population's costs on the sample: (P,) summaries and the (P, M) arrays."""

    arrays: CostArrays
    j_tot: np.ndarray  # (P, M) J_Tot(std)
    worst: np.ndarray  # (P,) max over the sample
    mean: np.ndarray  # (P,)
    failures: np.ndarray  # (P,) starts that break the constraint (see feasibility_failures)
    penalised: np.ndarray  # (P,) what the optimiser minimises


def evaluate_population(problem: Problem, thetas: np.ndarray, executor: Executor) -> Costs:
    """Worst case, mean, failures and penalised cost of each theta (row) on the sample."""
    thetas = np.atleast_2d(np.asarray(thetas, dtype=np.float64))
    arrays = executor.map_costs(thetas, problem.x0, problem.scenario, problem.lower, problem.upper)
    tot = j_tot_std(arrays.j_ise, arrays.j_e, problem.lam)
    worst = tot.max(axis=1)
    failures = feasibility_failures(arrays.t_reach_s, arrays.final_distance_m, problem.latest_arrival,
                                    problem.final_radius).sum(axis=1)
    m = problem.x0.shape[0]
    penalised = np.where(failures > 0, worst + problem.penalty * (1.0 + failures / m), worst)
    return Costs(arrays, tot, worst, tot.mean(axis=1), failures, penalised)


# --------------------------------------------------------------------------- optimisers

@contextlib.contextmanager
def _global_numpy_rng(holder):
    """cma draws from numpy's global RandomState: give it the optimiser's own
    stream (saved in the checkpoint) and leave the caller's untouched."""
    outer = np.random.get_state()
    if holder._rng_state is not None:
        np.random.set_state(holder._rng_state)
    try:
        yield
    finally:
        holder._rng_state = np.random.get_state()
        np.random.set_state(outer)


class _Normal:
    """cma's 'randn' option: standard normals from the optimiser's own stream
    (picklable, so a checkpoint carries it; numpy's global stream is not used)."""

    def __init__(self, seed: int):
        self.generator = np.random.Generator(np.random.PCG64(seed))

    def __call__(self, *shape):
        return self.generator.standard_normal(shape if shape else None)


class CMAES:
    """CMA-ES (Hansen's ``cma`` package) behind ask/tell; picklable with its random stream."""

    name = "cmaes"

    def __init__(self, x0: np.ndarray, sigma0: float, seed: int, popsize: int | None = None,
                 bound: float | None = None):
        try:
            import cma
        except ImportError:
            raise ImportError("the cmaes optimiser needs cma: pip install cma (extra 'design')") from None
        self.version = cma.__version__
        options = {"randn": _Normal(seed), "seed": math.nan, "verbose": -9, "verb_log": 0, "verb_disp": 0,
                   "maxiter": math.inf, "maxfevals": math.inf, "tolstagnation": math.inf}
        if popsize:
            options["popsize"] = int(popsize)
        if bound is not None:  # cma's boundary handling: every candidate it asks for is inside the box
            options["bounds"] = [-float(bound), float(bound)]
        # Anything in cma that still draws from numpy's global stream gets a
        # private one (saved in the checkpoint too); the caller's is left alone.
        self._rng_state = np.random.RandomState(seed % 2**32).get_state()
        with _global_numpy_rng(self):
            self.es = cma.CMAEvolutionStrategy(np.asarray(x0, dtype=float), float(sigma0), options)
        self.popsize = self.es.popsize

    def ask(self) -> np.ndarray:
        with _global_numpy_rng(self):
            return np.array(self.es.ask())

    def tell(self, thetas: np.ndarray, costs: np.ndarray) -> None:
        with _global_numpy_rng(self):
            self.es.tell(list(thetas), list(map(float, costs)))

    @property
    def batch_size(self) -> int:
        """Candidates in the next ask()."""
        return self.popsize

    def stop(self) -> str | None:
        reasons = {k: v for k, v in self.es.stop().items() if k not in ("maxfevals", "maxiter")}
        return ("cma:" + ",".join(sorted(reasons))) if reasons else None

    def describe(self) -> str:
        return f"CMA-ES (cma {self.version}, popsize {self.popsize})"


class ElitistGA:
    """A real-coded GA with elitism in the manner of the paper's (MATLAB-style):
    the best ``elite`` carried over unevaluated, then tournament selection, uniform
    ("scattered") crossover for ``crossover_fraction`` of the rest and Gaussian
    mutation whose scale shrinks linearly over ``generations_hint``."""

    name = "ga"

    def __init__(self, x0: np.ndarray, sigma0: float, seed: int, popsize: int | None = None,
                 elite_fraction: float = 0.05, crossover_fraction: float = 0.8, tournament: int = 2,
                 generations_hint: int = 1000, bound: float | None = None):
        self.popsize = int(popsize or 200)
        if self.popsize < 4:
            raise ValueError("the GA needs a population of at least 4")
        self.elite = max(1, int(round(elite_fraction * self.popsize)))
        self.crossover_fraction = crossover_fraction
        self.tournament = tournament
        self.generations_hint = max(1, int(generations_hint))
        self.sigma0 = float(sigma0)
        self.bound = bound
        self.rng = np.random.Generator(np.random.PCG64(seed))
        x0 = np.asarray(x0, dtype=float)
        first = x0 + self.sigma0 * self.rng.standard_normal((self.popsize, x0.size))
        first[0] = x0
        self._pending = self._clip(first)
        self.population: np.ndarray | None = None
        self.fitness: np.ndarray | None = None
        self.generation = 0

    def ask(self) -> np.ndarray:
        if self.population is None:
            return self._pending.copy()
        pop, fit = self.population, self.fitness
        n_children = self.popsize - self.elite
        n_cross = int(round(self.crossover_fraction * n_children))
        scale = self.sigma0 * max(0.02, 1.0 - self.generation / self.generations_hint)

        def pick(count: int) -> np.ndarray:
            entrants = self.rng.integers(0, len(pop), (count, self.tournament))
            return entrants[np.arange(count), np.argmin(fit[entrants], axis=1)]

        a, b = pop[pick(n_cross)], pop[pick(n_cross)]
        mask = self.rng.random(a.shape) < 0.5
        crossed = np.where(mask, a, b)
        parents = pop[pick(n_children - n_cross)]
        mutated = parents + scale * self.rng.standard_normal(parents.shape)
        self._pending = self._clip(np.vstack([crossed, mutated]))
        return self._pending.copy()

    def _clip(self, x: np.ndarray) -> np.ndarray:
        return x if self.bound is None else np.clip(x, -self.bound, self.bound)

    def tell(self, thetas: np.ndarray, costs: np.ndarray) -> None:
        costs = np.asarray(costs, dtype=float)
        if self.population is None:
            pop, fit = np.asarray(thetas, dtype=float), costs
        else:
            order = np.argsort(self.fitness, kind="stable")[: self.elite]
            pop = np.vstack([self.population[order], thetas])
            fit = np.concatenate([self.fitness[order], costs])
        self.population, self.fitness = pop, fit
        self.generation += 1

    @property
    def batch_size(self) -> int:
        """Candidates in the next ask() (the elite is not evaluated again)."""
        return self.popsize if self.population is None else self.popsize - self.elite

    def stop(self) -> str | None:
        return None

    def describe(self) -> str:
        return f"elitist GA (population {self.popsize}, elite {self.elite})"


def make_optimiser(name: str, x0: np.ndarray, sigma0: float, seed: int, popsize: int | None,
                   generations_hint: int = 1000, bound: float | None = None):
    if name == "cmaes":
        return CMAES(x0, sigma0, seed, popsize, bound)
    if name == "ga":
        return ElitistGA(x0, sigma0, seed, popsize, generations_hint=generations_hint, bound=bound)
    raise ValueError(f"optimiser must be one of {OPTIMISERS}, got {name!r}")


# --------------------------------------------------------------------------- settings and state

@dataclass
class DesignSettings:
    """Everything that defines a design run (JSON-serialisable; kept in the checkpoint)."""

    lambdas: list[float] = field(default_factory=lambda: [0.5])
    samples: int = 100
    seed: int = 1
    initial_radius: float = 100.0
    order: int = 5
    lower: float = -60.0
    upper: float = 60.0
    duration: float = 1600.0
    dt: float = 0.1
    current: tuple[float, float] = (0.0, 0.0)
    failed_side: str = Side.STARBOARD.label  # a Side's label: the settings are a JSON record
    integrator: str = "euler"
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
        if self.validation < 0 or self.augment < 1 or self.validate_every < 1:
            raise ValueError(f"need --validation >= 0, --augment >= 1 and --validate-every >= 1, got "
                             f"{self.validation}, {self.augment}, {self.validate_every}")
        if self.validation and self.validation_seed_value() == self.seed:
            raise ValueError(f"--validation-seed must differ from --seed ({self.seed})")
        self.scenario()  # validates the plant options

    def scenario(self) -> Scenario:
        return Scenario(x0=CHI_0W, target=tuple(self.target), duration=self.duration, dt=self.dt,
                        current=tuple(self.current), failed_side=Side.parse(self.failed_side),
                        reach_radius=self.arrival_radius, integrator=self.integrator)

    def scenario_record(self) -> dict:
        return {"failed_side": Side.parse(self.failed_side).label, "dt_s": self.dt, "horizon_s": self.duration,
                "initial_radius_m": self.initial_radius, "target": list(self.target),
                "current_mps": list(self.current), "integrator": self.integrator,
                "arrival_radius_m": self.arrival_radius, "latest_arrival_s": self.latest_arrival,
                "final_radius_m": self.final_radius, "max_coefficient": self.max_coefficient}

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


@dataclass
class LambdaState:
    """One lambda's optimisation in progress (pickled in the checkpoint)."""

    lam: float
    optimiser: Any
    start: dict
    evaluations: int = 0
    generations: int = 0
    best_theta: np.ndarray | None = None
    best_penalised: float = math.inf
    best_feasible: bool = False
    best_arrays: np.ndarray | None = None  # (4, M): j_ise, j_e, t_reach, final distance
    history: list = field(default_factory=list)  # [gen, evals, best, gen_best, gen_median, wall_s]
    wall_s: float = 0.0
    cpu_s: float = 0.0
    last_generation_s: float = 0.0
    stop: str | None = None
    restarts: list = field(default_factory=list)  # [{evaluations, reason, popsize}]
    added: list = field(default_factory=list)  # [round, index] of the validation starts now in the design sample
    added_starts: np.ndarray | None = None  # (len(added), 6) those starts
    validations: list = field(default_factory=list)  # one record per validation (see validate_and_augment)
    tol_from: int = 0  # the tolerance window starts here in history (reset when the sample grows)

    def rescore(self, theta: np.ndarray, costs: Costs) -> None:
        """The incumbent on a changed sample: its new cost replaces the old, better or not."""
        self.best_theta = np.array(theta, dtype=float)
        self.best_penalised, self.best_feasible = float(costs.penalised[0]), bool(costs.failures[0] == 0)
        a = costs.arrays
        self.best_arrays = np.stack([a.j_ise[0], a.j_e[0], a.t_reach_s[0], a.final_distance_m[0]])

    def offer(self, thetas: np.ndarray, costs: Costs) -> None:
        """Keep the best: feasible beats infeasible, then the lower (penalised) cost."""
        for k in range(len(thetas)):
            feasible = bool(costs.failures[k] == 0)
            value = float(costs.penalised[k])
            if (feasible, -value) > (self.best_feasible, -self.best_penalised):
                self.best_theta = np.array(thetas[k], dtype=float)
                self.best_penalised, self.best_feasible = value, feasible
                a = costs.arrays
                self.best_arrays = np.stack([a.j_ise[k], a.j_e[k], a.t_reach_s[k], a.final_distance_m[k]])


def _stop_reason(state: LambdaState, settings: DesignSettings) -> str | None:
    if settings.max_evals is not None and state.evaluations + state.optimiser.batch_size > settings.max_evals:
        return "max-evals"
    if settings.max_generations is not None and state.generations >= settings.max_generations:
        return "max-generations"
    if settings.time_budget is not None and state.wall_s + state.last_generation_s > settings.time_budget:
        return "time-budget"
    k = settings.stall_generations
    if settings.tol > 0 and k and len(state.history) - state.tol_from > k:
        if state.history[-1 - k][2] - state.history[-1][2] < settings.tol:
            return f"tolerance ({settings.tol:g} over {k} generations)"
    return state.optimiser.stop()


# --------------------------------------------------------------------------- checkpoint

def save_checkpoint(path: str | os.PathLike, payload: dict) -> None:
    """Atomically (firmware_py.params.write_atomic_bytes): a failure leaves the previous checkpoint."""
    buffer = io.BytesIO()
    pickle.dump(payload, buffer, protocol=pickle.HIGHEST_PROTOCOL)
    write_atomic_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | os.PathLike) -> dict:
    with open(path, "rb") as stream:
        payload = pickle.load(stream)
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not a {CHECKPOINT_FORMAT} checkpoint")
    return payload


# --------------------------------------------------------------------------- the design loop

ProgressHook = Callable[[LambdaState, "Costs", DesignSettings], None]


def _start_for(settings: DesignSettings, lam: float, done: list[dict]) -> tuple[np.ndarray, dict]:
    n = 2 * settings.order + 1
    if settings.warm_start:
        table = load_table(settings.warm_start)
        if table.series_order != settings.order:
            raise ValueError(f"{settings.warm_start}: series order {table.series_order}, the design uses "
                             f"{settings.order}")
        row = min(table.rows, key=lambda r: (abs(r.lam - lam), r.lam))
        return np.array(row.theta, dtype=float), {"kind": "warm", "table": settings.warm_start, "lambda": row.lam}
    if settings.chain and done:
        previous = done[-1]
        return np.array(previous["theta"], dtype=float), {"kind": "chained", "lambda": previous["lambda"]}
    if settings.start == "zero":
        return np.zeros(n), {"kind": "cold", "from": "zero"}
    return reference_start(settings.order), {"kind": "cold", "from": "reference law (35)-(36) projected"}


def _new_state(settings: DesignSettings, lam: float, done: list[dict]) -> LambdaState:
    x0, start = _start_for(settings, lam, done)
    if settings.max_coefficient is not None:
        x0 = np.clip(x0, -settings.max_coefficient, settings.max_coefficient)
    sigma0 = settings.sigma0 or (10.0 if start["kind"] == "cold" else 2.0)
    start["sigma0"] = sigma0
    hint = 1000
    if settings.max_generations:
        hint = settings.max_generations
    elif settings.max_evals and settings.optimiser == "ga":
        pop = settings.popsize or 200
        hint = max(1, settings.max_evals // pop)
    optimiser = make_optimiser(settings.optimiser, x0, sigma0, settings.optimiser_seed(lam), settings.popsize, hint,
                               settings.max_coefficient)
    state = LambdaState(lam=lam, optimiser=optimiser, start=start)
    state.start["theta"] = [float(v) for v in x0]
    return state


def _restart(state: LambdaState, settings: DesignSettings, reason: str, sample_grew: bool = False) -> None:
    """IPOP-style: a fresh CMA-ES from the best theta, initial step again, twice the population
    (the same population when the restart is because the sample grew)."""
    popsize = (1 if sample_grew else 2) * state.optimiser.popsize
    state.restarts.append({"evaluations": state.evaluations, "reason": reason, "popsize": popsize,
                           "sample_grew": sample_grew})
    seed = settings.optimiser_seed(state.lam) + len(state.restarts)
    state.optimiser = make_optimiser(settings.optimiser, state.best_theta, state.start["sigma0"], seed, popsize,
                                     bound=settings.max_coefficient)


def _converged(stop: str | None) -> bool:
    """cma's own termination criteria fired (not the budget, not the tolerance)."""
    return stop is not None and stop.startswith("cma:")


#: validate(state, stop): validate the incumbent, True if the design sample grew (see design()).
Validator = Callable[[LambdaState, str | None], bool]


def stop_or_go_on(state: LambdaState, settings: DesignSettings, validate: Validator) -> str | None:
    """Why this lambda ends now, or None to go on. Before it ends, a validation (if any) may grow the
    sample, and the search goes on over it unless the budget is spent; a CMA-ES that converged on its
    own restarts with twice the population while settings.restarts allows."""
    stop = _stop_reason(state, settings)
    if stop and settings.validation and validate(state, stop):
        stop = _stop_reason(state, settings)
    if _converged(stop) and sum(1 for r in state.restarts if not r.get("sample_grew")) < settings.restarts:
        _restart(state, settings, stop)
        stop = _stop_reason(state, settings)
    return stop


#: Stops that end a lambda whatever a validation finds: the budget is spent.
BUDGET_STOPS = ("max-evals", "max-generations", "time-budget")


def generations_left(state: LambdaState, settings: DesignSettings) -> float:
    """How many more generations the budget allows (time: at the last generation's pace)."""
    left = [math.inf]
    if settings.max_evals is not None:
        left.append((settings.max_evals - state.evaluations) / state.optimiser.batch_size)
    if settings.max_generations is not None:
        left.append(settings.max_generations - state.generations)
    if settings.time_budget is not None and state.last_generation_s > 0:
        left.append((settings.time_budget - state.wall_s) / state.last_generation_s)
    return min(left)


def design_sample(x0: np.ndarray, state: LambdaState) -> np.ndarray:
    """The starts this lambda is optimised on: the Monte Carlo sample, then the validation starts added."""
    if state.added_starts is None:
        return x0
    return np.concatenate([x0, state.added_starts])


def validate_and_augment(state: LambdaState, settings: DesignSettings, problem: Problem, executor: Executor,
                         allowed: bool = True) -> bool:
    """Scenario generation for the min-max (22): the worst case over a finite sample
    understates the worst case over Omega, and most where a set creeps in slowly.
    Evaluate the incumbent on the next round of fresh validation starts; the starts where
    it breaks the constraint, then those costlier than the sample's worst case
    (costliest first), up to settings.augment of them, join the design sample.
    Returns True if the sample grew (never when ``allowed`` is False: then it only records)."""
    round_ = len(state.validations)
    validation = settings.validation_sample(round_)
    a = executor.map_costs(state.best_theta[None, :], validation, problem.scenario, problem.lower, problem.upper)
    tot = j_tot_std(a.j_ise[0], a.j_e[0], state.lam)
    broken = feasibility_failures(a.t_reach_s[0], a.final_distance_m[0], problem.latest_arrival,
                                  problem.final_radius)
    sample_worst = float(j_tot_std(state.best_arrays[0], state.best_arrays[1], state.lam).max())
    understated = broken | (tot > sample_worst)
    order = sorted((k for k in range(len(tot)) if understated[k]), key=lambda k: (not broken[k], -tot[k]))
    chosen = [int(k) for k in order[:settings.augment]] if allowed else []
    state.validations.append({
        "round": round_, "generation": state.generations, "evaluations": state.evaluations, "samples": int(len(tot)),
        "broken": int(broken.sum()), "above_sample_worst": int((tot > sample_worst).sum()),
        "worst_j_tot_std": float(tot.max()), "sample_worst_j_tot_std": sample_worst, "added": chosen})
    if chosen:
        state.added.extend([round_, k] for k in chosen)
        rows = validation[chosen]
        state.added_starts = rows if state.added_starts is None else np.concatenate([state.added_starts, rows])
    return bool(chosen)


def _result_record(state: LambdaState, settings: DesignSettings, x0: np.ndarray) -> dict:
    """``x0`` is the design sample the incumbent was scored on (design_sample)."""
    return {
        "lambda": state.lam, "theta": [float(v) for v in state.best_theta],
        "feasible": state.best_feasible,
        **costs_over_starts(state.lam, x0, *state.best_arrays, settings),
        "optimiser": state.optimiser.describe(), "optimiser_seed": settings.optimiser_seed(state.lam),
        "evaluations": state.evaluations, "generations": state.generations,
        "wall_s": round(state.wall_s, 3), "cpu_s": round(state.cpu_s, 3), "stop": state.stop,
        "start": state.start, "restarts": state.restarts, "history": state.history,
        "design_samples": int(len(x0)), "added_starts": len(state.added), "added": [list(a) for a in state.added],
        "validations": state.validations,
    }


def design(settings: DesignSettings, executor: Executor, checkpoint: str | None = None,
           resume: dict | None = None, progress: ProgressHook | None = None,
           sample: np.ndarray | None = None, meta: dict | None = None) -> list[dict]:
    """Run (or continue, from a loaded checkpoint) the design of every lambda;
    one result record each. ``sample`` replaces settings.sample() (benchmarks);
    ``meta`` is stored in the checkpoint as it is (the command line)."""
    settings.validate()
    if resume is not None:
        x0, done, state = resume["x0"], list(resume["done"]), resume["current"]
    else:
        x0, done, state = (settings.sample() if sample is None else np.asarray(sample, dtype=float)), [], None
    scenario = settings.scenario()

    def snapshot() -> dict:
        return {"format": CHECKPOINT_FORMAT, "settings": dataclasses.asdict(settings), "x0": x0,
                "done": done, "current": state, "meta": meta or {}}

    def problem_for(state: LambdaState) -> Problem:
        return Problem(state.lam, design_sample(x0, state), scenario, settings.lower, settings.upper,
                       settings.penalty, settings.latest_arrival, settings.final_radius)

    def validate(state: LambdaState, stop: str | None = None) -> bool:
        """Validate (validate_and_augment); True if the sample grew. It grows only while the budget leaves
        the optimiser 2 validation periods to answer (after that a new start could leave it infeasible with
        no time to recover), and not once the budget is spent (``stop``): those validations only record.
        If it grew, the incumbent is scored again on it, and a search that cannot go on starts afresh from
        it with the same population: an incumbent now infeasible (a converged search cannot climb out with
        its small step: the penalty counts broken starts, it has no slope), or a CMA-ES that had converged."""
        allowed = stop not in BUDGET_STOPS and generations_left(state, settings) >= 2 * settings.validate_every
        if not validate_and_augment(state, settings, problem_for(state), executor, allowed):
            return False
        state.rescore(state.best_theta, evaluate_population(problem_for(state), state.best_theta, executor))
        state.tol_from = len(state.history)
        if not state.best_feasible:
            _restart(state, settings, "sample grew: incumbent infeasible", sample_grew=True)
        elif _converged(stop):
            _restart(state, settings, stop, sample_grew=True)
        return True

    for lam in settings.lambdas:
        if any(abs(r["lambda"] - lam) < 1e-12 for r in done):
            continue
        if state is None or abs(state.lam - lam) > 1e-12:
            state = _new_state(settings, lam, done)
        # wall and CPU time of the whole loop (ask, evaluation, tell, checkpoint, progress line)
        wall_mark, cpu_mark = time.perf_counter(), time.process_time()
        while True:
            if state.generations == 0 and state.best_theta is None:
                thetas = np.array([state.start["theta"]])  # the start itself is the first incumbent
                tell = False
            else:
                state.stop = stop_or_go_on(state, settings, validate)
                if state.stop:
                    break
                thetas, tell = state.optimiser.ask(), True
            costs = evaluate_population(problem_for(state), thetas, executor)
            if tell:
                state.optimiser.tell(thetas, costs.penalised)
            state.offer(thetas, costs)
            state.evaluations += len(thetas)
            if settings.validation and tell and (state.generations + 1) % settings.validate_every == 0:
                validate(state)
            now, cpu_now = time.perf_counter(), time.process_time()
            state.last_generation_s = now - wall_mark
            state.wall_s += state.last_generation_s
            state.cpu_s += cpu_now - cpu_mark
            wall_mark, cpu_mark = now, cpu_now
            if tell:
                state.generations += 1
            state.history.append([state.generations, state.evaluations, state.best_penalised,
                                  float(costs.penalised.min()), float(np.median(costs.penalised)),
                                  round(state.wall_s, 3)])
            if checkpoint:
                save_checkpoint(checkpoint, snapshot())
            if progress is not None:
                progress(state, costs, settings)
        done.append(_result_record(state, settings, design_sample(x0, state)))
        state = None
        if checkpoint:
            save_checkpoint(checkpoint, snapshot())
    return done


def progress_printer(stream=None) -> ProgressHook:
    """One line per generation: best and median worst-case cost, evaluations/s, time left."""
    def show(state: LambdaState, costs: Costs, settings: DesignSettings) -> None:
        rate = state.evaluations / state.wall_s if state.wall_s > 0 else float("nan")
        lefts = []
        if settings.time_budget is not None:
            lefts.append(settings.time_budget - state.wall_s)
        if settings.max_evals is not None and rate > 0:
            lefts.append((settings.max_evals - state.evaluations) / rate)
        if settings.max_generations is not None and state.generations:
            lefts.append((settings.max_generations - state.generations) * state.wall_s / state.generations)
        left = f"{max(0.0, min(lefts)):.0f} s" if lefts else "?"
        flag = "" if state.best_feasible else " (infeasible)"
        if settings.validation:
            flag += f" on {costs.j_tot.shape[1]} starts"
        print(f"lambda {state.lam:.2f} gen {state.generations:4d} evals {state.evaluations:6d}  "
              f"best {state.best_penalised:.5f}{flag}  gen best {costs.penalised.min():.5f} "
              f"median {np.median(costs.penalised):.5f}  {rate:.1f} evals/s  left {left}",
              file=stream or sys.stderr, flush=True)
    return show


# --------------------------------------------------------------------------- evaluation after the design

def evaluate_theta(theta: Sequence[float], lam: float, x0: np.ndarray, settings: DesignSettings,
                   executor: Executor) -> dict:
    """Worst and mean J_Tot(std) (and its parts) of one theta over some starts."""
    a = executor.map_costs(np.atleast_2d(theta), x0, settings.scenario(), settings.lower, settings.upper)
    return {"samples": int(len(x0)),
            **costs_over_starts(lam, x0, a.j_ise[0], a.j_e[0], a.t_reach_s[0], a.final_distance_m[0], settings)}


def costs_over_starts(lam: float, x0: np.ndarray, j_ise: np.ndarray, j_e: np.ndarray, t_reach: np.ndarray,
                      final_distance: np.ndarray, settings: DesignSettings) -> dict:
    """One theta's costs from the starts x0 (M, 6), each (M,): the worst and mean J_Tot(std) and their
    parts, the worst start, the constraint's failures, the latest arrival and the largest final distance."""
    tot = j_tot_std(j_ise, j_e, lam)
    k = int(np.argmax(tot))
    worst, mean = standardised(j_ise[k], j_e[k], lam), standardised(np.mean(j_ise), np.mean(j_e), lam)
    return {"worst_j_tot_std": float(tot[k]), "mean_j_tot_std": float(tot.mean()),
            "worst_start": [float(v) for v in x0[k]],
            "worst_j_ise_std": float(worst["j_ise_std"]), "worst_j_e_std": float(worst["j_e_std"]),
            "mean_j_ise_std": float(mean["j_ise_std"]), "mean_j_e_std": float(mean["j_e_std"]),
            "failures": settings.failures(t_reach, final_distance), "never_arrived": int(np.isnan(t_reach).sum()),
            "max_t_reach_s": None if np.isnan(t_reach).any() else float(np.max(t_reach)),
            "max_final_distance_m": float(np.max(final_distance))}


def chi0w_record(theta: Sequence[float], lam: float, settings: DesignSettings, executor: Executor) -> dict:
    """Costs from the paper's worst start chi_0w (Table 3 and Fig. 5 are from there)."""
    start = np.array(CHI_0W, dtype=float)
    start[:2] += settings.target
    a = executor.map_costs(np.atleast_2d(theta), start[None, :], settings.scenario(), settings.lower, settings.upper)
    std = {key: float(value) for key, value in standardised(a.j_ise[0, 0], a.j_e[0, 0], lam).items()}
    t = float(a.t_reach_s[0, 0])
    return {**std, "if_ise": 100 * (1 - std["j_ise_std"]), "if_e": 100 * (1 - std["j_e_std"]),
            "if_tot": 100 * (1 - std["j_tot_std"]), "t_reach_s": None if math.isnan(t) else t}


def augment_report(results: list[dict], settings: DesignSettings, executor: Executor, heldout: int = 0,
                   heldout_seed: int | None = None, compare: str | None = None) -> dict:
    """chi_0w costs, the held-out sample and the comparison table's rows, per lambda."""
    x0 = settings.sample()
    held = None
    if heldout:
        seed = settings.seed + 1 if heldout_seed is None else heldout_seed
        held = monte_carlo_sample(heldout, seed, settings.initial_radius, settings.target, settings.current)
    table = load_table(compare) if compare else None
    for r in results:
        r["chi0w"] = chi0w_record(r["theta"], r["lambda"], settings, executor)
        r["sample"] = evaluate_theta(r["theta"], r["lambda"], x0, settings, executor)  # without added starts
        if held is not None:
            r["heldout"] = evaluate_theta(r["theta"], r["lambda"], held, settings, executor)
        if table is not None:
            try:
                row = table.row(r["lambda"])
            except KeyError:
                continue
            c = {"table": compare, "theta": list(row.theta),
                 "sample": evaluate_theta(row.theta, r["lambda"], x0, settings, executor),
                 "chi0w": chi0w_record(row.theta, r["lambda"], settings, executor)}
            if held is not None:
                c["heldout"] = evaluate_theta(row.theta, r["lambda"], held, settings, executor)
            r["compare"] = c
    return {"heldout_seed": (settings.seed + 1 if heldout_seed is None else heldout_seed) if heldout else None,
            "heldout_samples": heldout}


# --------------------------------------------------------------------------- output

def table_document(results: list[dict], settings: DesignSettings, name: str, command: str) -> dict:
    """The homing-coefficients/1 document (firmware_py.coefficients parses it)."""
    today = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    optimiser = results[0]["optimiser"] if results else settings.optimiser
    rows = []
    for r in sorted(results, key=lambda r: r["lambda"]):
        rows.append({
            "lambda": r["lambda"],
            "theta": [float(v) for v in r["theta"]],
            "provenance": {
                "lambda": r["lambda"], "seed": settings.seed, "sample_size": r.get("design_samples", settings.samples),
                "optimiser": r["optimiser"], "optimiser_seed": r["optimiser_seed"],
                "worst_case_j_tot_std": round(r["worst_j_tot_std"], 6),
                "mean_j_tot_std": round(r["mean_j_tot_std"], 6),
                "evaluations": r["evaluations"], "generations": r["generations"],
                "wall_s": round(r["wall_s"], 1), "stop": r["stop"],
                "start": {k: v for k, v in r["start"].items() if k != "theta"},
                **({"validation": {"size": settings.validation, "seed": settings.validation_seed_value(),
                                   "starts_added": r["added_starts"], "added": r["added"],
                                   "broken_at_end": r["validations"][-1]["broken"] if r["validations"] else None}}
                   if settings.validation else {}),
                "date": today, "scenario": settings.scenario_record(),
            },
        })
    return {
        "schema": SCHEMA, "name": name,
        "provenance": {
            "source": "homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of "
                      "Omega (Sections 2.2 and 4.1; REPRODUCTION.md for the cost)",
            "optimiser": optimiser,
            "cost": "max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) "
                    "over i = 0..n",
            "constraint": settings.constraint_text(),
            "sample": {"size": settings.samples, "seed": settings.seed, "generator": "numpy PCG64",
                       "initial_radius_m": settings.initial_radius,
                       "law": "chi0 = [R0 rand1, 0, 2 pi rand2, 0, 0, 0] about the target"},
            "command": command, "date": today,
        },
        "series_order": settings.order,
        "angle_convention": ANGLE_CONVENTION,
        "saturation": {"lower": float(settings.lower), "upper": float(settings.upper)},
        "scenario": settings.scenario_record(),
        "rows": rows,
    }


def add_predictions(document: dict, arrival_radius: float) -> list[str]:
    """sim_bridge.predictions' battery-policy block per row; returns the rows it could not do."""
    from sim_bridge.predictions import predict_row, prediction_record
    missing = []
    lower, upper = document["saturation"]["lower"], document["saturation"]["upper"]
    for row in document["rows"]:
        try:
            p = predict_row(row["theta"], lower, upper, arrival_radius, lam=row["lambda"])
        except RuntimeError as error:
            missing.append(str(error))
            continue
        row["prediction"] = prediction_record(p)
    document["predictions"] = {"method": "sim_bridge.predictions.predict_row (see that module)",
                               "arrival_radius_m": arrival_radius,
                               "computed": datetime.date.today().isoformat()}
    return missing


def control_action(theta: Sequence[float], alpha: np.ndarray, lower: float, upper: float) -> np.ndarray:
    """Saturated h(alpha) of eq. (26) through firmware_py.law."""
    return np.array([saturate(fourier_series(float(a), theta), lower, upper) for a in alpha])


def plot_figures(results: list[dict], settings: DesignSettings, directory: str,
                 action_lambdas: Sequence[float] = (0.05, 0.5, 0.95), prefix: str = "") -> list[str]:
    """Fig. 5 (Pareto front at chi_0w and improvement factors) and Fig. 6 (action vs alpha)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(directory, exist_ok=True)
    rs = sorted(results, key=lambda r: r["lambda"])
    lams = [r["lambda"] for r in rs]
    written = []

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4))
    ise = [r["chi0w"]["j_ise_std"] for r in rs]
    e = [r["chi0w"]["j_e_std"] for r in rs]
    ax.plot(ise, e, "o-", color="C0", label=r"designed, from $\chi_{0w}$")
    ax.plot([r["worst_j_ise_std"] for r in rs], [r["worst_j_e_std"] for r in rs], "s:", color="C0", alpha=0.6,
            mfc="none", label="designed, worst start of the sample")
    cmp_rows = [r for r in rs if "compare" in r]
    if cmp_rows:
        ax.plot([r["compare"]["chi0w"]["j_ise_std"] for r in cmp_rows],
                [r["compare"]["chi0w"]["j_e_std"] for r in cmp_rows], "^--", color="C3",
                label=r"Table B.8, from $\chi_{0w}$")
        ax.plot([r["compare"]["sample"]["worst_j_ise_std"] for r in cmp_rows],
                [r["compare"]["sample"]["worst_j_e_std"] for r in cmp_rows], "v:", color="C3", alpha=0.6,
                mfc="none", label="Table B.8, worst start of the sample")
    for r, x, y in zip(rs, ise, e):
        ax.annotate(f"{r['lambda']:g}", (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
    ax.set_xlabel(r"$J_{ISE(std)}$")
    ax.set_ylabel(r"$J_{E(std)}$")
    ax.set_title("(a) Pareto front")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    for key, label, colour in (("if_ise", "ISE", "C0"), ("if_e", "E", "C2"), ("if_tot", "Tot", "C1")):
        bx.plot(lams, [r["chi0w"][key] for r in rs], "o-", color=colour, label=f"$IF_{{{label}}}$ designed")
        if cmp_rows:
            bx.plot([r["lambda"] for r in cmp_rows], [r["compare"]["chi0w"][key] for r in cmp_rows], "--",
                    color=colour, alpha=0.6, label=f"$IF_{{{label}}}$ Table B.8")
    bx.set_xlabel(r"$\lambda$")
    bx.set_ylabel("improvement factor over the reference law (%)")
    bx.set_title(r"(b) improvement factors, from $\chi_{0w}$")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path = os.path.join(directory, f"{prefix}pareto.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)

    chosen = [r for r in rs if any(abs(r["lambda"] - lam) < 1e-9 for lam in action_lambdas)] or \
        [rs[0], rs[len(rs) // 2], rs[-1]][: len(rs)]
    alpha = np.linspace(-math.pi, math.pi, 721)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k, r in enumerate(chosen):
        colour = f"C{k}"
        ax.plot(alpha, control_action(r["theta"], alpha, settings.lower, settings.upper), color=colour,
                label=fr"designed $\lambda$ = {r['lambda']:g}")
        if "compare" in r:
            ax.plot(alpha, control_action(r["compare"]["theta"], alpha, settings.lower, settings.upper), "--",
                    color=colour, alpha=0.7, label=fr"Table B.8 $\lambda$ = {r['lambda']:g}")
    ax.set_xlabel(r"$\alpha$ (rad)")
    ax.set_ylabel(r"$a_p$")
    ax.set_title(r"Control action against $\alpha$ (Fig. 6)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(directory, f"{prefix}actions.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)
    return written


# --------------------------------------------------------------------------- command line

def lambda_list(text: str) -> list[float]:
    """'sweep' (0.05..0.95 step 0.05) or comma-separated lambdas."""
    if text.strip().lower() == "sweep":
        return list(PAPER_SWEEP)
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'sweep' or comma-separated numbers, got {text!r}") from None
    if not all(0.0 < v < 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"every lambda must be in (0, 1), got {text!r}")
    return values


def build_parser() -> OneLineParser:
    parser = OneLineParser(prog="homing-design", description=__doc__.split("\n\n")[0],
                           epilog="Example: homing-design --lambda 0.5 --max-evals 12000 --time-budget 600 "
                                  "--output coeffs/designed.yaml --report design.json")
    p = parser.add_argument_group("problem")
    p.add_argument("--lambda", dest="lambdas", type=lambda_list, default=None,
                   help="weighting factor(s): L, L1,L2,... or 'sweep' (0.05..0.95 step 0.05) (default: 0.5)")
    p.add_argument("--samples", type=positive_int, default=100, help="Monte Carlo initial conditions (default 100)")
    p.add_argument("--seed", type=int, default=1, help="seed of the sample and of the optimiser (default 1)")
    p.add_argument("--initial-radius", type=positive, default=100.0, help="R0 in m (default 100)")
    p.add_argument("--order", type=positive_int, default=5, help="series order N (default 5)")
    p.add_argument("--sat-min", type=finite, default=-60.0, help="a_pmin of (17) (default -60)")
    p.add_argument("--sat-max", type=finite, default=60.0, help="a_pmax of (17) (default 60)")
    p.add_argument("--arrival-radius", type=positive, default=3.0,
                   help="R_f in m: every sampled start must come this close before T_f (default 3)")
    p.add_argument("--latest-arrival", type=positive, default=None, metavar="S",
                   help="tighter: arrive by t = S s (default: any time before T_f)")
    p.add_argument("--final-radius", type=positive, default=None, metavar="M",
                   help="tighter: also be within M m of the point at T_f (default: not required)")
    p.add_argument("--max-coefficient", type=positive, default=None, metavar="B",
                   help="box bound |theta_k| <= B (default: unbounded; Table B.8 has |theta_k| <= 101.3)")
    p.add_argument("--penalty", type=non_negative, default=1.0,
                   help="added to an infeasible theta's cost, plus the same times the failing fraction (default 1)")
    add_plant_arguments(p, reach_radius=False)
    o = parser.add_argument_group("optimiser")
    o.add_argument("--optimiser", choices=OPTIMISERS, default="cmaes", help="(default cmaes)")
    o.add_argument("--popsize", type=positive_int, default=None,
                   help="population (default: cma's 4 + 3 ln n, 11 for N = 5; GA 200)")
    o.add_argument("--sigma0", type=positive, default=None, help="initial step (default 10 cold, 2 warm)")
    o.add_argument("--start", choices=STARTS, default="reference",
                   help="cold start: the reference law's Fourier projection, or zeros (default reference)")
    o.add_argument("--warm-start", metavar="TABLE", default=None,
                   help="start from the row of TABLE with the same (else nearest) lambda")
    o.add_argument("--no-chain", dest="chain", action="store_false",
                   help="in a sweep, start every lambda cold instead of from the previous result")
    b = parser.add_argument_group("budget (per lambda) and stopping")
    b.add_argument("--max-evals", type=positive_int, default=None,
                   help="cost evaluations (each over the whole sample); deterministic")
    b.add_argument("--max-generations", type=positive_int, default=None, help="deterministic")
    b.add_argument("--time-budget", type=positive, default=None, metavar="S",
                   help="wall time in s (makes the result depend on the machine's speed)")
    b.add_argument("--tol", type=non_negative, default=None,
                   help="stop when the best improved less than this over --stall-generations (default 1e-4; 0: off)")
    b.add_argument("--stall-generations", type=positive_int, default=None, help="(default 50)")
    b.add_argument("--restarts", type=int, default=None,
                   help="CMA-ES: up to this many restarts (from the best, twice the population) when cma's own "
                        "termination criteria fire before the budget is spent (default 0)")
    v = parser.add_argument_group("validation (scenario generation)")
    v.add_argument("--validation", type=int, default=0, metavar="N",
                   help="check the incumbent on N fresh starts every --validate-every generations and before a "
                        "lambda ends; starts where the sample understates it join the design sample (default 0: off)")
    v.add_argument("--validation-seed", type=int, default=None, help="(default: seed + 2)")
    v.add_argument("--augment", type=positive_int, default=5, help="starts added per validation, at most (default 5)")
    v.add_argument("--validate-every", type=positive_int, default=20, help="generations (default 20)")
    b.add_argument("--checkpoint", default=None, help="write the state here after every generation")
    b.add_argument("--resume", metavar="CHECKPOINT", default=None,
                   help="continue a run (problem settings from the checkpoint; budget options may be given)")
    x = parser.add_argument_group("execution")
    x.add_argument("--executor", choices=("local", "dask"), default="local", help="(default local)")
    x.add_argument("--workers", type=positive_int, default=None,
                   help="local: processes (default 1: in-process, numba threads on every core); "
                        "dask: LocalCluster workers")
    x.add_argument("--scheduler", default=None, help="Dask scheduler address (implies --executor dask)")
    x.add_argument("--backend", choices=("auto", "numba", "numpy"), default="auto", help="(default auto)")
    w = parser.add_argument_group("output")
    w.add_argument("--output", default=None, help="coefficient YAML to write")
    w.add_argument("--name", default=None, help="table name (default: designed-<optimiser>-n<N>)")
    w.add_argument("--report", default=None, help="JSON report to write")
    w.add_argument("--plots", metavar="DIR", default=None, help="write pareto.png and actions.png here")
    w.add_argument("--predictions", action="store_true",
                   help="add the battery policy's prediction block to each row (sim_bridge.predictions)")
    w.add_argument("--heldout", type=int, default=0, metavar="N",
                   help="also evaluate the result on N other starts (default 0)")
    w.add_argument("--heldout-seed", type=int, default=None, help="(default: seed + 1)")
    w.add_argument("--compare", metavar="TABLE", default=None,
                   help="evaluate TABLE's rows for the same lambdas too (e.g. coeffs/table_b8.yaml)")
    w.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def settings_from_args(args: argparse.Namespace) -> DesignSettings:
    return DesignSettings(
        lambdas=args.lambdas or [0.5], samples=args.samples, seed=args.seed, initial_radius=args.initial_radius,
        order=args.order, lower=args.sat_min, upper=args.sat_max, duration=args.duration, dt=args.dt,
        current=tuple(args.current), failed_side=args.failed_side.label, integrator=args.integrator,
        target=tuple(args.target), arrival_radius=args.arrival_radius, latest_arrival=args.latest_arrival,
        final_radius=args.final_radius, max_coefficient=args.max_coefficient, penalty=args.penalty,
        optimiser=args.optimiser, popsize=args.popsize, sigma0=args.sigma0, start=args.start,
        warm_start=args.warm_start, chain=args.chain, max_evals=args.max_evals,
        max_generations=args.max_generations, time_budget=args.time_budget,
        tol=1e-4 if args.tol is None else args.tol, stall_generations=args.stall_generations or 50,
        restarts=args.restarts or 0, validation=args.validation, validation_seed=args.validation_seed,
        augment=args.augment, validate_every=args.validate_every,
        backend=args.backend)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else argv
    resume = None
    try:
        if args.resume:
            resume = load_checkpoint(args.resume)
            settings = DesignSettings(**resume["settings"])
            for name in BUDGET_FIELDS:  # the budget may be changed on resume
                if getattr(args, name) is not None:
                    setattr(settings, name, getattr(args, name))
            checkpoint = args.checkpoint or args.resume
        else:
            settings = settings_from_args(args)
            checkpoint = args.checkpoint
        settings.current = tuple(settings.current)
        settings.target = tuple(settings.target)
        settings.validate()
        if settings.warm_start:
            load_table(settings.warm_start)
        heldout_seed = settings.seed + 1 if args.heldout_seed is None else args.heldout_seed
        if args.heldout and settings.validation and heldout_seed == settings.validation_seed_value():
            raise ValueError(f"--heldout-seed {heldout_seed} is the validation seed: those starts are not held out")
        if args.compare:
            load_table(args.compare)
        resolve_backend(settings.backend)
    except (OSError, ValueError, KeyError, pickle.UnpicklingError) as error:
        parser.error(str(error).splitlines()[0] if str(error) else repr(error))
    try:
        executor = make_executor(args.executor, args.workers, args.scheduler, settings.backend)
    except (ImportError, ValueError, OSError) as error:
        parser.error(str(error))
    command = "homing-design " + shlex.join(argv)
    if resume is not None and resume.get("meta", {}).get("command"):
        command = f"{resume['meta']['command']} (resumed: {command})"
    with executor:
        if not args.quiet:
            print(f"homing-design: {len(settings.lambdas)} lambda(s), {settings.samples} starts, "
                  f"{settings.optimiser}, {executor.describe()}", file=sys.stderr)
        try:
            results = design(settings, executor, checkpoint, resume, None if args.quiet else progress_printer(),
                             meta={"command": command})
        except KeyboardInterrupt:
            where = f"; resume with --resume {checkpoint}" if checkpoint else ""
            print(f"homing-design: interrupted{where}", file=sys.stderr)
            return 130
        extra = augment_report(results, settings, executor, args.heldout, args.heldout_seed, args.compare)
        workers, executor_name = executor.workers, executor.describe()
    infeasible = [r["lambda"] for r in results if not r["feasible"]]
    name = args.name or f"designed-{settings.optimiser}-n{settings.order}"
    report = {"format": REPORT_FORMAT, "command": command, "settings": dataclasses.asdict(settings),
              "executor": executor_name, "workers": workers,
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              **extra, "results": results}
    if args.report:
        write_atomic(args.report, json.dumps(report, indent=1))
    if infeasible:
        print(f"homing-design: no feasible theta found for lambda {', '.join(f'{x:g}' for x in infeasible)} "
              f"({settings.constraint_text()}); no table written",
              file=sys.stderr)
        return 1
    document = table_document(results, settings, name, command)
    if args.predictions:
        for message in add_predictions(document, settings.arrival_radius):
            print(f"homing-design: no prediction: {message}", file=sys.stderr)
    if args.output:
        header = (f"# Fourier-series coefficients of the homing law (23)-(26), N = {settings.order}, designed by\n"
                  f"# {command}\n# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.\n")
        write_table(args.output, document, header)
    if args.plots:
        try:
            for path in plot_figures(results, settings, args.plots):
                if not args.quiet:
                    print(f"homing-design: wrote {path}", file=sys.stderr)
        except ImportError:
            print("homing-design: --plots needs matplotlib (extra 'plot')", file=sys.stderr)
    for r in results:
        line = (f"lambda {r['lambda']:.2f}: worst J_Tot(std) {r['worst_j_tot_std']:.5f}, mean "
                f"{r['mean_j_tot_std']:.5f} over {r['design_samples']} starts; {r['evaluations']} evaluations, "
                f"{r['wall_s']:.0f} s, stop: {r['stop']}")
        if "compare" in r:
            line += f"; {Path(r['compare']['table']).name}: worst {r['compare']['sample']['worst_j_tot_std']:.5f}"
        print(line)
    return 0


if __name__ == "__main__":
    # Run the imported module, not this __main__ copy: the checkpoint pickles LambdaState and the
    # optimisers by module name, and must load in `homing-design --resume` and in Python alike.
    from sim_bridge import design as _design

    sys.exit(_design.main())
