"""The JSON record of one run (homing-eval --json, homing-sitl --json): the costs with the law and
the scenario."""

from __future__ import annotations

import dataclasses


def result_record(costs: dict, scenario, law_name: str, lam) -> dict:
    """homing-eval's JSON record: the costs (Result.summary()'s keys) with the law and the scenario."""
    record = dict(costs)
    record.update({
        "law": law_name, "lambda": lam,
        "scenario": {"x0": list(scenario.x0), "target": list(scenario.target), "duration_s": scenario.duration,
                     "dt_s": scenario.dt, "current_mps": list(scenario.current),
                     "failed_side": scenario.failed_side.label, "reach_radius_m": scenario.reach_radius,
                     "integrator": scenario.integrator, "battery_energy_j": scenario.battery_energy_j,
                     "vehicle": scenario.vehicle,
                     "current_variation": None if scenario.current_variation is None else
                     dataclasses.asdict(scenario.current_variation)},
    })
    return record
