"""The fence in force in the pure core (firmware_py.geofence, firmware_py.controller): the breach
verdict and its debounce, the recovery point kept outside every zone, the switch, and what the
ground-station side is told. No sockets."""

from __future__ import annotations

import math

import pytest

from firmware_py import law_selector as C
from firmware_py.controller import Controller
from firmware_py.fence import FenceError
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
from firmware_py.geofence import Geofence
from firmware_py.modes import Mode
from firmware_py.params import ParamStore
from firmware_py.plan_file import GeoCircle, GeoFence, GeoPolygon, Plan, RallyPoint
from firmware_py.service.param_registry import registry
from helpers_core import TABLE, odometry


def geo_square(cx, cy, half, inclusion=False) -> GeoPolygon:
    corners = [(cx - half, cy - half), (cx - half, cy + half), (cx + half, cy + half), (cx + half, cy - half)]
    return GeoPolygon(tuple(to_geodetic(x, y, DEFAULT_ORIGIN) for x, y in corners), inclusion)


ZONE = Plan(GeoFence(polygons=(geo_square(100.0, 0.0, 10.0),)))


def core(**params) -> Controller:
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(params)
    return Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)


def fly(c: Controller, t: float, x: float, y: float) -> None:
    c.lockstep(odometry(t, (x, y, 0.0, 0.5, 0.0, 0.0)))


def texts(c: Controller):
    """What the core said about the fence (the law's own notices, and the route's, left out)."""
    return [(e.severity, e.text) for e in c.take_events()
            if ("fence" in e.text.lower() or "recovery point" in e.text.lower())
            and not e.text.startswith(("Route to", "No route"))]


def test_a_breach_is_declared_once_it_has_held_the_debounce_and_its_end_likewise():
    c = core(FTC_FENCE_DEB=0.5)
    c.replace_plan(ZONE)
    texts(c)
    fly(c, 1.0, 80.0, 0.0)
    fly(c, 1.1, 95.0, 0.0)  # inside from here on
    fly(c, 1.3, 95.0, 0.0)
    assert not c.status.fence.breached and texts(c) == []
    fly(c, 1.6, 96.0, 0.0)
    said = texts(c)
    assert c.status.fence.breached and c.status.fence.breach_count == 1 and c.status.fence.breach_time == 1.6
    assert len(said) == 1 and said[0][0] == "CRITICAL" and "inside exclusion polygon 0" in said[0][1]
    fly(c, 1.7, 80.0, 0.0)  # out for one sample only, then back: no end, no second breach
    fly(c, 1.8, 96.0, 0.0)
    fly(c, 3.0, 96.0, 0.0)
    assert c.status.fence.breached and c.status.fence.breach_count == 1 and texts(c) == []
    fly(c, 3.1, 80.0, 0.0)
    fly(c, 3.7, 80.0, 0.0)
    assert not c.status.fence.breached and texts(c) == [("NOTICE", "Fence breach ended")]


def test_a_start_inside_a_zone_is_a_breach_and_navigation_noise_at_the_boundary_is_not():
    c = core(FTC_FENCE_DEB=1.0)
    c.replace_plan(ZONE)
    for k in range(30):  # 3 s flickering across the boundary at x = 90 m, every other sample inside
        fly(c, 1.0 + 0.1 * k, 89.9 if k % 2 else 90.1, 0.0)
    assert c.status.fence.breach_count == 0
    d = core(FTC_FENCE_DEB=1.0)
    d.replace_plan(ZONE)
    for k in range(12):
        fly(d, 1.0 + 0.1 * k, 100.0, 0.0)
    assert d.status.fence.breached and d.status.fence.breach_count == 1


def test_outside_the_inclusion_fence_is_a_breach_and_a_disabled_fence_is_not_judged():
    c = core(FTC_FENCE_DEB=0.0)
    centre = (DEFAULT_ORIGIN.lat_deg, DEFAULT_ORIGIN.lon_deg)
    c.replace_plan(Plan(GeoFence(circles=(GeoCircle(centre, 50.0, True),))))
    fly(c, 1.0, 10.0, 0.0)
    assert not c.status.fence.breached
    fly(c, 1.1, 60.0, 0.0)
    assert c.status.fence.breached and c.status.fence.zone == "inclusion circle 0"
    assert c.set_fence_enabled(False) == "ACCEPTED" and c.params["FTC_FENCE_EN"] == 0
    fly(c, 1.2, 60.0, 0.0)
    assert not c.status.fence.breached and not c.status.fence.enabled and c.status.fence.present
    assert c.set_fence_enabled(True) == "ACCEPTED"
    fly(c, 1.3, 60.0, 0.0)
    assert c.status.fence.breached and c.status.fence.breach_count == 2


def test_the_verdict_holds_while_navigation_is_not_valid():
    c = core(FTC_FENCE_DEB=0.0, FTC_NAV_TOUT=0.5)
    c.replace_plan(ZONE)
    fly(c, 1.0, 100.0, 0.0)
    assert c.status.fence.breached
    c.step(5.0)  # no fix for 4 s: NAV_FAILSAFE would come armed; the estimate is not judged
    assert c.status.fence.breached and c.status.fence.breach_count == 1


def test_the_recovery_point_cannot_be_moved_into_a_zone_by_any_path():
    c = core()
    c.replace_plan(ZONE)
    texts(c)
    assert c.set_home(100.0, 0.0) == "DENIED"
    assert c.set_param("FTC_HOME_X", 100.0) is False
    lat, lon = to_geodetic(100.0, 2.0, DEFAULT_ORIGIN)
    assert c.set_home_global(lat, lon) == "DENIED"
    assert (c.params["FTC_HOME_X"], c.params["FTC_HOME_Y"]) == (0.0, 0.0)
    said = texts(c)
    assert len(said) == 3 and all(s == "WARNING" and "inside exclusion polygon 0" in t for s, t in said), said
    assert c.set_home(50.0, 0.0) == "ACCEPTED"


def test_a_plan_that_would_put_the_recovery_point_in_a_zone_is_refused_and_nothing_changes():
    c = core()
    c.set_home(100.0, 0.0)
    with pytest.raises(FenceError, match="recovery point .* inside exclusion polygon 0"):
        c.replace_plan(ZONE)
    assert not c.geofence.present and c.geofence.plan == Plan()


def test_rally_points_are_converted_to_the_local_frame_and_checked():
    g = Geofence(DEFAULT_ORIGIN)
    lat, lon = to_geodetic(-30.0, 40.0, DEFAULT_ORIGIN)
    g.replace(Plan(ZONE.fence, (RallyPoint(lat, lon, 0.0),)), (0.0, 0.0))
    assert g.rally[0] == pytest.approx((-30.0, 40.0), abs=1e-6)
    lat, lon = to_geodetic(100.0, 0.0, DEFAULT_ORIGIN)
    with pytest.raises(FenceError, match="rally point 0"):
        g.check(Plan(ZONE.fence, (RallyPoint(lat, lon, 0.0),)), (0.0, 0.0))


def test_with_no_fence_the_core_flies_exactly_as_without_the_feature():
    a, b = core(), core()
    b.replace_plan(Plan())
    b.set_fence_enabled(False)
    b.set_fence_enabled(True)
    a.arm(0.0)
    b.arm(0.0)
    for k in range(50):
        state = (60.0 - k, 30.0 + 0.5 * k, 0.3 * k, 0.5, 0.0, 0.0)
        oa = a.lockstep(odometry(0.1 * k + 0.1, state))
        ob = b.lockstep(odometry(0.1 * k + 0.1, state))
        assert (oa.a_port, oa.a_stbd, oa.mode) == (ob.a_port, ob.a_stbd, ob.mode)
    assert a.modes.mode == Mode.HOMING and not b.status.fence.present and math.isfinite(a.output.a_stbd)


# --- found by a hostile review ------------------------------------------------------------

@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_a_non_finite_recovery_point_with_a_fence_is_refused_not_raised(value):
    c = core()
    c.replace_plan(ZONE)
    assert c.set_param("FTC_HOME_X", value) is False
    assert c.set_home(value, 0.0) == "DENIED"
    assert (c.params["FTC_HOME_X"], c.params["FTC_HOME_Y"]) == (0.0, 0.0)


def breached_core() -> Controller:
    c = core(FTC_FENCE_DEB=0.5)
    c.replace_plan(ZONE)
    fly(c, 1.0, 95.0, 0.0)
    fly(c, 1.6, 95.0, 0.0)
    assert c.status.fence.breached and c.status.fence.breach_count == 1
    return c


def test_a_rally_change_or_the_same_fence_again_during_a_breach_neither_ends_nor_recounts_it():
    c = breached_core()
    c.replace_plan(c.geofence.with_rally((RallyPoint(*to_geodetic(-50.0, 0.0, DEFAULT_ORIGIN)),)))
    c.replace_plan(c.geofence.plan)
    texts(c)
    assert c.geofence.report(True).breached
    for k in range(10):
        fly(c, 1.7 + 0.1 * k, 95.0, 0.0)
    assert c.status.fence.breached and c.status.fence.breach_count == 1 and texts(c) == []


def test_a_new_fence_during_a_breach_judges_the_estimate_against_it():
    c = breached_core()
    elsewhere = Plan(GeoFence(polygons=(geo_square(-100.0, 0.0, 10.0),)))
    c.replace_plan(elsewhere)
    texts(c)
    assert c.status.fence.breached  # until its end is declared, as any end
    fly(c, 1.7, 95.0, 0.0)
    fly(c, 2.3, 95.0, 0.0)
    assert not c.status.fence.breached and texts(c) == [("NOTICE", "Fence breach ended")]
    assert c.status.fence.breach_count == 1


def test_a_gap_in_navigation_starts_the_debounce_again():
    c = core(FTC_FENCE_DEB=0.5, FTC_NAV_TOUT=0.3)
    c.replace_plan(ZONE)
    fly(c, 1.0, 95.0, 0.0)  # inside: the debounce starts
    c.step(3.0)  # no navigation for 2 s
    fly(c, 3.1, 95.0, 0.0)  # one sample after the gap is not 0.5 s inside
    assert not c.status.fence.breached
    fly(c, 3.7, 95.0, 0.0)
    assert c.status.fence.breached


def test_a_checked_fence_s_index_has_its_distance_grids_built_off_the_loop():
    """The avoidance asks the index for clearances (a route search, a way out of a zone, a refuge): its
    distance grids, built lazily at the first ask, are built by the check (the upload's worker thread),
    so the first route search in a control step builds nothing (it was 85 ms for a 250-vertex star)."""
    square = [to_geodetic(x, y, DEFAULT_ORIGIN) for x, y in ((40, -10), (60, -10), (60, 10), (40, 10))]
    index = Geofence(DEFAULT_ORIGIN).check(Plan(GeoFence(polygons=(GeoPolygon(tuple(square), False),))),
                                           (0.0, 0.0)).index
    assert index._nearest_built and all(polygon._distance is not None for polygon in index._polygons)


def test_a_breach_ends_said_when_the_fence_is_cleared_or_no_longer_monitored():
    """A clear (MISSION_CLEAR_ALL) or FTC_FENCE_EN = 0 during a breach ended it unsaid: a ground station's
    last word was the breach."""
    for end, said in ((lambda c: c.replace_plan(Plan()), "Fence breach ended: no fence in force"),
                      (lambda c: c.set_fence_enabled(False), "Fence breach ended: fence not monitored")):
        c = core(FTC_FENCE_DEB=0.0)
        c.replace_plan(ZONE)
        fly(c, 1.0, 96.0, 0.0)
        assert c.status.fence.breached
        texts(c)
        end(c)
        fly(c, 1.1, 96.0, 0.0)
        assert not c.status.fence.breached and ("NOTICE", said) in texts(c)
        fly(c, 1.2, 96.0, 0.0)
        assert texts(c) == []  # once
