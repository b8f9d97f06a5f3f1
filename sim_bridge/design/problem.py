"""homing-design's problem (22) for one lambda: the Monte Carlo sample of Omega, the cold start,
the constraint (15) and the penalised worst-case cost of a population on the sample."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from firmware_py.law import PAPER_SHAPE, LawShape, ReferenceLaw
from firmware_py.model.costs import j_tot_std
from firmware_py.model.plant import Scenario
from sim_bridge.eval.executors import CostArrays, Executor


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
    shape: LawShape = PAPER_SHAPE  # the law's: each candidate theta ++ phi ++ psi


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
    arrays = executor.map_costs(thetas, problem.x0, problem.scenario, problem.lower, problem.upper,
                                problem.shape)
    tot = j_tot_std(arrays.j_ise, arrays.j_e, problem.lam)
    worst = tot.max(axis=1)
    failures = feasibility_failures(arrays.t_reach_s, arrays.final_distance_m, problem.latest_arrival,
                                    problem.final_radius).sum(axis=1)
    m = problem.x0.shape[0]
    penalised = np.where(failures > 0, worst + problem.penalty * (1.0 + failures / m), worst)
    return Costs(arrays, tot, worst, tot.mean(axis=1), failures, penalised)
