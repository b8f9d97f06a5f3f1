"""firmware_py.avoidance: the recovery point itself without a fence or with FTC_OA_EN = 0; a route
planned in slices of ROUTE_WORK_PER_STEP units of work (hold until it comes, the old route meanwhile when a
zone appears mid-flight); a replan off the route; no route said once, CRITICAL, and the rally point
instead when one is reachable; and the controller: the law homes to the corner, system status
CRITICAL without a route."""

from __future__ import annotations

import math

import pytest

from firmware_py import avoidance as A
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.sliced_work import PIECE_MAX_UNITS
from route_checks import InForce

PARAMS = {**{d.name: d.default for d in A.PARAMS}, "FTC_HOME_X": 0.0, "FTC_HOME_Y": 0.0}
WALL = Fence(polygons=(PolygonZone(((30.0, -30.0), (34.0, -30.0), (34.0, 30.0), (30.0, 30.0)), False),))
HOME = (0.0, 0.0)
#: The wall and sixty small squares far off: more corners than one step's budget of work reaches.
FIELD = Fence(polygons=WALL.polygons + tuple(
    PolygonZone(((300.0, y), (304.0, y), (304.0, y + 4.0), (300.0, y + 4.0)), False) for y in range(-600, 600, 20)))
#: A box that the vehicle and the recovery point are in, the wall across it but for 20 m at each end: a
#: route at 40 m margin does not fit, one at less does.
BOXED = Fence(polygons=(PolygonZone(((-50.0, -50.0), (100.0, -50.0), (100.0, 50.0), (-50.0, 50.0)), True),
                        WALL.polygons[0]))


class Said:
    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def __call__(self, severity: str, text: str) -> None:
        self.lines.append((severity, text))


def avoidance(world: InForce, say=None) -> A.Avoidance:
    return A.Avoidance(world, world.params, world, say)


def steer_until_route(av: A.Avoidance, x: float, y: float, t0: float = 0.0, limit: int = 2000):
    """Steps at 0.1 s until the avoidance has a route (or says there is none); the points it gave."""
    given = []
    for k in range(limit):
        given.append(av.steer(t0 + 0.1 * k, x, y, HOME))
        if av.search is None:
            return given
    raise AssertionError("no result")


def test_without_a_fence_or_switched_off_the_law_homes_to_the_recovery_point():
    said = Said()
    world = InForce()
    av = avoidance(world, said)
    assert av.steer(0.0, 50.0, 0.0, HOME) == HOME
    world.put(WALL)
    world.params["FTC_OA_EN"] = 0
    assert av.steer(0.1, 50.0, 0.0, HOME) == HOME
    assert said.lines == [] and not av.active and av.replans == 0


def test_a_route_is_planned_in_slices_and_the_vehicle_holds_until_it_comes():
    said = Said()
    av = avoidance(InForce(FIELD), said)
    given = steer_until_route(av, 60.0, 0.0)
    assert all(point is None for point in given[:-1]) and len(given) > 1  # more than one step's budget
    assert av.work <= (A.ROUTE_WORK_PER_STEP + PIECE_MAX_UNITS) * len(given)
    route = av.route
    assert len(route.points) == 4 and route.margin_m == PARAMS["FTC_OA_MARGIN"]
    assert given[-1] == route.points[1]  # the first corner, past the wall's end
    assert abs(route.points[1][1]) > 30.0 + PARAMS["FTC_OA_MARGIN"]
    assert said.lines == [("INFO", f"Route to the recovery point: 2 corner(s), {route.length_m:.0f} m, "
                                   f"{PARAMS['FTC_OA_MARGIN']:.1f} m from the fence")]


def test_a_zone_that_appears_mid_flight_is_planned_round_while_the_old_route_is_flown():
    empty_far = Fence(polygons=(PolygonZone(((500.0, 500.0), (510.0, 500.0), (510.0, 510.0)), False),))
    world = InForce(empty_far)
    av = avoidance(world)
    steer_until_route(av, 60.0, 0.0)
    assert av.route.points == ((60.0, 0.0), HOME)  # nothing in the way: the straight line
    world.put(FIELD)
    first = av.steer(10.0, 60.0, 0.0, HOME)
    assert av.search is not None and first == HOME  # still the old route's point
    steer_until_route(av, 60.0, 0.0, t0=10.1)
    assert len(av.route.points) == 4 and av.replans == 2


def test_off_the_route_by_more_than_the_margin_it_plans_again_from_where_it_is():
    av = avoidance(InForce(FIELD))
    steer_until_route(av, 60.0, 0.0)
    (ax, ay), (bx, by) = av.route.points[:2]
    margin = PARAMS["FTC_OA_MARGIN"]
    mid = (0.5 * (ax + bx), 0.5 * (ay + by))
    av.steer(50.0, *mid, HOME)  # on the first leg: no replan
    assert av.replans == 1 and av.search is None
    length = math.hypot(bx - ax, by - ay)
    off = (mid[0] + (by - ay) / length * (margin + 1.0), mid[1] - (bx - ax) / length * (margin + 1.0))
    assert av.guidance.off_route(*off) == pytest.approx(margin + 1.0)
    av.steer(51.0, *off, HOME)
    av.steer(51.0 + A.OFF_ROUTE_S - 0.1, *off, HOME)
    assert av.replans == 1  # one outlying fix is no reason
    av.steer(51.0 + A.OFF_ROUTE_S, *off, HOME)
    assert av.replans == 2 and av.search is not None and av.search.start == off


def test_a_margin_grown_with_the_current_estimate_plans_again():
    from firmware_py.sea_current_estimate import CurrentEstimate
    world = InForce(FIELD)
    av = avoidance(world)
    steer_until_route(av, 60.0, 0.0)
    assert av.route.margin_m == PARAMS["FTC_OA_MARGIN"]
    start = av.route.points[0]
    within = 0.9 * A.MARGIN_STEP_M / PARAMS["FTC_OA_CUR_K"]  # m/s of current that add 0.9 MARGIN_STEP_M
    slow = CurrentEstimate(within - 0.001, 0.0, 0.001, 50, True)
    world.estimate = slow
    av.steer(60.0, *start, HOME)
    assert av.replans == 1
    unsure = CurrentEstimate(0.5, 0.0, 0.2, 50, True)  # not usable yet (sigma): no margin from it
    assert A.margin_for(PARAMS, unsure) == PARAMS["FTC_OA_MARGIN"]
    fast = CurrentEstimate(0.03, 0.0, 0.003, 50, True)
    expected = PARAMS["FTC_OA_MARGIN"] + PARAMS["FTC_OA_CUR_K"] * 0.033
    assert A.margin_for(PARAMS, fast) == pytest.approx(expected)
    world.estimate = fast
    av.steer(61.0, *start, HOME)
    assert av.replans == 2 and av.search.margin == pytest.approx(expected)
    assert A.margin_for({**PARAMS, "FTC_OA_NAV": 5.0}, None) == PARAMS["FTC_OA_MARGIN"] + 5.0


def test_a_line_to_the_next_point_that_enters_a_zone_is_replanned_after_two_checks():
    av = avoidance(InForce(FIELD))
    steer_until_route(av, 60.0, 0.0)
    corner = av.route.points[1]
    behind = (20.0, 0.5 * corner[1])  # pushed across: the line to the corner goes through the wall
    t = 100.0
    av.steer(t, *behind, HOME)
    assert av.replans == 1
    av.steer(t + A.LEG_CHECK_S, *behind, HOME)
    assert av.replans == 2  # from where it is (the straight line home is clear from there: found at once)
    assert (av.search.start if av.search is not None else av.route.points[0]) == behind


def test_no_route_is_said_once_critical_held_and_tried_again_later():
    said = Said()
    av = avoidance(InForce(BOXED, params={**PARAMS, "FTC_OA_MARGIN": 40.0}), said)
    given = steer_until_route(av, 60.0, 0.0)
    assert given[-1] is None and av.no_route and av.route is None
    assert said.lines == [("CRITICAL", "No route: no route keeps 40.0 m from the fence zones; holding (thruster off)")]
    av.steer(5.0, 60.0, 0.0, HOME)
    assert av.replans == 1  # not before REPLAN_NO_ROUTE_S
    av.steer(A.REPLAN_NO_ROUTE_S + 1.0, 60.0, 0.0, HOME)
    assert av.replans == 2 and len(said.lines) == 1  # tried again, not said again


def test_in_a_current_a_route_with_less_than_the_margin_needed_is_never_flown():
    """BOXED: a route at the still-water margin exists, none at the margin the current needs: the vehicle
    keeps station (a route with less margin is one the current is known to sweep it off), and in still
    water the same margin needed gives no route and a hold."""
    from firmware_py.sea_current_estimate import CurrentEstimate
    current = CurrentEstimate(0.03, 0.0, 0.003, 50, True)  # 0.033 m/s with its sigma: 33 m more at 1000 s
    said = Said()
    world = InForce(BOXED, params={**PARAMS, "FTC_OA_CUR_K": 1000.0}, current=current)
    index = world.index
    av = avoidance(world, said)
    point = steer_until_route(av, 60.0, 0.0)[-1]
    assert av.no_route and av.route is None and point == av.refuge and point is not None
    assert [s for s, _ in said.lines] == ["CRITICAL"] and "keeping station" in said.lines[0][1]
    assert index.clearance(*point) >= index.clearance(60.0, 0.0)  # no nearer a zone than where it was
    still = avoidance(InForce(BOXED, index, params={**PARAMS, "FTC_OA_MARGIN": 40.0}))
    assert steer_until_route(still, 60.0, 0.0)[-1] is None
    assert still.no_route and still.route is None and still.refuge is None


def test_in_a_current_with_no_route_the_vehicle_keeps_station_clear_of_the_zones_not_holds():
    """A vehicle that holds in a current drifts into what lies down-current: with no route it homes to a
    refuge found uphill in clearance from where it was when the search failed, said once; it tries
    again every REPLAN_NO_ROUTE_S from where it is, and takes a route once there is one."""
    from firmware_py.sea_current_estimate import CurrentEstimate
    current = CurrentEstimate(0.03, 0.0, 0.003, 50, True)
    params = {**PARAMS, "FTC_OA_MARGIN": 40.0}
    said = Said()
    world = InForce(BOXED, params=params, current=current)
    index = world.index
    av = avoidance(world, said)
    given = steer_until_route(av, 60.0, 0.0)
    point = given[-1]
    refuge = av.refuge
    assert av.no_route and av.route is None and point == refuge
    # uphill in clearance from (60, 0), 26 m from the wall and 40 m from the box's far side: towards the
    # middle of the 66 m between them, and there it stops (no probe gains)
    assert index.clearance(*refuge) > index.clearance(60.0, 0.0) + 5.0
    assert refuge[0] == pytest.approx(67.0, abs=1.0)
    needed = A.margin_for(params, current)
    assert said.lines == [("CRITICAL", f"No route: no route keeps {needed:.1f} m from the fence zones; keeping "
                                       f"station at ({refuge[0]:.0f}, {refuge[1]:.0f}) m (the current would carry a "
                                       "holding vehicle)")]
    t = 0.1 * len(given)
    drifted = (70.0, 10.0)
    assert av.steer(t + 5.0, *drifted, HOME) == refuge
    # the search again from where it has drifted: none; the refuge stays put
    point = steer_until_route(av, *drifted, t0=t + A.REPLAN_NO_ROUTE_S)[-1]
    assert av.replans == 2 and point == refuge and len(said.lines) == 1
    # a margin that fits (the current's share off): the route, and no refuge
    world.params.update({**PARAMS, "FTC_OA_CUR_K": 0.0})
    point = steer_until_route(av, *drifted, t0=t + 100.0)[-1]
    assert av.route is not None and av.refuge is None and not av.no_route and point == av.route.points[1]


def test_a_vehicle_in_a_zone_is_routed_out_by_the_shortest_way_and_not_replanned_for_crossing_its_edge():
    said = Said()
    av = avoidance(InForce(WALL), said)
    inside = (31.0, 5.0)  # 1 m into the wall's near side (x = 30)
    steer_until_route(av, *inside)
    route = av.route
    margin = PARAMS["FTC_OA_MARGIN"]
    assert route.points[0] == inside and route.points[1] == pytest.approx((30.0 - margin * 1.02, 5.0))
    assert route.points[-1] == HOME and not av.no_route
    assert av.steer(10.0, *inside, HOME) == route.points[1]
    for k in range(1, 4):  # the line out crosses the wall's edge: that is the route, not a reason to replan
        av.steer(10.0 + k * A.LEG_CHECK_S, *inside, HOME)
    assert av.replans == 1 and av.steer(14.0, *inside, HOME) == route.points[1]


def test_with_the_recovery_point_unreachable_the_nearest_reachable_rally_point_is_taken():
    # the recovery point boxed in by a ring of walls with no gap wider than twice the margin
    box = Fence(polygons=(PolygonZone(((-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)), False),))
    home_inside_margin = (0.0, 13.0)  # 3 m from the box: routes to it keep its own 3 m
    rally = ((60.0, 40.0), (80.0, 0.0))
    params = {**PARAMS, "FTC_OA_MARGIN": 5.0, "FTC_HOME_Y": home_inside_margin[1]}
    said = Said()
    av = avoidance(InForce(box, rally=rally, params=params), said)
    for k in range(1000):
        point = av.steer(0.1 * k, 60.0, 0.0, home_inside_margin)
        if av.search is None:
            break
    assert av.goal == home_inside_margin  # reachable: no rally point
    ring = Fence(polygons=tuple(PolygonZone(((x0, y0), (x0 + 4, y0), (x0 + 4, y0 + 4), (x0, y0 + 4)), False)
                                for x0, y0 in ((-12, -12), (-12, -2), (-12, 8), (-2, 8), (8, 8), (8, -2), (8, -12),
                                               (-2, -12))))
    said = Said()
    av = avoidance(InForce(ring, rally=rally, params={**params, "FTC_HOME_Y": 0.0}), said)
    for k in range(5000):
        point = av.steer(0.1 * k, 60.0, 0.0, HOME)
        if av.search is None:
            break
    assert av.goal == (80.0, 0.0) and point == (80.0, 0.0)  # the nearer of the two, from (60, 0)
    assert said.lines[-1][0] == "CRITICAL" and "rally point" in said.lines[-1][1]


def controller(fence: Fence = WALL, **params):
    from firmware_py import law_selector
    from firmware_py.controller import Controller
    from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
    from firmware_py.params import ParamStore
    from firmware_py.plan_file import GeoFence, GeoPolygon, Plan
    from firmware_py.service.param_registry import registry
    from helpers_core import TABLE

    store = ParamStore(registry(), law_selector.param_fixups(TABLE))
    store.update(params)
    core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)
    zones = tuple(GeoPolygon(tuple(to_geodetic(x, y, DEFAULT_ORIGIN) for x, y in zone.vertices), zone.inclusion)
                  for zone in fence.polygons)
    core.replace_plan(Plan(GeoFence(polygons=zones)))
    return core


def fly_steps(core, steps: int, x: float = 60.0, y: float = 0.0, psi: float = math.pi):
    from helpers_core import odometry
    t = core.clock or 0.0
    for _ in range(steps):
        t += 0.1
        core.lockstep(odometry(t, (x, y, psi, 0.05, 0.0, 0.0)))


def test_the_controller_homes_to_the_route_s_corner():
    from firmware_py.law import relative_angle
    core = controller(FTC_LAMBDA=0.5)
    assert core.arm(0.0) == "ACCEPTED"
    fly_steps(core, 100)
    route = core.control.avoidance.route
    assert route is not None and len(route.points) == 4
    corner = route.points[1]
    out = core.output
    assert out.alpha == relative_angle(60.0, 0.0, math.pi, *HOME)  # what is reported is the recovery point's
    law = core.laws.get(core.params)
    x, y, psi = core.nav.x, core.nav.y, core.nav.psi
    assert out.a_port == law.command(x, y, psi, *corner, core.nav.r, core.nav.u, out.t) != \
        law.command(x, y, psi, *HOME, core.nav.r, core.nav.u, out.t)
    assert core.system_status == "ACTIVE"


def test_the_controller_without_a_route_holds_and_is_critical():
    core = controller(BOXED, FTC_LAMBDA=0.5, FTC_OA_MARGIN=40.0)
    assert core.arm(0.0) == "ACCEPTED"
    fly_steps(core, 300)
    assert core.control.avoidance.no_route and core.output.a_port == 0.0 and core.output.a_stbd == 0.0
    assert core.system_status == "CRITICAL"
    said = [e.text for e in core.take_events() if e.text.startswith("No route")]
    assert len(said) == 1
    core.set_param("FTC_OA_EN", 0)  # avoidance off: the straight line again
    fly_steps(core, 1)
    assert not core.control.avoidance.no_route and core.output.a_port != 0.0 and core.system_status == "ACTIVE"
