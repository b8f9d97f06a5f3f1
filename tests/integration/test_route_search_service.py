"""The route search on the real service process over loopback UDP, in real time: a legal fence of 250
buoys uploaded while homing never stops the 10 Hz loop (the work of every step bounded, FTC_OA_WMX;
the commands keep coming), and a breach ended by a clear of the fence is said, with a FENCE_STATUS
that says so after it."""

from __future__ import annotations

import time

import pytest

from firmware_py.avoidance import ROUTE_WORK_PER_STEP
from firmware_py.mavlink.dialect import mavlink
from firmware_py.sliced_work import PIECE_MAX_UNITS
from helpers_mavlink import Service
from helpers_mission import FENCE, ZONE, geo, polygon, start_homing, upload

pytestmark = pytest.mark.slow

#: A hang detector between two commands: the loop's period is 0.1 s; a search that stalled it took
#: 0.43-0.87 s here before its work was bounded.
HANG_S = 2.5


def buoy_grid_items():
    """250 buoys of 1 m, 4 m apart along the way home and 10 m across it, between the vehicle at (150, 0) m
    and the recovery point: 4,000 corners for the search to judge."""
    return [(mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 1.0, *geo(30.0 + 4.0 * i, -45.0 + 10.0 * j))
            for i in range(25) for j in range(10)]


def named_int(s: Service, name: str) -> int:
    """The service's NAMED_VALUE_INT ``name`` (the stream's next one, 0.5 Hz; the waits are hang detectors)."""
    return s.gcs.wait("NAMED_VALUE_INT", lambda m: m.name == name, timeout=15.0).value


def test_a_fence_of_250_buoys_uploaded_while_homing_never_stalls_the_loop(tmp_path):
    s = Service(tmp_path)
    feed = None
    try:
        feed = start_homing(s)
        s.plant.wait("HIL_ACTUATOR_CONTROLS")
        assert upload(s.gcs, buoy_grid_items(), timeout=30.0) == mavlink.MAV_MISSION_ACCEPTED
        last, gaps = time.monotonic(), []
        end = last + 8.0  # the search's first 80 steps: the set-up, the corners' filter, the A*
        while last < end:
            s.plant.wait("HIL_ACTUATOR_CONTROLS", timeout=HANG_S)
            now = time.monotonic()
            gaps.append(now - last)
            last = now
        assert len(gaps) > 20  # the loop kept its rate (about 80)
        work = named_int(s, "FTC_OA_WMX")
        assert 0 < work <= ROUTE_WORK_PER_STEP + PIECE_MAX_UNITS, work  # the search ran, a budget a step
    finally:
        if feed is not None:
            feed.close()
        assert s.terminate() == 0
        s.close()


def test_a_clear_during_a_breach_ends_it_said_and_a_fence_status_follows(tmp_path):
    s = Service(tmp_path)
    feed = None
    try:
        s.connect_gcs()
        assert upload(s.gcs, polygon(ZONE)) == mavlink.MAV_MISSION_ACCEPTED
        feed = start_homing(s, 100.0, 0.0)  # inside the zone (90..110 m north)
        assert s.gcs.wait("FENCE_STATUS", lambda m: m.breach_status == 1, timeout=15.0).breach_count == 1
        s.gcs.mav.mission_clear_all_send(1, 1, FENCE)
        assert s.gcs.wait("MISSION_ACK", lambda m: m.mission_type == FENCE).type == mavlink.MAV_MISSION_ACCEPTED
        ended = s.gcs.wait("STATUSTEXT", lambda m: m.text.startswith("Fence breach ended"), timeout=5.0)
        assert ended.text == "Fence breach ended: no fence in force"
        after = s.gcs.wait("FENCE_STATUS", timeout=5.0)  # the last a station gets: not breached
        assert after.breach_status == 0 and after.breach_count == 1
        later = s.gcs.drain(2.5)
        assert not [m for m in later if m.get_type() == "FENCE_STATUS"]  # and then none: there is no fence
    finally:
        if feed is not None:
            feed.close()
        assert s.terminate() == 0
        s.close()
