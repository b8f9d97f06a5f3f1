"""The fence's mission protocol on the real service's ground-station link, over loopback UDP with
pymavlink on both ends: two ground stations on a listening link (``--gcs udpin:``), each on its own
socket; how soon an upload's MISSION_ACK follows its last item, in real time and in lockstep; and
a clear of nothing, which writes and says nothing."""

from __future__ import annotations

import pytest
from helpers_mavlink import Link, free_udp_port, mavlink
from helpers_mission import (
    FENCE,
    ZONE,
    download,
    last_item_to_ack,
    polygon,
    send_item,
    upload,
)

pytestmark = pytest.mark.slow

ACCEPTED = mavlink.MAV_MISSION_ACCEPTED


def hello(station: Link) -> None:
    """``station`` speaks (a HEARTBEAT, then a parameter read it waits for): the last one heard."""
    station.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    station.mav.param_request_read_send(1, 1, b"FTC_RATE_HZ", -1)
    station.wait("PARAM_VALUE", lambda m: m.param_id == "FTC_RATE_HZ")


def listening(start, *args: str):
    """The service listening for ground stations, and two of them on their own sockets, A (255:190)
    and B (255:191), both heard, B last: (service, A, B)."""
    port = free_udp_port()
    s = start("--gcs", f"udpin:127.0.0.1:{port}", *args)
    s.gcs.close()  # (the helper's own station: these two take its place)
    a, b = (Link(f"udpout:127.0.0.1:{port}", 255, compid) for compid in (190, 191))
    for station in (a, b):
        for _ in range(60):  # until the service is up (its start: ~1-2 s of CPU, slower when busy)
            station.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            if station.recv(0.5) is not None:
                break
        hello(station)
    return s, a, b


def test_on_a_listening_link_a_second_station_does_not_take_the_replies_of_the_first(start):
    """The link kept one peer, the last station heard: B's HEARTBEAT took A's telemetry, the repeat of
    A's unanswered item request, and (in 2 of 3 uploads) A's MISSION_ACK. Now whatever goes out goes to
    every station heard, as pymavlink's own udpin does."""
    s, a, b = listening(start)
    try:
        a.wait("HEARTBEAT")  # B spoke last; A still hears the vehicle
        items = polygon(ZONE)
        a.mav.mission_count_send(1, 1, len(items), FENCE)
        a.wait("MISSION_REQUEST_INT", lambda m: m.mission_type == FENCE and m.seq == 0)
        hello(b)  # B speaks while A's request waits for its answer
        a.wait("MISSION_REQUEST_INT", lambda m: m.mission_type == FENCE and m.seq == 0)  # the repeat, to A
        for seq in range(len(items)):
            send_item(a, items, seq)
            hello(b)
        assert a.wait("MISSION_ACK", lambda m: m.mission_type == FENCE).type == ACCEPTED
        assert len(download(a)) == len(items)
        assert upload(b, []) == ACCEPTED  # B's own clear: its ACK reaches B
        assert download(a) == []
        assert s.terminate() == 0
    finally:
        a.close()
        b.close()


#: A hang bound (s) on an upload's last item -> MISSION_ACK, generous: one control period (0.1 s at
#: 10 Hz) and the check (~1 ms) on a machine 5x slower. (It waited for the next 1 Hz round: 1 s
#: after an item sent just after a HEARTBEAT.) The figure itself: benchmarks/bench_fence.py.
ACK_HANG_S = 0.5


@pytest.mark.parametrize("lockstep", [False, True], ids=["realtime", "lockstep"])
def test_an_uploads_ack_follows_its_last_item_within_a_control_period(start, lockstep):
    """In real time the MISSION_ACK waited for the next 1 Hz round (median 575 ms, a clear by
    MISSION_COUNT 0 1.00 s), as the loop's next due time was not brought forward when the check
    started."""
    s = start(*(["--lockstep"] if lockstep else []))
    s.connect_gcs()
    for items in (polygon(ZONE), [], polygon(ZONE)):
        assert last_item_to_ack(s.gcs, items) < ACK_HANG_S
    assert s.terminate() == 0


def test_a_clear_of_nothing_writes_and_says_nothing(start):
    """A MISSION_COUNT 0 with nothing in force rewrote the kept fence file (with an fsync) and said "Fence: 0
    polygon(s) … in force" every time, past both rate limits; MISSION_CLEAR_ALL of the same nothing did
    neither. Now a count of 0 is that clear."""
    s = start()
    s.connect_gcs()
    kept = s.param_file.with_name("params.fence.plan")
    for _ in range(8):
        assert upload(s.gcs, []) == ACCEPTED
    assert not kept.exists()
    assert upload(s.gcs, polygon(ZONE)) == ACCEPTED
    assert upload(s.gcs, []) == ACCEPTED  # a real clear: written, said
    written = kept.stat()
    for _ in range(3):
        assert upload(s.gcs, []) == ACCEPTED
        s.gcs.mav.mission_clear_all_send(1, 1, FENCE)
        assert s.gcs.wait("MISSION_ACK", lambda m: m.mission_type == FENCE).type == ACCEPTED
    assert (kept.stat().st_ino, kept.stat().st_mtime_ns) == (written.st_ino, written.st_mtime_ns)
    said = [m.text for m in s.gcs.seen + s.gcs.drain(0.5) if m.get_type() == "STATUSTEXT" and "Fence:" in m.text]
    assert len(said) == 2, said  # the upload and the one real clear
    assert s.terminate() == 0
    assert s.stdout.count("Fence: 0 polygon(s)") == 1
