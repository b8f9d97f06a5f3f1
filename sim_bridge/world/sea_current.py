"""The sea's current: a constant mean (Section 4.4.2) plus, optionally, a slow random
variation of its magnitude and its direction, each a first-order Gauss-Markov process
(an Ornstein-Uhlenbeck process sampled exactly at the control period), seeded.

    magnitude(t) = |mean| + m(t),  direction(t) = bearing(mean) + d(t)
    m(k + 1) = m(k) e^(-dT/tau) + sigma_m sqrt(1 - e^(-2 dT/tau)) w_k     (w_k ~ N(0, 1))

so m and d are stationary with standard deviations sigma_m, sigma_d and correlation time
tau, starting from their stationary distribution. A mean of exactly 0 has no direction: the
variation then moves the current along north (direction d from north). The current is
held over each control period; the plant (firmware_py.model.plant) asks for it step by step.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass


@dataclass(frozen=True)
class CurrentVariation:
    """Slow random variation of the current: Gauss-Markov magnitude and direction."""

    magnitude_sigma_mps: float  # m/s, standard deviation of the magnitude about |mean|
    direction_sigma_rad: float  # rad, standard deviation of the direction about the mean's
    correlation_time_s: float  # s, tau of both processes
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("magnitude_sigma_mps", "direction_sigma_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 10.0):
                raise ValueError(f"current variation: {name} must be in [0, 10], got {value!r}")
        if not (math.isfinite(self.correlation_time_s) and 0.0 < self.correlation_time_s <= 1e7):
            raise ValueError(f"current variation: correlation time must be in (0, 1e7] s, "
                             f"got {self.correlation_time_s!r}")

    def process(self, mean: tuple[float, float], dt: float) -> "CurrentModel":
        """The current about ``mean`` at each control step of ``dt`` s, varying as this says."""
        return CurrentModel(mean, self, dt)


class CurrentModel:
    """The current (m/s, north, east) at each control step i = 0, 1, 2, ... in order."""

    def __init__(self, mean: tuple[float, float], variation: CurrentVariation | None, dt: float):
        self.mean = (float(mean[0]), float(mean[1]))
        self.variation = variation
        if variation is not None:
            self.speed = math.hypot(*self.mean)
            self.bearing = math.atan2(self.mean[1], self.mean[0]) if self.speed > 0.0 else 0.0
            self.decay = math.exp(-dt / variation.correlation_time_s)
            self.drive = math.sqrt(-math.expm1(-2.0 * dt / variation.correlation_time_s))
            self.rng = random.Random(f"{variation.seed}:current")
            self.magnitude = variation.magnitude_sigma_mps * self.rng.gauss(0.0, 1.0)  # stationary at t = 0
            self.direction = variation.direction_sigma_rad * self.rng.gauss(0.0, 1.0)

    def next(self) -> tuple[float, float]:
        """The current for the next control period (the first call gives t = 0)."""
        v = self.variation
        if v is None:
            return self.mean
        speed = self.speed + self.magnitude
        bearing = self.bearing + self.direction
        now = (speed * math.cos(bearing), speed * math.sin(bearing))
        self.magnitude = self.magnitude * self.decay + v.magnitude_sigma_mps * self.drive * self.rng.gauss(0.0, 1.0)
        self.direction = self.direction * self.decay + v.direction_sigma_rad * self.drive * self.rng.gauss(0.0, 1.0)
        return now
