"""The thruster driver's watchdog (firmware_py.model.plant.CommandWatchdog)."""

from __future__ import annotations

import pytest

from firmware_py.model.plant import CommandWatchdog

# --- the thruster driver's watchdog -----------------------------------------------

def test_watchdog_holds_the_last_command_then_cuts_to_zero():
    dog = CommandWatchdog(0.5)
    assert dog.command(0) == (0.0, 0.0)  # nothing received yet
    dog.update(1_000_000, 42.0, 0.0)
    assert dog.command(1_000_000) == (42.0, 0.0)
    assert dog.command(1_500_000) == (42.0, 0.0)  # exactly the timeout: still held
    assert dog.live(1_500_000) and not dog.live(1_500_001)
    assert dog.command(1_600_000) == (0.0, 0.0)
    assert dog.expired_steps == 1
    dog.update(1_700_000, -5.0, 3.0)  # a new command revives the thruster
    assert dog.command(1_700_000) == (-5.0, 3.0)
    with pytest.raises(ValueError):
        CommandWatchdog(0.0)


def test_watchdog_steps_at_dt():
    """With dT = 0.1 s and a 0.5 s timeout, five more periods fly the last command."""
    dog = CommandWatchdog(0.5)
    dog.update(0, 30.0, 0.0)
    applied = [dog.command(i * 100_000)[0] for i in range(10)]
    assert applied == [30.0] * 6 + [0.0] * 4
