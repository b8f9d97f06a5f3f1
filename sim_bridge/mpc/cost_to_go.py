"""The MPC's terminal cost-to-go: what the base law still costs from the window's end,
V(d) = c1 d + c2 d^2 + c3 d^3 in the distance d to the recovery point, c >= 0, fitted by
least squares to the base law's own cost-to-go along rollouts of the closed loop
(sim_bridge.eval.evaluator.simulate) from a ring of starts around the target.

The cost is the paper's, standardised and weighted by lambda, counted until the rollout
first enters the reach radius: (1 - lambda) d^2 dT / J_ISE(ref) + lambda P_thr dT / J_E(ref)
per sample, with the thruster's power only (the hotel load is paid until T_f whatever the
law does, so it does not belong to a cost that decides when to arrive). V(0) = 0.

Without it the window's cost alone is minimised by idling (lambda = 0.95) or by stalling
70-90 m out (lambda = 0.05): the feasibility notes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from firmware_py.model.closed_loop import Law
from firmware_py.model.paper import J_E_REF, J_ISE_REF
from firmware_py.model.plant import Scenario
from sim_bridge.eval.evaluator import simulate

BEARINGS = 4  # starts around the ring
HEADINGS = 4  # headings at each start, relative to the bearing
MIN_RADIUS_M = 20.0
RADIUS_MARGIN = 1.1  # the ring's radius over the start's distance
#: The rollouts' horizon, whatever the scenario's: 20 s a metre of the ring's radius (from chi_0w,
#: A, B and C the Fourier law's lambda = 0.95 row takes 13 s a metre, the reference law 15), at
#: least 200 s.
#: A rollout that has not arrived by then counts its cost up to there.
ROLLOUT_S_PER_M = 20.0
MIN_ROLLOUT_S = 200.0


def weights(lam: float) -> tuple[float, float]:
    """(w_ise, w_e) of the standardised cost: (1 - lambda) / J_ISE(ref), lambda / J_E(ref)."""
    if not (0.0 < lam < 1.0):
        raise ValueError(f"lambda must be in (0, 1), got {lam!r}")
    return (1.0 - lam) / J_ISE_REF, lam / J_E_REF


def ring_starts(scenario: Scenario) -> list[tuple[float, ...]]:
    """Starts at rest on a ring about the target, its radius 1.1 times the scenario's start distance
    (at least 20 m), at BEARINGS bearings with HEADINGS headings each."""
    x_r, y_r = scenario.target
    radius = max(MIN_RADIUS_M, RADIUS_MARGIN * math.hypot(scenario.x0[0] - x_r, scenario.x0[1] - y_r))
    starts = []
    for i in range(BEARINGS):
        bearing = 2.0 * math.pi * i / BEARINGS
        for j in range(HEADINGS):
            starts.append((x_r + radius * math.cos(bearing), y_r + radius * math.sin(bearing),
                           bearing + 2.0 * math.pi * j / HEADINGS, 0.0, 0.0, 0.0))
    return starts


def samples(law: Law, scenario: Scenario, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """(distance m, cost-to-go) at every sample before arrival of the base law's rollouts."""
    w_ise, w_e = weights(lam)
    hotel = scenario.params.P_hotel
    distances, to_go = [], []
    starts = ring_starts(scenario)
    radius = math.hypot(starts[0][0] - scenario.target[0], starts[0][1] - scenario.target[1])
    duration = max(MIN_ROLLOUT_S, ROLLOUT_S_PER_M * radius)
    for start in starts:
        run = dataclasses.replace(scenario, x0=start, duration=duration, battery_energy_j=None)
        trajectory = simulate(law, run, record=True).trajectory
        d = np.array([s.distance_m for s in trajectory])
        power = np.array([s.power_w for s in trajectory]) - hotel
        arrived = np.flatnonzero(d < scenario.reach_radius)
        end = arrived[0] if arrived.size else len(d)
        cost = (w_ise * d[:end] ** 2 + w_e * power[:end]) * scenario.dt
        distances.append(d[:end])
        to_go.append(np.cumsum(cost[::-1])[::-1])
    return np.concatenate(distances), np.concatenate(to_go)


def fit(law: Law, scenario: Scenario, lam: float) -> tuple[float, float, float]:
    """(c1, c2, c3) of V(d) for ``law`` in ``scenario``'s world (its vehicle, current, side, target)."""
    d, v = samples(law, scenario, lam)
    if d.size < 3:
        raise ValueError(f"cost-to-go: the base law arrived at once from every start (radius "
                         f"{scenario.reach_radius:g} m); nothing to fit")
    return non_negative_least_squares(np.stack([d, d * d, d * d * d], axis=1), v)


def non_negative_least_squares(basis: np.ndarray, values: np.ndarray) -> tuple[float, ...]:
    """argmin |basis c - values| over c >= 0, exactly, for a few columns: the best unconstrained fit
    on every subset of the columns whose coefficients come out non-negative. Non-negative
    coefficients make V increase with the distance: a free fit's negative c1 (the lambda = 0.05
    Fourier law's, -2e-5) puts V's minimum 2.5 m from the point, where the MPC then hovers."""
    columns = basis.shape[1]
    best, best_residual = np.zeros(columns), float(np.sum(values * values))
    for mask in range(1, 2 ** columns):
        chosen = [j for j in range(columns) if mask >> j & 1]
        coefficients, *_ = np.linalg.lstsq(basis[:, chosen], values, rcond=None)
        if np.any(coefficients < 0.0):
            continue
        residual = float(np.sum((basis[:, chosen] @ coefficients - values) ** 2))
        if residual < best_residual:
            best_residual = residual
            best = np.zeros(columns)
            best[chosen] = coefficients
    return tuple(float(c) for c in best)


def value(coefficients: tuple[float, float, float], d):
    """V(d) (numbers or casadi expressions)."""
    c1, c2, c3 = coefficients
    return d * (c1 + d * (c2 + d * c3))
