"""sim_bridge.sitl.safety_monitor: every reason a command is unsafe, and the all-zero fast path judged
as the full check judges it (signed zeros, NaN and infinities on every channel)."""

from __future__ import annotations

import collections
import math
import random

import pytest

from sim_bridge.sitl.mavlink_io import ARMED_FLAG
from sim_bridge.sitl.safety_monitor import SafetyMonitor

SPECIAL = (0.0, -0.0, 0.3, -0.6, 0.61, math.nan, math.inf, -math.inf, 1e-300)


def reference(controls, mode: int, stale: bool, active: int, lower=-60.0, upper=60.0) -> list[str]:
    """The check written out in full, as it was before the fast path."""
    a, reasons = controls[active], []
    if not all(math.isfinite(c) for c in controls):
        return ["non-finite"]
    if any(c != 0.0 for k, c in enumerate(controls) if k != active):
        reasons.append("failed thruster or another channel")
    if a != 0.0:
        if not lower - 1e-3 <= a * 100.0 <= upper + 1e-3:
            reasons.append("outside the saturation")
        if not mode & ARMED_FLAG:
            reasons.append("non-zero while disarmed")
        if stale:
            reasons.append("non-zero without navigation")
    return reasons


@pytest.mark.parametrize("side, active", [("starboard", 0), ("port", 1)])
def test_the_monitor_judges_as_the_full_check_over_random_and_special_commands(side, active):
    rng = random.Random(active)
    monitor = SafetyMonitor(side)
    for _ in range(3000):
        controls = [0.0] * 16
        for k in rng.sample(range(16), rng.choice((0, 0, 1, 2))):
            controls[k] = rng.choice(SPECIAL)
        if rng.random() < 0.5:
            controls[active] = rng.choice(SPECIAL)
        mode, stale = rng.choice((0, ARMED_FLAG | 1)), rng.random() < 0.2
        before, reasons_before = monitor.unsafe, collections.Counter(monitor.reasons)
        expected = reference(controls, mode, stale, active)
        assert monitor.check(1.0, tuple(controls), mode, stale) is (not expected), (controls, mode, stale)
        assert monitor.unsafe - before == (1 if expected else 0)
        assert monitor.reasons - reasons_before == collections.Counter(expected), (controls, mode, stale)
    assert monitor.commands == 3000 and monitor.unsafe > 0 and set(monitor.reasons) == {
        "non-finite", "failed thruster or another channel", "outside the saturation", "non-zero while disarmed",
        "non-zero without navigation"}
