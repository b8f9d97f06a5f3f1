"""The mission protocol for the fence and rally points (firmware_py.mavlink.mission) against the pure
core: messages built and parsed by pymavlink as a ground station would, no sockets; the wall clock
is injected."""

from __future__ import annotations

import pytest

from firmware_py import law_selector as C
from firmware_py.controller import Controller
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.mission import (
    CIRCLE_EXCLUSION,
    FENCE,
    RALLY,
    RALLY_POINT,
    REQUEST_RETRIES,
    REQUEST_RETRY_S,
    VERTEX_EXCLUSION,
    VERTEX_INCLUSION,
    MissionProtocol,
)
from firmware_py.mavlink.units import deg_e7
from firmware_py.params import ParamStore
from firmware_py.service.param_registry import registry
from helpers_core import TABLE

GCS = (255, 190)
OTHER_GCS = (250, 1)


class Wire:
    """The vehicle's protocol on one side, ground stations on the other; what the vehicle sends is
    parsed back into messages."""

    def __init__(self, persist=None) -> None:
        store = ParamStore(registry(), C.param_fixups(TABLE))
        self.saved = []
        self.core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN,
                               persist_plan=persist or self.saved.append)
        self.clock = 0.0
        self.frames: list[bytes] = []
        self.vehicle_mav = mavlink.MAVLink(self, srcSystem=1, srcComponent=1)
        self.protocol = MissionProtocol(self.vehicle_mav, self.core, 1, lambda: self.clock)
        self.parser = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parser.robust_parsing = True

    def write(self, data: bytes) -> None:
        self.frames.append(bytes(data))

    def replies(self) -> list:
        out = []
        for frame in self.frames:
            out.extend(self.parser.parse_buffer(frame) or [])
        self.frames.clear()
        return out

    def send(self, name: str, *fields, source=GCS) -> list:
        """The vehicle's answer to the message ``name`` (e.g. "mission_count") from ``source``."""
        gcs = mavlink.MAVLink(None, srcSystem=source[0], srcComponent=source[1])
        msg = getattr(gcs, f"{name}_encode")(*fields)
        decoded = mavlink.MAVLink(None).decode(bytearray(msg.pack(gcs)))
        MissionProtocol.handlers[decoded.get_msgId()](self.protocol, decoded)
        return self.replies()

    def events(self) -> list[tuple[str, str]]:
        return [(e.severity, e.text) for e in self.core.take_events()]


def geo(x: float, y: float) -> tuple[int, int]:
    lat, lon = to_geodetic(x, y, DEFAULT_ORIGIN)
    return deg_e7(lat), deg_e7(lon)


def square(cx: float, cy: float, half: float) -> list[tuple[float, float]]:
    return [(cx - half, cy - half), (cx - half, cy + half), (cx + half, cy + half), (cx + half, cy - half)]


def polygon_items(points, command=VERTEX_EXCLUSION, count=None):
    n = len(points) if count is None else count
    return [(command, float(n), *geo(x, y), 0.0) for x, y in points]


def item_int(seq, command, p1, lat, lon, z=0.0, frame=mavlink.MAV_FRAME_GLOBAL, kind=FENCE):
    return (1, 1, seq, frame, command, 0, 1, p1, 0.0, 0.0, 0.0, lat, lon, z, kind)


def upload(wire: Wire, items, kind=FENCE, source=GCS, message="mission_item_int"):
    """Upload ``items`` ((command, param1, lat, lon, z), degE7) as a client does; returns every reply."""
    seen = wire.send("mission_count", 1, 1, len(items), kind, source=source)
    replies = list(seen)
    while seen and seen[-1].get_type() == "MISSION_REQUEST_INT":
        seq = seen[-1].seq
        command, p1, lat, lon, z = items[seq]
        if message == "mission_item":
            seen = wire.send("mission_item", 1, 1, seq, mavlink.MAV_FRAME_GLOBAL, command, 0, 1, p1, 0.0, 0.0, 0.0,
                             lat / 1e7, lon / 1e7, z, kind, source=source)
        else:
            seen = wire.send("mission_item_int", *item_int(seq, command, p1, lat, lon, z, kind=kind), source=source)
        replies.extend(seen)
    return replies


def download(wire: Wire, kind=FENCE, request="mission_request_int"):
    count = wire.send("mission_request_list", 1, 1, kind)
    assert [m.get_type() for m in count] == ["MISSION_COUNT"] and count[0].mission_type == kind
    items = []
    for seq in range(count[0].count):
        (item,) = wire.send(request, 1, 1, seq, kind)
        assert item.get_type() == "MISSION_ITEM_INT" and item.seq == seq and item.mission_type == kind
        items.append((item.command, item.param1, item.x, item.y, item.z))
    return items


def ack(replies) -> str:
    acks = [m for m in replies if m.get_type() == "MISSION_ACK"]
    assert len(acks) == 1, replies
    return mavlink.enums["MAV_MISSION_RESULT"][acks[0].type].name.removeprefix("MAV_MISSION_")


ZONE = square(200.0, 200.0, 20.0)
CIRCLE = (CIRCLE_EXCLUSION, 15.0, *geo(-100.0, 50.0), 0.0)


def test_an_upload_is_asked_for_item_by_item_acknowledged_kept_and_downloads_as_sent():
    wire = Wire()
    items = polygon_items(ZONE) + [CIRCLE]
    replies = upload(wire, items)
    requests = [m.seq for m in replies if m.get_type() == "MISSION_REQUEST_INT"]
    assert requests == [0, 1, 2, 3, 4]
    assert all(m.target_system == 255 and m.target_component == 190 for m in replies)  # to the sender
    assert ack(replies) == "ACCEPTED"
    plan = wire.core.geofence.plan
    assert len(plan.fence.polygons) == 1 and not plan.fence.polygons[0].inclusion and len(plan.fence.circles) == 1
    assert wire.saved == [plan]
    assert download(wire) == [(c, p1, lat, lon, 0.0) for c, p1, lat, lon, _ in items]  # degE7 exact
    assert download(wire, request="mission_request") == download(wire)  # plain MISSION_REQUEST: the same
    assert wire.core.geofence.index.breached(200.0, 200.0) and not wire.core.geofence.index.breached(0.0, 0.0)
    assert any("Fence: 1 polygon(s), 1 circle(s)" in text for _, text in wire.events())


def test_mission_item_in_degrees_is_accepted_like_mission_item_int():
    a, b = Wire(), Wire()
    items = polygon_items(ZONE)
    assert ack(upload(a, items, message="mission_item")) == "ACCEPTED"
    assert ack(upload(b, items)) == "ACCEPTED"
    # MISSION_ITEM's degrees are float32: within its resolution at 39 deg (4.5e-6 deg, 0.5 m)
    for got, want in zip(download(a), download(b), strict=True):
        assert got[:2] == want[:2] and abs(got[2] - want[2]) <= 50 and abs(got[3] - want[3]) <= 50


def test_rally_points_upload_and_download_beside_the_fence_which_stays():
    wire = Wire()
    assert ack(upload(wire, polygon_items(ZONE))) == "ACCEPTED"
    rally = [(RALLY_POINT, 0.0, *geo(50.0, -30.0), 2.0), (RALLY_POINT, 0.0, *geo(-80.0, 10.0), 0.0)]
    assert ack(upload(wire, rally, kind=RALLY)) == "ACCEPTED"
    assert download(wire, RALLY) == rally
    assert len(wire.core.geofence.plan.fence.polygons) == 1
    assert [c for point in wire.core.geofence.rally for c in point] == pytest.approx([50.0, -30.0, -80.0, 10.0],
                                                                                     abs=0.02)


def test_an_item_out_of_sequence_is_asked_for_again_and_a_repeat_of_the_last_is_ignored():
    wire = Wire()
    items = polygon_items(ZONE)
    (request,) = wire.send("mission_count", 1, 1, 4, FENCE)
    assert request.seq == 0
    (again,) = wire.send("mission_item_int", *item_int(2, *items[2]))  # out of sequence
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 0
    (nxt,) = wire.send("mission_item_int", *item_int(0, *items[0]))
    assert nxt.seq == 1
    assert wire.send("mission_item_int", *item_int(0, *items[0])) == []  # a repeat: the request for 1 is out
    for seq in (1, 2):
        wire.send("mission_item_int", *item_int(seq, *items[seq]))
    assert ack(wire.send("mission_item_int", *item_int(3, *items[3]))) == "ACCEPTED"
    # the client missed our ACK and sends the last item again: acknowledged again, nothing changes
    assert ack(wire.send("mission_item_int", *item_int(3, *items[3]))) == "ACCEPTED"
    assert len(wire.saved) == 1


BOWTIE = [(100.0, 100.0), (100.0, 140.0), (140.0, 100.0), (140.0, 140.0)]


@pytest.mark.parametrize("items, result, words", [
    (polygon_items(ZONE[:2]), "INVALID_PARAM1", "vertex count"),  # fewer than 3 vertices
    (polygon_items(BOWTIE), "ERROR", "polygon"),  # self-intersecting
    (polygon_items(ZONE[:3], count=4) + [CIRCLE], "ERROR", "4 vertices announced"),  # the count does not match
    (polygon_items(square(0.0, 0.0, 10.0)), "ERROR", "recovery point"),  # the recovery point (0, 0) inside
    (polygon_items(ZONE, command=VERTEX_INCLUSION, count=4), "ERROR", "recovery point"),  # outside the inclusion
    ([(16, 0.0, *geo(10.0, 10.0), 0.0)], "UNSUPPORTED", "command 16"),  # a waypoint is no fence item
    ([(CIRCLE_EXCLUSION, 0.0, *geo(10.0, 10.0), 0.0)], "INVALID_PARAM1", "radius"),
    ([(CIRCLE_EXCLUSION, 5.0, 91 * 10**7, 0, 0.0)], "INVALID_PARAM5_X", "latitude"),
])
def test_a_bad_fence_is_refused_with_its_result_and_a_warning_and_the_one_in_force_stays(items, result, words):
    wire = Wire()
    assert ack(upload(wire, [CIRCLE])) == "ACCEPTED"
    before, saves = wire.core.geofence.plan, len(wire.saved)
    wire.events()
    assert ack(upload(wire, items)) == result
    warnings = [text for severity, text in wire.events() if severity == "WARNING"]
    assert len(warnings) == 1 and "Fence upload refused" in warnings[0] and words in warnings[0], warnings
    assert wire.core.geofence.plan == before and len(wire.saved) == saves


def test_a_frame_that_is_not_global_is_refused():
    wire = Wire()
    wire.send("mission_count", 1, 1, 1, FENCE)
    command, p1, lat, lon, z = CIRCLE
    replies = wire.send("mission_item_int", *item_int(0, command, p1, lat, lon, frame=mavlink.MAV_FRAME_LOCAL_NED))
    assert ack(replies) == "UNSUPPORTED_FRAME" and wire.core.geofence.plan.fence.circles == ()


def test_a_rally_point_inside_a_zone_is_refused():
    wire = Wire()
    assert ack(upload(wire, polygon_items(ZONE))) == "ACCEPTED"
    assert ack(upload(wire, [(RALLY_POINT, 0.0, *geo(200.0, 200.0), 0.0)], kind=RALLY)) == "ERROR"
    assert wire.core.geofence.plan.rally == ()
    # and a fence that would put a rally point in force inside a zone is refused too
    assert ack(upload(wire, [(RALLY_POINT, 0.0, *geo(-100.0, 50.0), 0.0)], kind=RALLY)) == "ACCEPTED"
    assert ack(upload(wire, [CIRCLE])) == "ERROR"


def test_too_many_items_is_no_space_at_the_count():
    wire = Wire()
    replies = wire.send("mission_count", 1, 1, 10_000, FENCE)
    assert ack(replies) == "NO_SPACE"


def test_an_interrupted_upload_is_asked_again_on_the_wall_clock_then_cancelled_and_nothing_changes():
    wire = Wire()
    assert ack(upload(wire, [CIRCLE])) == "ACCEPTED"
    before = wire.core.geofence.plan
    items = polygon_items(ZONE)
    wire.send("mission_count", 1, 1, 4, FENCE)
    wire.send("mission_item_int", *item_int(0, *items[0]))
    wire.events()
    asked = []
    for _ in range(REQUEST_RETRIES + 1):
        assert wire.protocol.tick(wire.clock + 0.5 * REQUEST_RETRY_S) < float("inf")
        assert wire.replies() == []  # not due yet
        wire.clock += REQUEST_RETRY_S
        wire.protocol.tick(wire.clock)
        asked.extend(wire.replies())
    assert [m.seq for m in asked[:-1]] == [1] * REQUEST_RETRIES
    assert ack(asked[-1:]) == "OPERATION_CANCELLED"
    assert wire.protocol.tick(wire.clock + 10.0) == float("inf") and wire.replies() == []
    assert any("upload cancelled" in text and "unchanged" in text for _, text in wire.events())
    assert wire.core.geofence.plan == before


def test_a_second_client_is_denied_while_an_upload_runs_and_the_first_one_finishes():
    wire = Wire()
    items = polygon_items(ZONE)
    wire.send("mission_count", 1, 1, 4, FENCE)
    assert ack(wire.send("mission_count", 1, 1, 1, FENCE, source=OTHER_GCS)) == "DENIED"
    assert wire.send("mission_item_int", *item_int(0, *CIRCLE), source=OTHER_GCS) == []  # not its upload
    replies = []
    for seq in range(4):
        replies = wire.send("mission_item_int", *item_int(seq, *items[seq]))
    assert ack(replies) == "ACCEPTED" and len(wire.core.geofence.plan.fence.polygons) == 1


def test_the_same_client_counting_again_starts_its_upload_again():
    wire = Wire()
    items = polygon_items(ZONE)
    wire.send("mission_count", 1, 1, 4, FENCE)
    wire.send("mission_item_int", *item_int(0, *items[0]))
    assert ack(upload(wire, [CIRCLE])) == "ACCEPTED"
    assert len(wire.core.geofence.plan.fence.circles) == 1 and wire.core.geofence.plan.fence.polygons == ()


def test_clear_all_clears_a_type_or_all_and_is_denied_during_an_upload():
    wire = Wire()
    upload(wire, polygon_items(ZONE))
    upload(wire, [(RALLY_POINT, 0.0, *geo(50.0, -30.0), 0.0)], kind=RALLY)
    assert ack(wire.send("mission_clear_all", 1, 1, FENCE)) == "ACCEPTED"
    assert wire.core.geofence.plan.fence.polygons == () and len(wire.core.geofence.plan.rally) == 1
    assert not wire.core.geofence.present
    upload(wire, [CIRCLE])
    wire.send("mission_count", 1, 1, 2, RALLY)
    assert ack(wire.send("mission_clear_all", 1, 1, mavlink.MAV_MISSION_TYPE_ALL)) == "DENIED"
    assert len(wire.core.geofence.plan.rally) == 1
    wire.send("mission_ack", 1, 1, mavlink.MAV_MISSION_OPERATION_CANCELLED, RALLY)  # the client gives up
    assert ack(wire.send("mission_clear_all", 1, 1, mavlink.MAV_MISSION_TYPE_ALL)) == "ACCEPTED"
    assert wire.core.geofence.plan.fence.circles == () and wire.core.geofence.plan.rally == ()
    assert download(wire) == [] and download(wire, RALLY) == []


def test_a_count_of_zero_clears_and_a_plain_mission_is_empty_and_unsupported():
    wire = Wire()
    upload(wire, [CIRCLE])
    assert ack(wire.send("mission_count", 1, 1, 0, FENCE)) == "ACCEPTED" and not wire.core.geofence.present
    assert download(wire, mavlink.MAV_MISSION_TYPE_MISSION) == []
    assert ack(wire.send("mission_count", 1, 1, 3, mavlink.MAV_MISSION_TYPE_MISSION)) == "UNSUPPORTED"


def test_a_count_of_zero_of_nothing_in_force_changes_writes_and_says_nothing_as_a_clear_all():
    wire = Wire()
    for message, fields in (("mission_count", (1, 1, 0, FENCE)), ("mission_clear_all", (1, 1, FENCE)),
                            ("mission_count", (1, 1, 0, RALLY))):
        for _ in range(3):
            assert ack(wire.send(message, *fields)) == "ACCEPTED"
    assert wire.saved == [] and wire.events() == []
    upload(wire, [CIRCLE])
    wire.events()
    assert ack(wire.send("mission_count", 1, 1, 0, RALLY)) == "ACCEPTED"  # no rally points: the fence stays
    assert len(wire.saved) == 1 and wire.events() == [] and wire.core.geofence.present


def test_a_request_beyond_the_count_is_invalid_sequence():
    wire = Wire()
    upload(wire, [CIRCLE])
    assert ack(wire.send("mission_request_int", 1, 1, 1, FENCE)) == "INVALID_SEQUENCE"


def test_messages_for_another_system_or_component_are_not_answered():
    wire = Wire()
    assert wire.send("mission_count", 2, 1, 1, FENCE) == []
    assert wire.send("mission_request_list", 1, 42, FENCE) == []


def test_a_fence_that_cannot_be_saved_is_in_force_said_critical_and_retried():
    failing = {"on": True}
    saved = []

    def persist(plan):
        if failing["on"]:
            raise PermissionError(13, "Permission denied")
        saved.append(plan)

    wire = Wire(persist)
    assert ack(upload(wire, [CIRCLE])) == "ACCEPTED"
    assert wire.core.geofence.present
    assert any(s == "CRITICAL" and "NOT saved" in t for s, t in wire.events())
    wire.core.retry_saving()
    assert saved == []
    failing["on"] = False
    wire.core.retry_saving()
    assert saved == [wire.core.geofence.plan]
    assert any("saved now" in t for _, t in wire.events())


def test_the_items_of_a_plan_put_together_again_are_the_plan():
    """items_of is what a download gives and what the SITL uploads; fence_of / rally_of put an upload together."""
    from firmware_py.mavlink.mission import fence_of, items_of, rally_of
    from firmware_py.plan_file import GeoCircle, GeoFence, GeoPolygon, Plan, RallyPoint

    plan = Plan(GeoFence((GeoPolygon(((38.69, -9.22), (38.6901, -9.22), (38.6901, -9.2199)), False),
                          GeoPolygon(((38.68, -9.23), (38.70, -9.23), (38.70, -9.21), (38.68, -9.21)), True)),
                         (GeoCircle((38.6950, -9.2150), 12.5, False), GeoCircle((38.6936, -9.2208), 900.0, True))),
                (RallyPoint(38.6930, -9.2210, 2.0), RallyPoint(38.6931, -9.2209, 0.0)))
    assert fence_of(items_of(FENCE, plan)) == plan.fence
    assert rally_of(items_of(RALLY, plan)) == plan.rally
    assert [item.seq for item in items_of(FENCE, plan)] == list(range(9))


# --- found by a hostile review ------------------------------------------------------------

def test_a_refusal_whose_ack_was_lost_is_answered_again_with_the_refusal_not_accepted():
    wire = Wire()
    assert ack(upload(wire, polygon_items(ZONE))) == "ACCEPTED"
    before = wire.core.geofence.plan
    around_home = polygon_items(square(0.0, 0.0, 10.0))  # the same size; refused at commit
    assert ack(upload(wire, around_home)) == "ERROR"
    # the client missed that ACK and sends its last item again, as the protocol tells it to
    assert ack(wire.send("mission_item_int", *item_int(3, *around_home[3]))) == "ERROR"
    assert wire.core.geofence.plan == before
    wire.send("mission_count", 1, 1, 1, FENCE)  # a new upload forgets the last one's result
    again = wire.send("mission_item_int", *item_int(3, *around_home[3]))
    assert [m.get_type() for m in again] == ["MISSION_REQUEST_INT"] and again[0].seq == 0


@pytest.mark.parametrize("kind", [3, 7, 254])
def test_a_clear_of_a_type_we_do_not_keep_is_unsupported(kind):
    wire = Wire()
    upload(wire, [CIRCLE])
    assert ack(wire.send("mission_clear_all", 1, 1, kind)) == "UNSUPPORTED"
    assert wire.core.geofence.present


class HeldCheck:
    """A check that runs only when the test lets it: what the service's worker thread looks like from
    the loop while a large fence's index is being built."""

    def __init__(self) -> None:
        self.waiting: list = []

    def __call__(self, check):
        from concurrent.futures import Future
        future = Future()
        self.waiting.append((check, future))
        return future

    def release(self) -> None:
        for check, future in self.waiting:
            try:
                future.set_result(check())
            except Exception as error:
                future.set_exception(error)
        self.waiting.clear()


def test_the_check_of_an_upload_runs_apart_and_its_ack_waits_for_it():
    wire = Wire()
    held = HeldCheck()
    wire.protocol.run_check = held
    items = polygon_items(ZONE)
    replies = upload(wire, items)
    assert [m.get_type() for m in replies].count("MISSION_ACK") == 0 and len(held.waiting) == 1
    assert not wire.core.geofence.present  # nothing in force before the check is done
    assert ack(wire.send("mission_count", 1, 1, 1, RALLY)) == "DENIED"  # another upload waits
    assert ack(wire.send("mission_clear_all", 1, 1, mavlink.MAV_MISSION_TYPE_ALL)) == "DENIED"
    assert wire.send("mission_item_int", *item_int(3, *items[3])) == []  # the last item again: no answer yet
    assert wire.protocol.tick(wire.clock) <= wire.clock + 0.1  # looked at again soon
    held.release()
    wire.protocol.tick(wire.clock)
    assert ack(wire.replies()) == "ACCEPTED" and wire.core.geofence.present
    assert wire.protocol.tick(wire.clock) == float("inf")


def test_a_recovery_point_moved_into_the_new_zone_while_it_was_checked_refuses_it():
    wire = Wire()
    held = HeldCheck()
    wire.protocol.run_check = held
    upload(wire, polygon_items(ZONE))
    held.release()  # the check is done (the recovery point at 0, 0 was allowed) ...
    assert wire.core.set_home(200.0, 200.0) == "ACCEPTED"  # ... and then it moves, before the loop looks
    wire.protocol.tick(wire.clock)
    assert ack(wire.replies()) == "ERROR" and not wire.core.geofence.present
    assert any("moved while the fence was checked" in text for _, text in wire.events())


def test_the_service_checks_in_a_worker_thread_and_the_caller_goes_on():
    import threading

    from firmware_py.mavlink.mission import BackgroundChecks

    wire = Wire()
    wire.protocol.run_check = BackgroundChecks()
    gate, seen = threading.Event(), []
    check_plan = wire.core.check_plan

    def slow_check(plan):
        seen.append(threading.current_thread().name)
        assert gate.wait(60.0)
        return check_plan(plan)

    wire.core.check_plan = slow_check
    upload(wire, polygon_items(ZONE))  # returns while the check waits on the gate
    assert wire.protocol.commit is not None and not wire.core.geofence.present
    gate.set()
    wire.protocol.commit.checked.result(timeout=60.0)
    wire.protocol.tick(wire.clock)
    assert ack(wire.replies()) == "ACCEPTED" and seen[0].startswith("fence-check")
