"""The closed loop of a homing law in-process: the law object the service flies
(firmware_py.law, firmware_py.adaptive) stepping the one plant model
(sim_bridge.plant), with the paper's costs: J_ISE (20), J_E (21), their
standardised forms and J_Tot(std) (REPRODUCTION.md), the time of first entry
into a reach radius, the final distance. homing-eval, the predictions and the
tests run this; the SITL runs the same plant with the law in another process.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol

from firmware_py.hold import HoldGate
from firmware_py.law import thruster_pair
from firmware_py.current_estimate import CurrentEstimator, in_line_of_sight
from firmware_py.navigation import NavigationSettings, PositionEstimator
from firmware_py.planner import Standing
from firmware_py.side import Side
from sim_bridge.costs import standardised
from sim_bridge.medusa import State
from sim_bridge.plant import Plant, Sample, Scenario
from sim_bridge.sensors import NavigationSensors, SensorSpec


class Law(Protocol):
    failed_side: Side

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float: ...


class StateLaw(Protocol):
    """A law that reads the plant's whole state and clock (sim_bridge.mpc): simulate hands it the
    plant at the start of the run and calls the command function it returns, with a Law's arguments."""

    failed_side: Side

    def attach(self, plant: Plant) -> Callable[[float, float, float, float, float], float]: ...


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
    energy_to_reach_j: float | None = None  # J drawn up to and with the first sample inside the reach radius
    trajectory: list[Sample] | None = None  # one per sample t_i (record=True)

    def summary(self) -> dict:
        keys = ("j_ise", "j_e", "j_ise_std", "j_e_std", "j_tot_std", "t_reach_s", "final_distance_m",
                "battery_exhausted_s", "energy_left_j")
        return {k: getattr(self, k) for k in keys}


def simulate(law: Law | StateLaw, scenario: Scenario, lam: float | None = None, record: bool = False,
             hold: HoldGate | None = None, sensors: SensorSpec | None = None,
             navigation: NavigationSettings | None = None, seed: int = 0) -> Result:
    """Run the closed loop from scenario.x0 and accumulate the paper's costs.

    With ``hold`` the thruster is off while the gate holds (firmware_py.hold).
    With a battery (scenario.battery_energy_j) the thruster and the hotel load
    stop when it runs out; J_E counts what was drawn. A law with ``observe``
    (firmware_py.adaptive) is fed the energy left, the distance, the time left, the
    current estimate and where the vehicle stands (for its rollouts).

    With ``sensors`` (sim_bridge.sensors, seeded by ``seed``) the law flies on what the
    controller gets, not on the truth: heading and velocities as measured, the position
    from firmware_py.navigation's estimator (``navigation``: its settings, the
    controller's defaults if None) on the fixes; without a valid position the thruster
    is off, as in the controller's NAV_FAILSAFE. The costs are always the truth's.

    A StateLaw (one with ``attach``) flies on the plant's own state, so not on sensors.
    """
    loop = ClosedLoop(law, scenario, record, hold, sensors, navigation, seed)
    loop.advance(scenario.steps + 1)
    return loop.result(lam)


class ClosedLoop:
    """The closed loop, resumable: ``advance(n)`` runs up to n control periods and says how many
    it ran; ``simulate`` runs it to the end, a rollout (sim_bridge.rollout) a slice at a time."""

    def __init__(self, law: Law | StateLaw, scenario: Scenario, record: bool = False, hold: HoldGate | None = None,
                 sensors: SensorSpec | None = None, navigation: NavigationSettings | None = None, seed: int = 0):
        if law.failed_side != scenario.failed_side:
            raise ValueError(f"law is for a failed {law.failed_side} thruster, scenario has {scenario.failed_side}")
        attach = getattr(law, "attach", None)  # a StateLaw (sim_bridge.mpc)
        if attach is not None and sensors is not None and not sensors.ideal:
            raise ValueError("a law that reads the plant's state (an MPC) cannot fly on sensors")
        self.law, self.scenario, self.hold = law, scenario, hold
        self.plant = Plant(scenario)
        self._command = law.command if attach is None else attach(self.plant)
        self.trajectory: list[Sample] | None = [] if record else None
        self._measure = None if sensors is None or sensors.ideal else \
            NavigationSensors(sensors, scenario.dt, seed).measure
        self._estimator = PositionEstimator(navigation or NavigationSettings())
        # the controller's own estimate of the sea, for a law that adapts (firmware_py.adaptive)
        self._currents = CurrentEstimator() if hasattr(law, "observe") else None

    @property
    def done(self) -> bool:
        return self.plant.done

    def advance(self, steps: int) -> int:
        """Run up to ``steps`` more control periods (fewer at the end); returns how many ran."""
        plant, scenario, hold = self.plant, self.scenario, self.hold
        x_r, y_r = scenario.target
        law = self.law
        command, failed, horizon = self._command, scenario.failed_side, scenario.duration
        observe = getattr(law, "observe", None)
        to_thrusters, step, battery = plant.command, plant.step, plant.battery
        measure, estimator, currents, trajectory = self._measure, self._estimator, self._currents, self.trajectory
        record = trajectory is not None
        current = estimate = None
        count = min(steps, plant.n + 1 - plant.index)
        for _ in range(count):
            x, y, psi, u, v, r = plant.state
            known = True
            fix = (x, y)
            if measure is not None:  # the controller's view: measured heading, velocities and yaw rate; estimated position
                fix_x, fix_y, psi, u, v, r = measure(plant.index, plant.state)
                fix = None if fix_x != fix_x else (fix_x, fix_y)
                position = estimator.update(plant.t_s, fix, psi, u, v)
                known = position is not None
                if known:
                    x, y = position
            if currents is not None:
                estimate = currents.update(plant.t_s, fix, psi, u, v)
                current = in_line_of_sight(estimate, x, y, x_r, y_r) if known else None
            off = (battery is not None and battery.depleted) or not known
            holding = False
            if observe is not None or hold is not None:
                distance = math.hypot(x - x_r, y - y_r) if measure is not None else plant.distance
                if hold is not None:  # the gate moves only while the thruster could drive
                    holding = hold.holding if off else hold.update(distance)
                if observe is not None:
                    t_s = plant.t_s
                    def stand(t_s=t_s, x=x, y=y, psi=psi, u=u, v=v, holding=holding, estimate=estimate):
                        return Standing(t_s, (x, y, psi, u, v, plant.state[5]), holding,
                                        (estimate.north_mps, estimate.east_mps) if estimate is not None
                                        and estimate.north_mps == estimate.north_mps else None,
                                        plant.energy_left_j, horizon - t_s)
                    observe(t_s, plant.energy_left_j, distance if known else math.inf, horizon - t_s,
                            hold is not None, current, stand if known else None)
            if off or holding:
                to_thrusters(0.0, 0.0)
            else:
                to_thrusters(*thruster_pair(command(x, y, psi, x_r, y_r, r, u, plant.t_s), failed))
            sample = step(record)
            if record:
                trajectory.append(sample)
        return count

    def result(self, lam: float | None = None) -> Result:
        out = self.plant.outcome()
        return Result(j_ise=out["j_ise"], j_e=out["j_e"], **standardised(out["j_ise"], out["j_e"], lam),
                      t_reach_s=out["t_reach_s"], final_distance_m=out["final_distance_m"],
                      final_state=self.plant.state, battery_exhausted_s=out["battery_exhausted_s"],
                      energy_left_j=out["energy_left_j"], energy_to_reach_j=out["energy_to_reach_j"],
                      trajectory=self.trajectory)
