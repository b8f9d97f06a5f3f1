"""The ideal closed loop: a homing law (firmware_py.law, firmware_py.adaptive) stepping the one
plant model (firmware_py.model.plant), with the paper's costs: J_ISE (20), J_E (21), their
standardised forms and J_Tot(std) (REPRODUCTION in the docs), the time of first entry into a
reach radius, the final distance. Pure Python: the service's rollouts fly it
(firmware_py.rollout), and homing-eval and the predictions run it through
sim_bridge.eval.evaluator.simulate, which adds the simulator's navigation sensors (``measure``:
what the controller gets instead of the truth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol

from firmware_py.hold import HoldGate
from firmware_py.law import thruster_pair
from firmware_py.model.costs import standardised
from firmware_py.model.medusa import State
from firmware_py.model.plant import Plant, Sample, Scenario
from firmware_py.navigation import NavigationSettings, PositionEstimator
from firmware_py.planner import Standing
from firmware_py.sea_current_estimate import CurrentEstimator, in_line_of_sight
from firmware_py.side import Side

#: What navigation sensors make of the truth at step i: (fix x, fix y (NaN without a fix), psi, u, v, r).
Measure = Callable[[int, State], tuple[float, float, float, float, float, float]]


class Law(Protocol):
    failed_side: Side

    def command(self, x: float, y: float, psi: float, x_r: float, y_r: float, r: float = 0.0, u: float = 0.0,
                t: float = 0.0) -> float: ...


class StateLaw(Protocol):
    """A law that reads the plant's whole state and clock (sim_bridge.mpc.law): simulate hands it the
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


class ClosedLoop:
    """The closed loop, resumable: ``advance(n)`` runs up to n control periods and says how many
    it ran; ``simulate`` runs it to the end, a rollout (firmware_py.rollout) a slice at a time."""

    def __init__(self, law: Law | StateLaw, scenario: Scenario, record: bool = False, hold: HoldGate | None = None,
                 measure: Measure | None = None, navigation: NavigationSettings | None = None):
        if law.failed_side != scenario.failed_side:
            raise ValueError(f"law is for a failed {law.failed_side} thruster, scenario has {scenario.failed_side}")
        attach = getattr(law, "attach", None)  # a StateLaw (sim_bridge.mpc.law)
        if attach is not None and measure is not None:
            raise ValueError("a law that reads the plant's state (an MPC) cannot fly on sensors")
        self.law, self.scenario, self.hold = law, scenario, hold
        self.plant = Plant(scenario)
        self._command = law.command if attach is None else attach(self.plant)
        self.trajectory: list[Sample] | None = [] if record else None
        self._measure = measure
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
