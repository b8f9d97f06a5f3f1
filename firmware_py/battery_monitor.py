"""Which battery reports to believe (pure; SI; time injected).

The battery policy acts on the energy left, and one wrong BATTERY_STATUS (a gauge that
glitches to 0 %, a counter that runs backwards) would otherwise move the coefficient set,
raise "nothing fits" and flap the system status. A report is believed when it is plausible
against the last believed one: the energy left does not rise by more than a gauge step
(GAUGE_STEP_*), and it does not fall faster than FTC_BATT_PMAX allows (plus a step); and,
after a report that was not believed, when it is plausible against that one too (a gauge
that flaps between two values never gets one of them believed as the gap since the last
believed report widens the bound). A report that is not believed is held back and counted;
the energy left is the last believed report's, which goes stale (unknown) after the
controller's battery timeout. Reports not believed that agree among themselves (each
plausible against the one before it) for PERSIST_S are a real change (a gauge that
recalibrated) and are believed from then on. The operator is told once when the reports become implausible and
once when they are plausible again (``take_notice``).

The energy is judged as the policy derives it (firmware_py.policy.usable_energy) from the
capacity FTC_BATT_J; without a capacity nothing can be judged and every report is believed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from firmware_py.inputs import Battery
from firmware_py.params import FLOAT, ParamDef
from firmware_py.policy import usable_energy

PARAMS = (
    ParamDef("FTC_BATT_PMAX", FLOAT, 500.0, 1.0, 1.0e6, "W",
             "Largest plausible battery draw: a report whose energy left falls faster than this (plus a gauge "
             "step) is not believed; nor one that rises by more than a gauge step."),
)
_DEFAULTS = {d.name: d.default for d in PARAMS}
#: A gauge step: the energy left may move by this fraction of the capacity between two reports
#: (battery_remaining is a whole percent, and gauges jitter by one), but by at least GAUGE_STEP_MIN_J.
GAUGE_STEP_FRACTION = 0.015
GAUGE_STEP_MIN_J = 200.0
#: s: implausible reports that agree among themselves this long are believed (a real change).
PERSIST_S = 10.0
#: s: reports plausible again for this long end an "implausible" episode (said once).
RECOVER_S = 30.0


@dataclass(frozen=True)
class BatteryCheckSettings:
    max_power_w: float = _DEFAULTS["FTC_BATT_PMAX"]

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> "BatteryCheckSettings":
        return cls(max_power_w=params["FTC_BATT_PMAX"])


class BatteryMonitor:
    """The believed battery state, from reports judged one at a time (``report``)."""

    def __init__(self, settings: BatteryCheckSettings = BatteryCheckSettings()) -> None:
        self.settings = settings
        self.battery = Battery()  # the believed state
        self.time: float | None = None  # when it was reported (controller clock)
        self.implausible = 0  # reports not believed
        self.episode = False  # reports are implausible now (told once)
        self._candidate: tuple[float, float, Battery] | None = None  # (since, last t, last report) held back
        self._last: tuple[float, Battery] | None = None  # the last report not believed (None: it was)
        self._plausible_since: float | None = None
        self._notices: list[tuple[str, str]] = []

    def reset_clock(self) -> None:
        """The controller clock went back: what was believed is of another clock (not fresh)."""
        self.time = None
        self._candidate = self._last = None
        self._plausible_since = None

    def report(self, now: float, battery: Battery, capacity_j: float) -> bool:
        """Judge one report at ``now``; True if it is believed."""
        if self.time is None or now < self.time:
            return self._believe(now, battery)
        new = usable_energy(battery.remaining, battery.energy_consumed, capacity_j)
        old = usable_energy(self.battery.remaining, self.battery.energy_consumed, capacity_j)
        last = None
        if self._last is not None and now >= self._last[0]:
            last = usable_energy(self._last[1].remaining, self._last[1].energy_consumed, capacity_j)
        if new is None or old is None or (self._plausible(old, new, now - self.time, capacity_j) and (
                last is None or self._plausible(last, new, now - self._last[0], capacity_j))):
            self._last = None
            self._candidate = None
            if self.episode:
                if self._plausible_since is None:
                    self._plausible_since = now
                elif now - self._plausible_since >= RECOVER_S:
                    self.episode, self._plausible_since = False, None
                    self._notices.append(("NOTICE", "Battery reports plausible again"))
            return self._believe(now, battery)
        self.implausible += 1
        self._plausible_since = None
        self._last = (now, battery)
        if not self.episode:
            self.episode = True
            self._notices.append(("WARNING", f"Battery report implausible ({new / 1000:.1f} kJ left {now - self.time:.1f} s "
                                       f"after {old / 1000:.1f} kJ): not believed, the policy keeps "
                                       f"{old / 1000:.1f} kJ"))
        candidate = self._candidate
        if candidate is not None:
            since, last_t, last = candidate
            before = usable_energy(last.remaining, last.energy_consumed, capacity_j)
            if before is not None and now >= last_t and self._plausible(before, new, now - last_t, capacity_j):
                if now - since >= PERSIST_S:  # they agree among themselves: a real change
                    self._candidate = None
                    self._notices.append(("WARNING", f"Battery reports agree on {new / 1000:.1f} kJ left for "
                                                     f"{now - since:.0f} s: believed"))
                    return self._believe(now, battery)
                self._candidate = (since, now, battery)
                return False
        self._candidate = (now, now, battery)
        return False

    def _plausible(self, before_j: float, after_j: float, dt_s: float, capacity_j: float) -> bool:
        step = max(GAUGE_STEP_FRACTION * capacity_j, GAUGE_STEP_MIN_J)
        return after_j <= before_j + step and after_j >= before_j - step - self.settings.max_power_w * dt_s

    def _believe(self, now: float, battery: Battery) -> bool:
        self.battery, self.time = battery, now
        return True

    def take_notice(self) -> tuple[str, str] | None:
        """The next (severity, text) the operator should hear, once; None if there is nothing new."""
        return self._notices.pop(0) if self._notices else None

