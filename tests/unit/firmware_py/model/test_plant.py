"""The one plant model (firmware_py.model.plant) beyond what the evaluator tests cover: the sea's
current, constant or varying as a first-order Gauss-Markov process, seeded."""

from __future__ import annotations

import math
import statistics

import pytest

from firmware_py.model.plant import Plant, Scenario
from sim_bridge.world.sea_current import CurrentModel, CurrentVariation


def series(model: CurrentModel, n: int) -> list[tuple[float, float]]:
    return [model.next() for _ in range(n)]


def autocorrelation(values: list[float], lag: int) -> float:
    mean = statistics.fmean(values)
    dev = [v - mean for v in values]
    return sum(a * b for a, b in zip(dev, dev[lag:])) / sum(d * d for d in dev)


def test_a_constant_current_is_the_mean_every_step():
    assert series(CurrentModel((0.03, -0.05), None, 0.1), 5) == [(0.03, -0.05)] * 5


def test_gauss_markov_current_has_its_mean_spread_and_correlation_time():
    dt, tau = 1.0, 120.0
    model = CurrentModel((0.0, -0.0596), CurrentVariation(0.01, math.radians(20.0), tau, seed=3), dt)
    samples = series(model, 400_000)
    speeds = [math.hypot(n, e) for n, e in samples]
    bearings = [math.atan2(e, n) for n, e in samples]
    assert statistics.fmean(speeds) == pytest.approx(0.0596, abs=5e-4)
    assert statistics.pstdev(speeds) == pytest.approx(0.01, rel=0.05)
    assert statistics.fmean(bearings) == pytest.approx(-math.pi / 2, abs=0.01)
    assert statistics.pstdev(bearings) == pytest.approx(math.radians(20.0), rel=0.05)
    lag = int(tau / dt)
    assert autocorrelation(speeds, lag) == pytest.approx(math.exp(-1.0), abs=0.05)  # e^-1 at one tau
    assert autocorrelation(speeds, 1) == pytest.approx(math.exp(-dt / tau), abs=0.01)


def test_the_variation_is_seeded():
    v = CurrentVariation(0.02, 0.3, 60.0, seed=7)
    assert series(CurrentModel((0.05, 0.0), v, 0.1), 50) == series(CurrentModel((0.05, 0.0), v, 0.1), 50)
    other = CurrentVariation(0.02, 0.3, 60.0, seed=8)
    assert series(CurrentModel((0.05, 0.0), v, 0.1), 50) != series(CurrentModel((0.05, 0.0), other, 0.1), 50)


def test_the_plant_drifts_with_the_varying_current_and_records_it():
    variation = CurrentVariation(0.02, 0.5, 30.0, seed=1)
    plant = Plant(Scenario(x0=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), duration=60.0, current=(0.05, 0.0),
                           current_variation=variation))
    samples = [plant.step() for _ in range(600)]
    drift_n = sum(s.current_n_mps for s in samples) * 0.1
    drift_e = sum(s.current_e_mps for s in samples) * 0.1
    assert plant.state[0] == pytest.approx(drift_n, abs=1e-9) and plant.state[1] == pytest.approx(drift_e, abs=1e-9)
    assert len({(s.current_n_mps, s.current_e_mps) for s in samples}) == len(samples)  # it moves every step


def test_bad_variation_is_refused_and_the_batch_evaluator_says_it_takes_a_constant_current():
    with pytest.raises(ValueError, match="correlation time"):
        CurrentVariation(0.01, 0.1, 0.0)
    with pytest.raises(ValueError, match="magnitude_sigma_mps"):
        CurrentVariation(float("nan"), 0.1, 10.0)
    from sim_bridge.eval.batch import evaluate_batch
    with pytest.raises(ValueError, match="constant current"):
        evaluate_batch(None, [1.0, 0.0, 0.0], Scenario(current_variation=CurrentVariation(0.01, 0.1, 10.0)))
