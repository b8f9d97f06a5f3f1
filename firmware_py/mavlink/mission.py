"""The ground-station link's mission protocol (https://mavlink.io/en/services/mission.html) for the
fence (MAV_MISSION_TYPE_FENCE) and the rally points (MAV_MISSION_TYPE_RALLY): upload, download
and clear. The vehicle keeps no flight plan, so a plain mission (type 0) downloads empty and its
upload is UNSUPPORTED.

- Upload: MISSION_COUNT -> MISSION_REQUEST_INT(seq) -> MISSION_ITEM_INT or MISSION_ITEM ... ->
  MISSION_ACK. Items are asked for one at a time; one out of sequence or a duplicate is dropped
  and the one expected asked for again; an unanswered request is repeated every
  REQUEST_RETRY_S on the wall clock (also in lockstep, where the controller clock is the
  plant's), and after REQUEST_RETRIES the upload is cancelled. Each item is checked as it comes
  and the whole set before it replaces the one in force (firmware_py.geofence): a failed,
  interrupted or refused upload leaves the fence in force as it was. A second partner's upload
  of the same type while one runs is DENIED; the same partner's MISSION_COUNT starts it again.
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT, then each MISSION_REQUEST_INT (or
  MISSION_REQUEST) is served as it comes, in any order and as often as asked (clients pipeline
  several; MAVProxy never sends the final MISSION_ACK).
- Clear: MISSION_CLEAR_ALL of a type, or of all (255), or a MISSION_COUNT 0 of a type; a clear of
  nothing is ACCEPTED and changes, writes and says nothing.
- The check of a whole upload builds the zones' index (26 ms for 10 polygons x 20 vertices, up to
  0.6 s for a 250-vertex star): it runs in a worker thread (BackgroundChecks) while the control
  loop goes on, and the MISSION_ACK goes out when it is done; meanwhile another upload's
  MISSION_COUNT and a clear are DENIED.

Items: fence polygons are runs of vertices (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION/EXCLUSION)
whose param1 is the run's length; circles MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION/EXCLUSION with the
radius (m) in param1; rally points MAV_CMD_NAV_RALLY_POINT. Global frames only, altitude ignored;
MISSION_ITEM_INT's x/y are degE7 (clients send degE7 also with frame GLOBAL), MISSION_ITEM's
degrees. A breach-return point (MAV_CMD_NAV_FENCE_RETURN_POINT) is accepted and not kept: the
vehicle has one place to go, the recovery point.
"""

from __future__ import annotations

import logging
import math
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

from firmware_py.fence import FenceError
from firmware_py.geofence import MAX_FENCE_ITEMS, MAX_RALLY_POINTS
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.identity import for_us
from firmware_py.mavlink.units import deg_e7, from_deg_e7
from firmware_py.plan_file import GeoCircle, GeoFence, GeoPolygon, Plan, RallyPoint

FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
MISSION = mavlink.MAV_MISSION_TYPE_MISSION
ALL = mavlink.MAV_MISSION_TYPE_ALL
TYPE_NAME = {FENCE: "Fence", RALLY: "Rally points", MISSION: "Mission"}
#: The wall-clock retry of an unanswered MISSION_REQUEST_INT (s), and how many before the upload is
#: cancelled (the protocol's defaults are 1.5 s and 5; MAVSDK waits 0.5 s x 5 for each answer).
REQUEST_RETRY_S = 1.0
REQUEST_RETRIES = 5
#: s: how often a check under way in the background is looked at (wall clock): a quarter of the
#: shortest control period (FTC_RATE_HZ 50), so the MISSION_ACK follows the check within one.
CHECK_POLL_S = 0.005
log = logging.getLogger("homing-controller")
LIMIT = {FENCE: MAX_FENCE_ITEMS, RALLY: MAX_RALLY_POINTS}

VERTEX_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
VERTEX_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CIRCLE_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
CIRCLE_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
RETURN_POINT = mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT
RALLY_POINT = mavlink.MAV_CMD_NAV_RALLY_POINT
COMMANDS = {
    FENCE: frozenset({VERTEX_INCLUSION, VERTEX_EXCLUSION, CIRCLE_INCLUSION, CIRCLE_EXCLUSION, RETURN_POINT}),
    RALLY: frozenset({RALLY_POINT}),
}
#: Frames an item may have (altitude ignored): GLOBAL, GLOBAL_RELATIVE_ALT and GLOBAL_TERRAIN_ALT,
#: INT or not.
ITEM_FRAMES = frozenset({
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})


@dataclass(frozen=True)
class Item:
    """A mission item in degrees, whichever message carried it."""

    seq: int
    frame: int
    command: int
    param1: float
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


def item_of(msg) -> Item:
    """The Item of a MISSION_ITEM_INT (x/y in degE7) or MISSION_ITEM (degrees)."""
    scaled = msg.get_msgId() == mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT
    lat, lon = (from_deg_e7(msg.x), from_deg_e7(msg.y)) if scaled else (msg.x, msg.y)
    return Item(msg.seq, msg.frame, msg.command, msg.param1, lat, lon, msg.z)


def check_item(mission_type: int, item: Item) -> None:
    """FenceError (with the MISSION_ACK result) if ``item`` cannot be one of ``mission_type``'s."""
    where = f"item {item.seq}"
    if item.command not in COMMANDS[mission_type]:
        raise FenceError(f"{where}: command {item.command} is not a {TYPE_NAME[mission_type].lower()} item",
                         "UNSUPPORTED")
    if item.frame not in ITEM_FRAMES:
        raise FenceError(f"{where}: frame {item.frame} is not a global frame", "UNSUPPORTED_FRAME")
    if not (math.isfinite(item.lat_deg) and -90.0 <= item.lat_deg <= 90.0):
        raise FenceError(f"{where}: latitude {item.lat_deg!r} is outside [-90, 90]", "INVALID_PARAM5_X")
    if not (math.isfinite(item.lon_deg) and -180.0 <= item.lon_deg <= 180.0):
        raise FenceError(f"{where}: longitude {item.lon_deg!r} is outside [-180, 180]", "INVALID_PARAM6_Y")
    if item.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION) and not (math.isfinite(item.param1)
                                                                     and item.param1 > 0.0):
        raise FenceError(f"{where}: circle radius {item.param1!r} m is not positive", "INVALID_PARAM1")
    if item.command in (VERTEX_INCLUSION, VERTEX_EXCLUSION) and not (
            math.isfinite(item.param1) and item.param1 == int(item.param1) and item.param1 >= 3):
        raise FenceError(f"{where}: polygon vertex count {item.param1!r} (at least 3)", "INVALID_PARAM1")


def fence_of(items: list[Item]) -> GeoFence:
    """The fence of a checked run of fence items; FenceError if the polygons' runs do not add up."""
    polygons: list[GeoPolygon] = []
    circles: list[GeoCircle] = []
    i = 0
    while i < len(items):
        item = items[i]
        if item.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION):
            circles.append(GeoCircle((item.lat_deg, item.lon_deg), float(item.param1),
                                     item.command == CIRCLE_INCLUSION))
            i += 1
            continue
        if item.command == RETURN_POINT:
            i += 1
            continue
        count = int(item.param1)
        run = items[i:i + count]
        for vertex in run:
            if vertex.command != item.command or vertex.param1 != item.param1:
                raise FenceError(f"polygon from item {item.seq}: {count} vertices announced, item {vertex.seq} "
                                 f"is not one of them", "ERROR")
        if len(run) < count:
            raise FenceError(f"polygon from item {item.seq}: {count} vertices announced, {len(run)} sent",
                             "ERROR")
        polygons.append(GeoPolygon(tuple((v.lat_deg, v.lon_deg) for v in run), item.command == VERTEX_INCLUSION))
        i += count
    return GeoFence(tuple(polygons), tuple(circles))


def rally_of(items: list[Item]) -> tuple[RallyPoint, ...]:
    return tuple(RallyPoint(item.lat_deg, item.lon_deg, float(item.alt_m) if math.isfinite(item.alt_m) else 0.0)
                 for item in items)


def items_of(mission_type: int, plan: Plan) -> list[Item]:
    """The items a download of ``mission_type`` gives for ``plan`` (the inverse of fence_of / rally_of)."""
    items: list[Item] = []
    if mission_type == FENCE:
        for polygon in plan.fence.polygons:
            command = VERTEX_INCLUSION if polygon.inclusion else VERTEX_EXCLUSION
            for lat, lon in polygon.vertices:
                items.append(Item(len(items), mavlink.MAV_FRAME_GLOBAL, command, float(len(polygon.vertices)),
                                  lat, lon))
        for circle in plan.fence.circles:
            command = CIRCLE_INCLUSION if circle.inclusion else CIRCLE_EXCLUSION
            items.append(Item(len(items), mavlink.MAV_FRAME_GLOBAL, command, circle.radius, *circle.centre))
    elif mission_type == RALLY:
        for point in plan.rally:
            items.append(Item(len(items), mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, RALLY_POINT, 0.0, point.lat_deg,
                              point.lon_deg, point.alt_m))
    return items


def run_now(check: Callable[[], tuple]) -> Future:
    """Run ``check`` here and now (the pure core's tests, and anything without a loop to keep)."""
    future: Future = Future()
    try:
        future.set_result(check())
    except Exception as error:  # handed over as the Future's, as a thread's would be
        future.set_exception(error)
    return future


class BackgroundChecks:
    """Runs an upload's check in one worker thread, so that the control loop keeps its rate while a
    large fence's index is built (the interpreter hands the loop the lock every few milliseconds)."""

    def __init__(self) -> None:
        self._pool: ThreadPoolExecutor | None = None

    def __call__(self, check: Callable[[], tuple]) -> Future:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fence-check")
        return self._pool.submit(check)


@dataclass
class Commit:
    """A whole upload from ``partner`` being checked (``checked``: its CheckedPlan, firmware_py.geofence),
    its last item ``last_seq``."""

    partner: tuple[int, int]
    mission_type: int
    last_seq: int | None
    checked: Future


@dataclass
class Upload:
    """An upload under way: from ``partner`` (sysid, compid), ``count`` items of ``mission_type``."""

    partner: tuple[int, int]
    mission_type: int
    count: int
    asked_at: float  # wall clock (s) of the last request
    items: list[Item] = field(default_factory=list)
    retries: int = 0


class MissionProtocol:
    """The mission protocol on ``mav`` for ``core``'s fence (firmware_py.controller.Controller:
    ``geofence``, ``replace_plan``, ``emit``); ``wall()``: the wall clock (s)."""

    def __init__(self, mav, core, sysid: int, wall: Callable[[], float],
                 run_check: Callable[[Callable[[], tuple]], Future] = run_now) -> None:
        self.mav, self.core, self.sysid, self.wall = mav, core, sysid, wall
        self.run_check = run_check  # where an upload's check runs (BackgroundChecks in the service)
        self.uploads: dict[int, Upload] = {}  # by mission type
        self.commit: Commit | None = None  # the whole upload being checked
        #: Each type's last finished upload: (partner, its last item's seq, the MISSION_ACK result it got).
        #: A repeat of that item is answered with the same result again (the client missed our ACK);
        #: a new MISSION_COUNT or a clear forgets it.
        self.completed: dict[int, tuple[tuple[int, int], int, str]] = {}

    # -- what goes out ---------------------------------------------------------------

    def _ack(self, partner: tuple[int, int], mission_type: int, result: str) -> None:
        self.mav.mission_ack_send(partner[0], partner[1], getattr(mavlink, f"MAV_MISSION_{result}"), mission_type)

    def _request(self, upload: Upload) -> None:
        upload.asked_at = self.wall()
        self.mav.mission_request_int_send(upload.partner[0], upload.partner[1], len(upload.items),
                                          upload.mission_type)

    def _refuse(self, partner, mission_type: int, error: FenceError, upload: bool = True) -> None:
        self.completed.pop(mission_type, None)
        self.core.emit("WARNING", f"{TYPE_NAME.get(mission_type, 'Mission')} "
                                  f"{'upload' if upload else 'change'} refused: {error}")
        self._ack(partner, mission_type, error.result)

    # -- upload ------------------------------------------------------------------------

    def on_mission_count(self, msg) -> None:
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        partner, kind = _partner(msg), msg.mission_type
        if kind not in LIMIT:
            self._ack(partner, kind, "UNSUPPORTED")  # no flight plan (or an unknown type)
            return
        self.completed.pop(kind, None)
        if self.commit is not None:
            self.core.emit("WARNING", f"{TYPE_NAME[kind]} upload denied: the last one is still being checked")
            self._ack(partner, kind, "DENIED")
            return
        running = self.uploads.get(kind)
        if running is not None and running.partner != partner:
            self.core.emit("WARNING", f"{TYPE_NAME[kind]} upload from {partner[0]}:{partner[1]} denied: one from "
                                      f"{running.partner[0]}:{running.partner[1]} is under way")
            self._ack(partner, kind, "DENIED")
            return
        self.uploads.pop(kind, None)  # the same partner starts again
        if msg.count > LIMIT[kind]:
            self._refuse(partner, kind, FenceError(f"{msg.count} items, at most {LIMIT[kind]}", "NO_SPACE"))
            return
        if msg.count == 0:  # the protocol's other clear: the same (a clear of nothing writes and says nothing)
            self._clear(partner, kind, (kind,))
            return
        upload = Upload(partner, kind, msg.count, 0.0)
        self.uploads[kind] = upload
        self._request(upload)

    def on_mission_item(self, msg) -> None:
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        partner, kind = _partner(msg), msg.mission_type
        upload = self.uploads.get(kind)
        if upload is None or upload.partner != partner:
            done = self.completed.get(kind)
            if done is not None and done[:2] == (partner, msg.seq):
                self._ack(partner, kind, done[2])  # the last item again: our ACK was lost
            return
        if msg.seq != len(upload.items):
            if msg.seq != len(upload.items) - 1:  # out of sequence: ask for the one expected again
                self._request(upload)
            return  # (a repeat of the last one: the request for the next is out already)
        item = item_of(msg)
        try:
            check_item(kind, item)
        except FenceError as error:
            del self.uploads[kind]
            self._refuse(partner, kind, error)
            return
        upload.items.append(item)
        upload.retries = 0
        if len(upload.items) < upload.count:
            self._request(upload)
            return
        del self.uploads[kind]
        self._commit(partner, kind, upload.items)

    def _commit(self, partner, kind: int, items: list[Item]) -> None:
        """The whole upload (``items``) to be checked (run_check) and put in force, or refused (nothing
        changed); the MISSION_ACK goes out when the check is done (_finish)."""
        core = self.core
        last_seq = items[-1].seq if items else None
        try:
            if self.commit is not None:
                raise FenceError("the last upload is still being checked; upload again", "DENIED")
            plan = (core.geofence.with_fence(fence_of(items)) if kind == FENCE
                    else core.geofence.with_rally(rally_of(items)))
        except FenceError as error:
            self._refused(partner, kind, last_seq, error)
            return
        self.commit = Commit(partner, kind, last_seq, self.run_check(lambda: core.check_plan(plan)))
        self._finish()

    def _refused(self, partner, kind: int, last_seq: int | None, error: FenceError) -> None:
        self._refuse(partner, kind, error)
        if last_seq is not None:
            self.completed[kind] = (partner, last_seq, error.result)

    def _finish(self) -> None:
        """Put the upload checked in force and acknowledge it, once its check is done."""
        commit = self.commit
        if commit is None or not commit.checked.done():
            return
        self.commit = None
        partner, kind = commit.partner, commit.mission_type
        try:
            self.core.install_plan(commit.checked.result())
        except FenceError as error:
            self._refused(partner, kind, commit.last_seq, error)
            return
        except Exception as error:  # never expected: the check is pure; the fence in force stays
            log.exception("fence check failed (survived; please report)")
            self._refused(partner, kind, commit.last_seq, FenceError(f"check failed: {error}", "ERROR"))
            return
        if commit.last_seq is not None:
            self.completed[kind] = (partner, commit.last_seq, "ACCEPTED")
        self._ack(partner, kind, "ACCEPTED")

    def tick(self, wall: float) -> float:
        """Repeat the unanswered requests due at ``wall``, cancel the uploads that ran out of retries;
        returns when to be called again (inf: nothing under way). A check done in the background is
        put in force here."""
        self._finish()
        for kind, upload in list(self.uploads.items()):
            if wall - upload.asked_at < REQUEST_RETRY_S:
                continue
            if upload.retries >= REQUEST_RETRIES:
                del self.uploads[kind]
                self.core.emit("WARNING", f"{TYPE_NAME[kind]} upload cancelled: item {len(upload.items)} of "
                                          f"{upload.count} never came; the {TYPE_NAME[kind].lower()} in force "
                                          f"is unchanged")
                self._ack(upload.partner, kind, "OPERATION_CANCELLED")
                continue
            upload.retries += 1
            self._request(upload)
        return self.due(wall)

    def due(self, wall: float) -> float:
        """When tick should be called next (wall clock; inf: nothing under way): a request's retry, and
        within CHECK_POLL_S while a check runs."""
        due = min((u.asked_at + REQUEST_RETRY_S for u in self.uploads.values()), default=math.inf)
        return min(due, wall + CHECK_POLL_S) if self.commit is not None else due

    # -- download ----------------------------------------------------------------------

    def on_mission_request_list(self, msg) -> None:
        if for_us(self.sysid, msg.target_system, msg.target_component):
            partner = _partner(msg)
            self.mav.mission_count_send(partner[0], partner[1], len(items_of(msg.mission_type, self.core.geofence.plan)),
                                        msg.mission_type)

    def on_mission_request(self, msg) -> None:
        """MISSION_REQUEST_INT or MISSION_REQUEST: answered with MISSION_ITEM_INT either way."""
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        partner, kind = _partner(msg), msg.mission_type
        items = items_of(kind, self.core.geofence.plan)
        if not 0 <= msg.seq < len(items):
            self._ack(partner, kind, "INVALID_SEQUENCE")
            return
        item = items[msg.seq]
        self.mav.mission_item_int_send(partner[0], partner[1], item.seq, item.frame, item.command,
                                       1 if item.seq == 0 else 0, 1, item.param1, 0.0, 0.0, 0.0,
                                       deg_e7(item.lat_deg), deg_e7(item.lon_deg), item.alt_m, kind)

    # -- clear -------------------------------------------------------------------------

    def on_mission_clear_all(self, msg) -> None:
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        partner, kind = _partner(msg), msg.mission_type
        if kind not in LIMIT and kind not in (ALL, MISSION):
            self._ack(partner, kind, "UNSUPPORTED")
            return
        kinds = tuple(LIMIT) if kind == ALL else (kind,) if kind in LIMIT else ()
        for cleared in kinds:
            self.completed.pop(cleared, None)
        # (a check under way would put back what a clear took away: its plan was made before)
        busy = [k for k in kinds if k in self.uploads or self.commit is not None]
        if busy:
            self.core.emit("WARNING", f"{TYPE_NAME[busy[0]]} not cleared: an upload is under way")
            self._ack(partner, kind, "DENIED")
            return
        self._clear(partner, kind, kinds)

    def _clear(self, partner, kind: int, kinds: tuple[int, ...]) -> None:
        """Clear ``kinds`` (of the fence and rally points) and acknowledge ``kind``: only a change is put in
        force, kept and said."""
        plan = self.core.geofence.plan
        if FENCE in kinds:
            plan = Plan(fence=GeoFence(), rally=plan.rally)
        if RALLY in kinds:
            plan = Plan(fence=plan.fence, rally=())
        if plan != self.core.geofence.plan:
            try:
                self.core.replace_plan(plan)
            except FenceError as error:  # never expected: less is always allowed
                self._refuse(partner, kind, error, upload=False)
                return
        self._ack(partner, kind, "ACCEPTED")

    def on_mission_ack(self, msg) -> None:
        """A client's ACK: ends nothing we wait for (downloads are stateless); a client that cancels
        our upload request ends that upload."""
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        upload = self.uploads.get(msg.mission_type)
        if upload is not None and upload.partner == _partner(msg) and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            del self.uploads[msg.mission_type]
            self.core.emit("WARNING", f"{TYPE_NAME[msg.mission_type]} upload cancelled by the ground station; "
                                      f"the {TYPE_NAME[msg.mission_type].lower()} in force is unchanged")

    handlers = {
        mavlink.MAVLINK_MSG_ID_MISSION_COUNT: on_mission_count,
        mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT: on_mission_item,
        mavlink.MAVLINK_MSG_ID_MISSION_ITEM: on_mission_item,
        mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: on_mission_request_list,
        mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT: on_mission_request,
        mavlink.MAVLINK_MSG_ID_MISSION_REQUEST: on_mission_request,
        mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: on_mission_clear_all,
        mavlink.MAVLINK_MSG_ID_MISSION_ACK: on_mission_ack,
    }


def _partner(msg) -> tuple[int, int]:
    header = msg._header
    return header.srcSystem, header.srcComponent
