"""Local NED <-> geodetic, flat earth (local tangent plane at the origin). Pure.

Good to centimetres within a few kilometres of the origin, which is the scale
of a homing mission. Angles in degrees here; degE7 belongs to
firmware_py.mavlink.units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: WGS-84 equatorial radius (m).
EARTH_RADIUS = 6378137.0


@dataclass(frozen=True)
class Origin:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -89.0 <= self.lat_deg <= 89.0):
            raise ValueError(f"lat_deg must be in [-89, 89], got {self.lat_deg!r}")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"lon_deg must be in [-180, 180], got {self.lon_deg!r}")
        if not (math.isfinite(self.alt_m) and -11000.0 <= self.alt_m <= 9000.0):
            raise ValueError(f"alt_m must be in [-11000, 9000], got {self.alt_m!r}")


#: Doca de Pedroucos, Lisbon (where MEDUSA-class vehicles are tried), sea level.
DEFAULT_ORIGIN = Origin(38.6936, -9.2208, 0.0)


def to_geodetic(x: float, y: float, origin: Origin) -> tuple[float, float]:
    """(lat_deg, lon_deg) of the local point x north, y east (m)."""
    lat = origin.lat_deg + math.degrees(x / EARTH_RADIUS)
    lon = origin.lon_deg + math.degrees(y / (EARTH_RADIUS * math.cos(math.radians(origin.lat_deg))))
    lon = (lon + 180.0) % 360.0 - 180.0
    return lat, lon


def to_local(lat_deg: float, lon_deg: float, origin: Origin) -> tuple[float, float]:
    """(x north, y east) in m of a geodetic point, inverse of :func:`to_geodetic`."""
    dlon = (lon_deg - origin.lon_deg + 180.0) % 360.0 - 180.0
    x = math.radians(lat_deg - origin.lat_deg) * EARTH_RADIUS
    y = math.radians(dlon) * EARTH_RADIUS * math.cos(math.radians(origin.lat_deg))
    return x, y
