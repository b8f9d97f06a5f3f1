"""The SITL's link impairments (sim_bridge.sitl.impairments): noise, dropouts, loss, delay."""

from __future__ import annotations

import math

from sim_bridge.sitl.impairments import DelayLine, LinkImpairments, Loss
from sim_bridge.world.sensors import SensorSpec

# --- navigation and link impairments ------------------------------------------------

def test_nav_noise_dropout_and_determinism():
    state = (10.0, -5.0, 1.0, 0.3, 0.0, 0.1)

    def links(noise=0.0, dropout=None, seed=0):
        return LinkImpairments(SensorSpec(fix_noise_m=noise), 0.1, dropout, seed=seed)

    assert links().navigation(30, 3_000_000, 3.0, state) == (3_000_000, state)
    a, b = links(0.5, seed=7), links(0.5, seed=7)
    samples = [a.navigation(i, i * 100_000, 0.1 * i, state)[1] for i in range(200)]
    assert samples == [b.navigation(i, i * 100_000, 0.1 * i, state)[1] for i in range(200)]
    assert samples != [links(0.5, seed=8).navigation(i, i * 100_000, 0.1 * i, state)[1] for i in range(200)]
    dx = [s[0] - 10.0 for s in samples]
    assert abs(sum(dx) / len(dx)) < 0.15 and 0.35 < math.sqrt(sum(d * d for d in dx) / len(dx)) < 0.65
    assert all(s[2:] == state[2:] for s in samples)  # heading and velocities untouched
    gap = links(dropout=(10.0, 2.0))
    assert gap.navigation(99, 9_900_000, 9.9, state) is not None and gap.navigation(100, 10_000_000, 10.0, state) is None
    assert gap.navigation(119, 11_900_000, 11.9, state) is None
    assert gap.navigation(120, 12_000_000, 12.0, state) is not None


def test_loss_is_deterministic_and_about_p():
    drops = [Loss(0.1, 3, "up").drop() for _ in range(1)]
    loss = Loss(0.1, 3, "up")
    pattern = [loss.drop() for _ in range(5000)]
    again = Loss(0.1, 3, "up")
    assert pattern == [again.drop() for _ in range(5000)]
    other = Loss(0.1, 3, "down")
    assert pattern != [other.drop() for _ in range(5000)]  # directions are independent streams
    assert 400 < loss.lost < 600 and drops is not None
    never = Loss(0.0, 3, "up")
    assert not any(never.drop() for _ in range(1000))


def test_delay_line():
    line = DelayLine(2)
    for step in range(5):
        line.push(step, step * 10)
        assert line.due(step) == ([] if step < 2 else [(step - 2) * 10])
    assert DelayLine(0).due(0) == []
