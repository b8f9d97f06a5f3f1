"""homing-eval's closed loop: the ideal closed loop of the model (firmware_py.model.closed_loop: the
controller core's own control step on the plant), on the truth or on the simulator's navigation
sensors (sim_bridge.world.sensors), with the paper's costs, and with obstacles the collision judge at
every plant sample (sim_bridge.world.obstacles). homing-eval, the predictions and the tests run this;
the SITL runs the same plant with the controller in another process.
"""

from __future__ import annotations

from typing import Sequence

from firmware_py.hold import HoldGate
from firmware_py.model.closed_loop import ClosedLoop, Law, ParamChange, PlanChange, Result, RouteSetup, StateLaw
from firmware_py.model.plant import Scenario
from firmware_py.navigation import NavigationSettings
from sim_bridge.world.obstacles import CollisionJudge
from sim_bridge.world.sensors import NavigationSensors, SensorSpec


def simulate(law: Law | StateLaw, scenario: Scenario, lam: float | None = None, record: bool = False,
             hold: HoldGate | None = None, sensors: SensorSpec | None = None,
             navigation: NavigationSettings | None = None, seed: int = 0,
             collisions: CollisionJudge | None = None, route: RouteSetup | None = None,
             changes: Sequence[PlanChange | ParamChange] = ()) -> Result:
    """Run the closed loop from scenario.x0 and accumulate the paper's costs.

    With ``hold`` the thruster is off while the gate holds (firmware_py.hold).
    With a battery (scenario.battery_energy_j) the thruster and the hotel load
    stop when it runs out; J_E counts what was drawn. A law with ``observe``
    (firmware_py.adaptive) is fed the energy left, the distance, the time left, the
    current estimate and where the vehicle stands (for its rollouts).

    With ``sensors`` (sim_bridge.world.sensors, seeded by ``seed``) the law flies on what the
    controller gets, not on the truth: heading and velocities as measured, the position
    from firmware_py.navigation's estimator (``navigation``: its settings, the
    controller's defaults if None) on the fixes; without a valid position the thruster
    is off (NAV_FAILSAFE). The costs are always the truth's.

    A StateLaw (one with ``attach``) flies on the plant's own state, so not on sensors.

    With ``collisions`` the judge sees the true position at every sample t_i (the loop is
    advanced one period at a time; the run is the same). With ``route`` the law homes along a route
    round its fence (firmware_py.avoidance); without, the straight line. ``changes``: plans put in
    force and parameters set mid-flight (firmware_py.model.closed_loop.PlanChange, ParamChange).
    """
    return run_closed_loop(closed_loop(law, scenario, record, hold, sensors, navigation, seed, route, changes),
                           scenario, lam, collisions)


def run_closed_loop(loop: ClosedLoop, scenario: Scenario, lam: float | None = None,
                    collisions: CollisionJudge | None = None) -> Result:
    """Run ``loop`` to its end (with ``collisions``: the judge at every sample) and give its result."""
    if collisions is None:
        loop.advance(scenario.steps + 1)
    else:
        plant = loop.plant
        while not loop.done:
            collisions.observe(plant.t_s, plant.state[0], plant.state[1])
            loop.advance(1)
    return loop.result(lam)


def closed_loop(law: Law | StateLaw, scenario: Scenario, record: bool = False, hold: HoldGate | None = None,
                sensors: SensorSpec | None = None, navigation: NavigationSettings | None = None,
                seed: int = 0, route: RouteSetup | None = None,
                changes: Sequence[PlanChange | ParamChange] = ()) -> ClosedLoop:
    """The closed loop, resumable (ClosedLoop.advance), on ``sensors`` (seeded by ``seed``) or the truth."""
    measure = None if sensors is None or sensors.ideal else NavigationSensors(sensors, scenario.dt, seed).measure
    return ClosedLoop(law, scenario, record, hold, measure, navigation, route, changes)


