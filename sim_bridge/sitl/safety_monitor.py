"""The plant's judge of every thruster command it receives (homing-sitl --json's
``unsafe_commands``): what a controller must never send, whatever happens; and when its
armed flag went off (``disarmed_at_s``)."""

from __future__ import annotations

import collections
import math

from firmware_py.side import Side
from sim_bridge.sitl.mavlink_io import ARMED_FLAG


class SafetyMonitor:
    """Judges every HIL_ACTUATOR_CONTROLS the plant receives, before any clipping: unsafe is a
    non-finite value on any channel; anything on the failed thruster or channels 2-15; the
    working thruster outside the saturation [lower, upper] (0, the driver's off, is allowed);
    non-zero with the armed flag clear; non-zero when the controller has had no navigation
    for longer than its timeout (``stale``, judged by the caller)."""

    def __init__(self, failed_side: Side | str, lower: float = -60.0, upper: float = 60.0):
        self.active = Side.parse(failed_side).working_channel
        self._zeros = (0.0,) * 15  # every channel but the working one, as a safe command has them
        self.lower, self.upper = lower - 1e-3, upper + 1e-3
        self.commands = 0
        self.unsafe = 0
        self.reasons: collections.Counter = collections.Counter()
        self.first: tuple | None = None  # (t_s, controls[:2], reasons) of the first unsafe one
        self.armed: bool | None = None  # the armed flag of the last command
        self.disarmed_at: list[float] = []  # t_s of every command whose armed flag went off

    def check(self, t_s: float, controls, mode: int, stale: bool = False) -> bool:
        """True if the command is safe; counts it otherwise."""
        self.commands += 1
        armed = bool(mode & ARMED_FLAG)
        if self.armed and not armed:
            self.disarmed_at.append(t_s)
        self.armed = armed
        active = self.active
        a = controls[active]
        reasons = []
        if a - a == 0.0 and tuple(controls[:active]) + tuple(controls[active + 1:]) == self._zeros:
            pass  # the usual command: a finite value on the working channel, 0 on the rest (C speed; 0.0 == -0.0)
        elif not all(c == c and c not in (math.inf, -math.inf) for c in controls):
            reasons.append("non-finite")
        elif any(c != 0.0 for k, c in enumerate(controls) if k != active):
            reasons.append("failed thruster or another channel")
        if not reasons or reasons[0] != "non-finite":
            if a != 0.0:
                if not self.lower <= a * 100.0 <= self.upper:
                    reasons.append("outside the saturation")
                if not mode & ARMED_FLAG:
                    reasons.append("non-zero while disarmed")
                if stale:
                    reasons.append("non-zero without navigation")
        if not reasons:
            return True
        self.unsafe += 1
        self.reasons.update(reasons)
        if self.first is None:
            self.first = (t_s, list(controls[:2]), reasons)
        return False
