"""The control laws of firmware_py.law: angle convention, periodicity, saturation, mirror."""

import math
import random

import pytest

from firmware_py.law import (
    FourierLaw,
    LawShape,
    ReferenceLaw,
    SampledLaw,
    fourier_series,
    law_value,
    relative_angle,
    saturate,
    side_angle,
    thruster_pair,
)
from firmware_py.side import Side

THETA_005 = (100.53, 29.09, -12.70, -8.38, 4.05, 3.68, 5.24, 3.48, -6.56, -2.62, -3.14)


def direct_series(alpha, theta):
    """Eq. (25) written out term by term, to check the recurrence."""
    n = (len(theta) - 1) // 2
    return theta[0] / 2 + sum(theta[2 * j - 1] * math.cos(j * alpha) + theta[2 * j] * math.sin(j * alpha)
                              for j in range(1, n + 1))


@pytest.mark.parametrize("order", [0, 1, 2, 5, 9])
def test_fourier_series_matches_eq25_for_any_order(order):
    rng = random.Random(order)
    theta = [rng.uniform(-50, 50) for _ in range(2 * order + 1)]
    for _ in range(50):
        alpha = rng.uniform(-10, 10)
        assert fourier_series(alpha, theta) == pytest.approx(direct_series(alpha, theta), rel=1e-12, abs=1e-9)


def test_relative_angle_uses_bearing_from_recovery_point():
    # Vehicle due north of the point, heading north (away from it): alpha = 0 in
    # REPRODUCTION.md's convention (eq. 24 + pi); eq. (24) as printed would give pi.
    assert relative_angle(10.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(0.0)
    assert abs(relative_angle(10.0, 0.0, math.pi, 0.0, 0.0)) == pytest.approx(math.pi)
    # The recovery point anywhere: only the relative geometry matters.
    assert relative_angle(110.0, -40.0, 0.3, 100.0, -40.0) == pytest.approx(0.3)


def test_relative_angle_is_wrapped():
    rng = random.Random(1)
    for _ in range(200):
        a = relative_angle(rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), rng.uniform(-1e4, 1e4), 3.0, -7.0)
        assert -math.pi <= a <= math.pi


@pytest.mark.parametrize("m", [-1000, -3, -1, 1, 2, 7, 12345])
def test_law_is_2pi_periodic_in_heading(m):
    law = FourierLaw(THETA_005)
    rng = random.Random(m)
    for _ in range(50):
        x, y, psi = rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-math.pi, math.pi)
        assert law.command(x, y, psi + 2 * math.pi * m, 1.0, 2.0) == pytest.approx(
            law.command(x, y, psi, 1.0, 2.0), abs=1e-7)


def test_saturation_limits_and_nan():
    assert saturate(75.0, -60.0, 60.0) == 60.0
    assert saturate(-75.0, -60.0, 60.0) == -60.0
    assert saturate(12.5, -60.0, 60.0) == 12.5
    assert saturate(float("nan"), -60.0, 60.0) == 0.0
    assert saturate(float("inf"), -60.0, 60.0) == 60.0


def test_fourier_law_saturates_at_configured_limits():
    law = FourierLaw(THETA_005)  # b0/2 = 50.3 with large harmonics: it hits +60
    values = [law.command(10.0, 0.0, a, 0.0, 0.0) for a in [i * 0.01 for i in range(629)]]
    assert max(values) == 60.0 and min(values) > -60.0
    unsaturated = [direct_series(a, THETA_005) for a in [i * 0.01 for i in range(629)]]
    assert max(unsaturated) > 60.0  # so the clamp above did something
    narrow = FourierLaw(THETA_005, lower=20.0, upper=40.0)
    narrow_values = [narrow.command(10.0, 0.0, a, 0.0, 0.0) for a in [i * 0.01 for i in range(629)]]
    assert min(narrow_values) == 20.0 and max(narrow_values) == 40.0


def test_port_failed_law_is_the_mirror():
    star = FourierLaw(THETA_005, failed_side="starboard")
    port = FourierLaw(THETA_005, failed_side="port")
    rng = random.Random(5)
    for _ in range(100):
        x, y, psi = rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-4, 4)
        # port-failed at the mirrored state (y -> -y, psi -> -psi) = starboard-failed at the state
        assert port.command(x, -y, -psi, 0.0, 0.0) == pytest.approx(star.command(x, y, psi, 0.0, 0.0), abs=1e-9)
    assert side_angle(0.4, Side.PORT) == -0.4
    assert thruster_pair(33.0, Side.STARBOARD) == (33.0, 0.0)
    assert thruster_pair(33.0, Side.PORT) == (0.0, 33.0)


def test_reference_law_switches_between_a0_plus_minus_delta():
    law = ReferenceLaw()
    # sin(psi + dpsi - psi_r) > 0 -> a0 + da; < 0 -> a0 - da
    assert law.command(10.0, 0.0, math.pi + math.radians(63) + 0.5, 0.0, 0.0) == 60.0
    assert law.command(10.0, 0.0, math.pi + math.radians(63) - 0.5, 0.0, 0.0) == 30.0
    custom = ReferenceLaw(a0=50.0, delta_a=5.0, delta_psi=0.0)
    assert custom.command(10.0, 0.0, math.pi + 0.5, 0.0, 0.0) == 55.0


def test_bad_law_construction_is_rejected():
    with pytest.raises(ValueError, match="2N\\+1"):
        FourierLaw((1.0, 2.0))
    with pytest.raises(ValueError, match="non-finite"):
        FourierLaw((1.0, float("nan"), 2.0))
    with pytest.raises(ValueError, match="limits"):
        FourierLaw((1.0,), lower=10.0, upper=-10.0)
    with pytest.raises(ValueError, match="failed side"):
        FourierLaw((1.0,), failed_side="bow")


# --- the extended law (LawShape, SampledLaw) -------------------------------------------

PHI = (3.0, -2.0, 1.5, 0.5, -4.0)  # M = 2
PSI = (-6.0, 2.5, 1.0)  # K = 1
EXTENDED = LawShape(rate_order=2, surge_order=1, rate_scale=0.1, surge_scale=0.2)


def test_a_law_without_extra_series_ignores_the_yaw_rate_surge_and_clock():
    law = FourierLaw(THETA_005)
    for r, u, t in ((0.3, 0.5, 12.0), (-0.4, -0.1, 0.0)):
        assert law.command(30.0, -5.0, 2.0, 0.0, 0.0, r, u, t) == law.command(30.0, -5.0, 2.0, 0.0, 0.0)


def test_extended_law_is_the_paper_series_plus_rate_and_surge_series():
    law = FourierLaw(THETA_005, -1e9, 1e9, Side.STARBOARD, PHI, PSI, EXTENDED)
    rng = random.Random(4)
    for _ in range(50):
        x, y, psi = rng.uniform(-80, 80), rng.uniform(-80, 80), rng.uniform(-7, 7)
        r, u = rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.8)
        alpha = relative_angle(x, y, psi, 0.0, 0.0)
        expected = direct_series(alpha, THETA_005) + r / 0.1 * direct_series(alpha, PHI) \
            + u / 0.2 * direct_series(alpha, PSI)
        assert law.command(x, y, psi, 0.0, 0.0, r, u) == pytest.approx(expected, rel=1e-12, abs=1e-9)
        assert law_value(alpha, r, u, THETA_005, PHI, PSI, EXTENDED) == pytest.approx(expected, rel=1e-12, abs=1e-9)
    saturated = FourierLaw(THETA_005, -60.0, 60.0, Side.STARBOARD, PHI, PSI, EXTENDED)
    assert saturated.command(30.0, 0.0, 3.0, 0.0, 0.0, 5.0, 0.0) in (-60.0, 60.0)  # a large r saturates
    assert saturated.command(30.0, 0.0, 3.0, 0.0, 0.0, float("nan"), 0.0) == 0.0  # NaN: thruster off


def test_port_failed_extended_law_is_the_mirror():
    """The mirror image y -> -y, psi -> -psi, r -> -r (u unchanged) gives the same command."""
    star = FourierLaw(THETA_005, -60.0, 60.0, Side.STARBOARD, PHI, PSI, EXTENDED)
    port = FourierLaw(THETA_005, -60.0, 60.0, Side.PORT, PHI, PSI, EXTENDED)
    rng = random.Random(5)
    for _ in range(50):
        x, y, psi, r, u = (rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-4, 4), rng.uniform(-0.4, 0.4),
                           rng.uniform(0, 0.6))
        assert port.command(x, -y, -psi, 0.0, 0.0, -r, u) == pytest.approx(star.command(x, y, psi, 0.0, 0.0, r, u),
                                                                            abs=1e-9)


def test_extended_law_checks_its_shape():
    with pytest.raises(ValueError, match="rate_theta needs 5 numbers"):
        FourierLaw(THETA_005, rate_theta=PHI[:3], surge_theta=PSI, shape=EXTENDED)
    with pytest.raises(ValueError, match="surge_theta needs 0 numbers"):
        FourierLaw(THETA_005, surge_theta=PSI)  # the paper's shape has no surge series
    with pytest.raises(ValueError, match="rate_theta has a non-finite"):
        FourierLaw(THETA_005, rate_theta=(1.0, float("inf"), 0.0, 0.0, 0.0), surge_theta=PSI, shape=EXTENDED)
    for bad in ({"rate_order": -1}, {"rate_scale": 0.0}, {"surge_scale": float("nan")}, {"rate_scale": 1e-308},
                {"surge_scale": 1e3}, {"hold_s": 6.0},
                {"hold_s": -0.1}, {"rate_order": True}):
        with pytest.raises(ValueError):
            LawShape(**bad)


def test_law_shape_splits_a_design_vector():
    vector = (*THETA_005, *PHI, *PSI)
    assert EXTENDED.split(vector) == (THETA_005, PHI, PSI)
    assert EXTENDED.sizes() == (5, 3) and EXTENDED.extended and not LawShape().extended
    assert LawShape(hold_s=0.5).extended and LawShape().split(THETA_005) == (THETA_005, (), ())
    with pytest.raises(ValueError, match="do not hold"):
        EXTENDED.split(THETA_005[:4])


class CountingLaw:
    """A law that returns how often it was evaluated."""
    failed_side, lower, upper = Side.STARBOARD, -60.0, 60.0

    def __init__(self):
        self.calls = 0

    def command(self, *args):
        self.calls += 1
        return float(self.calls)


def test_sampled_law_evaluates_every_hold_and_holds_in_between():
    law = SampledLaw(CountingLaw(), 0.5)
    # at 10 Hz: evaluated at 0, 0.5, 1.0, ... (0.1 * 5 and 0.1 * 15 are not exact in binary)
    values = [law.command(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, i * 0.1) for i in range(16)]
    assert values == [1.0] * 5 + [2.0] * 5 + [3.0] * 5 + [4.0]
    assert law.command(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.2) == 5.0  # the clock went back: evaluate now
    assert law.command(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 9.0) == 6.0  # long after: at once
    law.reset()
    assert law.command(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 9.1) == 7.0
    assert law.failed_side is Side.STARBOARD and (law.lower, law.upper) == (-60.0, 60.0)
    for bad in (0.0, -1.0, float("nan"), 5.5):
        with pytest.raises(ValueError, match="hold must be"):
            SampledLaw(CountingLaw(), bad)
    with pytest.raises(ValueError, match="control period"):
        SampledLaw(CountingLaw(), 0.5, 0.0)


def test_sampled_law_holds_whole_periods_on_a_late_or_early_clock_and_a_new_point():
    """A real-time caller's ticks come a little late, by different amounts: still every 5th tick."""
    rng = random.Random(8)
    law = SampledLaw(CountingLaw(), 0.5, 0.1)
    values = [law.command(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, i * 0.1 + rng.uniform(0.0, 0.004)) for i in range(60)]
    assert values == [float(1 + i // 5) for i in range(60)]
    assert law.command(10.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 6.01) == 13.0  # the recovery point moved: evaluate now
    assert law.command(10.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 6.11) == 13.0


def test_the_control_step_resets_a_held_law_when_it_stops_driving():
    """Disarmed, holding, without navigation or with the battery empty, the next HOMING step evaluates
    afresh: a command from before the break is never flown after it."""
    from firmware_py.inputs import NavSample
    from firmware_py.modes import Mode
    from firmware_py.step import Situation, control_output

    here = Situation(NavSample(0.0, 50.0, 0.0, 0.0), 50.0, 0.0)

    def step(t, mode, where, steer=(0.0, 0.0), battery_empty=False):
        return control_output(t, mode, where, (-60.0, 60.0), law, 0, 0.5, steer, battery_empty).a_port
    for pause in (Mode.STANDBY, Mode.HOLD, None, "battery"):
        law = SampledLaw(CountingLaw(), 3.0)
        assert step(0.0, Mode.HOMING, here) == 1.0
        assert step(0.1, Mode.HOMING, here) == 1.0  # held
        if pause is None:
            step(0.2, Mode.HOMING, Situation(None, None, None))  # nav lost
        elif pause == "battery":
            assert step(0.2, Mode.HOMING, here, battery_empty=True) == 0.0
        else:
            assert step(0.2, pause, here) == 0.0
        if pause is Mode.HOLD:  # no route (firmware_py.avoidance): HOMING without a point to home to
            assert step(0.25, Mode.HOMING, here, None) == 0.0
        assert step(0.3, Mode.HOMING, here) == 2.0, pause
