"""The controller core with rally points as pickups (its control step's next pickup and steer,
firmware_py.control_step; the clock, firmware_py.controller.advance)."""

from helpers_core import TABLE, odometry

from firmware_py import inputs as I
from firmware_py import law_selector
from firmware_py.avoidance import ROUTE_WORK_PER_STEP
from firmware_py.controller import Controller
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Plant, Scenario
from firmware_py.params import ParamStore
from firmware_py.plan_file import GeoFence, GeoPolygon, Plan, RallyPoint
from firmware_py.service.param_registry import registry
from firmware_py.sliced_work import PIECE_MAX_UNITS

RALLY = (70.0, 40.0)
ENERGY = 25_000.0
#: a small keep-out square far off: the avoidance (and the survey's route searches) are on
FAR = ((-300.0, -300.0), (-290.0, -300.0), (-290.0, -290.0), (-300.0, -290.0))


def core_with(polygons=(FAR,), rally=(RALLY,), **params):
    store = ParamStore(registry(), law_selector.param_fixups(TABLE))
    store.update({"FTC_LAMBDA": -1.0, "FTC_BATT_J": ENERGY, "FTC_ARRIVE_R": 3.0, "FTC_HOLD_REL": 6.0,
                  "FTC_TF": 1600.0, **params})
    core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)
    zones = tuple(GeoPolygon(tuple(to_geodetic(x, y, DEFAULT_ORIGIN) for x, y in poly), False) for poly in polygons)
    core.replace_plan(Plan(GeoFence(polygons=zones),
                           tuple(RallyPoint(*to_geodetic(*p, DEFAULT_ORIGIN)) for p in rally)))
    return core


def battery(core, plant, t):
    core.on_input(I.Battery(voltage=15.8, current=1.8, remaining=plant.battery.remaining_fraction,
                            energy_consumed=plant.battery.energy_used_j, charge_consumed=None), t)


#: small keep-out squares scattered over the way: searches of many segment tests
SCATTER = tuple(((x, y), (x + 4.0, y), (x + 4.0, y + 4.0), (x, y + 4.0))
                for x in (12.0, 32.0, 52.0) for y in (8.0, 24.0, 52.0) if (x, y) != (52.0, 52.0))


def test_one_control_step_spends_at_most_one_budget_of_route_work():
    """The survey runs "only in steps where the avoidance is not searching itself"; but the budget is
    judged before the steer, so the step in which the pickup changes (the avoidance plans afresh for it)
    does both: the survey's last slice and the avoidance's first."""
    core = core_with(SCATTER)
    plant = Plant(Scenario(x0=CHI_0W, battery_energy_j=ENERGY, reach_radius=3.0, duration=1600.0))
    core.arm(0.0)
    worst = (0, None)
    for _ in range(600):
        t = plant.t_s
        battery(core, plant, t)
        p0, a0, changes = core.control.pickup.work, core.control.avoidance.work, core.control.pickup.changes
        out = core.lockstep(odometry(t, plant.state))
        spent = max(core.control.pickup.work - p0, 0) + core.control.avoidance.work - a0
        if spent > worst[0]:
            worst = (spent, (t, core.control.pickup.changes > changes))
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    assert core.control.pickup.point is not None  # the rally point was taken
    # the budget, and at most the piece under way beyond it
    assert worst[0] <= ROUTE_WORK_PER_STEP + PIECE_MAX_UNITS, f"{worst[0]} units in one step (t, pickup changed) = {worst[1]}"


def test_a_clock_that_went_back_does_not_stop_the_pickup_surveys():
    """Controller.advance resets the modes', the law's, the battery's and the report's timers on a
    clock reset, not the pickup's: after the clock goes back 1000 s no survey runs for ~1000 s."""
    core = core_with()
    plant = Plant(Scenario(x0=CHI_0W, battery_energy_j=ENERGY, reach_radius=3.0, duration=1600.0))
    core.arm(1000.0)
    t = 1000.0
    for _ in range(20):
        battery(core, plant, t)
        core.on_input(odometry(t, plant.state), t)
        core.step(t)
        t += 0.1
    surveys = core.control.pickup.surveys
    assert surveys >= 1
    t = 10.0  # the controller clock went back (e.g. a restarted time source): a clock reset
    for k in range(int(120 / 0.5)):  # two minutes, four survey periods
        battery(core, plant, t)
        core.on_input(odometry(t, plant.state), t)
        core.step(t)
        t += 0.5
    assert core.control.pickup.surveys > surveys, f"no survey in 120 s after the clock reset (next due at " \
                                          f"{core.control.pickup._next_survey_s:.0f} s, now {t:.0f} s)"


def test_with_the_pickup_point_unreachable_the_recovery_point_is_still_a_fallback():
    """Rally point R in a ring of small keep-out squares (6 m gaps): reachable at FTC_OA_MARGIN = 2, taken
    as the pickup. The battery report then goes stale (the survey cannot judge: the pickup stays) and the
    margin grows to 7 m: no route to R. The avoidance's fallbacks are the rally points other than the
    pickup -- the recovery point, reachable, is not among them: the vehicle holds (no route, CRITICAL)."""
    rx, ry = RALLY
    ring = tuple(((rx + x0, ry + y0), (rx + x0 + 4, ry + y0), (rx + x0 + 4, ry + y0 + 4), (rx + x0, ry + y0 + 4))
                 for x0, y0 in ((-12, -12), (-12, -2), (-12, 8), (-2, 8), (8, 8), (8, -2), (8, -12), (-2, -12)))
    core = core_with(ring, FTC_OA_MARGIN=2.0)
    plant = Plant(Scenario(x0=CHI_0W, battery_energy_j=ENERGY, reach_radius=3.0, duration=1600.0))
    core.arm(0.0)
    t = 0.0
    while t < 60.0:
        t = plant.t_s
        if t < 1.0:
            battery(core, plant, t)
        if abs(t - 12.0) < 0.05:
            assert core.control.pickup.point == core.geofence.rally[0] and core.energy_left(t) is None
            assert core.set_param("FTC_OA_MARGIN", 7.0)
        out = core.lockstep(odometry(t, plant.state))
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    from firmware_py.route_search import plan_route
    reachable = plan_route(core.geofence.fence, (core.nav.x, core.nav.y), (0.0, 0.0), 7.0, core.geofence.index)
    assert hasattr(reachable, "points")  # the recovery point is reachable from where the vehicle is
    assert not core.control.avoidance.no_route, (f"no route and {core.system_status}: holding at "
                                         f"({core.nav.x:.0f}, {core.nav.y:.0f}) with the recovery point reachable")
