"""Hold at the recovery point: stop the thruster inside the arrival radius and
drift (the vehicle is positively buoyant, at the surface); homing re-engages
when it drifts beyond a second, larger radius. Pure; no clocks."""

from __future__ import annotations

import math


class HoldGate:
    """Distance hysteresis between homing and holding."""

    def __init__(self, arrive_radius_m: float, release_radius_m: float):
        if not (math.isfinite(arrive_radius_m) and arrive_radius_m > 0):
            raise ValueError(f"arrival radius must be > 0, got {arrive_radius_m!r}")
        if not (math.isfinite(release_radius_m) and release_radius_m > arrive_radius_m):
            raise ValueError(f"release radius must exceed the arrival radius {arrive_radius_m:g}, "
                             f"got {release_radius_m!r}")
        self.arrive_radius_m = arrive_radius_m
        self.release_radius_m = release_radius_m
        self.holding = False

    def update(self, distance_m: float) -> bool:
        """True while the thruster should stay off. A non-finite distance releases the hold
        (the caller's navigation failsafe decides what to do then)."""
        if not math.isfinite(distance_m):
            self.holding = False
        elif self.holding:
            self.holding = distance_m <= self.release_radius_m
        else:
            self.holding = distance_m < self.arrive_radius_m
        return self.holding


def hold_step(gate: HoldGate, distance: float | None) -> bool:
    """Whether the thruster stays off at the point after this step: the gate moves with the
    ``distance`` while there is a position (a distance); without one it lets go."""
    if distance is None:
        gate.holding = False
        return False
    return gate.update(distance)
