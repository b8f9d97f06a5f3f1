"""The battery-aware coefficient policy (pure logic, time injected)."""

import math

import pytest

from firmware_py.law import fourier_series
from firmware_py.policy import (
    CoefficientBlend,
    CoefficientPolicy,
    PolicySettings,
    SetPrediction,
    usable_energy,
)

DIST = (0.0, 50.0, 100.0)
# Fast and hungry, medium, slow and frugal: reach times (s) from 0/50/100 m and powers (W).
FAST = SetPrediction(0.05, DIST, (0.0, 560.0, 1110.0), homing_power_w=30.5, wait_power_w=29.0, hold_power_w=26.2)
MID = SetPrediction(0.50, DIST, (0.0, 570.0, 1120.0), homing_power_w=29.0, wait_power_w=28.0, hold_power_w=26.2)
SLOW = SetPrediction(0.95, DIST, (0.0, 650.0, 1290.0), homing_power_w=27.8, wait_power_w=27.2, hold_power_w=26.1)
SETS = (FAST, MID, SLOW)


def need(p, d, t_left, hold=False):
    return p.energy_needed(d, t_left, hold)[1]


def policy(initial_lambda=None, **kw):
    kw = {"reserve_j": 1000.0, "hysteresis_j": 300.0, "min_dwell_s": 20.0, **kw}
    return CoefficientPolicy(SETS, PolicySettings(**kw), initial_lambda)


def test_prediction_interpolates_and_extrapolates():
    assert FAST.time_to_reach(75.0) == pytest.approx(835.0)
    assert FAST.time_to_reach(150.0) == pytest.approx(1110.0 + 50 * 550 / 50)
    assert FAST.time_to_reach(-5.0) == 0.0
    reach, energy = FAST.energy_needed(100.0, 1600.0, hold=False)
    assert reach == 1110.0 and energy == pytest.approx(1110 * 30.5 + 490 * 29.0)
    assert FAST.energy_needed(100.0, 1600.0, hold=True)[1] == pytest.approx(1110 * 30.5 + 490 * 26.2)
    # Time runs out before it gets there: only the homing part until T_f counts.
    assert FAST.energy_needed(100.0, 600.0, hold=False)[1] == pytest.approx(600 * 30.5)


def test_ample_energy_keeps_the_fastest_set():
    p = policy(initial_lambda=0.95)
    d = p.update(0.0, 1e6, 100.0, 1600.0)
    assert d.lam == 0.05 and d.fits and d.changed
    assert p.update(100.0, 1e6, 90.0, 1500.0).lam == 0.05


@pytest.mark.parametrize("energy, expected", [(49_500.0, 0.05), (47_500.0, 0.50), (46_000.0, 0.95)])
def test_fastest_set_that_fits_after_the_reserve(energy, expected):
    p = policy(hysteresis_j=0.0, initial_lambda=0.95)
    d = p.update(0.0, energy, 100.0, 1600.0)
    assert d.lam == expected and d.fits
    assert d.predicted_need_j + 1000.0 <= energy


def test_reserve_is_respected():
    e = need(FAST, 100.0, 1600.0) + 500.0  # fits with no reserve, not with 1000 J
    assert policy(reserve_j=0.0, hysteresis_j=0.0).update(0.0, e, 100.0, 1600.0).lam == 0.05
    assert policy(reserve_j=1000.0, hysteresis_j=0.0).update(0.0, e, 100.0, 1600.0).lam != 0.05


def test_nothing_fits_takes_the_set_that_ends_closest_at_t_f_and_says_so():
    """30 kJ from 100 m over 1600 s: no set can reach and wait (the hotel load alone is 41.6 kJ).
    Each runs dry on the way; the middle one gets farthest before it does."""
    p = policy(initial_lambda=0.95)
    d = p.update(0.0, 30_000.0, 100.0, 1600.0)
    finals = {q.lam: q.distance_at_horizon(100.0, 1600.0, 30_000.0, False) for q in p.predictions}
    assert d.fits is False and "closest" in d.reason and not d.coast
    assert d.predicted_final_m == min(finals.values()) == finals[d.lam]
    assert d.lam == 0.50 and finals[0.50] < finals[0.95]  # the most economical set would end farther out
    assert d.arrival_energy_j is None  # it does not arrive


def test_hysteresis_a_faster_set_must_fit_with_a_margin():
    p = policy(hysteresis_j=300.0, initial_lambda=0.95, min_dwell_s=0.0)
    e_fast = need(FAST, 100.0, 1600.0) + 1000.0  # fits exactly, without the margin
    d = p.update(0.0, e_fast + 100.0, 100.0, 1600.0)
    assert d.lam != 0.05
    assert p.update(1.0, e_fast + 400.0, 100.0, 1600.0).lam == 0.05
    # ... and once chosen it is kept while it fits without the margin (no flapping at the edge)
    assert p.update(2.0, e_fast + 10.0, 100.0, 1600.0).lam == 0.05


def test_dwell_defers_a_change():
    p = policy(min_dwell_s=20.0, initial_lambda=0.95)
    assert p.update(0.0, 1e6, 100.0, 1600.0).changed  # -> 0.05
    d = p.update(5.0, 46_500.0, 100.0, 1595.0)  # 0.05 no longer fits, but only 5 s after the change
    assert d.lam == 0.05 and not d.changed and "dwell" in d.reason
    d = p.update(21.0, 46_500.0, 100.0, 1579.0)
    assert d.lam != 0.05 and d.changed


@pytest.mark.parametrize("energy", [float("nan"), -1.0, -500.0, None, float("inf") * 0])
def test_nonsense_battery_figures_keep_the_set_and_do_not_pretend(energy):
    p = policy(initial_lambda=0.50)
    d = p.update(0.0, energy, 100.0, 1600.0)
    assert d.lam == 0.50 and d.fits is None and not d.changed and d.predicted_need_j is None


def test_usable_energy_from_battery_reports():
    assert usable_energy(0.5, None, 46_000.0) == 23_000.0
    assert usable_energy(None, 6_000.0, 46_000.0) == 40_000.0
    assert usable_energy(-0.01, 6_000.0, 46_000.0) == 40_000.0  # -1 % means unknown: use consumed
    assert usable_energy(None, 50_000.0, 46_000.0) == 0.0
    for bad in (float("nan"), -1.0, float("inf")):
        assert usable_energy(bad, bad, 46_000.0) is None
    assert usable_energy(0.5, 10.0, float("nan")) is None


def test_blend_has_no_step_in_the_command():
    theta_a = (100.53, 29.09, -12.70, -8.38, 4.05, 3.68, 5.24, 3.48, -6.56, -2.62, -3.14)
    theta_b = (94.75, 29.25, -17.99, -13.89, 7.20, 0.99, 16.53, 2.53, -4.73, -5.39, -8.87)
    blend = CoefficientBlend(theta_a, duration_s=5.0)
    alpha = 1.3
    before = fourier_series(alpha, blend.theta(9.9))
    blend.retarget(10.0, theta_b)
    commands = [fourier_series(alpha, blend.theta(10.0 + 0.1 * k)) for k in range(60)]
    assert commands[0] == pytest.approx(before)
    full_step = abs(fourier_series(alpha, theta_b) - fourier_series(alpha, theta_a))
    assert full_step > 5.0
    assert max(abs(b - a) for a, b in zip(commands, commands[1:])) <= full_step / 50 + 1e-9
    assert commands[-1] == pytest.approx(fourier_series(alpha, theta_b))
    # Retargeting mid-blend starts from where the blend is, not from either end.
    blend.retarget(20.0, theta_a)
    mid = blend.theta(22.5)
    blend.retarget(22.5, theta_b)
    assert blend.theta(22.5) == pytest.approx(mid)


def test_bad_predictions_are_rejected():
    with pytest.raises(ValueError, match="increase"):
        SetPrediction(0.1, (0.0, 50.0, 40.0), (0, 1, 2), 30, 29, 26)
    with pytest.raises(ValueError, match="homing_power_w"):
        SetPrediction(0.1, DIST, (0, 1, 2), math.nan, 29, 26)
    with pytest.raises(ValueError):
        CoefficientPolicy([])


def test_predictions_are_generated_loaded_and_validated(tmp_path):
    import yaml

    from coeffs import PAPER_TABLE
    from firmware_py.coefficients import CoefficientFileError, load_table
    from sim_bridge.cli import predictions

    document = yaml.safe_load(PAPER_TABLE.read_text())
    document["rows"] = document["rows"][:1] + document["rows"][-1:]  # 0.05 and 0.95
    path = tmp_path / "two.yaml"
    path.write_text("# header kept\n" + yaml.safe_dump(document, sort_keys=False))
    assert predictions.main([str(path), "--distances", "10,30", "--headings", "2", "--currents", "-1,0,1",
                             "--horizon", "2500"]) == 0
    assert path.read_text().startswith("# header kept\n")
    table = load_table(path)
    fast, slow = table.predictions
    for p in (fast, slow):  # under current: a head current (along < 0) slows it, a following one speeds it up
        e = p.current
        assert e.distances_m == (3.0, 10.0, 30.0) and e.along_mps == pytest.approx((-0.0662, 0.0, 0.0662))
        head, still, follow = (e.reach(30.0, a, 0.0)[0] for a in e.along_mps)
        assert still == pytest.approx(p.reach_time_s[2]) and head > still > follow
        assert e.reach(30.0, 0.0, 0.0)[1] > e.reach(10.0, 0.0, 0.0)[1] > 0.0
        assert e.hold_power(0.0) == pytest.approx(p.hold_power_w) and e.hold_power(0.0662) >= e.hold_power(0.0)
    for p in (fast, slow):
        assert p.distances_m == (3.0, 10.0, 30.0)
        assert p.reach_time_s[0] == 0.0 < p.reach_time_s[1] < p.reach_time_s[2]
        assert p.homing_power_w > 26.0  # hotel load plus the thruster
        assert 26.0 <= p.hold_power_w < p.wait_power_w  # holding saves energy
    assert fast.homing_power_w > slow.homing_power_w
    assert table.predictions[0].lam == 0.05 and table.row(0.95).prediction is slow

    bad = yaml.safe_load(path.read_text())
    bad["rows"][1]["prediction"]["hold_power_w"] = "lots"
    bad_path = tmp_path / "bad.yaml"
    bad_path.write_text(yaml.safe_dump(bad))
    with pytest.raises(CoefficientFileError, match=r"rows\[1\] \(lambda=0.95\)\.prediction\.hold_power_w"):
        load_table(bad_path)
    partial = yaml.safe_load(path.read_text())
    del partial["rows"][0]["prediction"]
    partial_path = tmp_path / "partial.yaml"
    partial_path.write_text(yaml.safe_dump(partial))
    assert load_table(partial_path).predictions == ()  # all rows or none
    assert len(load_table(PAPER_TABLE).predictions) == 19  # the shipped table has them


def test_the_nothing_fits_verdict_does_not_flap_on_a_stepping_battery_figure():
    edge = need(SLOW, 100.0, 1600.0) + 1000.0  # the slow set fits exactly here (reserve 1000 J)
    wobble = [edge + (250.0 if k % 2 else 50.0) for k in range(10)]  # above the edge, within the margin
    p = policy(hysteresis_j=300.0, min_dwell_s=0.0, initial_lambda=0.95)
    assert [p.update(float(k), e, 100.0, 1600.0).fits for k, e in enumerate(wobble)] == [True] * 10
    p = policy(hysteresis_j=300.0, min_dwell_s=0.0, initial_lambda=0.95)
    assert p.update(0.0, edge - 150.0, 100.0, 1600.0).fits is False
    # back above the need, but not by the margin: still short, no "fits again" every other second
    assert [p.update(1.0 + k, e, 100.0, 1600.0).fits for k, e in enumerate(wobble)] == [False] * 10
    assert p.update(20.0, edge + 350.0, 100.0, 1600.0).fits is True


def test_the_policy_defaults_are_its_parameters_defaults():
    """One source: the ParamDefs. A default written again in PolicySettings, CoefficientPolicy,
    CoefficientBlend or AdaptiveFourierLaw that drifts from them fails here."""
    from coeffs import PAPER_TABLE
    from firmware_py.adaptive import AdaptiveFourierLaw
    from firmware_py.coefficients import load_table
    from firmware_py.params import ParamStore
    from firmware_py.service.param_registry import registry

    declared = PolicySettings.from_params(ParamStore(registry()))
    assert PolicySettings() == declared
    assert (declared.reserve_j, declared.hysteresis_j, declared.min_dwell_s, declared.blend_s) == \
        (2000.0, 500.0, 30.0, 5.0)  # as README's parameter table says
    default_policy = CoefficientPolicy(SETS)
    assert (default_policy.reserve_j, default_policy.hysteresis_j, default_policy.min_dwell_s) == \
        (declared.reserve_j, declared.hysteresis_j, declared.min_dwell_s)
    law = AdaptiveFourierLaw(load_table(PAPER_TABLE), "starboard")
    assert law.settings == declared and law.blend.duration_s == declared.blend_s
    assert law.policy.reserve_j == declared.reserve_j
