"""One thruster between its driver's command and its propeller: transport delay,
dead zone, rate limit and first-order lag (firmware_py.model.vehicle.ActuatorParams),
stepped with the plant's integration step h. Pure; time is the step count.

Over each step the command the propeller sees is held (zero-order hold), so the
lag is integrated exactly: s(t_k + t) = c + (s_k - c) exp(-w t). The thrust and
the electrical power of the step are computed from the propeller's mean speed
over the step, c + (s_k - c)(1 - exp(-w h)) / (w h): it tends to the command as
w grows (the paper's ideal thruster, which this module then reproduces
exactly) and to s_k as w shrinks. A delay rounds up to whole steps: a command
sent at t_k takes effect at the first step that starts at or after t_k + delay.

The batch kernels (sim_bridge.eval.batch, sim_bridge.eval.batch_numba) carry the same
arithmetic, tested equal.
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple

from firmware_py.model.vehicle import ActuatorParams


class ActuatorConstants(NamedTuple):
    """The per-step numbers of an actuator at step h (floats and an int, for the kernels too)."""

    delay_steps: int  # whole steps of transport delay
    dead_zone: float  # command units
    max_change: float  # largest change of the reference per step (inf: no rate limit)
    decay: float  # exp(-w h) (0: no lag)
    mean_gain: float  # (1 - exp(-w h)) / (w h): weight of the step's start speed in its mean (0: no lag)
    lag: bool


def actuator_constants(params: ActuatorParams, h: float) -> ActuatorConstants:
    if not (h > 0 and math.isfinite(h)):
        raise ValueError(f"actuator step must be > 0, got {h!r}")
    delay_steps = math.ceil(params.delay_s / h - 1e-9) if params.delay_s > 0 else 0
    rate = params.rate_limit_per_s
    pole = params.lag_pole_rad_s
    if pole is None:
        decay, mean_gain = 0.0, 0.0
    else:
        wh = pole * h
        decay = math.exp(-wh)
        mean_gain = -math.expm1(-wh) / wh
    return ActuatorConstants(delay_steps, params.dead_zone, math.inf if rate is None else rate * h, decay,
                             mean_gain, pole is not None)


class Thruster:
    """One thruster's propeller speed (command units, % of n_max) from its driver's command."""

    __slots__ = ("c", "queue", "reference", "speed")

    def __init__(self, params: ActuatorParams, h: float):
        self.c = actuator_constants(params, h)
        self.queue: collections.deque = collections.deque([0.0] * self.c.delay_steps)
        self.reference = 0.0  # after the rate limit
        self.speed = 0.0  # the propeller's, at the start of the step (with a lag)

    def step(self, command: float) -> tuple[float, float]:
        """(what the propeller is driven with, its mean speed) over the next step, for ``command``
        from the driver now; the first is 0 exactly when the driver is off (0 W)."""
        c = self.c
        if c.delay_steps:
            self.queue.append(command)
            command = self.queue.popleft()
        if -c.dead_zone < command < c.dead_zone:
            command = 0.0
        if c.max_change != math.inf:
            change = command - self.reference
            if change > c.max_change:
                command = self.reference + c.max_change
            elif change < -c.max_change:
                command = self.reference - c.max_change
            self.reference = command
        if not c.lag:
            return command, command
        start = self.speed
        self.speed = command + (start - command) * c.decay
        return command, command + (start - command) * c.mean_gain
