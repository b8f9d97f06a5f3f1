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
from batch_checks import (
    EXTENDED,
    NAMED,
    NUMPY_AND_NUMBA,
    REL,
    TABLE,
    THETAS,
    assert_matches_scalar,
    check,
    extended_laws,
    random_states,
    scalar_results,
)

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw, SampledLaw, fourier_series
from firmware_py.model.costs import standardised
from firmware_py.model.medusa import DEFAULT_PARAMS
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Scenario
from firmware_py.side import Side
from sim_bridge.eval.batch import (
    BACKENDS,
    evaluate_batch,
    law_polynomials,
    numba_available,
    plant_constants,
)
from sim_bridge.eval.evaluator import simulate

# --- equality with the scalar evaluator ---------------------------------------------------------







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






# --- the extended law --------------------------------------------------------------------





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
