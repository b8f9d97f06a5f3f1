"""The vehicle's navigation sensors as the SITL reports them to the controller: position
fixes at their own rate (an acoustic USBL fix, GNSS at the surface) with noise, latency,
outliers and lost fixes; heading with noise and a bias (AHRS); water-relative body
velocities with noise (DVL in water track); yaw rate with noise. Pure, seeded, SI units.

A navigation message goes out at every control step; its position is the newest fix that
has arrived by then if one arrived at this step, else unknown (NaN): the controller knows
where the vehicle was when a fix arrives, and flies on its heading and velocities between
fixes. A fix measured at t_m arrives at t_m + latency; the message carries the time it is
sent. Named presets (``SENSOR_PRESETS``) are what scenario files and --sensors use.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, fields, replace
from typing import Any, Mapping

NAN = float("nan")


@dataclass(frozen=True)
class SensorSpec:
    """What the navigation sensors report and how badly. 0 means none of that impairment."""

    fix_rate_hz: float | None = None  # position fixes per second; None: a fix at every control step
    fix_noise_m: float = 0.0  # 1-sigma white noise on each axis of a fix
    fix_latency_s: float = 0.0  # a fix arrives this long after it was measured
    fix_loss: float = 0.0  # probability that a fix is lost
    outlier_probability: float = 0.0  # probability that a fix is an outlier ...
    outlier_m: float = 0.0  # ... off by this much in a random direction
    heading_noise_rad: float = 0.0  # 1-sigma white noise on the heading
    heading_bias_rad: float = 0.0  # constant heading error
    velocity_noise_mps: float = 0.0  # 1-sigma white noise on u and v
    yaw_rate_noise_radps: float = 0.0  # 1-sigma white noise on r

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name == "fix_rate_hz":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"sensors: {f.name} must be a finite number, got {value!r}")
        if self.fix_rate_hz is not None and not 0.0 < self.fix_rate_hz <= 1000.0:
            raise ValueError(f"sensors: fix_rate_hz must be in (0, 1000], got {self.fix_rate_hz!r}")
        for name in ("fix_loss", "outlier_probability"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ValueError(f"sensors: {name} must be a probability in [0, 1), got {getattr(self, name)!r}")
        limits = {"fix_noise_m": 1e4, "fix_latency_s": 60.0, "outlier_m": 1e5, "heading_noise_rad": math.pi,
                  "heading_bias_rad": math.pi, "velocity_noise_mps": 10.0, "yaw_rate_noise_radps": 10.0}
        for name, limit in limits.items():
            value = getattr(self, name)
            if not (0.0 <= value <= limit or (name == "heading_bias_rad" and -limit <= value <= limit)):
                raise ValueError(f"sensors: {name} must be in [0, {limit:g}], got {value!r}")

    @property
    def ideal(self) -> bool:
        return self == SensorSpec()


#: Named sensor sets. ``ideal``: the truth at every step (the paper's set-up). ``dsor``: DSOR-ISR's
#: simulated sensors (GNSS 10 Hz with no noise added, AHRS sigma 0.051 rad / 0.017 rad/s, DVL water
#: track sigma 0.01 m/s; farol_bringup/config/defaults/mred/sim.yaml @ 83ab91a). ``gnss``: at the
#: surface, 5 Hz, 1.5 m, 0.2 s latency, a compass with 2 deg of noise and 1 deg of bias. ``acoustic``:
#: a USBL fix once a second with 3 m of noise, 1 s of latency, 5 % of fixes lost and 2 % outliers at
#: 25 m, the AHRS and DVL of ``dsor`` and a 1 deg heading bias.
SENSOR_PRESETS: dict[str, SensorSpec] = {
    "ideal": SensorSpec(),
    "dsor": SensorSpec(fix_rate_hz=10.0, heading_noise_rad=0.051, velocity_noise_mps=0.01,
                       yaw_rate_noise_radps=0.017),
    "gnss": SensorSpec(fix_rate_hz=5.0, fix_noise_m=1.5, fix_latency_s=0.2, heading_noise_rad=math.radians(2.0),
                       heading_bias_rad=math.radians(1.0), velocity_noise_mps=0.02, yaw_rate_noise_radps=0.01),
    "acoustic": SensorSpec(fix_rate_hz=1.0, fix_noise_m=3.0, fix_latency_s=1.0, fix_loss=0.05,
                           outlier_probability=0.02, outlier_m=25.0, heading_noise_rad=0.051,
                           heading_bias_rad=math.radians(1.0), velocity_noise_mps=0.01, yaw_rate_noise_radps=0.017),
}


def sensor_spec(value: str | Mapping[str, Any], base: SensorSpec | None = None) -> SensorSpec:
    """A preset by name, or a mapping of SensorSpec fields over a preset named by its
    ``preset`` key (default ``ideal``); ValueError (one line) for anything else."""
    if isinstance(value, str):
        if value not in SENSOR_PRESETS:
            raise ValueError(f"unknown sensor preset {value!r} (known: {', '.join(SENSOR_PRESETS)})")
        return SENSOR_PRESETS[value]
    if not isinstance(value, Mapping):
        raise ValueError(f"sensors: expected a preset name or a mapping of settings, got {value!r}")
    settings = dict(value)
    preset = settings.pop("preset", None)
    spec = sensor_spec(preset) if preset is not None else (base or SensorSpec())
    known = {f.name for f in fields(SensorSpec)}
    unknown = sorted(set(settings) - known, key=str)
    if unknown:
        raise ValueError(f"sensors: unknown setting {unknown[0]!r} (known: preset, {', '.join(sorted(known))})")
    return replace(spec, **settings)


class NavigationSensors:
    """The sensors, stepped with the plant's control period; deterministic per seed."""

    def __init__(self, spec: SensorSpec, dt: float, seed: int = 0):
        self.spec = spec
        self.dt = dt
        self.rng = random.Random(f"{seed}:nav")
        self.fix_period_steps = 1 if spec.fix_rate_hz is None else max(1, round(1.0 / (spec.fix_rate_hz * dt)))
        self.latency_steps = round(spec.fix_latency_s / dt)
        self.pending: list[tuple[int, float, float]] = []  # (arrival step, x, y) of fixes on their way
        self.fixes = self.lost = self.outliers = 0

    def measure(self, step: int, state) -> tuple[float, float, float, float, float, float]:
        """(x, y, psi, u, v, r) reported at ``step``; x, y are NaN when no fix arrives now."""
        spec, gauss = self.spec, self.rng.gauss
        x, y, psi, u, v, r = state
        if step % self.fix_period_steps == 0:  # a fix is measured now
            if spec.fix_loss and self.rng.random() < spec.fix_loss:
                self.lost += 1
            else:
                fx, fy = x, y
                if spec.fix_noise_m:
                    fx += gauss(0.0, spec.fix_noise_m)
                    fy += gauss(0.0, spec.fix_noise_m)
                if spec.outlier_probability and self.rng.random() < spec.outlier_probability:
                    angle = self.rng.uniform(-math.pi, math.pi)
                    fx += spec.outlier_m * math.cos(angle)
                    fy += spec.outlier_m * math.sin(angle)
                    self.outliers += 1
                self.pending.append((step + self.latency_steps, fx, fy))
        fix_x = fix_y = NAN
        while self.pending and self.pending[0][0] <= step:
            _, fix_x, fix_y = self.pending.pop(0)  # the newest one that has arrived
            self.fixes += 1
        if spec.heading_noise_rad or spec.heading_bias_rad:
            psi = psi + spec.heading_bias_rad + (gauss(0.0, spec.heading_noise_rad) if spec.heading_noise_rad else 0.0)
        if spec.velocity_noise_mps:
            u += gauss(0.0, spec.velocity_noise_mps)
            v += gauss(0.0, spec.velocity_noise_mps)
        if spec.yaw_rate_noise_radps:
            r += gauss(0.0, spec.yaw_rate_noise_radps)
        return fix_x, fix_y, psi, u, v, r
