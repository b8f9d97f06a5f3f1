"""homing-design (sim_bridge.design): the cost, the sample, saturation, the
constraint, reproducibility, checkpoint and resume, the output schema and the
executors' equality. Small samples and short horizons: the whole file runs in
well under a minute."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import pickle
import sys

import numpy as np
import pytest
from design_checks import (
    EXECUTOR,
    LATEST,
    TABLE,
    _expected_choice,
    _incumbent,
    small,
    stop_after,
    strip_times,
)

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw, LawShape, ReferenceLaw, fourier_series
from firmware_py.model.costs import j_tot_std, standardised
from firmware_py.model.plant import Scenario
from firmware_py.side import Side
from sim_bridge import design as D
from sim_bridge.cli import design as DC
from sim_bridge.design import loop as design_loop
from sim_bridge.eval.evaluator import simulate
from sim_bridge.eval.executors import (
    chunk_bounds,
)

pytest.importorskip("cma", reason="homing-design's default optimiser needs cma (extras 'design' and 'test')")









# --------------------------------------------------------------------------- the problem

def test_sample_is_section_4_1_and_seeded():
    x0 = D.monte_carlo_sample(500, seed=11, radius=100.0)
    assert x0.shape == (500, 6)
    assert np.all((x0[:, 0] >= 0) & (x0[:, 0] < 100.0)) and np.all(x0[:, 1] == 0.0)
    assert np.all((x0[:, 2] >= 0) & (x0[:, 2] < 2 * math.pi)) and np.all(x0[:, 3:] == 0.0)
    assert x0[:, 0].max() > 95 and x0[:, 2].max() > 6.0  # uniform, not a fixed pattern
    np.testing.assert_array_equal(x0, D.monte_carlo_sample(500, seed=11))
    rng = np.random.Generator(np.random.PCG64(11)).random((500, 2))  # the documented recipe
    np.testing.assert_array_equal(x0[:, 0], 100.0 * rng[:, 0])
    np.testing.assert_array_equal(x0[:, 2], 2 * math.pi * rng[:, 1])
    assert not np.array_equal(x0, D.monte_carlo_sample(500, seed=12))
    shifted = D.monte_carlo_sample(50, seed=11, target=(5.0, -7.0))
    np.testing.assert_allclose(shifted[:, :2] - [5.0, -7.0], x0[:50, :2], atol=1e-12)
    with_current = D.monte_carlo_sample(200, seed=11, current=(0.0, -0.05))
    assert np.all(np.hypot(with_current[:, 0], with_current[:, 1]) < 100.0)
    assert np.ptp(with_current[:, 1]) > 50  # the bearing is sampled too


def test_reference_start_is_the_reference_law_projected():
    theta = D.reference_start(5)
    assert theta[0] == pytest.approx(90.0)  # b0 / 2 = a0 = 45
    law = ReferenceLaw()
    alpha = np.linspace(-3.0, 3.0, 601)
    exact = np.array([law.command(1.0, 0.0, a, 0.0, 0.0) for a in alpha])
    approx = np.array([fourier_series(a, theta) for a in alpha])
    assert np.sqrt(np.mean((exact - approx) ** 2)) < 4.0  # a square wave of +-15 about 45, 5 harmonics
    assert np.corrcoef(exact, approx)[0, 1] > 0.95
    assert not np.allclose(theta, TABLE.row(0.5).theta, atol=5.0)  # owes nothing to Table B.8


@pytest.mark.parametrize("lam, side", [(0.3, "starboard"), (0.85, Side.PORT)])
def test_cost_is_the_scalar_evaluators_j_tot_std(lam, side):
    settings = small(lambdas=[lam], failed_side=side, samples=5)
    x0 = settings.sample()
    thetas = np.array([TABLE.row(lam).theta, D.reference_start(5), np.zeros(11)])
    problem = D.Problem(lam, x0, settings.scenario(), -60.0, 60.0, penalty=1.0)
    costs = D.evaluate_population(problem, thetas, EXECUTOR)
    for p, theta in enumerate(thetas):
        expected, failures = [], 0
        for start in x0:
            scenario = Scenario(x0=tuple(start), duration=250.0, reach_radius=3.0, failed_side=side)
            run = simulate(FourierLaw(tuple(theta), -60.0, 60.0, side), scenario, lam)
            assert run.j_tot_std == pytest.approx(standardised(run.j_ise, run.j_e, lam)["j_tot_std"])
            expected.append(run.j_tot_std)
            failures += run.t_reach_s is None
        np.testing.assert_allclose(costs.j_tot[p], expected, rtol=1e-9)
        assert costs.worst[p] == pytest.approx(max(expected), rel=1e-9)
        assert costs.mean[p] == pytest.approx(np.mean(expected), rel=1e-9)
        assert costs.failures[p] == failures
        penalty = 0.0 if failures == 0 else 1.0 * (1 + failures / len(x0))
        assert costs.penalised[p] == pytest.approx(max(expected) + penalty, rel=1e-12)
    # theta = 0: the vehicle never moves, so only the starts already inside 3 m arrive
    outside = int(np.sum(np.hypot(x0[:, 0], x0[:, 1]) >= 3.0))
    assert costs.failures[2] == outside > 0


def test_saturation_is_enforced():
    settings = small(samples=4)
    x0 = settings.sample()
    huge = np.zeros(11)
    huge[0] = 1e7
    huge[1:] = 3e5  # h far outside [-60, 60] for almost every alpha
    flat = np.zeros(11)
    flat[0] = 120.0  # h = 60 everywhere
    problem = D.Problem(0.5, x0, settings.scenario(), -60.0, 60.0)
    a = D.evaluate_population(problem, np.array([huge, flat]), EXECUTOR)
    # every command of the huge law is clipped to one of the limits, as the scalar law does
    for start, j_ise, j_e in zip(x0, a.arrays.j_ise[0], a.arrays.j_e[0]):
        run = simulate(FourierLaw(tuple(huge), -60.0, 60.0), Scenario(x0=tuple(start), duration=250.0))
        assert (j_ise, j_e) == pytest.approx((run.j_ise, run.j_e), rel=1e-9)
    # other limits: --sat-max 30 with h >= 30 everywhere is the constant 30 law
    problem30 = D.Problem(0.5, x0, settings.scenario(), -60.0, 30.0)
    b = D.evaluate_population(problem30, np.array([flat, [60.0] + [0.0] * 10]), EXECUTOR)
    np.testing.assert_array_equal(b.arrays.j_e[0], b.arrays.j_e[1])
    assert np.all(b.arrays.j_e[0] < a.arrays.j_e[1])  # 30 draws less power than 60
    unclipped = D.Problem(0.5, x0, settings.scenario(), -1e9, 1e9)
    c = D.evaluate_population(unclipped, huge[None, :], EXECUTOR)
    assert np.all(c.arrays.j_e[0] > 100 * a.arrays.j_e[0])  # so the limits did something


def test_an_infeasible_theta_is_never_the_best():
    state = D.LambdaState(lam=0.5, optimiser=None, start={})
    x0 = small(samples=3, initial_radius=12.0).sample()
    x0[:, 0] = np.maximum(x0[:, 0], 5.0)  # all outside the arrival radius
    problem = D.Problem(0.5, x0, small().scenario())
    good = D.reference_start(5)
    costs = D.evaluate_population(problem, np.array([np.zeros(11), good]), EXECUTOR)
    assert costs.failures[0] == 3 and costs.failures[1] == 0
    # even if the infeasible one had the lower raw worst case, the feasible one wins
    rigged = dataclasses.replace(costs, penalised=np.array([0.0, costs.penalised[1]]))
    state.offer(np.array([np.zeros(11), good]), rigged)
    assert state.best_feasible and np.array_equal(state.best_theta, good)


def test_optional_margins_tighten_the_constraint():
    t_reach = np.array([np.nan, 10.0, 200.0, 50.0])
    final = np.array([1.0, 1.0, 1.0, 5.0])
    assert D.feasibility_failures(t_reach, final).tolist() == [True, False, False, False]
    assert D.feasibility_failures(t_reach, final, latest_arrival=100.0).tolist() == [True, False, True, False]
    assert D.feasibility_failures(t_reach, final, final_radius=3.0).tolist() == [True, False, False, True]
    settings = small(samples=6, latest_arrival=150.0, final_radius=2.5, max_evals=45)
    r = D.design(settings, EXECUTOR)[0]
    assert r["feasible"] and r["failures"] == 0
    assert r["max_t_reach_s"] <= 150.0 and r["max_final_distance_m"] < 2.5


@pytest.mark.parametrize("optimiser, popsize", [("cmaes", None), ("ga", 12)])
def test_max_coefficient_is_a_box_on_every_candidate(optimiser, popsize, monkeypatch):
    asked = []
    real = D.evaluate_population

    def spy(problem, thetas, executor):
        asked.append(np.array(thetas))
        return real(problem, thetas, executor)

    monkeypatch.setattr(design_loop, "evaluate_population", spy)
    r = D.design(small(max_coefficient=25.0, optimiser=optimiser, popsize=popsize, max_evals=60), EXECUTOR)[0]
    everything = np.vstack(asked)
    assert len(everything) == r["evaluations"] and np.abs(everything).max() <= 25.0
    assert r["start"]["theta"][0] == 25.0  # the reference start's b0 = 90, clipped
    assert np.abs(everything).max() > 20.0  # the box is used, not just respected


def test_no_feasible_theta_writes_no_table(tmp_path, capsys):
    out, report = tmp_path / "t.yaml", tmp_path / "r.json"
    code = DC.main(["--samples", "3", "--initial-radius", "12", "--duration", "100", "--arrival-radius", "0.001",
                   "--max-evals", "12", "--output", str(out), "--report", str(report), "--quiet"])
    assert code == 1 and not out.exists()
    assert "no feasible theta" in capsys.readouterr().err
    assert json.loads(report.read_text())["results"][0]["feasible"] is False


# --------------------------------------------------------------------------- the loop

@pytest.mark.parametrize("optimiser, popsize", [("cmaes", None), ("ga", 12)])
def test_same_seed_same_result(optimiser, popsize):
    settings = small(optimiser=optimiser, popsize=popsize)
    first = D.design(dataclasses.replace(settings), EXECUTOR)
    np.random.seed(12345)  # the caller's global stream must not matter
    again = D.design(dataclasses.replace(settings), EXECUTOR)
    assert strip_times(first) == strip_times(again)
    other = D.design(dataclasses.replace(settings, seed=4), EXECUTOR)
    assert other[0]["theta"] != first[0]["theta"]
    r = first[0]
    assert r["evaluations"] <= 60 and r["stop"] == "max-evals" and r["feasible"]
    # the best is the start (evaluated first) or better, and is the history's last best
    assert r["worst_j_tot_std"] <= r["history"][0][2]
    assert r["history"][-1][2] == pytest.approx(r["worst_j_tot_std"], abs=0)


@pytest.mark.parametrize("optimiser", ["cmaes", "ga"])
def test_resume_after_an_interruption_gives_the_uninterrupted_result(tmp_path, optimiser):
    settings = small(lambdas=[0.2, 0.7], optimiser=optimiser, popsize=10, max_evals=81)
    reference = D.design(dataclasses.replace(settings), EXECUTOR)
    checkpoint = tmp_path / "run.ckpt"
    calls = []

    def interrupt(state, costs, s):
        calls.append(state.generations)
        if state.lam == 0.7 and state.generations == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        D.design(dataclasses.replace(settings), EXECUTOR, str(checkpoint), progress=interrupt)
    saved = D.load_checkpoint(checkpoint)
    assert [r["lambda"] for r in saved["done"]] == [0.2] and saved["current"].generations == 3
    np.random.seed(7)
    seen = []
    resumed = D.design(D.DesignSettings(**saved["settings"]), EXECUTOR, str(checkpoint), resume=saved,
                       progress=lambda state, costs, s: seen.append((state.lam, state.generations)))
    assert seen[0] == (0.7, 4)  # it continued: lambda 0.2 and 3 generations of 0.7 were not redone
    assert strip_times(resumed) == strip_times(reference)
    finished = D.load_checkpoint(checkpoint)
    assert finished["current"] is None and len(finished["done"]) == 2


def test_resume_from_the_command_line_with_a_larger_budget(tmp_path, monkeypatch):
    checkpoint = tmp_path / "c.ckpt"
    settings = small(max_evals=78)
    longer = D.design(dataclasses.replace(settings), EXECUTOR)

    def interrupt(state, costs, s):
        if state.evaluations >= 34:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        D.design(dataclasses.replace(settings, max_evals=34), EXECUTOR, str(checkpoint), progress=interrupt)
    assert D.load_checkpoint(checkpoint)["current"].evaluations == 34
    report = tmp_path / "r.json"
    calls = []
    real = D.evaluate_population
    monkeypatch.setattr(design_loop, "evaluate_population", lambda *a: calls.append(len(a[1])) or real(*a))
    assert DC.main(["--resume", str(checkpoint), "--max-evals", "78", "--quiet", "--report", str(report)]) == 0
    assert calls == [11, 11, 11, 11]  # from 34 to 78 evaluations, nothing redone
    resumed = json.loads(report.read_text())["results"]
    assert resumed[0]["evaluations"] == 78
    assert resumed[0]["theta"] == longer[0]["theta"]
    assert [h[:5] for h in resumed[0]["history"]] == [h[:5] for h in longer[0]["history"]]




def test_cma_restarts_from_the_best_with_twice_the_population(monkeypatch):
    def stop_after_two(self):  # as if cma's tolfun fired after 2 generations of each instance
        return "cma:tolfun" if self.es.countiter >= 2 else None

    monkeypatch.setattr(D.CMAES, "stop", stop_after_two)
    r = D.design(small(max_evals=200, restarts=2), EXECUTOR)[0]
    assert [x["popsize"] for x in r["restarts"]] == [22, 44]
    assert [x["evaluations"] for x in r["restarts"]] == [1 + 2 * 11, 1 + 2 * 11 + 2 * 22]
    assert r["stop"] == "cma:tolfun" and r["evaluations"] == 1 + 22 + 44 + 88
    none = D.design(small(max_evals=200), EXECUTOR)[0]
    assert none["restarts"] == [] and none["evaluations"] == 23


def test_warm_start_begins_at_the_table_row_and_never_ends_worse():
    settings = small(lambdas=[0.5, 0.62], warm_start=str(coeffs.PAPER_TABLE), max_evals=34)
    results = D.design(settings, EXECUTOR)
    for r, lam in zip(results, (0.5, 0.6)):  # 0.62 is not in the table: the nearest row
        row = TABLE.row(lam)
        assert r["start"]["kind"] == "warm" and r["start"]["lambda"] == lam
        assert r["start"]["theta"] == list(row.theta)
        start_cost = D.evaluate_theta(row.theta, r["lambda"], settings.sample(), settings, EXECUTOR)
        assert r["history"][0][2] == pytest.approx(start_cost["worst_j_tot_std"], abs=0)
        assert r["worst_j_tot_std"] <= start_cost["worst_j_tot_std"]


def test_sweep_chains_from_the_previous_lambda():
    results = D.design(small(lambdas=[0.3, 0.4], max_evals=23), EXECUTOR)
    assert results[0]["start"]["kind"] == "cold"
    assert results[1]["start"] == {**results[1]["start"], "kind": "chained", "lambda": 0.3}
    assert results[1]["start"]["theta"] == results[0]["theta"]


def test_progress_line_per_generation(capsys):
    settings = small(max_evals=34, time_budget=60.0)
    D.design(settings, EXECUTOR, progress=DC.progress_printer())
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 + 3  # the start, then 3 generations of 11
    for word in ("best", "median", "evals/s", "left"):
        assert word in lines[-1]


# --------------------------------------------------------------------------- validation (scenario generation)







def test_validation_adds_the_broken_then_the_costliest_understated_starts():
    settings = small(validation=60, augment=3, latest_arrival=LATEST)
    theta = TABLE.row(0.5).theta
    state, problem = _incumbent(settings, theta)
    sample_worst = float(j_tot_std(state.best_arrays[0], state.best_arrays[1], 0.5).max())
    round0, round1 = settings.validation_sample(0), settings.validation_sample(1)
    assert not np.array_equal(round0, round1)  # every round draws fresh starts
    expected, broken = _expected_choice(settings, theta, round0, sample_worst)
    assert 0 < broken.sum() < 3 < len(expected)  # the case exercises both rules
    assert D.validate_and_augment(state, settings, problem, EXECUTOR) is True
    assert state.added == [[0, k] for k in expected[:3]]
    np.testing.assert_array_equal(state.added_starts, round0[expected[:3]])
    v = D.evaluate_theta(theta, 0.5, round0, settings, EXECUTOR)
    record = state.validations[-1]
    assert record["round"] == 0 and record["added"] == expected[:3]
    assert record["broken"] == int(broken.sum()) == v["failures"]
    assert record["sample_worst_j_tot_std"] == sample_worst and record["worst_j_tot_std"] == v["worst_j_tot_std"]
    # the next round: the next fresh starts, the same rule; allowed=False only records
    expected1, _ = _expected_choice(settings, theta, round1, sample_worst)
    assert D.validate_and_augment(state, settings, problem, EXECUTOR) is bool(expected1)
    assert state.added[3:] == [[1, k] for k in expected1[:3]]
    assert D.validate_and_augment(state, settings, problem, EXECUTOR, allowed=False) is False
    assert [v["round"] for v in state.validations] == [0, 1, 2] and state.validations[2]["added"] == []
    assert len(state.added) == len(state.added_starts) == 3 + len(expected1[:3])


def test_a_validated_design_is_scored_on_the_grown_sample_and_resumes(tmp_path):
    settings = small(validation=60, validate_every=2, augment=3, max_evals=111)
    reference = D.design(dataclasses.replace(settings), EXECUTOR)
    r = reference[0]
    added = [[v["round"], k] for v in r["validations"] for k in v["added"]]
    assert added and added == r["added"] and len(added) == r["added_starts"]
    assert r["design_samples"] == 8 + len(added)
    grown = np.concatenate([settings.sample(), [settings.validation_sample(i)[k] for i, k in added]])
    again = D.evaluate_theta(r["theta"], 0.5, grown, settings, EXECUTOR)
    assert again["worst_j_tot_std"] == r["worst_j_tot_std"] and again["failures"] == r["failures"] == 0
    # the last validation (when the budget ran out) only records
    last = r["validations"][-1]
    assert last["added"] == [] and last["generation"] == r["generations"]
    assert [v["round"] for v in r["validations"]] == list(range(len(r["validations"])))
    # on all the validation rounds together, the validated design breaks the constraint less often
    # than the plain one on the same budget
    plain = D.design(dataclasses.replace(settings, validation=0), EXECUTOR)[0]
    assert plain["validations"] == [] and plain["design_samples"] == 8
    seen = np.concatenate([settings.validation_sample(i) for i in range(len(r["validations"]))])
    broken = [D.evaluate_theta(t, 0.5, seen, settings, EXECUTOR)["failures"] for t in (r["theta"], plain["theta"])]
    assert broken[0] < broken[1]
    # interrupted after the sample grew, it resumes to the same result
    checkpoint = tmp_path / "v.ckpt"
    with pytest.raises(KeyboardInterrupt):
        D.design(dataclasses.replace(settings), EXECUTOR, str(checkpoint), progress=stop_after(5))
    saved = D.load_checkpoint(checkpoint)
    assert saved["current"].added
    resumed = D.design(D.DesignSettings(**saved["settings"]), EXECUTOR, str(checkpoint), resume=saved)
    assert strip_times(resumed) == strip_times(reference)


def test_a_converged_cma_es_goes_on_when_the_sample_grows(monkeypatch):
    def stop_after_two(self):
        return "cma:tolfun" if self.es.countiter >= 2 else None

    monkeypatch.setattr(D.CMAES, "stop", stop_after_two)
    settings = small(validation=60, validate_every=5, augment=3, max_evals=300)  # 27 generations of 11
    r = D.design(settings, EXECUTOR)[0]
    grew = [x for x in r["restarts"] if x["sample_grew"]]
    assert grew and all(x["popsize"] == 11 for x in grew)  # same population; --restarts 0 is not used up
    assert not [x for x in r["restarts"] if not x["sample_grew"]]
    assert r["stop"] == "cma:tolfun" and r["validations"][-1]["added"] == []
    # the sample grows only while 2 validation periods of budget are left
    for v in r["validations"]:
        if v["added"]:
            assert (300 - v["evaluations"]) / 11 >= 10
    assert r["evaluations"] < 300 - 11
    assert r["added_starts"] == sum(len(v["added"]) for v in r["validations"])


def test_a_start_that_leaves_the_incumbent_infeasible_restarts_the_search():
    settings = small(validation=60, validate_every=2, augment=3, max_evals=200, latest_arrival=120.0)
    r = D.design(settings, EXECUTOR)[0]
    restarts = [x for x in r["restarts"] if x["reason"] == "sample grew: incumbent infeasible"]
    assert restarts and all(x["popsize"] == 11 and x["sample_grew"] for x in restarts)
    # each came right after a validation that added a start the incumbent breaks
    grown_at = {v["evaluations"] for v in r["validations"] if v["added"] and v["broken"]}
    assert {x["evaluations"] for x in restarts} <= grown_at
    assert r["feasible"] and r["failures"] == 0 and r["added_starts"] >= 3


# --------------------------------------------------------------------------- output

def test_output_table_loads_and_reproduces_its_costs(tmp_path):
    out, report, plots = tmp_path / "designed.yaml", tmp_path / "report.json", tmp_path / "plots"
    code = DC.main(["--lambda", "0.2,0.8", "--samples", "6", "--seed", "5", "--initial-radius", "12",
                   "--duration", "250", "--order", "3", "--sat-min", "-50", "--sat-max", "55",
                   "--max-evals", "30", "--output", str(out), "--report", str(report), "--quiet",
                   "--compare", str(coeffs.PAPER_TABLE), "--heldout", "10", "--plots", str(plots)])
    assert code == 0
    table = load_table(out)  # the service's loader
    assert table.series_order == 3 and table.lambdas == (0.2, 0.8)
    assert (table.lower, table.upper) == (-50.0, 55.0)
    assert table.scenario["horizon_s"] == 250.0 and table.scenario["arrival_radius_m"] == 3.0
    for key in ("source", "optimiser", "cost", "sample", "command", "date"):
        assert key in table.provenance
    rep = json.loads(report.read_text())
    settings = D.DesignSettings(**rep["settings"])
    for row, result in zip(table.rows, rep["results"]):
        assert len(row.theta) == 7
        prov = row.extra["provenance"]
        for key in ("lambda", "seed", "sample_size", "optimiser", "worst_case_j_tot_std", "date", "scenario"):
            assert key in prov
        assert prov["seed"] == 5 and prov["sample_size"] == 6
        again = D.evaluate_theta(row.theta, row.lam, settings.sample(), settings, EXECUTOR)
        assert again["worst_j_tot_std"] == result["worst_j_tot_std"]  # exactly: theta round-trips
        assert result["heldout"]["samples"] == 10 and result["compare"]["sample"]["samples"] == 6
        assert result["failures"] == 0 and result["max_t_reach_s"] < 250.0
    if importlib.util.find_spec("matplotlib") is not None:  # extra 'plot'
        assert (plots / "pareto.png").stat().st_size > 10_000 and (plots / "actions.png").exists()


def test_an_extended_law_design_writes_schema_3_and_its_costs_are_the_flown_laws(tmp_path):
    """--rate-order/--surge-order/--hold: the table loads with the shape, each row's worst case is
    what homing-eval's closed loop (simulate with table.law) gives on the sample, and the start
    from Table B.8 is its row with zero extra series."""
    out, report = tmp_path / "extended.yaml", tmp_path / "report.json"
    code = DC.main(["--lambda", "0.5", "--samples", "4", "--seed", "5", "--initial-radius", "12", "--duration", "250",
                   "--rate-order", "2", "--surge-order", "1", "--hold", "0.5", "--warm-start", str(coeffs.PAPER_TABLE),
                   "--max-evals", "30", "--output", str(out), "--report", str(report), "--quiet",
                   "--compare", str(coeffs.PAPER_TABLE)])
    assert code == 0
    table = load_table(out)
    assert table.shape == LawShape(rate_order=2, surge_order=1, hold_s=0.5)
    row = table.row(0.5)
    assert len(row.theta) == 11 and len(row.rate_theta) == 5 and len(row.surge_theta) == 3
    rep = json.loads(report.read_text())
    result = rep["results"][0]
    assert result["start"]["theta"] == [*load_table(coeffs.PAPER_TABLE).row(0.5).theta, *[0.0] * 8]
    settings = D.DesignSettings(**rep["settings"])
    flown = [simulate(table.law(0.5), dataclasses.replace(settings.scenario(), x0=tuple(x0)), 0.5).j_tot_std
             for x0 in settings.sample()]
    assert max(flown) == pytest.approx(result["worst_j_tot_std"], rel=1e-9)
    assert result["compare"]["theta"] == list(load_table(coeffs.PAPER_TABLE).row(0.5).theta)
    assert "rate_theta" not in result["compare"]  # B.8 is the paper's law
    # warm from the extended table itself: its own series are the start
    again = DC.main(["--lambda", "0.5", "--samples", "4", "--seed", "5", "--initial-radius", "12", "--duration", "250",
                    "--rate-order", "2", "--surge-order", "1", "--hold", "0.5", "--warm-start", str(out),
                    "--max-evals", "14", "--quiet", "--report", str(report)])
    assert again == 0
    assert json.loads(report.read_text())["results"][0]["start"]["theta"] == list(table.vector(0.5))


@pytest.mark.parametrize("args, fragment", [
    (["--lambda", "0.5", "--max-evals", "5", "--rate-order", "2", "--predictions"], "paper's law only"),
    (["--lambda", "0.5", "--max-evals", "5", "--hold", "9"], "hold_s must be in"),
    (["--lambda", "0.5", "--max-evals", "5", "--hold", "0.25"], "--hold 0.25 is not a whole number"),
    (["--lambda", "0.5", "--max-evals", "5", "--surge-order", "-1"], "surge_order must be"),
    (["--lambda", "0.5"], "budget"),
    (["--lambda", "1.5", "--max-evals", "5"], "--lambda"),
    (["--sat-min", "60", "--sat-max", "-60", "--max-evals", "5"], "--sat-min"),
    (["--max-evals", "5", "--warm-start", "/no/such.yaml"], "/no/such.yaml"),
    (["--max-evals", "0"], "--max-evals"),
    (["--resume", "/no/such.ckpt"], "/no/such.ckpt: No such file or directory"),
    (["--max-evals", "40", "--optimiser", "ga", "--popsize", "50"], "--max-evals 40 is less than"),
    (["--max-evals", "5", "--failed-side", "bow"], "--failed-side"),
    (["--max-evals", "5", "--validation", "-3"], "--validation"),
    (["--max-evals", "5", "--validation", "10", "--validation-seed", "1"], "--validation-seed"),
    (["--max-evals", "5", "--validation", "10", "--heldout", "10", "--heldout-seed", "3"], "not held out"),
])
def test_bad_arguments_exit_2_with_one_line(args, fragment, capsys):
    with pytest.raises(SystemExit) as exit_info:
        DC.main(args)
    assert exit_info.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Errno" not in lines[0]


def test_without_cma_one_line_names_the_extra_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "cma", None)  # as after pip install ".[plot]": no cma
    with pytest.raises(SystemExit) as exit_info:
        DC.main(["--lambda", "0.5", "--max-evals", "5"])
    assert exit_info.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "pip install 'auv-ftc-homing[design]'" in lines[0] and "--optimiser ga" in lines[0]


def test_ga_keeps_a_small_evaluation_budget_and_says_where_it_wrote(tmp_path, capsys):
    report, table = tmp_path / "r.json", tmp_path / "t.yaml"
    code = DC.main(["--lambda", "0.5", "--optimiser", "ga", "--max-evals", "40", "--samples", "3", "--duration", "300",
                   "--initial-radius", "12", "--quiet", "--report", str(report), "--output", str(table)])
    assert code == 0
    (result,) = json.loads(report.read_text())["results"]
    assert (result["evaluations"], result["stop"]) == (40, "max-evals")  # the start + a population of 39
    err = capsys.readouterr().err
    assert f"wrote the report {report}" in err and f"wrote the coefficient table {table}" in err
    assert table.exists()


# --------------------------------------------------------------------------- executors

def test_chunks_cover_every_trajectory_once():
    for count, chunks in ((0, 3), (1, 4), (10, 3), (1100, 2), (7, 7)):
        bounds = chunk_bounds(count, chunks)
        assert bounds[0][0] == 0 and bounds[-1][1] == count
        assert all(a[1] == b[0] for a, b in zip(bounds, bounds[1:]))










def test_checkpoint_is_written_atomically(tmp_path, monkeypatch):
    path = tmp_path / "x.ckpt"
    D.save_checkpoint(path, {"format": D.CHECKPOINT_FORMAT, "n": 1})

    def broken_dump(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(pickle, "dump", broken_dump)
    with pytest.raises(OSError):
        D.save_checkpoint(path, {"format": D.CHECKPOINT_FORMAT, "n": 2})
    monkeypatch.undo()
    assert D.load_checkpoint(path)["n"] == 1  # the previous checkpoint survives


def test_a_table_that_does_not_load_is_never_written(tmp_path):
    from firmware_py.coefficients import CoefficientFileError
    from sim_bridge.table_writer import write_table
    path = tmp_path / "t.yaml"
    path.write_text("kept\n")
    with pytest.raises(CoefficientFileError, match="t.yaml"):
        write_table(path, {"schema": "homing-coefficients/1", "rows": []})
    assert path.read_text() == "kept\n" and [p.name for p in tmp_path.iterdir()] == ["t.yaml"]  # no temporaries


@pytest.mark.parametrize("optimiser", ["cmaes", "ga"])
def test_a_checkpoint_from_before_the_package_split_resumes(tmp_path, optimiser):
    """sim_bridge/design.py (one module) pickled its classes as sim_bridge.design.<name>: still loadable."""
    from sim_bridge.design.checkpoint import MOVED_CLASSES
    settings = small(optimiser=optimiser, popsize=10, max_evals=81)
    checkpoint = tmp_path / "new.ckpt"
    with pytest.raises(KeyboardInterrupt):
        D.design(dataclasses.replace(settings), EXECUTOR, str(checkpoint), progress=stop_after(3))
    data = pickle.dumps(D.load_checkpoint(checkpoint), protocol=2)  # protocol 2: classes as "c<module>\n<name>\n"
    for (old_module, name), (module, _) in MOVED_CLASSES.items():
        data = data.replace(f"c{module}\n{name}\n".encode(), f"c{old_module}\n{name}\n".encode())
    assert b"csim_bridge.design." not in data and b"csim_bridge.design\nLambdaState\n" in data
    old = tmp_path / "old.ckpt"
    old.write_bytes(data)
    saved = D.load_checkpoint(old)
    assert type(saved["current"]) is D.LambdaState and saved["current"].generations == 3
    resumed = D.design(D.DesignSettings(**saved["settings"]), EXECUTOR, resume=saved)
    assert strip_times(resumed) == strip_times(D.design(dataclasses.replace(settings), EXECUTOR))
