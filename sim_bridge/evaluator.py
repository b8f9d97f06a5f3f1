"""Closed-loop evaluation of a homing law on the MEDUSA model, with the costs
of the paper: J_ISE (20), J_E (21), their standardised forms and J_Tot(std)
(REPRODUCTION.md), time of first entry into a reach radius, final distance.

The law is the very ``firmware_py.law`` object the service flies; the plant is
``sim_bridge.medusa``. Costs are sampled at t_i = i dT for i = 0..n, n = T_f/dT,
as the sums (20)-(21) are written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from firmware_py.hold import HoldGate
from firmware_py.law import thruster_pair
from firmware_py.side import Side
from sim_bridge import medusa
from sim_bridge.battery import Battery, BatteryParams
from sim_bridge.costs import standardised
from sim_bridge.medusa import DEFAULT_PARAMS, MedusaParams, State
from sim_bridge.paper import CHI_0W

INTEGRATORS = ("euler", "rk4")


class Law(Protocol):
    failed_side: Side

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float) -> float: ...


@dataclass(frozen=True)
class Scenario:
    """Everything about a run except the law. SI units."""

    x0: State = CHI_0W
    target: tuple[float, float] = (0.0, 0.0)  # m, local NED
    duration: float = 1600.0  # s, T_f
    dt: float = 0.1  # s, control and cost sampling period
    current: tuple[float, float] = (0.0, 0.0)  # m/s, inertial (north, east)
    failed_side: Side = Side.STARBOARD
    reach_radius: float = 1.5  # m
    integrator: str = "euler"
    substeps: int = 4  # RK4 substeps per dt
    battery_energy_j: float | None = None  # usable energy at start; None: unlimited
    params: MedusaParams = field(default=DEFAULT_PARAMS, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "failed_side", Side.parse(self.failed_side))
        if len(self.x0) != 6 or not all(math.isfinite(v) for v in self.x0):
            raise ValueError(f"x0 must be 6 finite numbers, got {self.x0!r}")
        if not all(math.isfinite(v) for v in (*self.target, *self.current)):
            raise ValueError("target and current must be finite")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be > 0, got {self.dt!r}")
        if not (self.duration >= 0 and math.isfinite(self.duration)):
            raise ValueError(f"duration must be >= 0, got {self.duration!r}")
        if not self.reach_radius > 0:
            raise ValueError(f"reach radius must be > 0, got {self.reach_radius!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        if self.battery_energy_j is not None and not (self.battery_energy_j > 0 and math.isfinite(self.battery_energy_j)):
            raise ValueError(f"battery energy must be finite and > 0, got {self.battery_energy_j!r}")
        if self.substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {self.substeps!r}")

    @property
    def steps(self) -> int:
        """n = T_f / dT (the sums run over i = 0..n)."""
        return int(round(self.duration / self.dt))

    def step(self, state: State, a_port: float, a_stbd: float) -> State:
        """One control period of the plant, failed thruster forced off."""
        a_port, a_stbd = medusa.applied_commands(a_port, a_stbd, self.failed_side)
        if self.integrator == "euler":
            return medusa.step_euler(state, a_port, a_stbd, self.dt, self.params, self.current)
        return medusa.step_rk4(state, a_port, a_stbd, self.dt, self.params, self.current, self.substeps)

    def power(self, state: State, a_port: float, a_stbd: float) -> float:
        """Electrical power (W) drawn at this state and command."""
        a_port, a_stbd = medusa.applied_commands(a_port, a_stbd, self.failed_side)
        return medusa.electrical_power(state, a_port, a_stbd, self.params)


@dataclass
class Result:
    j_ise: float  # m^2 s, eq. (20)
    j_e: float  # J, eq. (21)
    j_ise_std: float
    j_e_std: float
    j_tot_std: float | None  # None when no lambda applies (reference law)
    t_reach_s: float | None  # first t_i with distance < reach radius
    final_distance_m: float
    final_state: State
    battery_exhausted_s: float | None = None  # when the battery ran out (None: never)
    energy_left_j: float | None = None  # None with an unlimited battery
    trajectory: list[tuple[float, ...]] | None = None  # (t, x, y, psi, u, v, r, a_port, a_stbd, P)

    def summary(self) -> dict:
        keys = ("j_ise", "j_e", "j_ise_std", "j_e_std", "j_tot_std", "t_reach_s", "final_distance_m",
                "battery_exhausted_s", "energy_left_j")
        return {k: getattr(self, k) for k in keys}


def simulate(law: Law, scenario: Scenario, lam: float | None = None, record: bool = False,
             hold: HoldGate | None = None) -> Result:
    """Run the closed loop from scenario.x0 and accumulate the paper's costs.

    With ``hold`` the thruster is off while the gate holds (firmware_py.hold).
    With a battery (scenario.battery_energy_j) the thruster and the hotel load
    stop when it runs out; J_E counts what was drawn.
    """
    if law.failed_side != scenario.failed_side:
        raise ValueError(f"law is for a failed {law.failed_side} thruster, scenario has {scenario.failed_side}")
    x_r, y_r = scenario.target
    dt, n = scenario.dt, scenario.steps
    reach2 = scenario.reach_radius ** 2
    command, step, power = law.command, scenario.step, scenario.power
    observe = getattr(law, "observe", None)  # a law that adapts to the battery (firmware_py.adaptive)
    failed = scenario.failed_side
    state = tuple(float(v) for v in scenario.x0)
    j_ise = j_e = 0.0
    t_reach = None
    battery = None if scenario.battery_energy_j is None else Battery(BatteryParams(scenario.battery_energy_j))
    trajectory = [] if record else None
    for i in range(n + 1):
        x, y, psi = state[0], state[1], state[2]
        dist2 = (x - x_r) ** 2 + (y - y_r) ** 2
        if observe is not None:
            energy_left = None if battery is None else battery.remaining_j
            observe(i * dt, energy_left, math.sqrt(dist2), scenario.duration - i * dt, hold is not None)
        empty = battery is not None and battery.depleted
        if empty or (hold is not None and hold.update(math.sqrt(dist2))):
            a_port = a_stbd = 0.0
        else:
            a_port, a_stbd = thruster_pair(command(x, y, psi, x_r, y_r), failed)
        p_el = power(state, a_port, a_stbd)
        if battery is not None:  # what the pack delivers: all, what is left, or nothing once empty
            p_el = battery.draw(p_el, dt, i * dt)
        j_ise += dist2 * dt
        j_e += p_el * dt
        if t_reach is None and dist2 < reach2:
            t_reach = i * dt
        if trajectory is not None:
            trajectory.append((i * dt, *state, a_port, a_stbd, p_el))
        if i < n:
            state = step(state, a_port, a_stbd)
    final = math.hypot(state[0] - x_r, state[1] - y_r)
    return Result(j_ise=j_ise, j_e=j_e, **standardised(j_ise, j_e, lam), t_reach_s=t_reach,
                  final_distance_m=final, final_state=state,
                  battery_exhausted_s=None if battery is None else battery.depleted_at_s,
                  energy_left_j=None if battery is None else battery.remaining_j, trajectory=trajectory)
