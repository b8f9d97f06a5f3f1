"""homing-design's loop: one lambda after another, generation by generation (ask, evaluate,
tell, keep the best feasible theta, checkpoint), the validation that grows the design sample,
and the one decision to stop, validate or restart (stop_or_go_on)."""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from firmware_py.coefficients import load_table
from firmware_py.model.costs import j_tot_std
from sim_bridge.design.checkpoint import CHECKPOINT_FORMAT, save_checkpoint
from sim_bridge.design.optimisers import make_optimiser
from sim_bridge.design.problem import (
    Costs,
    Problem,
    evaluate_population,
    feasibility_failures,
    reference_start,
)
from sim_bridge.design.report import result_record
from sim_bridge.design.settings import DesignSettings
from sim_bridge.eval.executors import Executor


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
    restarts: list = field(default_factory=list)  # [{evaluations, reason, popsize, sample_grew}]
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
    """What ends the search now: the budget, the tolerance or the optimiser's own criteria; else None."""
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


ProgressHook = Callable[[LambdaState, Costs, DesignSettings], None]


def _start_for(settings: DesignSettings, lam: float, done: list[dict]) -> tuple[np.ndarray, dict]:
    """The first vector: theta, then for an extended law phi and psi (LawShape.split): a warm table's
    own if its law has the design's shape, zeros from a table of the paper's law (the start then
    flies as the law it came from, bar the hold)."""
    n = 2 * settings.order + 1
    shape = settings.law_shape()
    no_rate = np.zeros(sum(shape.sizes()))
    if settings.warm_start:
        table = load_table(settings.warm_start)
        if table.series_order != settings.order:
            raise ValueError(f"{settings.warm_start}: series order {table.series_order}, the design uses "
                             f"{settings.order}")
        row = min(table.rows, key=lambda r: (abs(r.lam - lam), r.lam))
        if table.shape.extended and table.shape != shape:
            raise ValueError(f"{settings.warm_start}: its law's shape {table.shape} is not the design's {shape}")
        vector = table.vector(row.lam) if table.shape.extended else (*row.theta, *no_rate)
        return np.array(vector, dtype=float), {"kind": "warm", "table": settings.warm_start, "lambda": row.lam}
    if settings.chain and done:
        previous = done[-1]
        return np.array(previous["theta"], dtype=float), {"kind": "chained", "lambda": previous["lambda"]}
    if settings.start == "zero":
        return np.zeros(n + len(no_rate)), {"kind": "cold", "from": "zero"}
    return np.concatenate([reference_start(settings.order), no_rate]), \
        {"kind": "cold", "from": "reference law (35)-(36) projected"}


def _new_state(settings: DesignSettings, lam: float, done: list[dict]) -> LambdaState:
    x0, start = _start_for(settings, lam, done)
    if settings.max_coefficient is not None:
        x0 = np.clip(x0, -settings.max_coefficient, settings.max_coefficient)
    sigma0 = settings.sigma0 or (10.0 if start["kind"] == "cold" else 2.0)
    start["sigma0"] = sigma0
    popsize = settings.population()
    hint = 1000
    if settings.max_generations:
        hint = settings.max_generations
    elif settings.max_evals and settings.optimiser == "ga":
        hint = max(1, settings.max_evals // popsize)
    optimiser = make_optimiser(settings.optimiser, x0, sigma0, settings.optimiser_seed(lam), popsize, hint,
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
    a = executor.map_costs(state.best_theta[None, :], validation, problem.scenario, problem.lower, problem.upper,
                           problem.shape)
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
                       settings.penalty, settings.latest_arrival, settings.final_radius, settings.law_shape())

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
        done.append(result_record(state, settings, design_sample(x0, state)))
        state = None
        if checkpoint:
            save_checkpoint(checkpoint, snapshot())
    return done
