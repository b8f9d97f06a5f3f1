"""The SITL's summary (sim_bridge.sitl.report): Table 4's row, J_ISE divided by ten."""

from __future__ import annotations

from firmware_py.model.paper import TABLE_4
from firmware_py.model.plant import Scenario
from sim_bridge.sitl.report import format_summary, table4_row

# --- summary -------------------------------------------------------------------

def test_table4_row_only_for_the_papers_set_up():
    assert table4_row(Scenario(), 0.05) == TABLE_4[0.05]
    assert table4_row(Scenario(), 0.5) == TABLE_4[0.50]
    assert table4_row(Scenario(), 0.3) is None
    assert table4_row(Scenario(failed_side="port"), 0.05) is None
    assert table4_row(Scenario(duration=100.0), 0.05) is None


def _record(**changes):
    record = {"j_ise": 3.7879e6, "j_e": 4.8777e4, "t_reach_s": 1102.8, "final_distance_m": 1.64, "lambda": 0.05,
              "scenario_name": "chi0w", "mode": "lockstep", "speed": None, "controller": "spawned",
              "real_time_factor": 400.0, "wall_s": 4.0, "steps": 16001, "replies_missed": 0, "lost_up": 0,
              "lost_down": 0, "watchdog_steps": 0, "energy_left_j": 151e3, "battery_exhausted_s": None,
              "battery_remaining_pct": 75.6, "scenario": {"battery_energy_j": 200e3}, "completed": True,
              "run_dir": "runs/x", "plot": "runs/x/trajectory.png", "notes": [], "lambda_changes": [],
              "lambda_final": 0.05}
    record.update(changes)
    return record


def test_summary_shows_table4_with_j_ise_divided_by_ten():
    text = format_summary(_record(), Scenario())
    assert "paper Table 4" in text and "3.7879e+06 (printed /10)" in text and "4.8772e+04" in text
    assert "18.48 min" in text and "18.38 min" in text
    assert "runs/x/trajectory.png" in text and "16001 steps" in text
    other = format_summary(_record(lam=0.3), Scenario(x0=(1.0, 2.0, 0.0, 0.0, 0.0, 0.0)))
    assert "paper Table 4" not in other


def test_summary_says_the_collisions_only_when_there_are_obstacles():
    assert "obstacles" not in format_summary(_record(), Scenario())
    hit = format_summary(_record(collisions=2, first_collision_s=82.9, first_collision_zone="exclusion polygon 0",
                                 collision_samples=672, min_clearance_m=-2.8, obstacle_zones=1, fence_breaches_reported=1),
                         Scenario())
    line = next(line for line in hit.splitlines() if line.startswith("obstacles:"))
    assert "2 collision(s)" in line and "82.9 s (exclusion polygon 0)" in line and "-2.80 m" in line
    assert "the controller reported 1 fence breach(es)" in line
    clear = format_summary(_record(collisions=0, first_collision_s=None, first_collision_zone=None,
                                   collision_samples=0, min_clearance_m=16.79, obstacle_zones=1, fence_breaches_reported=0),
                           Scenario())
    assert "obstacles: 0 collisions with 1 zone(s), least clearance 16.79 m" in clear
