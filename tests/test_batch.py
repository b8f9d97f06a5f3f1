"""sim_bridge.eval.batch against the scalar evaluator (the definition of the costs).

Every equality test runs sim_bridge.eval.evaluator.simulate with a FourierLaw on
the same trajectories and requires 1e-9 relative agreement on J_ISE and J_E,
identical times of reach and matching final distances, for each backend.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw, LawShape, SampledLaw, fourier_series
from firmware_py.model.costs import standardised
from firmware_py.model.medusa import DEFAULT_PARAMS, mirror_state
from firmware_py.model.paper import CHI_0W, NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import ActuatorParams
from firmware_py.side import Side
from sim_bridge.eval.batch import (
    BACKENDS,
    BatchResult,
    evaluate_batch,
    law_polynomials,
    numba_available,
    plant_constants,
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


# --- equality with the scalar evaluator ---------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_full_mission_named_and_random_states_many_table_rows(backend):
    """22 trajectories over the full 1600 s: chi0w, A, B, C with three rows each,
    plus moving random starts with random rows (one theta per trajectory)."""
    rows = [0, 9, 18]
    x0 = np.vstack([np.repeat(NAMED, len(rows), axis=0), random_states(10, seed=1)])
    theta = np.vstack([THETAS[rows * len(NAMED)], THETAS[np.random.default_rng(2).integers(0, len(THETAS), 10)]])
    batch = check(x0, theta, Scenario(), backend, chunk_size=8)
    assert batch.j_ise[0] == pytest.approx(3.78794e6, rel=1e-5)  # the paper's set-up (REPRODUCTION.md)
    assert batch.j_e[0] == pytest.approx(4.87766e4, rel=1e-5)
    assert np.isfinite(batch.t_reach_s).sum() >= 12


@pytest.mark.slow
@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_full_mission_port_failed_current_and_offset_target(backend):
    target = (25.0, -40.0)
    # Mirror images of the named starts, moved so the target is the recovery point.
    x0 = np.array([mirror_state(s) for s in NAMED_INITIAL_CONDITIONS.values()]) + [*target, 0, 0, 0, 0]
    x0 = np.vstack([x0, random_states(3, seed=3) + [*target, 0, 0, 0, 0]])
    scenario = Scenario(target=target, current=(0.02, -0.015), failed_side=Side.PORT)
    check(x0, THETAS[[0, 4, 9, 13, 18, 2, 7]], scenario, backend)


@pytest.mark.slow
@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
@pytest.mark.parametrize("failed_side", [Side.STARBOARD, Side.PORT])
def test_rk4_with_substeps(backend, failed_side):
    scenario = Scenario(integrator="rk4", substeps=3, duration=300.0, current=(-0.01, 0.03),
                        target=(-5.0, 8.0), failed_side=failed_side)
    check(random_states(4, seed=4), THETAS[[1, 6, 11, 16]], scenario, backend)


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_other_params_series_orders_and_limits(backend):
    """Params come from the scenario; any N; asymmetric limits."""
    params = dataclasses.replace(DEFAULT_PARAMS, K=4.2e-3, L=0.3, m_u=40.0, X_uu=-20.0, l_y=0.2, P_hotel=11.0,
                                 n_max=60.0, R_a=0.5)
    scenario = Scenario(duration=200.0, params=params, reach_radius=20.0)
    rng = np.random.default_rng(5)
    x0 = random_states(3, seed=5, radius=40.0)
    for order in (0, 1, 2, 7):
        theta = rng.normal(0.0, 20.0, (3, 2 * order + 1))
        theta[:, 0] += 80.0
        check(x0, theta, scenario, backend, lower=-30.0, upper=75.0)


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_power_rules_zero_command_and_no_regeneration(backend):
    """Command exactly 0 draws 0 W; a slow propeller on a fast hull would regenerate: clipped to 0."""
    scenario = Scenario(duration=60.0)
    x0 = np.array([[30.0, -20.0, 1.0, 2.0, 0.1, 0.05], CHI_0W])
    off = check(x0, np.zeros((2, 11)), scenario, backend)
    np.testing.assert_allclose(off.j_e, (scenario.steps + 1) * scenario.params.P_hotel * scenario.dt, rtol=1e-12)
    slow = np.zeros(11)
    slow[0] = 2.0  # command 1 everywhere
    check(x0, slow, scenario, backend)
    check(x0, THETAS[0], scenario, backend, lower=0.0, upper=0.0)
    check(x0, THETAS[0], scenario, backend, lower=-5.0, upper=-5.0)  # reverse thrust


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_start_exactly_at_the_target(backend):
    """d = 0: the bearing is atan2 of signed zeros, as in relative_angle()."""
    x0 = np.array([[0.0, 0.0, 0.3, 0.0, 0.0, 0.0], [-0.0, 0.0, 0.3, 0.0, 0.0, 0.0],
                   [0.0, -0.0, -2.0, 0.0, 0.0, 0.0], [-0.0, -0.0, 2.5, 0.0, 0.0, 0.0]])
    batch = check(x0, THETAS[0], Scenario(duration=50.0), backend)
    assert np.all(batch.t_reach_s == 0.0)
    check(x0 + [3.0, 4.0, 0, 0, 0, 0], THETAS[0], Scenario(duration=50.0, target=(3.0, 4.0)), backend)


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
def test_never_reached_is_nan_and_zero_duration(backend):
    batch = check(NAMED, THETAS[0], Scenario(duration=30.0), backend)
    assert np.all(np.isnan(batch.t_reach_s))
    zero = check(NAMED, THETAS[0], Scenario(duration=0.0), backend)
    np.testing.assert_array_equal(zero.final_state, NAMED)


# --- broadcasting, chunking and backends ------------------------------------------------------------

def test_broadcasting_and_chunks_give_identical_numbers():
    scenario = Scenario(duration=100.0)
    x0 = random_states(7, seed=6)
    per_row = evaluate_batch(x0, np.tile(THETAS[3], (7, 1)), scenario, backend="numpy")
    shared = evaluate_batch(x0, THETAS[3], scenario, backend="numpy", chunk_size=3)
    single = evaluate_batch(x0[:1], THETAS[3][None, :], scenario, backend="numpy")
    for name in ("j_ise", "j_e", "t_reach_s", "final_distance_m", "final_state"):
        np.testing.assert_array_equal(getattr(per_row, name), getattr(shared, name), err_msg=name)
        np.testing.assert_array_equal(getattr(per_row, name)[:1], getattr(single, name), err_msg=name)
    one_state = evaluate_batch(x0[2], THETAS[:5], scenario, backend="numpy")
    assert one_state.j_ise.shape == (5,) and one_state.final_state.shape == (5, 6)
    alone = evaluate_batch(x0[2], THETAS[3], scenario, backend="numpy")
    assert one_state.j_ise[3] == alone.j_ise[0] and one_state.j_e[3] == alone.j_e[0]


def test_shapes_defaults_and_inputs_untouched():
    x0 = random_states(3, seed=7)
    x0_copy = x0.copy()
    result = evaluate_batch(x0, THETAS[0], Scenario(duration=10.0), backend="numpy")
    np.testing.assert_array_equal(x0, x0_copy)
    for name in ("j_ise", "j_e", "t_reach_s", "final_distance_m"):
        assert getattr(result, name).shape == (3,)
    default = evaluate_batch(None, THETAS[0], Scenario(duration=10.0), backend="numpy")
    ref = simulate(FourierLaw(TABLE.rows[0].theta), Scenario(duration=10.0))
    assert default.j_ise.shape == (1,) and default.j_ise[0] == pytest.approx(ref.j_ise, rel=REL)
    for backend in ("numpy", "auto"):
        empty = evaluate_batch(np.zeros((0, 6)), THETAS[0], Scenario(duration=10.0), backend=backend)
        assert empty.j_ise.shape == (0,) and empty.final_state.shape == (0, 6)


def test_standardised_costs_match_the_evaluator():
    result = evaluate_batch(NAMED[:2], THETAS[[0, 9]], Scenario(duration=200.0), backend="numpy")
    for k, lam in enumerate((0.05, 0.5)):
        expected = standardised(result.j_ise[k], result.j_e[k], lam)
        assert result.j_ise_std[k] == pytest.approx(expected["j_ise_std"], rel=1e-15)
        assert result.j_e_std[k] == pytest.approx(expected["j_e_std"], rel=1e-15)
        assert result.j_tot_std(lam)[k] == pytest.approx(expected["j_tot_std"], rel=1e-15)
    np.testing.assert_allclose(result.j_tot_std(np.array([0.05, 0.5])),
                               [standardised(result.j_ise[k], result.j_e[k], lam)["j_tot_std"]
                                for k, lam in enumerate((0.05, 0.5))], rtol=1e-15)


@pytest.mark.slow
@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_numba_equals_numpy():
    x0 = np.vstack([NAMED, random_states(12, seed=8)])
    theta = THETAS[np.random.default_rng(9).integers(0, len(THETAS), len(x0))]
    for scenario in (Scenario(duration=800.0),
                     Scenario(duration=300.0, failed_side=Side.PORT, current=(0.01, 0.02), target=(4.0, -3.0)),
                     Scenario(duration=200.0, integrator="rk4")):
        fast = evaluate_batch(x0, theta, scenario, backend="numba")
        slow = evaluate_batch(x0, theta, scenario, backend="numpy", chunk_size=5)
        np.testing.assert_allclose(fast.j_ise, slow.j_ise, rtol=1e-12)
        np.testing.assert_allclose(fast.j_e, slow.j_e, rtol=1e-12)
        np.testing.assert_array_equal(fast.t_reach_s, slow.t_reach_s)
        np.testing.assert_allclose(fast.final_state, slow.final_state, rtol=1e-10, atol=1e-10)
    auto = evaluate_batch(x0[:2], theta[:2], Scenario(duration=10.0))
    assert auto.backend == "numba"


def test_numba_missing_is_reported(monkeypatch):
    import sim_bridge.eval.batch as batch
    monkeypatch.setattr(batch, "numba_available", lambda: False)
    assert evaluate_batch(NAMED[:1], THETAS[0], Scenario(duration=1.0)).backend == "numpy"
    with pytest.raises(ImportError, match="numba"):
        evaluate_batch(NAMED[:1], THETAS[0], Scenario(duration=1.0), backend="numba")


# --- the pieces ----------------------------------------------------------------------------------

@pytest.mark.parametrize("order", [0, 1, 2, 5, 9])
@pytest.mark.parametrize("failed_side", [Side.STARBOARD, Side.PORT])
def test_law_polynomials_reproduce_the_fourier_series(order, failed_side):
    rng = np.random.default_rng(order)
    theta = rng.normal(0.0, 10.0, 2 * order + 1)
    poly_cos, poly_sin = law_polynomials(theta, failed_side)
    assert poly_cos.shape == (order + 1,) and poly_sin.shape == (order,)
    sign = 1.0 if failed_side == Side.STARBOARD else -1.0
    for alpha in rng.uniform(-math.pi, math.pi, 50):
        cos_part = sum(coefficient * math.cos(alpha) ** k for k, coefficient in enumerate(poly_cos))
        sin_part = sum(coefficient * math.cos(alpha) ** k for k, coefficient in enumerate(poly_sin))
        value = cos_part + math.sin(alpha) * sin_part
        assert value == pytest.approx(fourier_series(sign * alpha, theta), rel=1e-12, abs=1e-11)


def test_plant_constants_follow_the_params_and_side():
    params = dataclasses.replace(DEFAULT_PARAMS, L=0.4, l_y=0.2, K=5e-3, P_hotel=3.0)
    starboard = plant_constants(Scenario(params=params))
    port = plant_constants(Scenario(params=params, failed_side=Side.PORT))
    assert starboard.yaw_arm == 0.4 and port.yaw_arm == -0.4
    assert starboard.advance_yaw_gain == -0.2 and port.advance_yaw_gain == 0.2
    assert starboard.thrust_gain == 5e-3 and starboard.P_hotel == 3.0


# --- validation ------------------------------------------------------------------------------------

@pytest.mark.parametrize("x0, theta, match", [
    (np.zeros(5), THETAS[0], r"x0 must have shape \(M, 6\) or \(6,\), got \(5,\)"),
    (np.zeros((3, 7)), THETAS[0], r"x0 must have shape .* got \(3, 7\)"),
    (np.zeros((2, 3, 6)), THETAS[0], r"x0 must have shape"),
    (NAMED, np.zeros(10), r"theta must have shape .*odd last axis, got \(10,\)"),
    (NAMED, np.zeros((2, 2, 11)), r"theta must have shape"),
    (NAMED, THETAS[:3], r"x0 \(4, 6\) and theta \(3, 11\) disagree on the number of trajectories \(4 vs 3\)"),
    (np.array([[np.nan, 0, 0, 0, 0, 0]]), THETAS[0], "x0 has a non-finite value"),
    (NAMED, np.full(11, np.inf), "theta has a non-finite coefficient"),
])
def test_bad_shapes_and_values_raise(x0, theta, match):
    with pytest.raises(ValueError, match=match):
        evaluate_batch(x0, theta, Scenario(duration=1.0))


def test_bad_options_raise():
    scenario = Scenario(duration=1.0)
    with pytest.raises(ValueError, match="command limits"):
        evaluate_batch(NAMED, THETAS[0], scenario, lower=10.0, upper=-10.0)
    with pytest.raises(ValueError, match="command limits"):
        evaluate_batch(NAMED, THETAS[0], scenario, lower=-np.inf)
    with pytest.raises(ValueError, match="backend must be one of"):
        evaluate_batch(NAMED, THETAS[0], scenario, backend="cuda")
    with pytest.raises(ValueError, match="chunk_size"):
        evaluate_batch(NAMED, THETAS[0], scenario, chunk_size=0)
    with pytest.raises(ValueError, match="Scenario"):
        evaluate_batch(NAMED, THETAS[0], {"duration": 1.0})
    assert BACKENDS == ("auto", "numpy", "numba")


DSOR_LIKE = ActuatorParams(lag_pole_rad_s=7.2115, delay_s=0.345, dead_zone=8.6)


@pytest.mark.slow
@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
@pytest.mark.parametrize("integrator, side, actuator", [
    ("euler", Side.STARBOARD, DSOR_LIKE),
    ("rk4", Side.PORT, DSOR_LIKE),
    ("euler", Side.PORT, dataclasses.replace(DSOR_LIKE, rate_limit_per_s=40.0)),
    ("rk4", Side.STARBOARD, dataclasses.replace(DSOR_LIKE, rate_limit_per_s=40.0, delay_s=0.0)),
])
def test_thruster_dynamics_equal_the_scalar_plant(backend, integrator, side, actuator):
    """Every actuator term on (delay, dead zone, lag, rate limit), a current and an offset target:
    the batch kernels are the scalar plant's copies to 1e-9, including reach times."""
    scenario = Scenario(duration=700.0, integrator=integrator, failed_side=side, current=(0.012, -0.02),
                        target=(3.0, -4.0), reach_radius=3.0, actuator=actuator)
    x0 = random_states(6, seed=11, radius=40.0)
    theta = THETAS[[0, 9, 18, 4, 12, 7]]
    batch = evaluate_batch(x0, theta, scenario, backend=backend, chunk_size=4)
    assert_matches_scalar(batch, scalar_results(x0, theta, scenario))
    assert not np.isnan(batch.t_reach_s).all()  # some arrive: the comparison covers the reach times too


# --- the extended law --------------------------------------------------------------------

EXTENDED = LawShape(rate_order=2, surge_order=1, hold_s=0.5)


def extended_laws(count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """theta from Table B.8's rows, phi and psi random: (count, 11), (count, 5), (count, 3)."""
    rng = np.random.default_rng(seed)
    theta = THETAS[rng.integers(len(THETAS), size=count)]
    return theta, rng.normal(0.0, 8.0, (count, 5)), rng.normal(0.0, 8.0, (count, 3))


@pytest.mark.parametrize("backend", NUMPY_AND_NUMBA)
@pytest.mark.parametrize("side", ["starboard", "port"])
@pytest.mark.parametrize("hold", [0.0, 0.5, 0.3])
def test_the_extended_law_equals_the_scalar_law_it_flies(backend, side, hold):
    """Moving starts (r and u matter from the first step), one law per trajectory; holds of 5 and 3
    control periods (0.3 s is not exact in binary)."""
    shape = dataclasses.replace(EXTENDED, hold_s=hold)
    x0 = random_states(5, seed=11)
    theta, phi, psi = extended_laws(5, seed=12)
    scenario = Scenario(duration=300.0, failed_side=side)
    batch = evaluate_batch(x0, theta, scenario, rate_theta=phi, surge_theta=psi, shape=shape, backend=backend)
    scalar = []
    for k in range(5):
        law = FourierLaw(tuple(theta[k]), -60.0, 60.0, side, tuple(phi[k]), tuple(psi[k]), shape)
        law = SampledLaw(law, hold) if hold else law
        scalar.append(simulate(law, dataclasses.replace(scenario, x0=tuple(x0[k]))))
    assert_matches_scalar(batch, scalar)
    plain = evaluate_batch(x0, theta, scenario, backend=backend)  # the extra series change the flight
    assert not np.allclose(plain.j_e, batch.j_e)


def test_a_shared_extended_law_broadcasts_and_numba_equals_numpy():
    x0 = random_states(6, seed=13)
    theta, phi, psi = extended_laws(1, seed=14)
    scenario = Scenario(duration=200.0)
    results = [evaluate_batch(x0, theta[0], scenario, rate_theta=phi[0], surge_theta=psi[0], shape=EXTENDED,
                              backend=b, chunk_size=4) for b in (["numpy", "numba"] if numba_available() else ["numpy"])]
    repeated = evaluate_batch(x0, np.repeat(theta, 6, 0), scenario, rate_theta=np.repeat(phi, 6, 0),
                              surge_theta=np.repeat(psi, 6, 0), shape=EXTENDED, backend="numpy")
    np.testing.assert_array_equal(results[0].j_e, repeated.j_e)
    for other in results[1:]:
        np.testing.assert_allclose(other.j_ise, results[0].j_ise, rtol=1e-12)
        np.testing.assert_allclose(other.j_e, results[0].j_e, rtol=1e-12)


def test_extended_series_must_match_the_shape():
    theta, phi, psi = extended_laws(1, seed=15)
    with pytest.raises(ValueError, match="rate_theta must be given exactly when"):
        evaluate_batch(None, theta[0], Scenario(duration=1.0), surge_theta=psi[0], shape=EXTENDED)
    with pytest.raises(ValueError, match="rate_theta must be given exactly when"):
        evaluate_batch(None, theta[0], Scenario(duration=1.0), rate_theta=phi[0])  # the paper's shape
    with pytest.raises(ValueError, match=r"surge_theta must have shape \(M, 3\)"):
        evaluate_batch(None, theta[0], Scenario(duration=1.0), rate_theta=phi[0], surge_theta=phi[0], shape=EXTENDED)
    with pytest.raises(ValueError, match="not a whole number of control periods"):
        evaluate_batch(None, theta[0], Scenario(duration=1.0), rate_theta=phi[0], surge_theta=psi[0],
                       shape=dataclasses.replace(EXTENDED, hold_s=0.55))
    with pytest.raises(ValueError, match="rate_theta has a non-finite"):
        evaluate_batch(None, theta[0], Scenario(duration=1.0), rate_theta=phi[0] * np.inf, surge_theta=psi[0],
                       shape=EXTENDED)


def test_a_table_row_is_evaluated_as_the_table_flies_it(tmp_path):
    """evaluate_table_row: a schema-3 row with its series and hold (what design_runs and the envelope
    use), Table B.8's as before."""
    import yaml

    from sim_bridge.eval.batch import evaluate_table_row
    document = yaml.safe_load(open(coeffs.PAPER_TABLE))
    document.update({"schema": "homing-coefficients/3", "rate_series": {"order": 1, "scale_radps": 0.1},
                     "hold_s": 0.3, "rows": [{"lambda": 0.5, "theta": list(TABLE.row(0.5).theta),
                                              "rate_theta": [-20.0, 5.0, 3.0]}]})
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(document))
    table = load_table(path)
    x0 = random_states(3, seed=16)
    scenario = Scenario(duration=200.0)
    assert_matches_scalar(evaluate_table_row(x0, table, 0.5, scenario, backend="numpy"),
                          [simulate(table.law(0.5), dataclasses.replace(scenario, x0=tuple(s))) for s in x0])
    assert_matches_scalar(evaluate_table_row(x0, TABLE, 0.5, scenario, backend="numpy"),
                          scalar_results(x0, np.array(TABLE.row(0.5).theta), scenario))
