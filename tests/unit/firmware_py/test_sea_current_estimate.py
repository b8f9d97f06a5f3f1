"""The online current estimate (firmware_py.sea_current_estimate) from a real plant and its
sensors: known currents, noise, lost fixes and outliers, dropouts, a current that changes,
velocities that are unknown."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw
from firmware_py.model.plant import Plant, Scenario
from firmware_py.sea_current_estimate import CurrentEstimator
from sim_bridge.world.sea_current import CurrentVariation
from sim_bridge.world.sensors import SENSOR_PRESETS, NavigationSensors, SensorSpec

V_F = 0.0662
LAW = FourierLaw(load_table(default_table_path()).row(0.5).theta)


def fly(current, seconds, sensors: SensorSpec, seed=1, variation=None, blind=None, dropout=None, tau=None):
    """The estimates at each step of a homing run from 90 m, the true current beside each."""
    plant = Plant(Scenario(x0=(90.0, 10.0, 2.0, 0.0, 0.0, 0.0), duration=seconds, current=current,
                           current_variation=variation))
    sensing = NavigationSensors(sensors, 0.1, seed)
    estimator = CurrentEstimator() if tau is None else CurrentEstimator(tau)  # FTC_CUR_TAU's default
    out = []
    while not plant.done:
        t = plant.t_s
        x, y, psi, u, v, _ = sensing.measure(plant.index, plant.state)
        if blind is not None and blind[0] <= t < blind[1]:
            u = v = float("nan")
        in_dropout = dropout is not None and dropout[0] <= t < dropout[1]
        estimate = None if in_dropout else estimator.update(t, None if x != x else (x, y), psi, u, v)
        state = plant.state
        plant.command(LAW.command(state[0], state[1], state[2], 0.0, 0.0), 0.0)
        sample = plant.step()
        out.append((t, estimate, (sample.current_n_mps, sample.current_e_mps)))
    return estimator, out


def error(estimate, truth) -> float:
    return math.hypot(estimate.north_mps - truth[0], estimate.east_mps - truth[1])


@pytest.mark.parametrize("fraction, bearing_deg", [(0.5, -90.0), (0.9, 30.0), (0.9, 180.0)])
def test_converges_within_two_minutes_on_noisy_fixes(fraction, bearing_deg):
    c = (fraction * V_F * math.cos(math.radians(bearing_deg)), fraction * V_F * math.sin(math.radians(bearing_deg)))
    noisy = SensorSpec(fix_rate_hz=5.0, fix_noise_m=1.5, velocity_noise_mps=0.01, heading_noise_rad=0.02)
    _, out = fly(c, 300.0, noisy)
    at_2_min = [e for t, e, _ in out if 120.0 <= t]
    assert all(error(e, c) < 0.01 for e in at_2_min)  # within 1 cm/s from 2 min on
    last = out[-1][1]
    assert last.sigma_mps < 0.01 and error(last, c) < 3.0 * last.sigma_mps + 0.002  # an honest uncertainty


def test_acoustic_fixes_with_lost_fixes_and_outliers():
    """One fix a second with 3 m of noise says less: 1.5 cm/s from 3 minutes on, and the
    uncertainty says so (a heading bias would bias any estimate of this kind: left out)."""
    c = (0.0, -0.9 * V_F)
    acoustic = replace(SENSOR_PRESETS["acoustic"], heading_bias_rad=0.0)
    estimator, out = fly(c, 600.0, acoustic, seed=4)
    assert estimator.outliers >= 5  # the 25 m outliers (2 % of the fixes) are left out
    late = [e for t, e, _ in out if t >= 180.0]
    assert all(error(e, c) < 0.015 for e in late)
    assert all(error(e, c) < 3.0 * math.sqrt(2.0) * e.sigma_mps for e in late)


def test_a_changing_current_is_followed():
    """A current that wanders (0.5 cm/s and 15 deg, over 10 minutes), followed with FTC_CUR_TAU = 30 s on
    good fixes (the default 120 s averages longer: steadier on poor fixes, later on a changing current)."""
    variation = CurrentVariation(0.005, math.radians(15.0), 600.0, seed=2)
    _, out = fly((0.03, -0.02), 1200.0, SensorSpec(fix_rate_hz=5.0, fix_noise_m=1.0), variation=variation, tau=30.0)
    errors = sorted(error(e, truth) for t, e, truth in out if t >= 180.0)
    assert errors[int(0.9 * len(errors))] < 0.01 and errors[-1] < 0.015  # 90 % of the time within 1 cm/s of it


def test_unknown_velocities_keep_the_last_estimate_and_say_so():
    c = (0.02, 0.03)
    estimator, out = fly(c, 400.0, SensorSpec(fix_rate_hz=5.0, fix_noise_m=1.0), blind=(200.0, 400.0))
    before = next(e for t, e, _ in out if t >= 199.9)
    blind = [e for t, e, _ in out if 200.0 <= t < 400.0]
    assert before.velocities_known and error(before, c) < 0.01
    assert all(not e.velocities_known and (e.north_mps, e.east_mps) == (before.north_mps, before.east_mps) for e in blind)


def test_a_dropout_restarts_the_fit_and_it_converges_again():
    c = (-0.04, 0.0)
    _, out = fly(c, 600.0, SensorSpec(fix_rate_hz=5.0, fix_noise_m=1.0), dropout=(200.0, 210.0))
    after = [e for t, e, _ in out if t >= 340.0 and e is not None]
    assert after and all(error(e, c) < 0.01 for e in after)


def test_still_water_is_zero():
    _, out = fly((0.0, 0.0), 300.0, SENSOR_PRESETS["ideal"])
    assert error(out[-1][1], (0.0, 0.0)) < 1e-6


def test_a_fix_older_than_the_fit_starts_it_afresh_instead_of_overflowing():
    """Found by the fuzz test: a sample an hour older than the last fix (another source's clock)
    made the fit's decay exp(+t/tau) overflow. Now it restarts the fit, and it learns again."""
    est = CurrentEstimator(time_constant_s=5.0)
    for k in range(40):
        est.update(5000.0 + k, (0.05 * k, 0.0), 0.0, 0.0, 0.0)  # still in the water, drifting north 5 cm/s
    assert est.estimate().north_mps == pytest.approx(0.05, abs=1e-9)
    est.update(1.0, (0.0, 0.0), 0.0, 0.0, 0.0)  # 5000 s back
    assert est.north.s0 == pytest.approx(1.0)  # only the new fix is in the fit
    for k in range(1, 40):
        est.update(1.0 + k, (-0.02 * k, 0.0), 0.0, 0.0, 0.0)
    assert est.estimate().north_mps == pytest.approx(-0.02, abs=1e-9)


def test_the_prediction_handed_to_add_is_the_one_add_would_work_out(monkeypatch):
    """The outlier test's predictions are reused by the fit (to save a second line fit per axis): the
    estimates are those of a fit that works every prediction out afresh, to the bit, over a noisy
    stream with outliers, gaps, lost velocities and time going back."""
    import random

    from firmware_py import sea_current_estimate as S

    def stream(seed):
        rng = random.Random(seed)
        t, x, y = 0.0, 50.0, 20.0
        for _ in range(6000):
            t += 0.1 if rng.random() > 0.01 else rng.uniform(-5.0, 30.0)
            x, y = x + rng.gauss(0, 0.05), y + rng.gauss(0, 0.05)
            outlier = rng.gauss(0, 30) if rng.random() < 0.02 else rng.gauss(0, 1)
            fix = None if rng.random() < 0.3 else (x + outlier, y + rng.gauss(0, 1))
            yield t, fix, rng.uniform(-3, 3), None if rng.random() < 0.005 else rng.uniform(-0.3, 0.3), 0.01

    for seed in range(3):
        reused = [repr(e) for e in map(lambda s, est=S.CurrentEstimator(60.0): est.update(*s), stream(seed))]
        add = S._AxisFit.add
        with monkeypatch.context() as m:
            m.setattr(S._AxisFit, "add", lambda self, t, y, predicted=False: add(self, t, y))  # always afresh
            afresh = [repr(e) for e in map(lambda s, est=S.CurrentEstimator(60.0): est.update(*s), stream(seed))]
        assert reused == afresh and len(set(reused)) > 100
