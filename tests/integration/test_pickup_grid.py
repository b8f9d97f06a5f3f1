"""The acceptance bar: the automatic choice never ends farther from the point at T_f than
the best fixed set plus the hold release slack. The full grid (918 cases) is
experiments/pickup_grid.py; here the cases the issue measured, and the grid's arithmetic."""

from __future__ import annotations

import math

import pytest
from grid_flights import CHI0W_HEAD, ISSUE_CASES, LONG_CASES, fly

from firmware_py.coefficients import default_table_path, load_table
from sim_bridge.eval import pickup_grid as G

TABLE = load_table(default_table_path())


@pytest.mark.parametrize("case", [pytest.param(case, marks=[pytest.mark.long] if name in LONG_CASES else [], id=name)
                                  for name, case in ISSUE_CASES.items()])
def test_the_issues_cases_end_no_farther_than_the_best_fixed_set(case):
    outcome = fly(case)
    assert outcome.passed, (outcome.auto_m, outcome.best_fixed_m, outcome.auto_lambdas)
    assert len(outcome.fixed_m) == len(TABLE.rows)


@pytest.mark.long
def test_a_head_current_with_a_short_battery_is_not_flown_on_the_most_economical_set():
    """The second cause in the issue: against 0.9 v_f the 'economical' set is the slow one, and
    the hotel load makes it the dearest; nothing fits, and the choice is not lambda 0.95."""
    outcome = fly(CHI0W_HEAD)
    assert 0.95 not in outcome.auto_lambdas[:1]
    assert outcome.auto_m < outcome.fixed_m[0.95] - 10.0


def test_the_cases_are_made_from_the_fixed_sets_arrivals():
    arrivals = {0.05: (1000.0, 40_000.0), 0.5: (1200.0, 36_000.0), 0.95: (math.nan, math.nan)}
    cases = G.cases_for("A", 0.5, 90.0, arrivals, hotel_w=26.0, horizon_factors=(1.1, 2.0), battery_factors=(0.8,))
    assert [c.horizon_s for c in cases] == [1100.0, 2000.0]
    # T_f 1100 s: only lambda 0.05 is there by then: 40 kJ + 26 W x 100 s; at 2000 s the cheaper of both.
    assert cases[0].battery_j == pytest.approx(0.8 * (40_000.0 + 2_600.0), abs=0.1)
    assert cases[1].battery_j == pytest.approx(0.8 * min(40_000.0 + 26_000.0, 36_000.0 + 20_800.0), abs=0.1)
    assert cases[0].current == pytest.approx((0.0, 0.5 * G.V_F)) and cases[0].current[0] == pytest.approx(0.0)
    assert G.cases_for("A", 0.5, 90.0, {0.5: (math.nan, math.nan)}, 26.0) == []


def test_the_verdict_is_the_distance_beyond_the_best_fixed_set():
    case = G.Case("A", 0.0, 0.0, (0.0, 0.0), 1000.0, 1.0)
    near = G.Outcome(case, 9.0, {0.05: 3.5, 0.5: 20.0}, (0.5,))
    far = G.Outcome(case, 9.6, {0.05: 3.5, 0.5: 20.0}, (0.5,))
    assert near.passed and near.excess_m == pytest.approx(5.5)
    assert not far.passed
    summary = G.summary([near, far])
    assert summary["failed"] == 1 and summary["auto_minus_best_fixed_m"]["max"] == pytest.approx(6.1)
    assert summary["auto_closer_than_fixed"]["0.5"] == 2 and summary["auto_farther_than_fixed"]["0.05"] == 2


def test_each_fixed_set_is_judged_by_the_same_bar():
    """The README compares the automatic choice's failures with each fixed set's under the same bar."""
    case = G.Case("A", 0.0, 0.0, (0.0, 0.0), 1000.0, 1.0)
    outcomes = [G.Outcome(case, 4.0, {0.05: 3.0, 0.5: 9.5}, (0.5,)),  # 0.5 is 6.5 m beyond 0.05: fails
                G.Outcome(case, 4.0, {0.05: 12.0, 0.5: 5.0}, (0.5,)),  # 0.05 fails
                G.Outcome(case, 4.0, {0.05: 8.0, 0.5: 2.0}, (0.5,))]  # 6.0 beyond: passes (the slack is inclusive)
    assert G.summary(outcomes)["fixed_failed"] == {"0.05": 1, "0.5": 1}
