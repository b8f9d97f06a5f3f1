"""Vehicle files: every parameter of the MEDUSA model (the paper's Table 2) and of
its thrusters' dynamics, with its unit, in one YAML per vehicle, validated and
loaded once.

Schema ``homing-vehicle/1``::

    schema: homing-vehicle/1
    name: paper
    description: <text>
    provenance: {source: ..., ...}        # mapping, required: where every number comes from
    dynamics:                             # eqs. (6)-(13)
      X_u: {value: -0.2, unit: kg/s}
      ...
    power:                                # eqs. (27)-(34), REPRODUCTION.md §2
      R_a: {value: 0.66, unit: ohm}
      ...
    actuator:                             # per thruster, between the driver's command and the propeller
      lag_pole: {value: null, unit: rad/s}       # first-order lag; null: the propeller follows at once
      delay: {value: 0.0, unit: s}               # transport delay
      dead_zone: {value: 0.0, unit: "%"}         # |command| below this drives nothing
      rate_limit: {value: null, unit: "%/s"}     # largest change of the propeller's speed; null: none

Every field is required, each with the unit written beside it (a wrong unit is
an error, not a conversion). Packaged vehicles live in ``firmware_py/model/vehicles/``
and are named by their file stem (``paper``, ``dsor``, ...); ``--vehicle``
takes such a name or a path. Any defect raises VehicleFileError with one line
naming the file, the field and the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

from firmware_py.yamlfile import read_yaml

SCHEMA = "homing-vehicle/1"
DIRECTORY = Path(__file__).resolve().parent / "vehicles"
DEFAULT_VEHICLE = "paper"


class VehicleFileError(ValueError):
    """A vehicle file that cannot be used; the message is one line."""


@dataclass(frozen=True)
class MedusaParams:
    """The vehicle model (eqs. 6-13) and Häusler's energy model (eqs. 27-34), SI units."""

    # Hydrodynamic damping, eqs. (11)-(13); negative by convention.
    X_u: float  # kg/s
    X_uu: float  # kg/m       (X_|u|)
    Y_v: float  # kg/s
    Y_vv: float  # kg/m      (Y_|v|)
    N_r: float  # kg m^2/s
    N_rr: float  # kg m^2     (N_|r|)
    # Thrust F = K |a| a, eqs. (6)-(7), and lever arm of each stern thruster.
    K: float  # N (per command unit squared)
    L: float  # m
    # Mass and inertia with added mass, eqs. (8)-(10).
    m_u: float  # kg
    m_v: float  # kg
    m_r: float  # kg m^2
    # Thruster power model, eqs. (27)-(34) (Häusler 2015, L-model).
    R_a: float  # ohm, armature resistance
    K_e: float  # V s/rev: electrical constant, multiplies n in rev/s (REPRODUCTION.md §2)
    K_t: float  # N m/A, torque constant
    P_hotel: float  # W, computers and payload (P_p)
    b_friction: float  # N m s, viscous friction of the propeller shaft
    n_max: float  # rev/s at command 100
    rho: float  # kg/m^3, sea water
    d_p: float  # m, propeller diameter (R_p = d_p / 2)
    l_y: float  # m, lateral offset of the propeller from the centre of mass
    k1: float  # -, blade-section radius fraction
    k2: float  # -, pitch ratio: zeta = atan(k2 / pi)
    C_L_max: float  # -
    C_D_max: float  # -
    C_D_min: float  # -
    o_L: float  # rad, lift offset angle (alpha_L)
    o_D: float  # rad, drag offset angle (alpha_D)

    # Derived once (not constructor arguments).
    m_uv: float = field(init=False)  # kg, m_u - m_v
    zeta: float = field(init=False)  # rad, propeller pitch angle, eq. (34)
    torque_factor: float = field(init=False)  # kg/m: rho/2 * pi R_p^2 d_p

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not math.isfinite(value):
                raise ValueError(f"MedusaParams.{name} must be finite, got {value!r}")
        object.__setattr__(self, "m_uv", self.m_u - self.m_v)
        object.__setattr__(self, "zeta", math.atan(self.k2 / math.pi))
        radius = 0.5 * self.d_p
        object.__setattr__(self, "torque_factor", 0.5 * self.rho * math.pi * radius * radius * self.d_p)


@dataclass(frozen=True)
class ActuatorParams:
    """Each thruster between the driver's command and the propeller (command units: % of n_max).

    The command is delayed by ``delay_s``; below ``dead_zone`` in magnitude it drives
    nothing; the propeller's speed follows it as a first-order lag with its pole at
    ``lag_pole_rad_s`` (None: at once), changing by at most ``rate_limit_per_s``
    (None: unlimited). The defaults are the paper's ideal thruster.
    """

    lag_pole_rad_s: float | None = None  # rad/s
    delay_s: float = 0.0  # s
    dead_zone: float = 0.0  # % of n_max
    rate_limit_per_s: float | None = None  # % of n_max per s

    def __post_init__(self) -> None:
        for name in ("lag_pole_rad_s", "rate_limit_per_s"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"ActuatorParams.{name} must be > 0 or None, got {value!r}")
        if not (math.isfinite(self.delay_s) and 0 <= self.delay_s <= 10.0):
            raise ValueError(f"ActuatorParams.delay_s must be in [0, 10] s, got {self.delay_s!r}")
        if not (math.isfinite(self.dead_zone) and 0 <= self.dead_zone < 100.0):
            raise ValueError(f"ActuatorParams.dead_zone must be in [0, 100) %, got {self.dead_zone!r}")

    @property
    def ideal(self) -> bool:
        """The propeller follows the command at once: the paper's model."""
        return (self.lag_pole_rad_s is None and self.delay_s == 0.0 and self.dead_zone == 0.0
                and self.rate_limit_per_s is None)


@dataclass(frozen=True)
class Vehicle:
    name: str
    params: MedusaParams
    actuator: ActuatorParams
    provenance: Mapping[str, Any]
    description: str = ""
    path: str = "<memory>"


# -- the file format -----------------------------------------------------------------

#: section -> field -> (unit as written in the file, lower bound, upper bound, may be null). Bounds
#: are physical sense checks, inclusive; None = unbounded.
DYNAMICS = {
    "X_u": ("kg/s", None, 0.0, False), "X_uu": ("kg/m", None, 0.0, False), "Y_v": ("kg/s", None, 0.0, False),
    "Y_vv": ("kg/m", None, 0.0, False), "N_r": ("kg m^2/s", None, 0.0, False), "N_rr": ("kg m^2", None, 0.0, False),
    "K": ("N", 1e-12, None, False), "L": ("m", 1e-6, None, False),
    "m_u": ("kg", 1e-6, None, False), "m_v": ("kg", 1e-6, None, False), "m_r": ("kg m^2", 1e-9, None, False),
}
POWER = {
    "R_a": ("ohm", 0.0, None, False), "K_e": ("V s/rev", 0.0, None, False), "K_t": ("N m/A", 1e-12, None, False),
    "P_hotel": ("W", 0.0, None, False), "b_friction": ("N m s", 0.0, None, False),
    "n_max": ("rev/s", 1e-6, None, False), "rho": ("kg/m^3", 1e-6, None, False), "d_p": ("m", 1e-6, None, False),
    "l_y": ("m", None, None, False), "k1": ("1", None, None, False), "k2": ("1", None, None, False),
    "C_L_max": ("1", None, None, False), "C_D_max": ("1", None, None, False), "C_D_min": ("1", None, None, False),
    "o_L": ("deg", -90.0, 90.0, False), "o_D": ("deg", -90.0, 90.0, False),
}
ANGLES_IN_DEGREES = ("o_L", "o_D")
ACTUATOR = {
    "lag_pole": ("rad/s", 1e-6, None, True), "delay": ("s", 0.0, 10.0, False),
    "dead_zone": ("%", 0.0, 99.9, False), "rate_limit": ("%/s", 1e-6, None, True),
}
#: The actuator section's fields as ActuatorParams names.
ACTUATOR_NAMES = {"lag_pole": "lag_pole_rad_s", "delay": "delay_s", "dead_zone": "dead_zone",
                  "rate_limit": "rate_limit_per_s"}
SECTIONS = ("dynamics", "power", "actuator")
TOP_LEVEL = ("schema", "name", "description", "provenance", *SECTIONS)


def _fail(path: str, where: str, message: str) -> VehicleFileError:
    return VehicleFileError(f"{path}: {where}: {message}")


def _entry(path: str, where: str, raw: Any, unit: str, low: float | None, high: float | None,
           nullable: bool = False) -> float | None:
    if not isinstance(raw, dict) or set(raw) != {"value", "unit"}:
        raise _fail(path, where, f"expected {{value: <number>, unit: {unit}}}, got {raw!r}")
    if raw["unit"] != unit:
        raise _fail(path, f"{where}.unit", f"expected {unit!r}, got {raw['unit']!r}")
    value = raw["value"]
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _fail(path, f"{where}.value", f"expected a finite number{' or null' if nullable else ''}, got {value!r}")
    if (low is not None and value < low) or (high is not None and value > high):
        bounds = f"[{'-inf' if low is None else f'{low:g}'}, {'inf' if high is None else f'{high:g}'}]"
        raise _fail(path, f"{where}.value", f"{value:g} {unit} is outside {bounds}")
    return float(value)


def _section(path: str, document: Mapping[str, Any], name: str, spec: Mapping[str, tuple]) -> dict[str, Any]:
    raw = document[name]
    if not isinstance(raw, dict):
        raise _fail(path, name, f"expected a mapping of {', '.join(spec)}")
    unknown = sorted(set(raw) - set(spec), key=str)
    if unknown:
        raise _fail(path, f"{name}.{unknown[0]}", f"unknown field (known: {', '.join(spec)})")
    missing = [key for key in spec if key not in raw]
    if missing:
        raise _fail(path, f"{name}.{missing[0]}", "required field is missing")
    return {key: _entry(path, f"{name}.{key}", raw[key], *spec[key]) for key in spec}


def parse_vehicle(document: Any, path: str = "<memory>") -> Vehicle:
    """Validate a parsed YAML document and build the vehicle."""
    if not isinstance(document, dict):
        raise _fail(path, "top level", f"expected a mapping of {', '.join(TOP_LEVEL)}")
    unknown = sorted(set(document) - set(TOP_LEVEL), key=str)
    if unknown:
        raise _fail(path, str(unknown[0]), f"unknown field (known: {', '.join(TOP_LEVEL)})")
    for key in ("schema", "name", "provenance", *SECTIONS):
        if key not in document:
            raise _fail(path, key, "required field is missing")
    if document["schema"] != SCHEMA:
        raise _fail(path, "schema", f"expected {SCHEMA!r}, got {document['schema']!r}")
    name = document["name"]
    if not isinstance(name, str) or not name.strip():
        raise _fail(path, "name", f"expected a non-empty text, got {name!r}")
    if not isinstance(document["provenance"], dict) or not document["provenance"]:
        raise _fail(path, "provenance", "expected a non-empty mapping (where the numbers come from)")
    values = {**_section(path, document, "dynamics", DYNAMICS), **_section(path, document, "power", POWER)}
    for key in ANGLES_IN_DEGREES:
        values[key] = math.radians(values[key])
    actuator = _section(path, document, "actuator", ACTUATOR)
    try:
        params = MedusaParams(**values)
        actuator_params = ActuatorParams(**{ACTUATOR_NAMES[k]: v for k, v in actuator.items()})
    except ValueError as error:
        raise _fail(path, "parameters", str(error)) from None
    return Vehicle(name.strip(), params, actuator_params, document["provenance"], str(document.get("description", "")),
                   path)


def packaged_vehicles() -> dict[str, Path]:
    """name -> file of the vehicles shipped with the package."""
    return {path.stem: path for path in sorted(DIRECTORY.glob("*.yaml"))}


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """A packaged vehicle by name (``paper``, ``dsor``, ...) or a vehicle file by path."""
    text = str(name_or_path)
    packaged = packaged_vehicles()
    path = packaged.get(text)
    if path is None:
        path = Path(text)
        if not (path.suffix in (".yaml", ".yml") or path.exists()):
            raise VehicleFileError(f"{text}: not a vehicle file, nor a packaged vehicle ({', '.join(packaged)})")
    return parse_vehicle(read_yaml(path, VehicleFileError), str(path))


def vehicle_record(vehicle: Vehicle) -> dict[str, Any]:
    """The vehicle as a JSON/YAML-safe record (name, file, actuator) for run records and provenance."""
    actuator = {f.name: getattr(vehicle.actuator, f.name) for f in fields(ActuatorParams)}
    return {"name": vehicle.name, "file": vehicle.path, "actuator": actuator}


#: The paper's Table 2: every paper number is computed with it.
PAPER = load_vehicle(DEFAULT_VEHICLE)
