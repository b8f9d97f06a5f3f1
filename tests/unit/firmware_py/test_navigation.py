"""The controller's position between fixes (firmware_py.navigation): dead reckoning, latency,
the outlier gate, blending, the timeout."""

from __future__ import annotations

import math

import pytest

from firmware_py.navigation import (
    FIX_GATE_RETRIES,
    NavigationSettings,
    PositionEstimator,
)

DT = 0.1


def fly(settings, fixes_at, steps=50, fix=lambda t: (t, 0.0)):
    """Straight north at 1 m/s (x = t); a fix (from ``fix``) at the steps in ``fixes_at``."""
    nav = PositionEstimator(settings)
    out = []
    for k in range(steps):
        t = k * DT
        out.append(nav.update(t, fix(t) if k in fixes_at else None, 0.0, 1.0, 0.0))
    return nav, out


def test_propagates_between_fixes_or_keeps_the_last_one():
    _, moving = fly(NavigationSettings(propagate=True), {0, 10})
    assert moving[5] == pytest.approx((0.5, 0.0)) and moving[15] == pytest.approx((1.5, 0.0))
    _, stale = fly(NavigationSettings(propagate=False), {0, 10})
    assert stale[5] == (0.0, 0.0) and stale[15] == (1.0, 0.0)


def test_dead_reckoning_follows_heading_and_sway():
    nav = PositionEstimator()
    nav.update(0.0, (0.0, 0.0), math.pi / 2, 1.0, 0.2)  # heading east, swaying to starboard (south)
    assert nav.update(1.0, None, 0.0, 0.0, 0.0) == pytest.approx((-0.2, 1.0))  # that motion, held for the second


def test_no_position_before_the_first_fix_and_after_the_timeout():
    _, out = fly(NavigationSettings(fix_timeout_s=1.0), {5}, steps=30)
    assert out[4] is None and out[5] == (0.5, 0.0)
    assert out[15] is not None and out[16] is None  # 1.1 s after the last fix


def test_a_late_fix_is_moved_on_by_what_the_vehicle_did_since():
    latency = 1.0
    late = lambda t: (t - latency, 0.0)  # the fix says where it was a second ago
    _, compensated = fly(NavigationSettings(fix_latency_s=latency), {0, 10, 20, 30}, fix=late)
    _, raw = fly(NavigationSettings(), {0, 10, 20, 30}, fix=late)
    assert compensated[20] == pytest.approx((2.0, 0.0)) and compensated[35] == pytest.approx((3.5, 0.0))
    assert raw[20] == pytest.approx((1.0, 0.0))  # a second behind without it


def test_outliers_are_gated_but_a_persistent_disagreement_is_taken():
    wild = lambda t: (t + 25.0, 0.0) if t >= 1.95 else (t, 0.0)
    nav, out = fly(NavigationSettings(gate_m=10.0), {0, 10, 20}, fix=wild)
    assert out[20] == pytest.approx((2.0, 0.0)) and nav.rejected == 1
    every = set(range(0, 100, 10))
    nav, out = fly(NavigationSettings(gate_m=10.0), every, steps=100, fix=wild)
    assert nav.rejected == FIX_GATE_RETRIES and out[50] == pytest.approx((30.0, 0.0))  # taken at the 4th


def test_a_gain_below_one_blends_the_fix_with_the_estimate():
    noisy = lambda t: (t + 1.0, 0.0) if t >= 0.95 else (t, 0.0)
    _, out = fly(NavigationSettings(gain=0.25), {0, 10}, fix=noisy)
    assert out[10] == pytest.approx((1.25, 0.0))


def test_a_source_clock_that_only_creeps_does_not_keep_a_fix_fresh():
    """After the last fix each sample's time is the last + 1 us: on the source clock the fix is
    never old, on the controller's (``now``, 10 Hz) it is, after FTC_FIX_TOUT."""
    estimator = PositionEstimator(NavigationSettings(fix_timeout_s=5.0))
    for k in range(60):  # 6 s of fixes, both clocks at 10 Hz
        assert estimator.update(0.1 * k, (1.0 * k, 0.0), 0.0, 1.0, 0.0, now=100.0 + 0.1 * k) is not None
    t, now, valid = 5.9, 105.9, []
    for _ in range(100):  # 10 s without a fix, the source clock creeping
        t, now = t + 1e-6, now + 0.1
        valid.append(estimator.update(t, None, 0.0, 1.0, 0.0, now=now) is not None)
    assert valid[:49] == [True] * 49 and not any(valid[51:])  # invalid 5 s after the last fix (wall)
    # without the controller clock (the evaluators) the source clock alone decides, as before
    creeping = PositionEstimator(NavigationSettings(fix_timeout_s=5.0))
    creeping.update(0.0, (0.0, 0.0), 0.0, 1.0, 0.0)
    assert creeping.update(1e-6 * 100, None, 0.0, 1.0, 0.0) is not None


def test_without_propagation_a_fix_taken_as_it_is_leaves_the_estimator_as_the_general_path_does():
    """FTC_NAV_PROP = 0, no gate, gain 1 (the closed loop on the truth) takes a shorter path through
    update; an outlier gate too wide to reject anything takes the general one: the same estimate, the
    same state, at every sample, through gaps and a timeout."""
    quick = PositionEstimator(NavigationSettings(propagate=False, fix_timeout_s=1.0))
    general = PositionEstimator(NavigationSettings(propagate=False, fix_timeout_s=1.0, gate_m=1e9))
    for k in range(80):
        t = 0.1 * k
        fix = None if 20 <= k < 40 else (3.0 * t, -t)  # 2 s without a fix: invalid after 1 s
        now = None if k % 3 else t + 5.0
        assert quick.update(t, fix, 0.2 * k, 0.5, 0.1, now) == general.update(t, fix, 0.2 * k, 0.5, 0.1, now), k
        assert vars(quick) == {**vars(general), "settings": quick.settings}, k
