"""The navigation sensors (sim_bridge.world.sensors): fix rate, latency, noise, outliers, lost
fixes, heading noise and bias, velocity noise, presets, and the scenario file's settings."""

from __future__ import annotations

import math
import statistics

import pytest

from sim_bridge.sitl.scenarios import ScenarioFileError, parse_scenario
from sim_bridge.world.sensors import (
    SENSOR_PRESETS,
    NavigationSensors,
    SensorSpec,
    sensor_spec,
)

DT = 0.1


def track(step: int) -> tuple:
    """A vehicle going north at 1 m/s: x = t, everything else fixed."""
    return (step * DT, 5.0, 0.3, 0.5, 0.05, 0.01)


def run(spec: SensorSpec, steps: int, seed: int = 1):
    sensors = NavigationSensors(spec, DT, seed)
    return sensors, [sensors.measure(k, track(k)) for k in range(steps)]


def test_ideal_sensors_report_the_truth_at_every_step():
    sensors, out = run(SensorSpec(), 50)
    assert out == [track(k) for k in range(50)] and SensorSpec().ideal


def test_fixes_come_at_their_rate_with_their_latency_and_noise():
    spec = SensorSpec(fix_rate_hz=1.0, fix_noise_m=3.0, fix_latency_s=1.0)
    _, out = run(spec, 20_000)
    arrivals = [k for k, m in enumerate(out) if not math.isnan(m[0])]
    assert arrivals[:3] == [10, 20, 30]  # measured at 0, 1, 2 s, each 1 s late
    assert len(arrivals) == 2000 - 1  # one a second; the last is still on its way
    errors = [out[k][0] - track(k - 10)[0] for k in arrivals]  # against where it was when measured
    assert statistics.fmean(errors) == pytest.approx(0.0, abs=0.2) and statistics.pstdev(errors) == pytest.approx(3.0, rel=0.05)


def test_lost_fixes_and_outliers():
    spec = SensorSpec(fix_rate_hz=2.0, fix_loss=0.1, outlier_probability=0.05, outlier_m=25.0)
    sensors, out = run(spec, 40_000)
    assert sensors.lost / 8000 == pytest.approx(0.1, abs=0.015)
    off = [math.hypot(m[0] - track(k)[0], m[1] - 5.0) for k, m in enumerate(out) if not math.isnan(m[0])]
    assert sum(d > 1.0 for d in off) / len(off) == pytest.approx(0.05, abs=0.01)
    assert all(abs(d - 25.0) < 1e-9 or d < 1e-9 for d in off)


def test_heading_noise_and_bias_velocity_and_yaw_rate_noise():
    spec = SensorSpec(heading_noise_rad=0.05, heading_bias_rad=0.02, velocity_noise_mps=0.01, yaw_rate_noise_radps=0.017)
    _, out = run(spec, 20_000)
    heading = [m[2] - 0.3 for m in out]
    assert statistics.fmean(heading) == pytest.approx(0.02, abs=0.002) and statistics.pstdev(heading) == pytest.approx(0.05, rel=0.05)
    assert statistics.pstdev(m[3] - 0.5 for m in out) == pytest.approx(0.01, rel=0.05)
    assert statistics.pstdev(m[4] - 0.05 for m in out) == pytest.approx(0.01, rel=0.05)
    assert statistics.pstdev(m[5] - 0.01 for m in out) == pytest.approx(0.017, rel=0.05)


def test_seeded():
    spec = SENSOR_PRESETS["acoustic"]
    assert run(spec, 500, seed=3)[1] == run(spec, 500, seed=3)[1] != run(spec, 500, seed=4)[1]


def test_presets_and_settings_one_by_one():
    assert set(SENSOR_PRESETS) == {"ideal", "dsor", "gnss", "acoustic"}
    assert sensor_spec("acoustic").fix_rate_hz == 1.0
    custom = sensor_spec({"preset": "acoustic", "fix_noise_m": 5.0})
    assert custom.fix_noise_m == 5.0 and custom.fix_latency_s == 1.0
    spec = parse_scenario({"sensors": {"preset": "gnss", "heading_bias_rad": 0.05}}, "s.yaml").values["sensors"]
    assert spec.heading_bias_rad == 0.05 and spec.fix_rate_hz == 5.0
    assert parse_scenario({"sensors": "dsor"}, "s.yaml").values["sensors"] == SENSOR_PRESETS["dsor"]


@pytest.mark.parametrize("value, message", [
    ("sonar", "s.yaml: sensors: unknown sensor preset 'sonar'"),
    ({"fix_rate": 1.0}, "s.yaml: sensors: sensors: unknown setting 'fix_rate'"),
    ({"fix_noise_m": float("nan")}, "s.yaml: sensors: sensors: fix_noise_m must be a finite number"),
    ({"fix_loss": 1.0}, "s.yaml: sensors: sensors: fix_loss must be a probability"),
    ({"fix_rate_hz": 0}, "s.yaml: sensors: sensors: fix_rate_hz must be in (0, 1000]"),
    (3, "s.yaml: sensors: sensors: expected a preset name or a mapping"),
])
def test_bad_sensor_settings_are_one_line(value, message):
    with pytest.raises(ScenarioFileError) as failure:
        parse_scenario({"sensors": value}, "s.yaml")
    assert str(failure.value).startswith(message) and "\n" not in str(failure.value)
