"""The one plant model: the MEDUSA vehicle and what stands between a thruster
command and the water, stepped once per control period dT.

A :class:`Plant` holds the vehicle state (firmware_py.model.medusa), the thruster
driver (it holds the last command it received and cuts it to 0 when its
watchdog expires; the failed thruster produces nothing), the thrusters'
dynamics (firmware_py.model.actuator: delay, dead zone, rate limit, lag; the power
model runs on the propeller's speed, not the command), the battery (when the
scenario has one: once it is empty the thrusters and the hotel load stop) and
the paper's cost sums (firmware_py.model.costs). Its step samples the electrical power
and the costs at t_i = i dT and integrates the state to t_{i+1}; the last
sample, at t_n = T_f, does not move the vehicle.

homing-eval's closed loop (sim_bridge.eval.evaluator.simulate), the SITL bridge and
the predictions step this class and nothing else, so a physical term is added
here (and in the batch kernels, sim_bridge.eval.batch, which are tested equal to it)
and nowhere in their loops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from firmware_py.model import medusa
from firmware_py.model.actuator import Thruster
from firmware_py.model.battery import Battery, BatteryParams
from firmware_py.model.costs import CostSums
from firmware_py.model.medusa import State
from firmware_py.model.paper import CHI_0W
from firmware_py.model.sea_current import SteadyCurrent
from firmware_py.model.vehicle import PAPER, ActuatorParams, MedusaParams, Vehicle
from firmware_py.side import Side

INTEGRATORS = ("euler", "rk4")
#: No setting of a run is larger in magnitude (m, s, m/s, J): beyond it the physics overflow
#: (OverflowError from a square) and the float32 of the wire cannot hold the state.
MAGNITUDE_LIMIT = 1e9
#: The shortest control period (s): the plant's clock counts whole microseconds, so a shorter dt
#: rounds by more than 0.05 % (4e-7 s rounded to 0 us: every sample at t = 0, all dropped as stale).
MIN_DT = 1e-3


def _within(values, limit: float = MAGNITUDE_LIMIT) -> bool:
    """Every value finite and at most ``limit`` in magnitude."""
    return all(math.isfinite(v) and abs(v) <= limit for v in values)


@dataclass(frozen=True)
class Scenario:
    """Everything about a run except the law. SI units."""

    x0: State = CHI_0W
    target: tuple[float, float] = (0.0, 0.0)  # m, local NED
    duration: float = 1600.0  # s, T_f
    dt: float = 0.1  # s, control and cost sampling period
    current: tuple[float, float] = (0.0, 0.0)  # m/s, inertial (north, east): constant, or the mean
    #: A slow variation about it (None: constant): an object whose process(mean, dt) steps it (the
    #: simulator's Gauss-Markov CurrentVariation, sim_bridge.world.sea_current)
    current_variation: Any = None
    failed_side: Side = Side.STARBOARD
    reach_radius: float = 1.5  # m
    integrator: str = "euler"
    substeps: int = 4  # RK4 substeps per dt
    battery_energy_j: float | None = None  # usable energy at start; None: unlimited
    params: MedusaParams = field(default=PAPER.params, repr=False)  # the vehicle model (Table 2 by default)
    actuator: ActuatorParams = PAPER.actuator  # the thrusters' dynamics (ideal by default)
    vehicle: str = PAPER.name  # the vehicle file the two come from, for records

    @classmethod
    def for_vehicle(cls, vehicle: Vehicle, **settings) -> "Scenario":
        """A scenario flying ``vehicle`` (its model, thrusters and name)."""
        return cls(params=vehicle.params, actuator=vehicle.actuator, vehicle=vehicle.name, **settings)

    def __post_init__(self) -> None:
        object.__setattr__(self, "failed_side", Side.parse(self.failed_side))
        if len(self.x0) != 6 or not _within(self.x0):
            raise ValueError(f"x0 must be 6 finite numbers of magnitude <= {MAGNITUDE_LIMIT:g}, got {self.x0!r}")
        for name in ("target", "current"):
            if not _within(getattr(self, name)):
                raise ValueError(f"{name} must be finite, of magnitude <= {MAGNITUDE_LIMIT:g}, "
                                 f"got {getattr(self, name)!r}")
        if not (MIN_DT <= self.dt <= MAGNITUDE_LIMIT):
            raise ValueError(f"dt must be in [{MIN_DT:g}, {MAGNITUDE_LIMIT:g}] s (the plant's clock counts whole "
                             f"microseconds), got {self.dt!r}")
        if not (0 <= self.duration <= MAGNITUDE_LIMIT):
            raise ValueError(f"duration must be in [0, {MAGNITUDE_LIMIT:g}] s, got {self.duration!r}")
        if not (0 < self.reach_radius <= MAGNITUDE_LIMIT):
            raise ValueError(f"reach radius must be in (0, {MAGNITUDE_LIMIT:g}] m, got {self.reach_radius!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        if self.battery_energy_j is not None and not 0 < self.battery_energy_j <= MAGNITUDE_LIMIT:
            raise ValueError(f"battery energy must be in (0, {MAGNITUDE_LIMIT:g}] J, got {self.battery_energy_j!r}")
        if self.substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {self.substeps!r}")

    @property
    def steps(self) -> int:
        """n = T_f / dT (the sums run over i = 0..n)."""
        return int(round(self.duration / self.dt))


def whole_microseconds(seconds: float) -> int:
    """The plant's own clock counts whole microseconds (no float round-off at a timeout's boundary;
    not a wire unit: those are firmware_py.mavlink.units')."""
    return int(round(seconds * 1e6))


class Sample(NamedTuple):
    """What the plant did over one control period, as seen at its start t_i. SI units;
    commands are the thruster references in [-100, 100]. The first ten fields are
    closed_loop.Result.trajectory's historical layout."""

    t_s: float
    x_m: float
    y_m: float
    psi_rad: float
    u_mps: float
    v_mps: float
    r_radps: float
    a_port: float  # what the thrusters were driven with (watchdog, failed side and battery applied)
    a_stbd: float
    power_w: float  # electrical power delivered by the battery (thrusters + hotel load)
    cmd_port: float  # the command the driver holds (0 once its watchdog expired)
    cmd_stbd: float
    distance_m: float  # to the recovery point
    energy_used_j: float  # battery energy used so far (J_E when there is no battery)
    battery_pct: float  # % of the usable energy left (100 without a battery)
    current_n_mps: float  # the sea's current over the period, north
    current_e_mps: float  # and east

    @property
    def state(self) -> medusa.State:
        return (self.x_m, self.y_m, self.psi_rad, self.u_mps, self.v_mps, self.r_radps)


class CommandWatchdog:
    """What a thruster driver does with its commands: hold the last one, and cut
    the thrust to 0 when none arrived for longer than the timeout (None: never).

    Time in integer microseconds: a command received at t_c is applied while
    t - t_c <= timeout.
    """

    __slots__ = ("timeout_us", "t_last_us", "a_port", "a_stbd", "expired_steps")

    def __init__(self, timeout_s: float | None):
        if timeout_s is not None and not (timeout_s > 0 and math.isfinite(timeout_s)):
            raise ValueError(f"command timeout must be > 0, got {timeout_s!r}")
        self.timeout_us = None if timeout_s is None else whole_microseconds(timeout_s)
        self.t_last_us: int | None = None
        self.a_port = self.a_stbd = 0.0
        self.expired_steps = 0  # steps at which a command had been received but timed out

    def update(self, t_us: int, a_port: float, a_stbd: float) -> None:
        self.t_last_us = t_us
        self.a_port = a_port
        self.a_stbd = a_stbd

    def live(self, t_us: int) -> bool:
        last = self.t_last_us
        return last is not None and (self.timeout_us is None or t_us - last <= self.timeout_us)

    def command(self, t_us: int) -> tuple[float, float]:
        """(a_port, a_stbd) to drive the thrusters with at ``t_us``."""
        if self.t_last_us is None:
            return 0.0, 0.0
        if self.timeout_us is not None and t_us - self.t_last_us > self.timeout_us:
            self.expired_steps += 1
            return 0.0, 0.0
        return self.a_port, self.a_stbd


class Plant:
    """The vehicle, its thruster driver and battery, and the cost sums, from scenario.x0.

    ``command(a_port, a_stbd)`` is the driver receiving a command now; ``step()``
    runs one control period. ``command_timeout_s`` is the driver's watchdog
    (None: it holds the last command for ever, as the paper's loop assumes).
    """

    def __init__(self, scenario: Scenario, command_timeout_s: float | None = None):
        self.scenario = scenario
        self.dt = scenario.dt
        self.dt_us = whole_microseconds(scenario.dt)
        self.n = scenario.steps
        self.x_r, self.y_r = scenario.target
        self.index = 0  # i of the next sample
        self.state: medusa.State = tuple(float(v) for v in scenario.x0)  # type: ignore[assignment]
        self.watchdog = CommandWatchdog(command_timeout_s)
        self.battery = None if scenario.battery_energy_j is None else \
            Battery(BatteryParams(usable_energy_j=scenario.battery_energy_j))
        self.costs = CostSums(scenario.dt, scenario.reach_radius)
        self._failed = scenario.failed_side
        self._params = scenario.params
        variation = scenario.current_variation
        self.current = SteadyCurrent(scenario.current) if variation is None else \
            variation.process(scenario.current, scenario.dt)
        self._rk4_substeps = scenario.substeps if scenario.integrator == "rk4" else 0
        h = scenario.dt / max(1, self._rk4_substeps)  # the integration step
        self.thrusters = None if scenario.actuator.ideal else \
            (Thruster(scenario.actuator, h), Thruster(scenario.actuator, h))  # port, starboard

    # -- where the vehicle is now (t_i) ------------------------------------------

    @property
    def t_s(self) -> float:
        return self.index * self.dt

    @property
    def t_us(self) -> int:
        return self.index * self.dt_us

    @property
    def done(self) -> bool:
        """Every sample i = 0..n has been taken."""
        return self.index > self.n

    @property
    def distance(self) -> float:
        x, y = self.state[0], self.state[1]
        return math.sqrt((x - self.x_r) ** 2 + (y - self.y_r) ** 2)

    @property
    def battery_empty(self) -> bool:
        return self.battery is not None and self.battery.depleted

    @property
    def energy_left_j(self) -> float | None:
        """Usable energy left (J); None with an unlimited battery."""
        return None if self.battery is None else self.battery.remaining_j

    # -- the control period ----------------------------------------------------

    def command(self, a_port: float, a_stbd: float) -> None:
        """The thruster driver receives a command at the current time."""
        self.watchdog.update(self.index * self.dt_us, a_port, a_stbd)

    def step(self, record: bool = True) -> Sample | None:
        """Sample t_i (power, costs), then integrate to t_{i+1} with what the
        thrusters do (unless t_i is the last sample, T_f). Returns the Sample
        (None with ``record=False``: the closed loop's fast path)."""
        i = self.index
        t_s, t_us = i * self.dt, i * self.dt_us
        state = self.state
        watchdog, battery, thrusters = self.watchdog, self.battery, self.thrusters
        current = self.current.next()
        cmd_port, cmd_stbd = watchdog.command(t_us)
        if battery is not None and battery.depleted:
            drive_port = drive_stbd = 0.0
        else:
            drive_port, drive_stbd = medusa.applied_commands(cmd_port, cmd_stbd, self._failed)
        if thrusters is None:  # the paper's ideal thrusters: the propellers follow the drive at once
            a_port, a_stbd = drive_port, drive_stbd
            p_el = medusa.electrical_power(state, a_port, a_stbd, self._params)
        else:  # the propellers' mean speeds over the first integration step; a driver that is off draws nothing
            on_port, a_port = thrusters[0].step(drive_port)
            on_stbd, a_stbd = thrusters[1].step(drive_stbd)
            p_el = medusa.electrical_power(state, a_port if on_port != 0.0 else 0.0,
                                           a_stbd if on_stbd != 0.0 else 0.0, self._params)
        if battery is not None:  # what the pack delivers: all, what is left, or nothing once empty
            p_el = battery.draw(p_el, self.dt, t_s)
            if p_el == 0.0:  # empty: thrusters and hotel load stop
                a_port = a_stbd = drive_port = drive_stbd = 0.0
        x, y = state[0], state[1]
        dist2 = (x - self.x_r) ** 2 + (y - self.y_r) ** 2
        costs = self.costs
        costs.add(t_s, dist2, p_el)
        sample = None
        if record:
            live = watchdog.live(t_us)
            if battery is None:
                used, left = costs.j_e, 100.0
            else:
                used, left = battery.energy_used_j, 100.0 * battery.remaining_fraction
            sample = Sample(t_s, *state, a_port, a_stbd, p_el, watchdog.a_port if live else 0.0,
                            watchdog.a_stbd if live else 0.0, math.sqrt(dist2), used, left, *current)
        if i < self.n:
            self.state = self._integrate(state, current, a_port, a_stbd, drive_port, drive_stbd)
        self.index = i + 1
        return sample

    def _integrate(self, state: State, current: tuple[float, float], a_port: float, a_stbd: float,
                   drive_port: float, drive_stbd: float) -> State:
        """The state one control period on in ``current``: thrust from the propellers' speeds a_*,
        the drives held (with thruster dynamics, every integration step moves the propellers on)."""
        params, substeps = self._params, self._rk4_substeps
        if not substeps:
            return medusa.step_euler(state, a_port, a_stbd, self.dt, params, current)
        thrusters = self.thrusters
        if thrusters is None:
            return medusa.step_rk4(state, a_port, a_stbd, self.dt, params, current, substeps)
        h = self.dt / substeps
        for k in range(substeps):
            if k:
                a_port, a_stbd = thrusters[0].step(drive_port)[1], thrusters[1].step(drive_stbd)[1]
            state = medusa.step_rk4(state, a_port, a_stbd, h, params, current, 1)
        return state

    # -- the outcome -----------------------------------------------------------

    def outcome(self) -> dict:
        """The costs so far and where it ended, SI (homing-eval's JSON keys)."""
        costs, battery = self.costs, self.battery
        return {"j_ise": costs.j_ise, "j_e": costs.j_e, "t_reach_s": costs.t_reach_s,
                "final_distance_m": math.hypot(self.state[0] - self.x_r, self.state[1] - self.y_r),
                "battery_exhausted_s": None if battery is None else battery.depleted_at_s,
                "energy_left_j": self.energy_left_j, "energy_to_reach_j": costs.energy_to_reach_j}
