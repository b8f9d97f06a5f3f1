"""QGroundControl .plan files: the geofence and rally points read from and written to them, and the fence
carried between degrees and the local frame. Pure but for load_plan's read; stdlib json.

Read: geoFence version 2 (polygons and circles), rallyPoints version 2 (``[lat, lon, alt]``) and
version 3 (``{"coordinate": [lat, lon, alt], "frame": ...}``; the frame is not kept). A missing
geoFence or rallyPoints is none; other keys (the mission, breachReturn) are ignored. The checks here
are of structure and range (finite numbers, latitude, longitude, booleans); what makes a zone
acceptable (vertex count, radius > 0, self-intersection) is firmware_py.fence.validate_fence's, so
files and uploads meet the one validator.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from numbers import Real

from firmware_py.fence import CircleZone, Fence, PolygonZone
from firmware_py.geo import Origin, to_geodetic, to_local
from firmware_py.yamlfile import MAX_FILE_BYTES, read_regular

#: What plan_to_json writes as the ground station.
GROUND_STATION = "auv-ftc-homing"
#: The longest value quoted in an error message (characters).
MAX_QUOTED = 60


@dataclass(frozen=True)
class GeoPolygon:
    vertices: tuple[tuple[float, float], ...]  # (lat_deg, lon_deg), in order, not closed
    inclusion: bool


@dataclass(frozen=True)
class GeoCircle:
    centre: tuple[float, float]  # (lat_deg, lon_deg)
    radius: float  # m
    inclusion: bool


@dataclass(frozen=True)
class GeoFence:
    polygons: tuple[GeoPolygon, ...] = ()
    circles: tuple[GeoCircle, ...] = ()


@dataclass(frozen=True)
class RallyPoint:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


@dataclass(frozen=True)
class Plan:
    fence: GeoFence = GeoFence()
    rally: tuple[RallyPoint, ...] = ()


class PlanError(ValueError):
    """A .plan that cannot be read; one line: "<file>: <field path>: <what> (<value>)"."""


#: A JSON integer of more digits than this is read as a _LongInteger, which no field takes, so the field's
#: check names it (Python refuses to make an int of over 4300 digits, with an error that names nothing).
MAX_INTEGER_DIGITS = 400


class _LongInteger:
    """A JSON integer too long to be any field's value; it says how long it is where the field names it."""

    def __init__(self, digits: int):
        self.digits = digits

    def __repr__(self) -> str:
        return f"an integer of {self.digits} digits"


def _integer(text: str):
    return int(text) if len(text) <= MAX_INTEGER_DIGITS else _LongInteger(len(text.lstrip("-")))


def _quote(value) -> str:
    text = repr(value)
    return text if len(text) <= MAX_QUOTED else text[:MAX_QUOTED - 3] + "..."


class _Reader:
    """The checks, each naming the file and the field path."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, what: str, value) -> PlanError:
        return PlanError(f"{self.source}: {path}: {what} ({_quote(value)})")

    def mapping(self, value, path: str) -> dict:
        if not isinstance(value, dict):
            raise self.fail(path, "must be a JSON object", value)
        return value

    def array(self, value, path: str) -> list:
        if not isinstance(value, list):
            raise self.fail(path, "must be a JSON array", value)
        return value

    def number(self, value, path: str, what: str = "must be a finite number") -> float:
        if not isinstance(value, Real) or isinstance(value, bool):
            raise self.fail(path, what, value)
        try:
            number = float(value)  # (a JSON integer of 400 digits is a Real that no float can hold)
        except OverflowError:
            raise self.fail(path, what, value) from None
        if not math.isfinite(number):
            raise self.fail(path, what, value)
        return number

    def boolean(self, value, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, "must be true or false", value)
        return value

    def version(self, section: dict, path: str, accepted: tuple[int, ...]) -> None:
        if "version" in section and (isinstance(section["version"], bool) or section["version"] not in accepted):
            raise self.fail(f"{path}.version", f"unsupported, this reads {' or '.join(map(str, accepted))}",
                            section["version"])

    def position(self, value, path: str, with_altitude: bool = False) -> tuple[float, ...]:
        """(lat, lon) or, with_altitude, (lat, lon, alt) from [lat, lon] / [lat, lon, alt]."""
        sizes = (2, 3) if with_altitude else (2,)
        if not (isinstance(value, list) and len(value) in sizes):
            shape = "[lat, lon] or [lat, lon, alt]" if with_altitude else "[lat, lon]"
            raise self.fail(path, f"must be {shape}", value)
        lat = self.number(value[0], path, "latitude must be a finite number")
        lon = self.number(value[1], path, "longitude must be a finite number")
        if not -90.0 <= lat <= 90.0:
            raise self.fail(path, "latitude must be in [-90, 90] degrees", value[0])
        if not -180.0 <= lon <= 180.0:
            raise self.fail(path, "longitude must be in [-180, 180] degrees", value[1])
        if not with_altitude:
            return lat, lon
        alt = self.number(value[2], path, "altitude must be a finite number") if len(value) == 3 else 0.0
        return lat, lon, alt

    def fence(self, section, path: str) -> GeoFence:
        section = self.mapping(section, path)
        self.version(section, path, (2,))
        polygons = []
        for k, entry in enumerate(self.array(section.get("polygons", []), f"{path}.polygons")):
            where = f"{path}.polygons[{k}]"
            entry = self.mapping(entry, where)
            inclusion = self.boolean(entry.get("inclusion"), f"{where}.inclusion")
            vertices = self.array(entry.get("polygon"), f"{where}.polygon")
            polygons.append(GeoPolygon(tuple(self.position(v, f"{where}.polygon[{i}]") for i, v in enumerate(vertices)),
                                       inclusion))
        circles = []
        for k, entry in enumerate(self.array(section.get("circles", []), f"{path}.circles")):
            where = f"{path}.circles[{k}]"
            entry = self.mapping(entry, where)
            inclusion = self.boolean(entry.get("inclusion"), f"{where}.inclusion")
            circle = self.mapping(entry.get("circle"), f"{where}.circle")
            centre = self.position(circle.get("center"), f"{where}.circle.center")
            radius = self.number(circle.get("radius"), f"{where}.circle.radius", "must be a finite number of m")
            circles.append(GeoCircle(centre, radius, inclusion))
        return GeoFence(tuple(polygons), tuple(circles))

    def rally(self, section, path: str) -> tuple[RallyPoint, ...]:
        section = self.mapping(section, path)
        self.version(section, path, (2, 3))
        points = []
        for k, entry in enumerate(self.array(section.get("points", []), f"{path}.points")):
            where = f"{path}.points[{k}]"
            if isinstance(entry, dict):  # version 3: {"coordinate": [lat, lon, alt], "frame": ...}
                where, entry = f"{where}.coordinate", entry.get("coordinate")
            points.append(RallyPoint(*self.position(entry, where, with_altitude=True)))
        return tuple(points)


def parse_plan(data: dict, source: str = "<plan>") -> Plan:
    """The fence and rally points of a parsed .plan document; PlanError naming ``source``, the field
    and the value for what is structurally wrong or out of range."""
    reader = _Reader(source)
    data = reader.mapping(data, "document")
    if data.get("fileType") != "Plan":
        raise reader.fail("fileType", 'not a QGroundControl plan, fileType must be "Plan"', data.get("fileType"))
    fence = reader.fence(data["geoFence"], "geoFence") if data.get("geoFence") is not None else GeoFence()
    rally = reader.rally(data["rallyPoints"], "rallyPoints") if data.get("rallyPoints") is not None else ()
    return Plan(fence, rally)


def load_plan(path) -> Plan:
    """The plan in the file at ``path``; PlanError naming the file when it cannot be read, is not
    UTF-8 JSON, or is not a valid plan."""
    try:
        data, _ = read_regular(path)
    except OSError as failure:
        raise PlanError(f"{path}: cannot read: {failure.strerror or failure}") from None
    if len(data) > MAX_FILE_BYTES:
        raise PlanError(f"{path}: cannot read: larger than {MAX_FILE_BYTES} bytes")
    try:
        document = json.loads(data.decode("utf-8"), parse_int=_integer)
    except UnicodeDecodeError as failure:
        raise PlanError(f"{path}: not UTF-8 text (byte {data[failure.start]:#04x} at {failure.start})") from None
    except json.JSONDecodeError as failure:
        raise PlanError(f"{path}: line {failure.lineno}: not valid JSON ({failure.msg})") from None
    except RecursionError:
        raise PlanError(f"{path}: not a plan (JSON nested too deeply)") from None
    except ValueError as failure:  # (never expected: whatever else the parser refuses, still one line)
        raise PlanError(f"{path}: not valid JSON ({' '.join(str(failure).split())})") from None
    return parse_plan(document, str(path))


def plan_to_json(plan: Plan) -> dict:
    """``plan`` as a QGroundControl .plan document (json.dump it): an empty mission whose planned home
    is the first polygon vertex (else the first circle's centre, the first rally point, or 0, 0),
    geoFence version 2, rallyPoints version 2. parse_plan(plan_to_json(p)) == p."""
    fence = plan.fence
    anchors = [*(p.vertices[0] for p in fence.polygons if p.vertices), *(c.centre for c in fence.circles),
               *((r.lat_deg, r.lon_deg) for r in plan.rally)]
    home = [*anchors[0], 0] if anchors else [0, 0, 0]
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": GROUND_STATION,
        "mission": {"version": 2, "firmwareType": 0, "vehicleType": 12, "cruiseSpeed": 1, "hoverSpeed": 1,
                    "items": [], "plannedHomePosition": home},
        "geoFence": {
            "version": 2,
            "polygons": [{"version": 1, "inclusion": p.inclusion, "polygon": [[lat, lon] for lat, lon in p.vertices]}
                         for p in fence.polygons],
            "circles": [{"version": 1, "inclusion": c.inclusion,
                         "circle": {"center": [c.centre[0], c.centre[1]], "radius": c.radius}}
                        for c in fence.circles],
        },
        "rallyPoints": {"version": 2, "points": [[r.lat_deg, r.lon_deg, r.alt_m] for r in plan.rally]},
    }


def to_local_fence(fence: GeoFence, origin: Origin) -> Fence:
    """The fence in the local frame at ``origin`` (x north, y east, m), by firmware_py.geo.to_local."""
    return Fence(tuple(PolygonZone(tuple(to_local(lat, lon, origin) for lat, lon in p.vertices), p.inclusion)
                       for p in fence.polygons),
                 tuple(CircleZone(to_local(*c.centre, origin), c.radius, c.inclusion) for c in fence.circles))


def to_geo_fence(fence: Fence, origin: Origin) -> GeoFence:
    """The inverse of to_local_fence, by firmware_py.geo.to_geodetic."""
    return GeoFence(tuple(GeoPolygon(tuple(to_geodetic(x, y, origin) for x, y in p.vertices), p.inclusion)
                          for p in fence.polygons),
                    tuple(GeoCircle(to_geodetic(*c.centre, origin), c.radius, c.inclusion) for c in fence.circles))
