"""Battery exhaustion and the hold mode in the evaluator (firmware_py.hold is the very gate the service uses)."""

import pytest

from coeffs import PAPER_TABLE
from firmware_py.coefficients import load_table
from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Scenario
from sim_bridge.eval.evaluator import simulate

TABLE = load_table(PAPER_TABLE)
LAW_005 = FourierLaw(TABLE.row(0.05).theta)


def test_hold_gate_hysteresis():
    gate = HoldGate(3.0, 6.0)
    assert [gate.update(d) for d in (10.0, 3.5, 2.9, 4.0, 5.9, 6.1, 4.0, 2.0)] == \
        [False, False, True, True, True, False, False, True]
    assert gate.update(float("nan")) is False
    with pytest.raises(ValueError, match="release radius"):
        HoldGate(3.0, 3.0)


def test_unlimited_battery_reports_nothing():
    result = simulate(LAW_005, Scenario(duration=100.0))
    assert result.battery_exhausted_s is None and result.energy_left_j is None


def test_battery_runs_out_and_everything_stops():
    ample = simulate(LAW_005, Scenario(x0=CHI_0W))
    result = simulate(LAW_005, Scenario(x0=CHI_0W, battery_energy_j=46_000.0), record=True)
    assert ample.j_e > 46_000.0
    assert result.j_e == pytest.approx(46_000.0)
    assert result.energy_left_j == pytest.approx(0.0, abs=1e-6)
    empty = result.battery_exhausted_s
    assert 1400.0 < empty < 1600.0
    after = [row for row in result.trajectory if row[0] > empty]
    assert after and all(row[7] == row[8] == 0.0 and row[9] == 0.0 for row in after)
    before = [row for row in result.trajectory if row[0] < empty]
    assert all(row[9] >= 26.0 for row in before)  # the hotel load was on until then


def test_enough_battery_leaves_the_difference():
    result = simulate(LAW_005, Scenario(x0=CHI_0W, battery_energy_j=60_000.0))
    assert result.battery_exhausted_s is None
    assert result.energy_left_j == pytest.approx(60_000.0 - result.j_e)


@pytest.mark.parametrize("current", [(0.0, 0.0), (0.0, -0.0331)])
def test_hold_saves_energy_and_still_arrives(current):
    scenario = Scenario(x0=CHI_0W, current=current, reach_radius=3.0)
    circling = simulate(LAW_005, scenario)
    holding = simulate(LAW_005, scenario, hold=HoldGate(3.0, 6.0), record=True)
    assert holding.t_reach_s == circling.t_reach_s  # same path until it first arrives
    assert holding.j_e < circling.j_e - 1000.0
    later = [row for row in holding.trajectory if row[0] > holding.t_reach_s + 60.0]
    distances = [(row[1] ** 2 + row[2] ** 2) ** 0.5 for row in later]
    assert max(distances) <= 12.0  # drifts out, re-homes, never wanders off
    assert sum(row[7] == 0.0 for row in later) > len(later) / 2  # mostly holding
    if current != (0.0, 0.0):  # pushed out beyond the release radius, it homes again and re-arrives
        assert any(row[7] > 0.0 for row in later)
        assert min(distances[distances.index(max(distances)):]) < 3.0
