"""Test-side helpers for the fence and rally points on the real service: zones in degrees, and an
upload and a download by pymavlink over one ground station's Link (helpers_mavlink); how soon an
upload's MISSION_ACK comes; a vehicle armed and homing with its ODOMETRY fed from a thread. Also used
by benchmarks/bench_fence.py."""

from __future__ import annotations

import math
import threading
import time

from helpers_mavlink import Link, Service, mavlink

from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
from firmware_py.mavlink.units import deg_e7

FENCE, RALLY = mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY


def geo(x: float, y: float) -> tuple[float, float]:
    return to_geodetic(x, y, DEFAULT_ORIGIN)


def square(cx: float, cy: float, half: float):
    return [geo(cx - half, cy - half), geo(cx - half, cy + half), geo(cx + half, cy + half), geo(cx + half, cy - half)]


ZONE = square(100.0, 0.0, 10.0)  # an exclusion zone 90..110 m north


def polygon(points, command=mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
    return [(command, float(len(points)), lat, lon) for lat, lon in points]


def send_item(gcs: Link, items, seq: int, kind=FENCE) -> None:
    command, p1, lat, lon = items[seq]
    gcs.mav.mission_item_int_send(1, 1, seq, mavlink.MAV_FRAME_GLOBAL, command, 0, 1, p1, 0, 0, 0,
                                  deg_e7(lat), deg_e7(lon), 0.0, kind)


def upload(gcs: Link, items, kind=FENCE, timeout=5.0) -> int:
    """Upload ``items`` ((command, param1, lat_deg, lon_deg)) with pymavlink; the MISSION_ACK result."""
    gcs.mav.mission_count_send(1, 1, len(items), kind)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = gcs.wait(("MISSION_REQUEST_INT", "MISSION_ACK"), lambda m: m.mission_type == kind, timeout)
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        send_item(gcs, items, msg.seq, kind)
    raise AssertionError("upload did not end")


def download(gcs: Link, kind=FENCE):
    gcs.mav.mission_request_list_send(1, 1, kind)
    count = gcs.wait("MISSION_COUNT", lambda m: m.mission_type == kind).count
    for seq in range(count):  # all requests at once, as MAVProxy pipelines them
        gcs.mav.mission_request_int_send(1, 1, seq, kind)
    items = {}
    while len(items) < count:
        item = gcs.wait("MISSION_ITEM_INT", lambda m: m.mission_type == kind)
        items[item.seq] = (item.command, item.param1, item.x, item.y)
    return [items[k] for k in range(count)]


def last_item_to_ack(gcs: Link, items, kind=FENCE) -> float:
    """Upload ``items`` (none: a MISSION_COUNT 0) all at once just after a HEARTBEAT, at the start of the
    service's 1 Hz round; the s from the last item (or the count) to the MISSION_ACK (ACCEPTED)."""
    gcs.drain(0.0)
    gcs.wait("HEARTBEAT")
    sent = time.monotonic()
    gcs.mav.mission_count_send(1, 1, len(items), kind)
    for seq in range(len(items)):
        gcs.wait("MISSION_REQUEST_INT", lambda m, seq=seq: m.mission_type == kind and m.seq == seq)
        sent = time.monotonic()
        send_item(gcs, items, seq, kind)
    ack = gcs.wait("MISSION_ACK", lambda m: m.mission_type == kind)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack
    return time.monotonic() - sent


class Odometry:
    """ODOMETRY at 10 Hz at (x, y) m heading ``psi``, in a thread, while a test talks to the service."""

    def __init__(self, s: Service, x: float = 150.0, y: float = 0.0, psi: float = math.pi):
        self.s, self.where, self.stop = s, (x, y, psi), threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            self.s.send_odometry(*self.where)
            self.stop.wait(0.1)

    def close(self):
        self.stop.set()
        self.thread.join(5)


def start_homing(s: Service, x: float = 150.0, y: float = 0.0, psi: float = math.pi) -> Odometry:
    """The ground station connected, the vehicle armed at (x, y) m heading ``psi`` (south), and its
    ODOMETRY feed running (the caller closes it)."""
    s.connect_gcs()
    for _ in range(3):
        s.send_odometry(x, y, psi)
        time.sleep(0.1)
    s.arm()
    return Odometry(s, x, y, psi)
