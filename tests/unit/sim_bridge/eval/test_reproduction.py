"""The paper's numbers, from chi_0w over 1600 s (REPRODUCTION.md, Tables 2, 3 and 4)."""

import pytest

from coeffs import PAPER_TABLE
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw, ReferenceLaw
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Scenario
from sim_bridge.eval.evaluator import simulate

TABLE = load_table(PAPER_TABLE)

# REPRODUCTION.md: J_ISE by eq. (20), J_E (J); Table 4: time to reach (min).
REPRODUCED = {0.05: (3.7879e6, 4.8777e4, 18.48), 0.50: (3.8536e6, 4.6207e4, 18.58), 0.95: (4.4295e6, 4.4307e4, 21.33)}

# Table 3: J_ISE(std), J_E(std), J_Tot(std), IF_ISE, IF_E, IF_Tot (%).
TABLE_3 = {
    0.05: (0.741, 0.908, 0.750, 25.88, 9.24, 25.04),
    0.20: (0.743, 0.891, 0.772, 25.74, 10.91, 22.78),
    0.35: (0.746, 0.874, 0.791, 25.45, 12.56, 20.94),
    0.50: (0.754, 0.860, 0.807, 24.59, 14.03, 19.31),
    0.65: (0.764, 0.850, 0.820, 23.57, 15.00, 18.00),
    0.80: (0.803, 0.835, 0.829, 19.69, 16.46, 17.10),
    0.95: (0.867, 0.824, 0.826, 13.28, 17.57, 17.35),
}


def run(lam):
    return simulate(FourierLaw(TABLE.row(lam).theta), Scenario(x0=CHI_0W), lam)


@pytest.mark.parametrize("lam", sorted(REPRODUCED))
def test_costs_and_time_to_reach_match_the_paper(lam):
    j_ise, j_e, minutes = REPRODUCED[lam]
    result = run(lam)
    assert result.j_ise == pytest.approx(j_ise, rel=3e-3)
    assert result.j_e == pytest.approx(j_e, rel=3e-3)
    assert result.t_reach_s / 60 == pytest.approx(minutes, rel=0.01)
    assert result.final_distance_m < 3.5  # it stays around the point


@pytest.mark.parametrize("lam", sorted(TABLE_3))
def test_every_cell_of_table_3(lam):
    ise_std, e_std, tot_std, if_ise, if_e, if_tot = TABLE_3[lam]
    result = run(lam)
    assert result.j_ise_std == pytest.approx(ise_std, abs=0.004)
    assert result.j_e_std == pytest.approx(e_std, abs=0.004)
    assert result.j_tot_std == pytest.approx(tot_std, abs=0.004)
    # eq. (37) with the reference standardised to 1
    assert 100 * (1 - result.j_ise_std) == pytest.approx(if_ise, abs=0.4)
    assert 100 * (1 - result.j_e_std) == pytest.approx(if_e, abs=0.4)
    assert 100 * (1 - result.j_tot_std) == pytest.approx(if_tot, abs=0.4)


def test_reference_law_matches_table_2():
    result = simulate(ReferenceLaw(), Scenario(x0=CHI_0W))
    assert result.j_ise == pytest.approx(5.1006e6, rel=0.02)
    assert result.j_e == pytest.approx(5.3712e4, rel=0.005)


def test_literal_eq_24_drives_the_vehicle_away():
    """Why REPRODUCTION.md §1 matters: with the printed bearing (alpha + pi) it spirals out."""

    class PrintedConventionLaw(FourierLaw):
        def command(self, x, y, psi, x_r, y_r, r=0.0, u=0.0, t=0.0):
            return super().command(x, y, psi + 3.141592653589793, x_r, y_r)

    result = simulate(PrintedConventionLaw(TABLE.row(0.05).theta), Scenario(x0=CHI_0W))
    assert result.t_reach_s is None and result.final_distance_m > 150.0
