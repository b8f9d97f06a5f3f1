"""The batch kernels over whole missions (sim_bridge.eval.batch): equal to the scalar closed loop,
numba equal to numpy, many rows and states."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from batch_checks import (
    DSOR_LIKE,
    NAMED,
    NUMPY_AND_NUMBA,
    THETAS,
    assert_matches_scalar,
    check,
    random_states,
    scalar_results,
)

from firmware_py.model.medusa import mirror_state
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import Scenario
from firmware_py.side import Side
from sim_bridge.eval.batch import (
    evaluate_batch,
    numba_available,
)


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_full_mission_named_and_random_states_many_table_rows(backend):
    """22 trajectories over the full 1600 s: chi0w, A, B, C with three rows each,
    plus moving random starts with random rows (one theta per trajectory)."""
    rows = [0, 9, 18]
    x0 = np.vstack([np.repeat(NAMED, len(rows), axis=0), random_states(10, seed=1)])
    theta = np.vstack([THETAS[rows * len(NAMED)], THETAS[np.random.default_rng(2).integers(0, len(THETAS), 10)]])
    batch = check(x0, theta, Scenario(), backend, chunk_size=11)  # two chunks
    assert batch.j_ise[0] == pytest.approx(3.78794e6, rel=1e-5)  # the paper's set-up (REPRODUCTION.md)
    assert batch.j_e[0] == pytest.approx(4.87766e4, rel=1e-5)
    assert np.isfinite(batch.t_reach_s).sum() >= 12


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_full_mission_port_failed_current_and_offset_target(backend):
    target = (25.0, -40.0)
    # Mirror images of the named starts, moved so the target is the recovery point.
    x0 = np.array([mirror_state(s) for s in NAMED_INITIAL_CONDITIONS.values()]) + [*target, 0, 0, 0, 0]
    x0 = np.vstack([x0, random_states(3, seed=3) + [*target, 0, 0, 0, 0]])
    scenario = Scenario(target=target, current=(0.02, -0.015), failed_side=Side.PORT)
    check(x0, THETAS[[0, 4, 9, 13, 18, 2, 7]], scenario, backend)


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
@pytest.mark.parametrize("failed_side", [Side.STARBOARD, Side.PORT])
def test_rk4_with_substeps(backend, failed_side):
    scenario = Scenario(integrator="rk4", substeps=3, duration=300.0, current=(-0.01, 0.03),
                        target=(-5.0, 8.0), failed_side=failed_side)
    check(random_states(4, seed=4), THETAS[[1, 6, 11, 16]], scenario, backend)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_numba_equals_numpy():
    x0 = np.vstack([NAMED, random_states(12, seed=8)])
    theta = THETAS[np.random.default_rng(9).integers(0, len(THETAS), len(x0))]
    for scenario in (Scenario(duration=800.0),
                     Scenario(duration=300.0, failed_side=Side.PORT, current=(0.01, 0.02), target=(4.0, -3.0)),
                     Scenario(duration=200.0, integrator="rk4")):
        fast = evaluate_batch(x0, theta, scenario, backend="numba")
        slow = evaluate_batch(x0, theta, scenario, backend="numpy", chunk_size=9)  # two chunks
        np.testing.assert_allclose(fast.j_ise, slow.j_ise, rtol=1e-12)
        np.testing.assert_allclose(fast.j_e, slow.j_e, rtol=1e-12)
        np.testing.assert_array_equal(fast.t_reach_s, slow.t_reach_s)
        np.testing.assert_allclose(fast.final_state, slow.final_state, rtol=1e-10, atol=1e-10)
    auto = evaluate_batch(x0[:2], theta[:2], Scenario(duration=10.0))
    assert auto.backend == "numba"


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
@pytest.mark.parametrize("integrator, side, actuator", [
    ("euler", Side.STARBOARD, DSOR_LIKE),
    ("rk4", Side.PORT, DSOR_LIKE),
    ("euler", Side.PORT, dataclasses.replace(DSOR_LIKE, rate_limit_per_s=40.0)),
    ("rk4", Side.STARBOARD, dataclasses.replace(DSOR_LIKE, rate_limit_per_s=40.0, delay_s=0.0)),
])
def test_thruster_dynamics_equal_the_scalar_plant(backend, integrator, side, actuator):
    """Every actuator term on (delay, dead zone, lag, rate limit), a current and an offset target:
    the batch kernels are the scalar plant's copies to 1e-9, including reach times (starts 20 m out,
    300 s: five of the six arrive, between 164 and 224 s, and one does not; the numpy kernel's rk4
    took 29 s of a loaded CI machine at 40 m and 700 s, for the same comparison)."""
    scenario = Scenario(duration=300.0, integrator=integrator, failed_side=side, current=(0.012, -0.02),
                        target=(3.0, -4.0), reach_radius=3.0, actuator=actuator)
    x0 = random_states(6, seed=11, radius=20.0)
    theta = THETAS[[0, 9, 18, 4, 12, 7]]
    batch = evaluate_batch(x0, theta, scenario, backend=backend, chunk_size=4)
    assert_matches_scalar(batch, scalar_results(x0, theta, scenario))
    reached = ~np.isnan(batch.t_reach_s)
    assert reached.any() and not reached.all()  # the comparison covers reach times, and a miss too
