"""Round a fence the battery policy takes only sets that hold their line across the current
(firmware_py.policy.CoefficientPolicy.allowed): the avoidance study's one collision with energy left
was the policy's lambda 0.95, which the dsor vehicle cannot hold against 0.5 v_f round the channel."""

import math

import pytest

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.planner import COAST, Outlook
from firmware_py.policy import CoefficientPolicy, PolicySettings

V_F = 0.0662  # m/s, the paper's v_f: the predictions' current grid is in steps of v_f / 4
TABLE = load_table(default_table_path())
PREDICTIONS = [row.prediction for row in TABLE.rows]
ACROSS_HALF = (0.0, 0.5 * V_F)  # 0.5 v_f across the line of sight


def policy(initial_lambda=0.5, **settings):
    return CoefficientPolicy(PREDICTIONS, PolicySettings(**settings), initial_lambda)


def test_how_hard_a_cross_current_each_set_holds_against_comes_from_its_predictions():
    holds = {row.lam: row.prediction.current.holds_across_mps() for row in TABLE.rows}
    # Table B.8's two most economical rows do not reach the point across v_f; the others do.
    assert holds[0.9] == pytest.approx(0.75 * V_F) and holds[0.95] == pytest.approx(0.75 * V_F)
    assert all(holds[lam] == pytest.approx(V_F) for lam in holds if lam <= 0.85)


def test_round_a_fence_the_sets_that_cannot_hold_twice_the_current_are_left_out():
    p = policy()
    every = {q.lam for q in PREDICTIONS}
    assert {q.lam for q in p.allowed(ACROSS_HALF, fenced=True)} == every - {0.9, 0.95}
    assert {q.lam for q in p.allowed(ACROSS_HALF, fenced=False)} == every  # open water: any set
    assert {q.lam for q in p.allowed(None, fenced=True)} == every  # the current unknown: any set
    assert {q.lam for q in p.allowed((0.0, 0.3 * V_F), fenced=True)} == every  # 0.6 v_f: all hold 0.75
    assert {q.lam for q in policy(cross_current_k=0.0).allowed(ACROSS_HALF, fenced=True)} == every
    # Stronger than any set holds: the strongest, never none.
    assert {q.lam for q in p.allowed((-0.9 * V_F, 0.0), fenced=True)} == every - {0.9, 0.95}


@pytest.mark.parametrize("energy_j", [60_000.0, 100_000.0])
def test_short_of_energy_round_a_fence_the_policy_takes_no_set_that_drifts(energy_j):
    open_water = policy().update(0.0, energy_j, 100.0, 4000.0, True, ACROSS_HALF)
    fenced = policy().update(0.0, energy_j, 100.0, 4000.0, True, ACROSS_HALF, None, True)
    assert open_water.lam == 0.95  # what the study's flight chose: the most economical
    assert fenced.lam == 0.85 and not fenced.fits  # the most economical of the sets that hold


def test_a_set_in_force_that_cannot_hold_is_left_at_once_dwell_or_no():
    p = policy(initial_lambda=0.5, min_dwell_s=60.0)
    assert p.update(0.0, 80_000.0, 100.0, 4000.0, True, ACROSS_HALF).lam == 0.95  # no fence yet
    kept = p.update(10.0, 80_000.0, 100.0, 4000.0, True, (0.0, 0.0), None, False)
    assert kept.lam == 0.95 and not kept.changed
    # A fence comes into force 20 s after the last change, inside the 60 s dwell.
    d = p.update(20.0, 80_000.0, 100.0, 4000.0, True, ACROSS_HALF, None, True)
    assert d.changed and d.lam == 0.85 and "cannot hold its line" in d.reason
    # Inside the dwell again, it does not go back to a barred set when the fence stays.
    assert p.update(30.0, 80_000.0, 100.0, 4000.0, True, ACROSS_HALF, None, True).lam == 0.85


def test_the_rollouts_cannot_bring_back_a_set_that_drifts():
    finals = {q.lam: 40.0 for q in PREDICTIONS}
    finals.update({0.95: 5.0, 0.9: 5.0, 0.5: 20.0, COAST: 60.0})  # the predictions' own choice is 0.85
    outlook = Outlook(0.0, finals, 1)
    unfenced = policy().update(0.0, 80_000.0, 100.0, 4000.0, True, ACROSS_HALF, outlook)
    fenced = policy().update(0.0, 80_000.0, 100.0, 4000.0, True, ACROSS_HALF, outlook, True)
    assert unfenced.lam in (0.9, 0.95)
    assert fenced.lam == 0.5 and fenced.predicted_final_m == 20.0 and fenced.reason.startswith("rollouts")


def test_the_pickup_survey_ranks_by_the_sets_the_policy_may_take():
    p = policy()
    # 0.9 v_f across: only the strongest sets reach; judged by them the vehicle gets closer, not farther.
    across = (0.0, 0.9 * V_F)
    fenced = p.closest_at_horizon(100.0, 4000.0, 60_000.0, True, across, fenced=True)
    unfenced = p.closest_at_horizon(100.0, 4000.0, 60_000.0, True, across, fenced=False)
    assert math.isfinite(fenced) and fenced >= unfenced


def test_round_a_fence_the_policy_never_coasts():
    # Far, little energy, a current towards the point: coasting is predicted to end closest.
    towards = (0.5 * V_F, 0.0)
    open_water = policy().update(0.0, 20_000.0, 130.0, 4000.0, True, towards)
    assert open_water.coast
    fenced = policy().update(0.0, 20_000.0, 130.0, 4000.0, True, towards, None, True)
    assert not fenced.coast and fenced.lam <= 0.85
    # Coasting when a fence comes into force, inside the dwell: the thruster is back at once.
    p = policy(min_dwell_s=60.0)
    assert p.update(0.0, 20_000.0, 130.0, 4000.0, True, towards).coast
    d = p.update(10.0, 20_000.0, 130.0, 4000.0, True, towards, None, True)
    assert d.changed and not d.coast and not p.coasting and d.reason == "fence: no coasting round a fence"
    # Nor do the rollouts bring it back, nor does the pickup survey count on it.
    outlook = Outlook(0.0, {**{q.lam: 150.0 for q in PREDICTIONS}, COAST: 20.0}, 1)
    assert policy().update(0.0, 20_000.0, 130.0, 4000.0, True, towards, outlook).coast
    assert not policy().update(0.0, 20_000.0, 130.0, 4000.0, True, towards, outlook, True).coast
    q = policy()
    assert q.closest_at_horizon(130.0, 4000.0, 20_000.0, True, towards, fenced=True) > \
        q.closest_at_horizon(130.0, 4000.0, 20_000.0, True, towards, fenced=False)


# -- from a hostile review of the rule (2026-12-24) -------------------------------------------------

THRESHOLD = 0.75 * V_F / 2.0  # the speed at which lambda 0.9 and 0.95 stop holding K (2) x the current


def test_a_current_that_is_not_a_number_is_unknown_never_an_exception():
    for fenced in (False, True):
        d = policy().update(0.0, 80_000.0, 100.0, 4000.0, True, (math.nan, 0.5 * V_F), None, fenced)
        assert d.lam in {q.lam for q in PREDICTIONS} and not d.coast
    assert policy().allowed((0.0, math.inf), fenced=True)
    with pytest.raises(ValueError, match="cross_current_k"):
        policy(cross_current_k=math.inf)


def test_with_the_energy_unknown_the_fence_still_bars_coasting_and_drifting_sets():
    towards = (0.5 * V_F, 0.0)
    p = policy(min_dwell_s=60.0)
    assert p.update(0.0, 20_000.0, 130.0, 4000.0, True, towards).coast
    for t, energy in ((10.0, None), (11.0, math.nan), (200.0, None)):
        d = p.update(t, energy, 130.0, 4000.0, True, towards, None, True)
        assert not d.coast and not p.coasting and d.fits is None
    p = policy(min_dwell_s=60.0)
    assert p.update(0.0, 80_000.0, 100.0, 4000.0, True, ACROSS_HALF).lam == 0.95
    d = p.update(20.0, None, 100.0, 4000.0, True, ACROSS_HALF, None, True)
    assert d.changed and d.lam == 0.85 and d.reason.endswith("(energy unknown)")


def test_an_estimate_hovering_at_the_threshold_does_not_make_the_policy_flap():
    p = policy()
    changes = []
    for t in range(300):
        speed = THRESHOLD * (1.02 if t % 2 == 0 else 0.98)  # +-2 % on the estimate
        d = p.update(float(t), 80_000.0, 100.0, 4000.0, True, (0.0, speed), None, True)
        if d.changed:
            changes.append((t, d.lam))
    assert len(changes) <= 2, changes
    # well below the threshold (by more than REALLOW_FACTOR) the barred sets are taken again
    assert {0.9, 0.95} <= {q.lam for q in p.allowed((0.0, 0.7 * THRESHOLD), fenced=True)}
    assert not {0.9, 0.95} & {q.lam for q in p.allowed((0.0, 0.9 * THRESHOLD), fenced=True)}
    # and with the current unknown what was barred stays barred
    assert not {0.9, 0.95} & {q.lam for q in p.allowed(None, fenced=True)}


def test_a_forced_change_to_a_set_that_fits_is_said_to_fit():
    energy = 2000.0 + 108_400.0  # reserve + a budget lambda 0.85 fits by 203 J here
    p = policy()
    assert p.update(0.0, energy, 100.0, 4000.0, True, ACROSS_HALF).lam in (0.9, 0.95)
    forced = p.update(20.0, energy, 100.0, 4000.0, True, ACROSS_HALF, None, True)
    assert forced.changed and forced.lam <= 0.85 and forced.fits
    later = p.update(60.0, energy, 100.0, 4000.0, True, ACROSS_HALF, None, True)
    assert later.fits and "no set fits" not in later.reason


def test_a_row_without_predictions_under_a_current_is_never_the_strongest():
    import yaml

    from firmware_py.coefficients import parse_table

    doc = yaml.safe_load(default_table_path().read_text(encoding="utf-8"))
    del doc["rows"][-1]["prediction"]["current"]  # lambda 0.95: still-water predictions only
    table = parse_table(doc, "mixed")
    p = CoefficientPolicy([row.prediction for row in table.rows], PolicySettings(), 0.5)
    assert {q.lam for q in p.allowed((0.0, 0.9 * V_F), fenced=True)} == {q.lam for q in PREDICTIONS} - {0.9, 0.95}
    assert p.update(0.0, 80_000.0, 100.0, 4000.0, True, (0.0, 0.9 * V_F), None, True).lam != 0.95


def test_a_rebuilt_policy_keeps_the_sets_barred_round_the_fence():
    """A PARAM_SET rebuilds the policy (firmware_py.law_selector): what was barred stays barred until it
    holds REALLOW_FACTOR times what is needed, as without the rebuild."""
    old = policy()
    old.update(0.0, 80_000.0, 100.0, 4000.0, True, (0.0, 1.02 * THRESHOLD), None, True)  # 0.9 and 0.95 barred
    new = policy(hysteresis_j=501.0)
    new.take_over(old)
    near = (0.0, 0.98 * THRESHOLD)  # just under the threshold: not far enough under to come back
    assert not {0.9, 0.95} & {q.lam for q in new.allowed(near, fenced=True)}
    assert {q.lam for q in new.allowed(near, fenced=True)} == {q.lam for q in old.allowed(near, fenced=True)}
