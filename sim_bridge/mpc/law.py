"""The paper's MPC (Section 4.3) as a law of the project's one closed loop
(sim_bridge.eval.evaluator.simulate): a casadi/IPOPT nonlinear programme re-solved every
``period_s`` over a ``window_s`` window of ``sampling_s`` commands, applying the plan's
first ``period_s``. Needs the ``mpc`` extra (casadi); the onboard service never imports it.

The programme (multiple shooting at the sampling nodes, sim_bridge.mpc.model between
them: the plant's own Euler steps of dT with the command held):

    min  sum over the window of the paper's standardised cost (the plant's samples)
         + V(d_N)                                   (the base law's cost-to-go, sim_bridge.mpc.cost_to_go)
    s.t. chi_0 = the plant's state now, chi_{k+1} = Phi(chi_k, tau_k), tau_k within the command limits

Each decision solves it once per seed of the multistart (sim_bridge.mpc.settings.SEEDS:
a fresh rollout of a law from the state now, held at the nodes; the last good plan shifted;
zero thrust) and keeps the best successful solution. A start that IPOPT does not solve
(or that returns a non-finite plan) is a failed solve; a decision whose every start failed is
a failed decision, and its plans are never applied: the vehicle flies on with the rest of the
last good plan, and once that is used up (or before there is one) with the base law itself,
evaluated every dT like any law. Both are counted (MpcStats).

The law reads the plant's whole state and its clock: it plugs into simulate through
``attach(plant)`` (the evaluator's hook for such laws) and cannot fly on sensors.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import statistics
import time
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import casadi as ca
import numpy as np

from firmware_py.law import DEFAULT_COMMAND_LIMITS, FourierLaw, ReferenceLaw
from firmware_py.model.closed_loop import Law
from firmware_py.model.plant import Plant, Scenario
from firmware_py.model.vehicle import MedusaParams
from firmware_py.side import Side
from sim_bridge.eval.evaluator import simulate
from sim_bridge.mpc import cost_to_go as mpc_cost_to_go
from sim_bridge.mpc.model import (
    command_of_tau,
    command_scale,
    interval_function,
    tau_of_command,
)
from sim_bridge.mpc.settings import MpcSettings

#: The objective is the standardised cost (O(1) over a whole mission) times this, so that
#: IPOPT's tolerances bite on a 60 s window.
OBJECTIVE_SCALE = 100.0
#: m: smoothing of the terminal distance sqrt(dx^2 + dy^2 + eps^2) (its slope at the point).
TERMINAL_EPS_M = 0.01
STATE_SIZE = 6


class Plan(NamedTuple):
    start_step: int  # the plant step the plan starts at
    states: np.ndarray  # (6, N + 1) predicted node states
    taus: np.ndarray  # (N,)
    commands: tuple[float, ...]  # (N,) what the plant receives, a = sign(tau) a_s sqrt|tau|
    objective: float
    seed: str


@dataclass
class MpcStats:
    """What the MPC did over one run."""

    decisions: int = 0
    failed_decisions: int = 0  # every start failed: the plans were not applied
    solves: int = 0  # IPOPT runs (decisions x starts)
    failed_solves: int = 0
    seed_wins: dict[str, int] = field(default_factory=dict)  # which seed gave the applied plan
    decision_times_s: list[float] = field(default_factory=list)  # wall time per decision (rollouts + solves)
    steps_planned: int = 0  # plant steps flown on the latest decision's plan
    steps_last_good_plan: int = 0  # on an older plan, because the latest decision failed
    steps_base_law: int = 0  # on the base law (no plan left)
    cost_to_go: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def summary(self) -> dict:
        times = sorted(self.decision_times_s)
        return {
            "decisions": self.decisions, "failed_decisions": self.failed_decisions, "solves": self.solves,
            "failed_solves": self.failed_solves, "seed_wins": dict(self.seed_wins),
            "decision_time_median_s": statistics.median(times) if times else None,
            "decision_time_p95_s": percentile(times, 95.0) if times else None,
            "decision_time_max_s": times[-1] if times else None,
            "steps_planned": self.steps_planned, "steps_last_good_plan": self.steps_last_good_plan,
            "steps_base_law": self.steps_base_law, "cost_to_go": list(self.cost_to_go),
        }


def percentile(sorted_values: list[float], q: float) -> float:
    """The q-th percentile (linear interpolation, numpy's default) of sorted values."""
    return float(np.percentile(np.asarray(sorted_values), q))


class HeldLaw:
    """A law's command evaluated at the nodes and held for ``steps`` plant steps (the seeds'
    rollouts: a plan of piecewise-constant commands), remembering what it commanded."""

    def __init__(self, law: Law | None, failed_side: Side, steps: int):
        self.law, self.failed_side, self.steps = law, failed_side, steps
        self.commands: list[float] = []
        self._calls = 0
        self._held = 0.0

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float:
        if self._calls % self.steps == 0:
            self._held = 0.0 if self.law is None else self.law.command(x, y, psi, x_r, y_r, r, u, t)
            self.commands.append(self._held)
        self._calls += 1
        return self._held


@functools.lru_cache(maxsize=8)
def _programme(params: MedusaParams, dt: float, steps: int, nodes: int, side: Side,
               current: tuple[float, float], scale: float, max_iter: int, tol: float):
    """The NLP solver for one model and window; parameters: target (2), weights (2), V's coefficients (3)."""
    interval = interval_function(params, dt, steps, side, current, scale)
    states = ca.SX.sym("X", STATE_SIZE, nodes + 1)
    taus = ca.SX.sym("U", nodes)
    parameters = ca.SX.sym("p", 7)
    target, weights, cost_to_go = parameters[0:2], parameters[2:4], parameters[4:7]
    objective = 0.0
    gaps = []
    for k in range(nodes):
        after, cost = interval(states[:, k], taus[k], target, weights)
        objective += cost
        gaps.append(states[:, k + 1] - after)
    dx, dy = states[0, nodes] - target[0], states[1, nodes] - target[1]
    objective += mpc_cost_to_go.value((cost_to_go[0], cost_to_go[1], cost_to_go[2]),
                                      ca.sqrt(dx * dx + dy * dy + TERMINAL_EPS_M ** 2))
    problem = {"x": ca.vertcat(ca.vec(states), taus), "p": parameters, "f": OBJECTIVE_SCALE * objective,
               "g": ca.vertcat(*gaps)}
    options = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": max_iter,
               "ipopt.tol": tol}
    return ca.nlpsol("mpc", "ipopt", problem, options)


class MpcLaw:
    """The MPC as a law of simulate(): ``attach(plant)`` starts a run (fits the cost-to-go, resets
    the plan and the statistics) and returns the command function simulate calls every dT."""

    def __init__(self, settings: MpcSettings, lam: float, failed_side: Side | str = Side.STARBOARD,
                 fourier: FourierLaw | None = None, lower: float | None = None, upper: float | None = None):
        self.settings = settings
        self.lam = lam
        self.weights = mpc_cost_to_go.weights(lam)
        self.failed_side = Side.parse(failed_side)
        needs_fourier = settings.base_law == "fourier" or "fourier" in settings.seeds
        if needs_fourier and fourier is None:
            raise ValueError(f"MPC configuration {settings.name!r} needs the Fourier law (its base law or a seed)")
        if fourier is not None and fourier.failed_side != self.failed_side:
            raise ValueError(f"Fourier law is for a failed {fourier.failed_side}, the MPC for {self.failed_side}")
        self.laws: dict[str, Law | None] = {"reference": ReferenceLaw(failed_side=self.failed_side), "idle": None}
        if fourier is not None:
            self.laws["fourier"] = fourier
        self.base = self.laws[settings.base_law]
        limits = DEFAULT_COMMAND_LIMITS if fourier is None else (fourier.lower, fourier.upper)
        self.lower = limits[0] if lower is None else lower
        self.upper = limits[1] if upper is None else upper
        self.scale = command_scale(self.lower, self.upper)
        self.stats = MpcStats()
        self.plan: Plan | None = None

    # -- a run -----------------------------------------------------------------------

    def attach(self, plant: Plant) -> Callable[[float, float, float, float, float], float]:
        scenario = plant.scenario
        self.check(scenario)
        s = self.settings
        self.scenario = scenario
        self.steps_per_node = s.steps_per_node(scenario.dt)
        self.steps_per_period = self.steps_per_node * s.nodes_per_period
        self.solver = _programme(scenario.params, scenario.dt, self.steps_per_node, s.nodes, self.failed_side,
                                 tuple(scenario.current), self.scale, s.max_iter, s.tol)
        cost_to_go = mpc_cost_to_go.fit(self.base, scenario, self.lam) if s.terminal_cost else (0.0, 0.0, 0.0)
        self.parameters = [*scenario.target, *self.weights, *cost_to_go]
        nx = STATE_SIZE * (s.nodes + 1)
        self.lbx = np.concatenate([np.full(nx, -np.inf), np.full(s.nodes, tau_of_command(self.lower, self.scale))])
        self.ubx = np.concatenate([np.full(nx, np.inf), np.full(s.nodes, tau_of_command(self.upper, self.scale))])
        self.stats = MpcStats(cost_to_go=cost_to_go)
        self.plan = None
        self._next_decision = 0
        self._last_decision_failed = False
        base = self.base

        def command(x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                    t: float = 0.0) -> float:
            i = plant.index
            if i >= self._next_decision:
                self._decide(i, plant.state)
                self._next_decision = i + self.steps_per_period
            plan = self.plan
            if plan is not None:
                k = (i - plan.start_step) // self.steps_per_node
                if k < len(plan.commands):
                    if self._last_decision_failed:
                        self.stats.steps_last_good_plan += 1
                    else:
                        self.stats.steps_planned += 1
                    return plan.commands[k]
            self.stats.steps_base_law += 1
            return base.command(x, y, psi, x_r, y_r, r, u, t)

        return command

    def check(self, scenario: Scenario) -> None:
        """ValueError (one line) unless the MPC's model is ``scenario``'s plant."""
        self.settings.steps_per_node(scenario.dt)
        if scenario.failed_side != self.failed_side:
            raise ValueError(f"MPC is for a failed {self.failed_side} thruster, scenario has {scenario.failed_side}")
        if scenario.integrator != "euler":
            raise ValueError(f"the MPC's model is the plant's Euler step; scenario integrator is {scenario.integrator!r}")
        if not scenario.actuator.ideal:
            raise ValueError(f"the MPC's model has ideal thrusters; vehicle {scenario.vehicle!r} has thruster dynamics")
        if scenario.current_variation is not None:
            raise ValueError("the MPC's model has a constant current; the scenario's current varies")

    # -- a decision ------------------------------------------------------------------

    def _decide(self, step: int, state: tuple[float, ...]) -> None:
        started = time.perf_counter()
        stats = self.stats
        best: tuple[float, str, np.ndarray] | None = None
        for seed in self.settings.seeds:
            guess = self._seed(seed, step, state)
            if guess is None:
                continue
            stats.solves += 1
            solved = self._solve(guess, state)
            if solved is None:
                stats.failed_solves += 1
            elif best is None or solved[0] < best[0]:
                best = (solved[0], seed, solved[1])
        stats.decisions += 1
        if best is None:
            stats.failed_decisions += 1
            self._last_decision_failed = True
        else:
            objective, seed, solution = best
            self.plan = self._plan(step, solution, objective, seed)
            stats.seed_wins[seed] = stats.seed_wins.get(seed, 0) + 1
            self._last_decision_failed = False
        stats.decision_times_s.append(time.perf_counter() - started)

    def _solve(self, guess: np.ndarray, state: tuple[float, ...]) -> tuple[float, np.ndarray] | None:
        """(objective, solution) of one start, or None if it failed (never to be applied)."""
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        lbx[:STATE_SIZE] = ubx[:STATE_SIZE] = state  # the first node is the plant's state now
        result = self.solver(x0=guess, p=self.parameters, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
        solution = np.asarray(result["x"]).ravel()
        objective = float(result["f"])
        if not self.solver.stats()["success"] or not (np.all(np.isfinite(solution)) and math.isfinite(objective)):
            return None
        return objective, solution

    def _plan(self, step: int, solution: np.ndarray, objective: float, seed: str) -> Plan:
        nodes = self.settings.nodes
        states = solution[:STATE_SIZE * (nodes + 1)].reshape((STATE_SIZE, nodes + 1), order="F")
        taus = np.clip(solution[STATE_SIZE * (nodes + 1):], self.lbx[-nodes:], self.ubx[-nodes:])
        return Plan(step, states, taus, tuple(command_of_tau(float(t), self.scale) for t in taus), objective, seed)

    # -- the multistart's seeds ------------------------------------------------------

    def _seed(self, seed: str, step: int, state: tuple[float, ...]) -> np.ndarray | None:
        """The initial guess of one start (node states and taus, the NLP's layout), or None
        ("shifted" with no plan left to shift)."""
        nodes = self.settings.nodes
        if seed != "shifted":
            states, taus = self._rollout(self.laws[seed], state, nodes)
            return self._vector(states, taus)
        plan = self.plan
        if plan is None:
            return None
        elapsed = (step - plan.start_step) // self.steps_per_node
        if elapsed >= nodes:
            return None
        tail_states, tail_taus = self._rollout(None, tuple(plan.states[:, -1]), elapsed)
        states = np.concatenate([plan.states[:, elapsed:], tail_states[:, 1:]], axis=1)
        states[:, 0] = state
        return self._vector(states, np.concatenate([plan.taus[elapsed:], tail_taus]))

    def _rollout(self, law: Law | None, state: tuple[float, ...], nodes: int) -> tuple[np.ndarray, np.ndarray]:
        """Node states (6, nodes + 1) and taus (nodes,) of ``law`` (None: zero thrust) held at the
        nodes, flown by the closed loop from ``state``."""
        held = HeldLaw(law, self.failed_side, self.steps_per_node)
        run = dataclasses.replace(self.scenario, x0=tuple(float(v) for v in state),
                                  duration=nodes * self.settings.sampling_s, battery_energy_j=None)
        trajectory = simulate(held, run, record=True).trajectory
        states = np.array([trajectory[k * self.steps_per_node].state for k in range(nodes + 1)]).T
        taus = np.array([tau_of_command(a, self.scale) for a in held.commands[:nodes]])
        return states, taus

    @staticmethod
    def _vector(states: np.ndarray, taus: np.ndarray) -> np.ndarray:
        return np.concatenate([states.reshape(-1, order="F"), taus])
