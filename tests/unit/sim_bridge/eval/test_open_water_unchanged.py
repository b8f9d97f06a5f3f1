"""Avoidance leaves open water alone: the same start flown in the closed loop with no fence, with a
fence whose zone is nowhere near the track (the route is the straight line), and with a fence across
the line but FTC_OA_EN = 0, gives the same trajectory and the same J_ISE and J_E to the bit; the fence
across the line with avoidance on gives another."""

from __future__ import annotations

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.law import FourierLaw
from firmware_py.model.closed_loop import RouteSetup
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import load_vehicle
from sim_bridge.eval.evaluator import closed_loop

X0 = (60.0, 40.0, 2.0, 0.0, 0.0, 0.0)


def box(x0, y0, x1, y1) -> Fence:
    return Fence(polygons=(PolygonZone(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), False),))


def fly(route: RouteSetup | None):
    table = load_table(str(default_table_path()))
    row = table.row(0.5)
    scenario = Scenario.for_vehicle(load_vehicle("paper"), x0=X0, duration=400.0, current=(0.02, 0.01))
    loop = closed_loop(FourierLaw(row.theta, table.lower, table.upper), scenario, True, None, None, None, 0, route)
    while not loop.done:
        loop.advance(1)
    result = loop.result(0.5)
    return [(s.x_m, s.y_m) for s in result.trajectory], result.j_ise, result.j_e


def test_with_no_fence_near_the_track_or_avoidance_off_the_flight_is_the_same_to_the_bit():
    plain = fly(None)
    far = box(-900.0, -900.0, -880.0, -880.0)
    assert fly(RouteSetup(far, FenceIndex(far))) == plain
    across = box(28.0, 0.0, 32.0, 60.0)  # a wall across the line from (60, 40) to the point
    assert fly(RouteSetup(across, FenceIndex(across), (), (("FTC_OA_EN", 0),))) == plain
    routed = fly(RouteSetup(across, FenceIndex(across)))
    assert routed[0] != plain[0]  # the route round the wall is another flight
