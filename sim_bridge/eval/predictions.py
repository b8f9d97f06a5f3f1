"""Offline energy and time predictions for every row of a coefficient table, for the
battery policy (firmware_py.policy reads them; it never runs the plant).

For each coefficient set, with the batch evaluator through the design tool's executor
(in-process, worker processes or Dask):

* under current (``prediction.current``, firmware_py.sea_current_prediction): the worst
  case over the initial headings of the time and the energy to reach the arrival radius,
  on a grid of start distances x the current's component along the line of sight
  (positive towards the point) x across it (positive to the right), up to 1.0 v_f each
  way; and the mean power while waiting in hold mode against the current's speed
  (the scalar closed loop with the hold gate, from where it arrived);
* in still water (the table's schema-1 fields, the zero-current slice of the same
  runs): the worst-case time to reach against the distance, the mean power while
  homing, and while waiting at the point circling and in hold mode.

``homing-predictions`` (sim_bridge.cli.predictions) writes them into a table; ``accuracy``
flies held-out random (distance, current, heading) cases against them.
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import PAPER, Vehicle
from firmware_py.policy import SetPrediction
from firmware_py.sea_current_prediction import CurrentEnvelope
from sim_bridge.eval.evaluator import simulate
from sim_bridge.eval.executors import Executor

V_F = 0.0662  # m/s, the paper's v_f (Section 4.4.2): the reference law's mean speed
DISTANCES_M = (10.0, 25.0, 50.0, 75.0, 100.0, 150.0)
CURRENT_FRACTIONS = (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0)  # of v_f, along and across
HOLD_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)  # of v_f
HEADINGS = 8
HORIZON_S = 6000.0
WAIT_WINDOW_S = 600.0
DT = 0.1


def starts(distances: tuple[float, ...], headings: int) -> np.ndarray:
    """The vehicle on the x axis at each distance from the point (at the origin), each heading."""
    x0 = np.zeros((len(distances) * headings, 6))
    for i, d in enumerate(distances):
        for k in range(headings):
            x0[i * headings + k, 0] = d
            x0[i * headings + k, 2] = 2.0 * math.pi * k / headings
    return x0


def current_vector(along_mps: float, across_mps: float) -> tuple[float, float]:
    """The current (north, east) for a vehicle on the +x axis looking at the origin: the line of
    sight is -x (south), its right-hand side -y (west)."""
    return -along_mps, -across_mps


def _worst(values: np.ndarray) -> float:
    """The worst case over headings; never (inf) if any heading never arrives."""
    return math.inf if np.isnan(values).any() else float(values.max())


def predict_row(theta, lower: float, upper: float, executor: Executor, arrival_radius_m: float = 3.0,
                release_radius_m: float = 6.0, vehicle: Vehicle = PAPER, lam: float = 0.0,
                distances_m: tuple[float, ...] = DISTANCES_M, fractions: tuple[float, ...] = CURRENT_FRACTIONS,
                headings: int = HEADINGS, horizon_s: float = HORIZON_S) -> SetPrediction:
    """The set's predictions (still water and under current) on the given grids."""
    currents = tuple(f * V_F for f in fractions)
    x0 = starts(distances_m, headings)
    times = np.full((len(distances_m), len(currents), len(currents)), math.inf)
    energies = np.full_like(times, math.inf)
    still = None
    for a, along in enumerate(currents):
        for c, across in enumerate(currents):
            scenario = Scenario.for_vehicle(vehicle, duration=horizon_s, dt=DT, reach_radius=arrival_radius_m,
                                            current=current_vector(along, across))
            costs = executor.map_costs(np.asarray(theta)[None], x0, scenario, lower, upper)
            t_reach = costs.t_reach_s[0].reshape(len(distances_m), headings)
            e_reach = costs.energy_to_reach_j[0].reshape(len(distances_m), headings)
            for i in range(len(distances_m)):
                times[i, a, c] = _worst(t_reach[i])
                energies[i, a, c] = _worst(e_reach[i])
            if along == 0.0 and across == 0.0:
                still = (costs, t_reach)
    if still is None or not np.isfinite(times[:, currents.index(0.0), currents.index(0.0)]).all():
        raise RuntimeError(f"lambda {lam:g}: does not reach {arrival_radius_m} m from every start in still water "
                           f"within {horizon_s:.0f} s")
    costs, t_reach = still
    arrived = np.isfinite(costs.t_reach_s[0])
    homing_power = float(costs.energy_to_reach_j[0][arrived].sum() / costs.t_reach_s[0][arrived].sum())
    after = (costs.j_e[0] - costs.energy_to_reach_j[0])[arrived] / (horizon_s + DT - costs.t_reach_s[0][arrived])
    hold_speeds = tuple(f * V_F for f in HOLD_FRACTIONS)
    law = FourierLaw(tuple(theta), lower, upper)
    arrivals = _arrivals(law, vehicle, arrival_radius_m)
    hold = tuple(_hold_power(law, arrivals, vehicle, arrival_radius_m, release_radius_m, speed) for speed in hold_speeds)
    zero = currents.index(0.0)
    envelope = CurrentEnvelope(
        distances_m=(arrival_radius_m, *distances_m), along_mps=currents, across_mps=currents,
        reach_time_s=(_zero_plane(len(currents)), *(_nested(times[i]) for i in range(len(distances_m)))),
        reach_energy_j=(_zero_plane(len(currents)), *(_nested(energies[i]) for i in range(len(distances_m)))),
        hold_speeds_mps=hold_speeds, hold_power_w=hold)
    return SetPrediction(
        lam=lam, distances_m=(arrival_radius_m, *distances_m),
        reach_time_s=(0.0, *(float(times[i, zero, zero]) for i in range(len(distances_m)))),
        homing_power_w=homing_power, wait_power_w=float(after.max()), hold_power_w=hold[0], current=envelope)


def _zero_plane(n: int) -> tuple[tuple[float, ...], ...]:
    return tuple((0.0,) * n for _ in range(n))


def _nested(plane: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in plane)


def _arrivals(law: FourierLaw, vehicle: Vehicle, arrival_radius_m: float) -> list[tuple]:
    """Where the set arrives (the state on entering the radius) from 25 m at four headings, still water."""
    states = []
    for k in range(4):
        approach = Scenario.for_vehicle(vehicle, x0=(25.0, 0.0, math.pi * k / 2, 0.0, 0.0, 0.0), duration=900.0,
                                        dt=DT, reach_radius=arrival_radius_m)
        run = simulate(law, approach, record=True)
        if run.t_reach_s is not None:
            states.append(run.trajectory[int(round(run.t_reach_s / DT))].state)
    return states


def _hold_power(law: FourierLaw, arrivals: list[tuple], vehicle: Vehicle, arrival_radius_m: float,
                release_radius_m: float, speed_mps: float) -> float:
    """Mean power waiting in hold mode in a current of ``speed_mps``: the worst over the arrival
    states, each held for WAIT_WINDOW_S with the current across its way in."""
    worst = 0.0
    for arrived in arrivals:
        waiting = Scenario.for_vehicle(vehicle, x0=arrived, duration=WAIT_WINDOW_S, dt=DT,
                                       reach_radius=arrival_radius_m, current=(0.0, speed_mps))
        held = simulate(law, waiting, hold=HoldGate(arrival_radius_m, release_radius_m))
        worst = max(worst, held.j_e / (WAIT_WINDOW_S + DT))
    return worst


def prediction_record(p: SetPrediction) -> dict:
    """The row's ``prediction`` block (YAML-safe; never = null)."""
    record = {"distances_m": [round(d, 3) for d in p.distances_m], "reach_time_s": [round(t, 1) for t in p.reach_time_s],
              "homing_power_w": round(p.homing_power_w, 4), "wait_power_w": round(p.wait_power_w, 4),
              "hold_power_w": round(p.hold_power_w, 4)}
    e = p.current
    if e is not None:
        def grid(g, digits):
            return [[[None if v == math.inf else round(v, digits) for v in row] for row in plane] for plane in g]
        record["current"] = {
            "distances_m": [round(d, 3) for d in e.distances_m], "along_mps": [round(v, 6) for v in e.along_mps],
            "across_mps": [round(v, 6) for v in e.across_mps], "reach_time_s": grid(e.reach_time_s, 1),
            "reach_energy_j": grid(e.reach_energy_j, 0), "hold_speeds_mps": [round(v, 6) for v in e.hold_speeds_mps],
            "hold_power_w": [round(v, 4) for v in e.hold_power_w]}
    return record


def accuracy(table, vehicle: Vehicle, cases: int, seed: int = 7) -> list[dict]:
    """Held-out cases (random distance 15-140 m, current components within the grid, heading, row):
    the prediction (worst case over headings, interpolated) against the simulated time and energy."""
    rng = np.random.default_rng(seed)
    out = []
    rows = [row for row in table.rows if row.prediction is not None and row.prediction.current is not None]
    for _ in range(cases):
        row = rows[int(rng.integers(len(rows)))]
        distance = float(rng.uniform(15.0, 140.0))
        along, across = (float(v) for v in rng.uniform(-V_F, V_F, 2))
        heading = float(rng.uniform(0.0, 2.0 * math.pi))
        predicted_t, predicted_e = row.prediction.current.reach(distance, along, across)
        scenario = Scenario.for_vehicle(vehicle, x0=(distance, 0.0, heading, 0.0, 0.0, 0.0), duration=HORIZON_S,
                                        dt=DT, reach_radius=row.prediction.distances_m[0],
                                        current=current_vector(along, across))
        run = simulate(FourierLaw(row.theta, table.lower, table.upper), scenario)
        out.append({"lambda": row.lam, "distance_m": distance, "along_mps": along, "across_mps": across,
                    "predicted_s": predicted_t, "simulated_s": run.t_reach_s, "predicted_j": predicted_e,
                    "simulated_j": run.energy_to_reach_j})
    return out


def accuracy_text(cases: list[dict]) -> str:
    both = [c for c in cases if c["simulated_s"] is not None and math.isfinite(c["predicted_s"])]
    lines = [f"{len(cases)} held-out cases; {len(both)} where both arrive; "
             f"{sum(c['simulated_s'] is None for c in cases)} never arrived in the simulation, "
             f"{sum(not math.isfinite(c['predicted_s']) for c in cases)} predicted never."]
    for key, unit in (("s", "time"), ("j", "energy")):
        errors = [c[f"predicted_{key}"] / c[f"simulated_{key}"] - 1.0 for c in both]
        under = sum(e < 0 for e in errors)
        lines.append(f"{unit}: predicted / simulated - 1: median {statistics.median(errors) * 100:+.1f} %, "
                     f"worst over {max(errors) * 100:+.1f} %, worst under {min(errors) * 100:+.1f} %; "
                     f"under-predicted in {under} of {len(errors)} (the prediction is the worst heading's)")
    return "\n".join(lines)
