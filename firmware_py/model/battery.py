"""A simple battery monitor for the SITL plant (SI units; MAVLink units live in sitl_link).

The pack is a 4S lithium-ion battery seen through its usable energy: the
energy that is left for the homing manoeuvre when the thruster fails
(``usable_energy_j``, option ``--battery-energy``). Its open-circuit voltage
falls linearly with the energy left, from 16.8 V (4.2 V a cell) full to 15.2 V
(3.8 V a cell) at the end of the usable window, 16.0 V nominal in the middle;
there is no internal resistance, so the current is I = P / V.

What the plant draws is the model's electrical power (thrusters plus the hotel
load, ``Scenario.power``), so the energy used after a mission is J_E of
eq. (21) exactly. Exhaustion follows homing-eval's ``--battery-energy``
(sim_bridge.eval.evaluator.simulate): in the period in which the usable energy runs
out the pack gives what is left; from then on it is *depleted*, the thrusters
and the hotel load stop and nothing more is drawn (J_E stops growing).

Default usable energy: 200 kJ (55.6 Wh, about a quarter of a 4S 14 Ah pack),
four times what a 1600 s homing from chi0w needs (49-54 kJ, Table 4). The
battery-aware issue uses 46 kJ, between the lambda = 0.95 and 0.05 needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

DEFAULT_USABLE_ENERGY_J = 200e3


class ChargeState(IntEnum):
    """How full the pack is, in MAV_BATTERY_CHARGE_STATE's values (encoded by sitl_link)."""

    OK = 1
    LOW = 2
    CRITICAL = 3
    EMERGENCY = 4


@dataclass(frozen=True)
class BatteryParams:
    usable_energy_j: float = DEFAULT_USABLE_ENERGY_J  # J at the start of the run
    v_full: float = 16.8  # V, open circuit with all the usable energy left
    v_empty: float = 15.2  # V, open circuit at the end of the usable energy
    low_fraction: float = 0.20  # charge state LOW at or below this
    critical_fraction: float = 0.10  # CRITICAL
    emergency_fraction: float = 0.05  # EMERGENCY (and at 0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.usable_energy_j) and self.usable_energy_j > 0):
            raise ValueError(f"usable battery energy must be > 0 J, got {self.usable_energy_j!r}")
        if not (0 < self.v_empty <= self.v_full and math.isfinite(self.v_full)):
            raise ValueError(f"need 0 < v_empty <= v_full, got {self.v_empty!r}, {self.v_full!r}")
        if not 0 <= self.emergency_fraction <= self.critical_fraction <= self.low_fraction <= 1:
            raise ValueError("need 0 <= emergency <= critical <= low <= 1")


@dataclass(frozen=True)
class BatteryStatus:
    """A snapshot in SI units (encoded to MAVLink by sitl_link.battery_status)."""

    voltage_v: float
    current_a: float
    charge_used_c: float
    energy_used_j: float
    remaining_fraction: float
    time_remaining_s: float | None
    charge_state: ChargeState
    depleted: bool


class Battery:
    """Coulomb and energy counter over an ideal linear pack.

    ``draw(power_w, dt_s)`` integrates one period at constant power; time is
    whatever the caller says (simulated time), never a clock.
    """

    def __init__(self, params: BatteryParams = BatteryParams()):
        self.params = params
        self.energy_used_j = 0.0  # J drawn, at most the usable energy
        self.charge_used_c = 0.0  # C
        self.elapsed_s = 0.0
        self.current_a = 0.0
        self.depleted_at_s: float | None = None

    @property
    def remaining_fraction(self) -> float:
        left = 1.0 - self.energy_used_j / self.params.usable_energy_j
        return 0.0 if left < 0.0 else left

    @property
    def remaining_j(self) -> float:
        return self.remaining_fraction * self.params.usable_energy_j

    @property
    def depleted(self) -> bool:
        return self.energy_used_j >= self.params.usable_energy_j

    def voltage(self) -> float:
        p = self.params
        return p.v_empty + (p.v_full - p.v_empty) * self.remaining_fraction

    def draw(self, power_w: float, dt_s: float, t_s: float | None = None) -> float:
        """Draw ``power_w`` (W, >= 0) for the period [t_s, t_s + dt_s]; returns the
        power actually delivered (W): all of it, what is left in the period in which
        the pack runs out (then ``depleted_at_s = t_s``), 0 once it is depleted."""
        if power_w < 0.0 or power_w != power_w:
            power_w = 0.0
        t_s = self.elapsed_s if t_s is None else t_s
        left = self.params.usable_energy_j - self.energy_used_j
        if left <= 0.0:
            power_w = 0.0
        elif power_w * dt_s >= left:  # runs out during this period: what is left
            power_w = left / dt_s
            self.depleted_at_s = t_s
        current = power_w / self.voltage()
        self.current_a = current
        if power_w > 0.0:
            if self.depleted_at_s == t_s:
                self.energy_used_j = self.params.usable_energy_j
            else:
                self.energy_used_j += power_w * dt_s
            self.charge_used_c += current * dt_s
        self.elapsed_s = t_s + dt_s
        return power_w

    def charge_state(self) -> ChargeState:
        p, left = self.params, self.remaining_fraction - 1e-12  # at the threshold counts as below
        if left <= p.emergency_fraction:
            return ChargeState.EMERGENCY
        if left <= p.critical_fraction:
            return ChargeState.CRITICAL
        if left <= p.low_fraction:
            return ChargeState.LOW
        return ChargeState.OK

    def time_remaining(self) -> float | None:
        """s left at the mean power drawn so far; None before anything was drawn."""
        if self.elapsed_s <= 0.0 or self.energy_used_j <= 0.0:
            return None
        mean_power = self.energy_used_j / self.elapsed_s
        return self.remaining_j / mean_power

    def status(self) -> BatteryStatus:
        return BatteryStatus(
            voltage_v=self.voltage(), current_a=self.current_a, charge_used_c=self.charge_used_c,
            energy_used_j=self.energy_used_j, remaining_fraction=self.remaining_fraction,
            time_remaining_s=self.time_remaining(), charge_state=self.charge_state(),
            depleted=self.depleted)
