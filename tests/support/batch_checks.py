"""What the batch kernels' tests share: the table's rows, starts, the scalar closed loop's results and the
comparison against them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw, LawShape
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import ActuatorParams
from sim_bridge.eval.batch import (
    BatchResult,
    evaluate_batch,
    numba_available,
)
from sim_bridge.eval.evaluator import simulate

REL = 1e-9


TABLE = load_table(coeffs.PAPER_TABLE)


THETAS = np.array([row.theta for row in TABLE.rows])


NAMED = np.array(list(NAMED_INITIAL_CONDITIONS.values()))


NUMPY_AND_NUMBA = [
    "numpy",
    pytest.param("numba", marks=pytest.mark.skipif(not numba_available(), reason="numba not installed")),
]


def random_states(count: int, seed: int, radius: float = 100.0, moving: bool = True) -> np.ndarray:
    """Initial states on a circle around the origin, random heading, optionally moving."""
    rng = np.random.default_rng(seed)
    bearing = rng.uniform(-math.pi, math.pi, count)
    states = np.zeros((count, 6))
    states[:, 0] = radius * np.cos(bearing)
    states[:, 1] = radius * np.sin(bearing)
    states[:, 2] = rng.uniform(-2 * math.pi, 2 * math.pi, count)
    if moving:
        states[:, 3] = rng.uniform(-0.2, 0.8, count)
        states[:, 4] = rng.uniform(-0.1, 0.1, count)
        states[:, 5] = rng.uniform(-0.2, 0.2, count)
    return states


def scalar_results(x0: np.ndarray, theta: np.ndarray, scenario: Scenario, lower=-60.0, upper=60.0):
    theta = np.broadcast_to(theta, (len(x0), theta.shape[-1]))
    results = []
    for state, coefficients in zip(x0, theta):
        law = FourierLaw(tuple(float(c) for c in coefficients), lower, upper, scenario.failed_side)
        results.append(simulate(law, dataclasses.replace(scenario, x0=tuple(float(s) for s in state))))
    return results


def assert_matches_scalar(batch: BatchResult, scalar: list) -> None:
    assert len(batch) == len(scalar)
    for k, ref in enumerate(scalar):
        where = f"trajectory {k}"
        assert batch.j_ise[k] == pytest.approx(ref.j_ise, rel=REL, abs=1e-300), where
        assert batch.j_e[k] == pytest.approx(ref.j_e, rel=REL), where
        if ref.t_reach_s is None:
            assert math.isnan(batch.t_reach_s[k]), where
        else:
            assert batch.t_reach_s[k] == ref.t_reach_s, where
        assert batch.final_distance_m[k] == pytest.approx(ref.final_distance_m, rel=REL, abs=1e-9), where
        if ref.energy_to_reach_j is None:
            assert math.isnan(batch.energy_to_reach_j[k]), where
        else:
            assert batch.energy_to_reach_j[k] == pytest.approx(ref.energy_to_reach_j, rel=REL), where
        np.testing.assert_allclose(batch.final_state[k], ref.final_state, rtol=1e-8, atol=1e-9, err_msg=where)


def check(x0, theta, scenario, backend, lower=-60.0, upper=60.0, **kwargs) -> BatchResult:
    x0, theta = np.asarray(x0, dtype=float), np.asarray(theta, dtype=float)
    batch = evaluate_batch(x0, theta, scenario, lower, upper, backend=backend, **kwargs)
    assert batch.backend == backend
    assert_matches_scalar(batch, scalar_results(np.atleast_2d(x0), theta, scenario, lower, upper))
    return batch


DSOR_LIKE = ActuatorParams(lag_pole_rad_s=7.2115, delay_s=0.345, dead_zone=8.6)


EXTENDED = LawShape(rate_order=2, surge_order=1, hold_s=0.5)


def extended_laws(count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """theta from Table B.8's rows, phi and psi random: (count, 11), (count, 5), (count, 3)."""
    rng = np.random.default_rng(seed)
    theta = THETAS[rng.integers(len(THETAS), size=count)]
    return theta, rng.normal(0.0, 8.0, (count, 5)), rng.normal(0.0, 8.0, (count, 3))
