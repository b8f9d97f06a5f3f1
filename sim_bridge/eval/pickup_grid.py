"""The pickup grid: does the battery-aware choice ever leave the vehicle
farther from the recovery point at T_f than flying one fixed coefficient set?

A case is a start, the sea's current, a pickup time T_f and a battery. The grid takes
starts 80-100 m out in six directions (the paper's A, B, C and chi0w, and two more),
currents of 0, 0.5 and 0.9 v_f flowing towards 8 directions, T_f from 1.1 to 2x the
fastest fixed set's arrival and batteries from 0.8 to 1.2x the cheapest fixed set's
need (its energy to reach plus the hotel load while waiting from arrival to T_f). Each
case is flown with the automatic choice (FTC_LAMBDA = -1: firmware_py.adaptive, fed the
closed loop's own current estimate, never the truth) and with every fixed set, all with
hold at the arrival radius (3 m) and release at 6 m, as the service flies them (the automatic
choice with its rollouts, firmware_py.model.rollout, in the scenario's vehicle); the
verdict is the distance to the point at T_f. The automatic choice passes a case if it
ends no farther than the best fixed set plus the hold release slack (6 m).

The arrival times and energies that set T_f and the battery come from the batch
evaluator (the time and energy to first reach the radius do not depend on hold); the
flights are the one closed loop (sim_bridge.eval.evaluator.simulate), in worker processes.

    python experiments/pickup_grid.py [--quick] [--executor local|dask] [--workers N] [--json FILE]
"""

from __future__ import annotations

import functools
import math
import statistics
from dataclasses import asdict, dataclass

import numpy as np

from firmware_py.coefficients import CoefficientTable, load_table
from firmware_py.hold import HoldGate
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import Scenario, State
from firmware_py.model.rollout import automatic_law
from firmware_py.model.vehicle import PAPER, Vehicle
from firmware_py.modes import DEFAULT_HOLD_RADII
from firmware_py.side import Side
from sim_bridge.eval.evaluator import simulate
from sim_bridge.eval.executors import LocalExecutor
from sim_bridge.eval.predictions import V_F

#: The starts: the paper's four and two more, so that the eight current directions meet the
#: way home from six sides (x north, y east, psi; 80-100 m out).
STARTS: dict[str, State] = {
    **NAMED_INITIAL_CONDITIONS,
    "D": (10.0, 88.0, math.pi, 0.0, 0.0, 0.0),  # east, heading south
    "E": (85.0, -35.0, -math.pi / 2, 0.0, 0.0, 0.0),  # north-west, heading west
}
CURRENT_FRACTIONS = (0.0, 0.5, 0.9)  # of v_f
DIRECTIONS_DEG = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)  # where the current flows to, from north
HORIZON_FACTORS = (1.1, 1.5, 2.0)  # T_f over the fastest fixed set's arrival
BATTERY_FACTORS = (0.8, 1.0, 1.2)  # battery over the cheapest fixed set's need
ARRIVAL_RADIUS_M, RELEASE_RADIUS_M = DEFAULT_HOLD_RADII  # the service's FTC_ARRIVE_R, FTC_HOLD_REL
#: The automatic choice may end this much farther than the best fixed set (the hold release slack).
SLACK_M = RELEASE_RADIUS_M
#: How long the reference runs may take to arrive (s): 0.9 v_f against the way home takes ~5,600 s.
REFERENCE_HORIZON_S = 12_000.0


@dataclass(frozen=True)
class Case:
    start: str
    current_fraction: float  # of v_f
    direction_deg: float  # where the current flows to, from north
    current: tuple[float, float]  # m/s, (north, east)
    horizon_s: float  # T_f
    battery_j: float
    horizon_factor: float | None = None  # what T_f and the battery were made from (None: given)
    battery_factor: float | None = None


@dataclass(frozen=True)
class Outcome:
    case: Case
    auto_m: float  # distance to the point at T_f, automatic choice
    fixed_m: dict  # lambda -> distance at T_f
    auto_lambdas: tuple  # the sets (or "coast") the automatic choice flew, in order

    @property
    def best_fixed_m(self) -> float:
        return min(self.fixed_m.values())

    @property
    def excess_m(self) -> float:
        """How much farther than the best fixed set the automatic choice ended (negative: closer)."""
        return self.auto_m - self.best_fixed_m

    @property
    def passed(self) -> bool:
        return self.excess_m <= SLACK_M


def current_vector(fraction: float, direction_deg: float) -> tuple[float, float]:
    speed, angle = fraction * V_F, math.radians(direction_deg)
    # rounded so that 90 deg is due east, not 4e-18 m/s north of it
    return (round(speed * math.cos(angle), 15) + 0.0, round(speed * math.sin(angle), 15) + 0.0)


def reference_arrivals(table: CoefficientTable, vehicle: Vehicle, starts: dict[str, State],
                       current: tuple[float, float], executor) -> dict[str, dict[float, tuple[float, float]]]:
    """start -> lambda -> (time, energy) to first reach the arrival radius, unlimited battery
    (NaN if not within REFERENCE_HORIZON_S)."""
    scenario = Scenario.for_vehicle(vehicle, duration=REFERENCE_HORIZON_S, reach_radius=ARRIVAL_RADIUS_M,
                                    current=current)
    thetas = np.array([table.vector(row.lam) for row in table.rows])  # each row's law as the table flies it
    x0 = np.array(list(starts.values()))
    costs = executor.map_costs(thetas, x0, scenario, table.lower, table.upper, table.shape)
    return {name: {row.lam: (float(costs.t_reach_s[p, m]), float(costs.energy_to_reach_j[p, m]))
                   for p, row in enumerate(table.rows)} for m, name in enumerate(starts)}


def cases_for(start: str, fraction: float, direction_deg: float, arrivals: dict[float, tuple[float, float]],
              hotel_w: float, horizon_factors=HORIZON_FACTORS, battery_factors=BATTERY_FACTORS) -> list[Case]:
    """The grid's cases at one start and current, from the fixed sets' arrivals there."""
    reached = {lam: te for lam, te in arrivals.items() if math.isfinite(te[0])}
    if not reached:
        return []
    fastest = min(t for t, _ in reached.values())
    out = []
    for h in horizon_factors:
        horizon = h * fastest
        needs = [e + hotel_w * (horizon - t) for t, e in reached.values() if t <= horizon]
        cheapest = min(needs)
        for b in battery_factors:
            out.append(Case(start, fraction, direction_deg, current_vector(fraction, direction_deg),
                            round(horizon, 1), round(b * cheapest, 1), h, b))
    return out


def fly(case: Case, table: CoefficientTable, vehicle: Vehicle = PAPER) -> Outcome:
    """The case flown with the automatic choice and with every fixed set (hold 3 m / 6 m)."""
    scenario = Scenario.for_vehicle(vehicle, x0=STARTS[case.start], duration=case.horizon_s, current=case.current,
                                    reach_radius=ARRIVAL_RADIUS_M, battery_energy_j=case.battery_j)
    fixed = {}
    for row in table.rows:
        law = table.law(row.lam, failed_side=Side.STARBOARD)
        fixed[row.lam] = simulate(law, scenario, hold=HoldGate(ARRIVAL_RADIUS_M, RELEASE_RADIUS_M)).final_distance_m
    hold = HoldGate(ARRIVAL_RADIUS_M, RELEASE_RADIUS_M)
    auto = automatic_law(table, scenario, hold)
    result = simulate(auto, scenario, hold=hold)
    flown = tuple(lam for _, lam in auto.changes) + (("coast",) if auto.coasting else ())
    return Outcome(case, result.final_distance_m, fixed, flown)


def _fly_many(cases: list[Case], table_path: str, vehicle: Vehicle) -> list[Outcome]:
    table = load_table(table_path)
    return [fly(case, table, vehicle) for case in cases]


def grid_cases(table: CoefficientTable, vehicle: Vehicle = PAPER, starts=None, fractions=CURRENT_FRACTIONS,
               directions=DIRECTIONS_DEG, horizon_factors=HORIZON_FACTORS,
               battery_factors=BATTERY_FACTORS) -> list[Case]:
    starts = {name: STARTS[name] for name in (starts or STARTS)}
    hotel_w = vehicle.params.P_hotel
    cases = []
    with LocalExecutor() as executor:
        for fraction in fractions:
            for direction in (directions if fraction else (0.0,)):
                arrivals = reference_arrivals(table, vehicle, starts, current_vector(fraction, direction), executor)
                for name in starts:
                    cases += cases_for(name, fraction, direction, arrivals[name], hotel_w, horizon_factors,
                                       battery_factors)
    return cases


def run_grid(cases: list[Case], table_path: str, vehicle: Vehicle = PAPER, executor=None) -> list[Outcome]:
    """Every case flown, through ``executor`` (sim_bridge.eval.executors: local processes or Dask;
    None: here), in the cases' order."""
    if executor is None:
        return _fly_many(cases, table_path, vehicle)
    chunks = [cases[k::executor.workers * 4] for k in range(executor.workers * 4)]
    parts = executor.map(functools.partial(_fly_many, table_path=table_path, vehicle=vehicle), chunks)
    order = {case: k for k, case in enumerate(cases)}
    return sorted((o for part in parts for o in part), key=lambda o: order[o.case])


def _quantiles(values: list[float]) -> dict:
    values = sorted(values)
    pick = lambda q: values[min(len(values) - 1, int(round(q * (len(values) - 1))))]  # noqa: E731
    return {"min": values[0], "p10": pick(0.1), "median": statistics.median(values), "p90": pick(0.9),
            "max": values[-1]}


def summary(outcomes: list[Outcome]) -> dict:
    """The distribution of the automatic choice's distance at T_f against the best fixed set and each set."""
    lams = sorted(outcomes[0].fixed_m)
    return {
        "cases": len(outcomes),
        "failed": sum(not o.passed for o in outcomes),
        "auto_minus_best_fixed_m": _quantiles([o.excess_m for o in outcomes]),
        "auto_minus_fixed_m": {f"{lam:g}": _quantiles([o.auto_m - o.fixed_m[lam] for o in outcomes]) for lam in lams},
        "auto_closer_than_fixed": {f"{lam:g}": sum(o.auto_m < o.fixed_m[lam] - 0.5 for o in outcomes) for lam in lams},
        "auto_farther_than_fixed": {f"{lam:g}": sum(o.auto_m > o.fixed_m[lam] + 0.5 for o in outcomes)
                                    for lam in lams},
        # the same bar for each fixed set: how often flying only it ends beyond the best of all + the slack
        "fixed_failed": {f"{lam:g}": sum(o.fixed_m[lam] > o.best_fixed_m + SLACK_M for o in outcomes) for lam in lams},
    }


def record(outcome: Outcome) -> dict:
    return {**asdict(outcome.case), "auto_m": outcome.auto_m,
            "fixed_m": {f"{k:g}": v for k, v in outcome.fixed_m.items()}, "auto_lambdas": list(outcome.auto_lambdas),
            "excess_m": outcome.excess_m, "passed": outcome.passed}
