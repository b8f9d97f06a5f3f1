"""The JSON record of one run (homing-eval --json, homing-sitl --json): the costs with the law and
the scenario; with obstacles, the collision judge's keys and their summary line."""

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


def collision_line(record: dict) -> str:
    """The summary line of the collision judge's keys (sim_bridge.world.obstacles.CollisionJudge.record)."""
    clearance = record["min_clearance_m"]
    shown = "n/a (no zones)" if clearance is None else f"{clearance:.2f} m"
    if not record["collisions"]:
        return f"0 collisions with {record['obstacle_zones']} zone(s), least clearance {shown}"
    return (f"{record['collisions']} collision(s) with {record['obstacle_zones']} zone(s): first at "
            f"{record['first_collision_s']:.1f} s ({record['first_collision_zone']}), "
            f"{record['collision_samples']} samples in collision, least clearance {shown}")
