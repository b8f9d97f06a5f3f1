"""The MEDUSA plant and the thruster power model."""

import dataclasses
import math

import pytest

from firmware_py.law import FourierLaw
from firmware_py.model import medusa
from firmware_py.model.medusa import DEFAULT_PARAMS as P
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Plant, Scenario
from firmware_py.side import Side
from sim_bridge.eval.evaluator import simulate

THETA_050 = (99.46, 29.25, -17.99, -9.78, 5.04, 2.62, 11.68, 2.10, -6.68, -3.43, -7.63)


def test_port_failed_run_is_the_mirror_of_starboard_failed():
    x0 = (40.0, -25.0, 1.0, 0.2, 0.01, 0.02)
    star = simulate(FourierLaw(THETA_050, failed_side="starboard"),
                    Scenario(x0=x0, duration=300.0, failed_side="starboard"), record=True)
    port = simulate(FourierLaw(THETA_050, failed_side="port"),
                    Scenario(x0=medusa.mirror_state(x0), duration=300.0, failed_side="port"), record=True)
    for s, p in zip(star.trajectory, port.trajectory):
        mirrored = medusa.mirror_state(s[1:7])
        assert p[1:7] == pytest.approx(mirrored, abs=1e-9)
        assert p[7:9] == pytest.approx((s[8], s[7]), abs=1e-9)  # commands swap thrusters
    assert port.j_ise == pytest.approx(star.j_ise, rel=1e-12)
    assert port.j_e == pytest.approx(star.j_e, rel=1e-12)


def test_failed_thruster_produces_nothing():
    assert medusa.applied_commands(40.0, 50.0, Side.STARBOARD) == (40.0, 0.0)
    assert medusa.applied_commands(40.0, 50.0, Side.PORT) == (0.0, 50.0)
    state = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    plant = Plant(Scenario(x0=state, failed_side="starboard"))
    plant.command(0.0, 60.0)
    plant.step()
    assert plant.state == state  # only the dead thruster commanded: nothing moves


def test_port_thrust_pushes_forward_and_turns_clockwise():
    d = medusa.derivatives((0, 0, 0, 0, 0, 0), 60.0, 0.0, P)
    assert d[3] == pytest.approx(P.K * 3600 / P.m_u)
    assert d[5] == pytest.approx(P.L * P.K * 3600 / P.m_r)
    assert medusa.derivatives((0, 0, 0, 0, 0, 0), 0.0, 60.0, P)[5] == pytest.approx(-d[5])


def test_constant_current_carries_a_still_vehicle():
    plant = Plant(Scenario(x0=(0, 0, 0.7, 0, 0, 0), current=(0.03, -0.0596)))
    for _ in range(1000):  # 100 s, thruster off
        plant.step()
    state = plant.state
    assert state[0] == pytest.approx(3.0) and state[1] == pytest.approx(-5.96)
    assert state[3:] == (0.0, 0.0, 0.0)


def test_damping_dissipates_the_kinetic_energy_of_a_coasting_vehicle():
    def kinetic(s):  # the Coriolis terms of (8)-(10) do no work
        return 0.5 * (P.m_u * s[3] ** 2 + P.m_v * s[4] ** 2 + P.m_r * s[5] ** 2)
    state = (0.0, 0.0, 0.0, 0.5, 0.1, 0.2)
    energies = [kinetic(state)]
    for _ in range(30):
        for _ in range(100):
            state = medusa.step_euler(state, 0.0, 0.0, 0.1)
        energies.append(kinetic(state))
    assert all(b < a for a, b in zip(energies, energies[1:]))
    assert energies[-1] < 1e-3 * energies[0]


def test_rk4_converges_to_the_fine_euler_solution():
    x0 = (30.0, 10.0, 0.3, 0.0, 0.0, 0.0)
    law = FourierLaw(THETA_050)
    coarse_rk4 = simulate(law, Scenario(x0=x0, duration=60.0, dt=0.1, integrator="rk4")).final_state
    coarse_euler = simulate(law, Scenario(x0=x0, duration=60.0, dt=0.1)).final_state
    # Same law at 0.1 s, plant integrated finely by RK4 with many substeps:
    fine = simulate(law, Scenario(x0=x0, duration=60.0, dt=0.1, integrator="rk4", substeps=40)).final_state
    rk4_error = math.dist(coarse_rk4[:2], fine[:2])
    euler_error = math.dist(coarse_euler[:2], fine[:2])
    assert rk4_error < 1e-6 < euler_error


def test_power_model_properties():
    assert medusa.thruster_power(0.3, 0.1, 0.0) == 0.0  # driver off
    at_rest = [medusa.thruster_power(0.0, 0.0, a) for a in (10, 20, 40, 60, 100)]
    assert all(b > a > 0 for a, b in zip(at_rest, at_rest[1:]))
    # Reversing at rest costs the same as forward (the L-model is odd in omega at v_a = 0)
    assert medusa.thruster_power(0.0, 0.0, -40.0) == pytest.approx(medusa.thruster_power(0.0, 0.0, 40.0), rel=0.3)
    for u in (-0.5, 0.0, 0.5, 1.5):
        for a in (-60, -5, 5, 60):
            assert medusa.thruster_power(u, 0.2, a) >= 0.0
    state = (0, 0, 0, 0.3, 0.02, 0.15)
    hotel_only = medusa.electrical_power(state, 0.0, 0.0)
    assert hotel_only == P.P_hotel
    # Starboard thruster at (u, r) is the port one at (u, -r): the mirror image.
    assert medusa.electrical_power(state, 0.0, 45.0) == pytest.approx(
        medusa.electrical_power(medusa.mirror_state(state), 45.0, 0.0))


def test_power_model_magnitude_matches_the_paper_at_the_worst_case():
    """J_E from chi_0w is ~4.9e4 J over 1600 s: ~30 W mean, 26 W of it hotel load."""
    result = simulate(FourierLaw(THETA_050), Scenario(x0=CHI_0W))
    mean_power = result.j_e / 1600.1
    assert 26.0 < mean_power < 32.0


def test_params_reject_non_finite_values():
    with pytest.raises(ValueError, match="MedusaParams.K"):
        dataclasses.replace(P, K=float("nan"))
    assert P.m_uv == P.m_u - P.m_v
