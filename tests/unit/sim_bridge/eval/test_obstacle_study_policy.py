"""The avoidance study's battery-policy flights that found defects, flown again in the closed loop
(sim_bridge.eval.obstacle_study.fly: the controller's avoidance and battery policy, the plant's
collision judge): each kept clear while it had energy once the policy kept to what the route can fly."""

import sim_bridge.eval.obstacle_study as S
from firmware_py.coefficients import default_table_path

TABLE = str(default_table_path())


def policy_flight(case: S.Case, k: float, battery_j: float = 80_000.0) -> dict:
    return S.fly(case, "policy", (("FTC_POL_XCUR_K", k),), battery_j=battery_j)


def clear_while_powered(record: dict) -> bool:
    first, dry = record["first_collision_s"], record["battery_exhausted_s"]
    return first is None or (dry is not None and first >= dry)


def test_the_channel_flight_no_longer_takes_a_set_the_dsor_vehicle_cannot_hold():
    """dsor, ideal navigation, 0.5 v_f towards 135 deg: with any set allowed the policy flew lambda
    0.95 and entered the channel's wall at 642 s with energy left; with FTC_POL_XCUR_K 2 it arrives."""
    case = S.Case("channel", "dsor", "ideal", (0.5, 135.0), 0, 1, TABLE)  # the study's flight
    barred = policy_flight(case, 2.0)
    assert clear_while_powered(barred) and barred["t_reach_s"] is not None
    anything = policy_flight(case, 0.0)
    assert not clear_while_powered(anything)  # the defect, as the study saw it


def test_the_breakwater_flight_no_longer_coasts_onto_the_wall():
    """paper, ideal, 0.5 v_f towards 135 deg, no route through the opening: the policy coasted from
    445 s and the current carried the vehicle onto the breakwater at 2,267 s with energy left."""
    case = S.Case("breakwater", "paper", "ideal", (0.5, 135.0), 2, 1, TABLE)
    record = policy_flight(case, 2.0)
    assert record["no_route"] and record["collisions"] == 0
