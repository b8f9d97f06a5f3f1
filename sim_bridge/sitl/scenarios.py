"""Scenarios for homing-sitl: the named ones (the paper's initial conditions) and YAML files.

A scenario file holds the same settings as the command line, under the
option's name with ``_`` for ``-`` (``failed_side``, ``reach_radius``,
``battery_energy``, ...) and ``lambda`` for ``--lambda``. Every key is
optional; options given on the command line win over the file. Example::

    schema: homing-sitl-scenario/1      # optional; if present it must be this
    name: A-current                     # run-folder name (default: the file's stem)
    description: Table 5 point A with the current of Section 4.4.2
    x0: A                               # a name (chi0w, A, B, C) or [x, y, psi] / [x, y, psi, u, v, r]
    target: [0.0, 0.0]                  # m, local NED
    duration: 1600                      # s
    dt: 0.1                             # s
    current: [0.0, -0.0596]             # m/s, north/east (constant, or the mean)
    current_variation: [0.01, 20, 300]  # Gauss-Markov: sigma m/s, sigma deg, tau s[, seed]
    failed_side: starboard              # or port
    integrator: euler                   # or rk4
    reach_radius: 1.5                   # m
    lambda: 0.5
    coeffs: ../coeffs/table_b8.yaml     # relative to this file
    vehicle: dsor                       # a packaged vehicle (paper, dsor) or a vehicle file
    battery_energy: 46000               # J usable at the start
    nav_noise: 0.0                      # m, 1-sigma position noise (on the fixes of the sensors below)
    sensors: acoustic                   # a preset (ideal, dsor, gnss, acoustic) or a mapping:
                                        #   {preset: acoustic, fix_noise_m: 5, fix_rate_hz: 0.5, ...}
    nav_dropout: [600, 20]              # s: start, duration
    loss_up: 0.0                        # probability, plant -> controller
    loss_down: 0.0                      # probability, controller -> plant
    delay: 0.0                          # s, one way, each direction
    command_timeout: 0.5                # s of simulated time
    seed: 1
    obstacles:                          # keep-out / keep-in zones, the plant's truth (uploaded to the
      frame: local                      #   controller as its fence): local (x north, y east, m) or
      polygons:                         #   geodetic (points are [lat, lon] in degrees)
        - inclusion: false              # optional, default false: keep out; true: stay inside
          vertices: [[40, -10], [40, 10], [60, 10], [60, -10]]   # at least 3, not closed
      circles:
        - {inclusion: false, centre: [20, 30], radius: 15}       # radius in m
    # plan: fence.plan                  # or a QGroundControl .plan file (its fence and rally points),
                                        #   relative to this file; not with obstacles

Any defect raises ScenarioFileError with one line naming the file and the key.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from firmware_py.fence import CircleZone, Fence, FenceError, PolygonZone, validate_fence
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import INTEGRATORS, MAGNITUDE_LIMIT
from firmware_py.model.vehicle import packaged_vehicles
from firmware_py.plan_file import GeoCircle, GeoFence, GeoPolygon, to_local_fence
from firmware_py.yamlfile import read_yaml
from sim_bridge.values import (
    current_variation,
    initial_state,
    lambda_choice,
    non_negative,
    origin,
    pair,
    positive,
    side_option,
)
from sim_bridge.world.sensors import sensor_spec

SCHEMA = "homing-sitl-scenario/1"


class ScenarioFileError(ValueError):
    """A scenario file that cannot be used; the message is one line."""


# ---- option types shared by the command line and the files -----------------

def probability(text: str) -> float:
    """A number in [0, 1)."""
    value = non_negative(text)
    if value >= 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability in [0, 1), got {text!r}")
    return value


def window(text: str) -> tuple[float, float]:
    """START,DURATION in s, both >= 0."""
    start, duration = pair(text)
    if start < 0 or duration < 0:
        raise argparse.ArgumentTypeError(f"expected START,DURATION >= 0, got {text!r}")
    return (start, duration)


def integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def choice(options: tuple[str, ...]) -> Callable[[str], str]:
    def check(text: str) -> str:
        if text not in options:
            raise argparse.ArgumentTypeError(f"expected one of {', '.join(options)}, got {text!r}")
        return text
    return check


#: YAML key -> (argparse dest, the command line's type function).
FIELDS: dict[str, tuple[str, Callable[[str], Any]]] = {
    "x0": ("x0", initial_state),
    "target": ("target", pair),
    "duration": ("duration", positive),
    "dt": ("dt", positive),
    "current": ("current", pair),
    "current_variation": ("current_variation", current_variation),
    "failed_side": ("failed_side", side_option),
    "integrator": ("integrator", choice(INTEGRATORS)),
    "reach_radius": ("reach_radius", positive),
    "law": ("law", choice(("fourier", "reference"))),
    "lambda": ("lam", lambda_choice),
    "coeffs": ("coeffs", str),
    "vehicle": ("vehicle", str),
    "battery_energy": ("battery_energy", positive),
    "hold_release": ("hold_release", positive),
    "nav_noise": ("nav_noise", non_negative),
    "sensors": ("sensors", sensor_spec),
    "nav_dropout": ("nav_dropout", window),
    "loss_up": ("loss_up", probability),
    "loss_down": ("loss_down", probability),
    "delay": ("delay", non_negative),
    "command_timeout": ("command_timeout", positive),
    "seed": ("seed", integer),
    "plan": ("plan", str),
    "origin": ("origin", origin),
}
TEXT_FIELDS = ("schema", "name", "description")
#: Settings that are a mapping, not a command-line value.
MAPPING_FIELDS = ("obstacles",)
#: Settings that name a file (a vehicle may also be a packaged vehicle's name).
FILE_FIELDS = ("coeffs", "vehicle", "plan")
#: The frames of an obstacles mapping's points.
OBSTACLE_FRAMES = ("local", "geodetic")


@dataclass(frozen=True)
class ScenarioSpec:
    name: str
    values: dict[str, Any] = field(default_factory=dict)  # argparse dest -> typed value
    source: str = "<named>"
    description: str = ""


def _named() -> dict[str, ScenarioSpec]:
    notes = {"chi0w": "worst initial condition of Section 4.1 (Tables 3-4)",
             "A": "initial condition A of Table 5", "B": "initial condition B of Table 5",
             "C": "initial condition C of Table 5"}
    return {name: ScenarioSpec(name, {"x0": state, "target": (0.0, 0.0)}, "<named>", notes.get(name, ""))
            for name, state in NAMED_INITIAL_CONDITIONS.items()}


#: The paper's initial conditions, recovery point F = (0, 0), everything else default.
NAMED_SCENARIOS: dict[str, ScenarioSpec] = _named()


def _as_option_text(value: Any, path: str, key: str) -> str:
    """The YAML value spelt as it would be on the command line."""
    if isinstance(value, bool) or value is None:
        raise ScenarioFileError(f"{path}: {key}: expected a value, got {value!r}")
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list):
        if not value or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise ScenarioFileError(f"{path}: {key}: expected a list of numbers, got {value!r}")
        return ",".join(repr(float(v)) for v in value)
    raise ScenarioFileError(f"{path}: {key}: unexpected {type(value).__name__} {value!r}")


def parse_scenario(document: Any, path: str = "<memory>") -> ScenarioSpec:
    """Validate a parsed YAML document (a mapping) into a ScenarioSpec."""
    if not isinstance(document, dict):
        raise ScenarioFileError(f"{path}: top level: expected a mapping of settings")
    unknown = sorted(set(document) - set(FIELDS) - set(TEXT_FIELDS) - set(MAPPING_FIELDS), key=str)
    if unknown:
        known = ", ".join([*TEXT_FIELDS, *FIELDS, *MAPPING_FIELDS])
        raise ScenarioFileError(f"{path}: {unknown[0]}: unknown setting (known: {known})")
    if "schema" in document and document["schema"] != SCHEMA:
        raise ScenarioFileError(f"{path}: schema: expected {SCHEMA!r}, got {document['schema']!r}")
    values: dict[str, Any] = {}
    if "sensors" in document:  # a preset's name, or a mapping of sim_bridge.world.sensors.SensorSpec fields
        try:
            values["sensors"] = sensor_spec(document["sensors"])
        except (ValueError, TypeError) as error:
            raise ScenarioFileError(f"{path}: sensors: {error}") from None
    for key, (dest, convert) in FIELDS.items():
        if key not in document or key == "sensors":
            continue
        text = _as_option_text(document[key], path, key)
        try:
            value = convert(text)
        except argparse.ArgumentTypeError as error:
            raise ScenarioFileError(f"{path}: {key}: {error}") from None
        if key in FILE_FIELDS and path != "<memory>" and not Path(value).is_absolute() \
                and (key != "vehicle" or value not in packaged_vehicles()):
            value = str((Path(path).parent / value).resolve())  # a file named relative to the scenario file
        values[dest] = value
    if "obstacles" in document:
        if "plan" in document:
            raise ScenarioFileError(f"{path}: plan: give the zones once, as obstacles or as a plan file, not both")
        values["obstacles"] = obstacle_zones(document["obstacles"], path)
    name = document.get("name", Path(path).stem if path != "<memory>" else "scenario")
    if not isinstance(name, str) or not name.strip():
        raise ScenarioFileError(f"{path}: name: expected a non-empty text, got {name!r}")
    description = document.get("description", "")
    return ScenarioSpec(name.strip(), values, path, str(description))


def _numbers(value: Any, count: int) -> bool:
    return (isinstance(value, list) and len(value) == count
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value))


def _point(value: Any, frame: str, where: str) -> tuple[float, float]:
    """[x, y] in m (local) or [lat, lon] in degrees (geodetic); ScenarioFileError naming ``where``."""
    shape = "[x, y] in m" if frame == "local" else "[lat, lon] in degrees"
    if not _numbers(value, 2):
        raise ScenarioFileError(f"{where}: expected {shape}, got {value!r}")
    a, b = float(value[0]), float(value[1])
    if frame == "local" and not (abs(a) <= MAGNITUDE_LIMIT and abs(b) <= MAGNITUDE_LIMIT):
        raise ScenarioFileError(f"{where}: coordinates must be of magnitude <= {MAGNITUDE_LIMIT:g} m, got {value!r}")
    if frame == "geodetic" and not (-90.0 <= a <= 90.0 and -180.0 <= b <= 180.0):
        raise ScenarioFileError(f"{where}: latitude must be in [-90, 90], longitude in [-180, 180], got {value!r}")
    return a, b


def _zone_entries(section: dict, key: str, fields: tuple[str, ...], where: str) -> list[dict]:
    entries = section.get(key, [])
    if not isinstance(entries, list):
        raise ScenarioFileError(f"{where}.{key}: expected a list, got {entries!r}")
    for k, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise ScenarioFileError(f"{where}.{key}[{k}]: expected a mapping, got {entry!r}")
        unknown = sorted(set(entry) - set(fields), key=str)
        if unknown:
            raise ScenarioFileError(f"{where}.{key}[{k}].{unknown[0]}: unknown key (known: {', '.join(fields)})")
        if not isinstance(entry.get("inclusion", False), bool):
            raise ScenarioFileError(f"{where}.{key}[{k}].inclusion: expected true or false, got {entry['inclusion']!r}")
    return entries


def obstacle_zones(section: Any, path: str) -> Fence | GeoFence:
    """A scenario file's ``obstacles`` mapping: a Fence (frame local) or a GeoFence (frame geodetic),
    whose zones firmware_py.fence.validate_fence accepts; ScenarioFileError (one line) otherwise."""
    where = f"{path}: obstacles"
    if not isinstance(section, dict):
        raise ScenarioFileError(f"{where}: expected a mapping of frame, polygons, circles, got {section!r}")
    unknown = sorted(set(section) - {"frame", "polygons", "circles"}, key=str)
    if unknown:
        raise ScenarioFileError(f"{where}.{unknown[0]}: unknown key (known: frame, polygons, circles)")
    frame = section.get("frame")
    if frame not in OBSTACLE_FRAMES:
        raise ScenarioFileError(f"{where}.frame: expected one of {', '.join(OBSTACLE_FRAMES)}, got {frame!r}")
    polygons, circles = [], []
    for k, entry in enumerate(_zone_entries(section, "polygons", ("inclusion", "vertices"), where)):
        vertices = entry.get("vertices")
        if not isinstance(vertices, list):
            raise ScenarioFileError(f"{where}.polygons[{k}].vertices: expected a list of points, got {vertices!r}")
        points = tuple(_point(v, frame, f"{where}.polygons[{k}].vertices[{i}]") for i, v in enumerate(vertices))
        polygons.append((points, entry.get("inclusion", False)))
    for k, entry in enumerate(_zone_entries(section, "circles", ("inclusion", "centre", "radius"), where)):
        centre = _point(entry.get("centre"), frame, f"{where}.circles[{k}].centre")
        radius = entry.get("radius")
        if not _numbers([radius], 1) or radius <= 0:
            raise ScenarioFileError(f"{where}.circles[{k}].radius: expected a number of m > 0, got {radius!r}")
        circles.append((centre, float(radius), entry.get("inclusion", False)))
    if frame == "local":
        zones: Fence | GeoFence = Fence(tuple(PolygonZone(p, inclusion) for p, inclusion in polygons),
                                        tuple(CircleZone(c, r, inclusion) for c, r, inclusion in circles))
        local = zones
    else:
        zones = GeoFence(tuple(GeoPolygon(p, inclusion) for p, inclusion in polygons),
                         tuple(GeoCircle(c, r, inclusion) for c, r, inclusion in circles))
        local = to_local_fence(zones, DEFAULT_ORIGIN)  # the shape's checks do not depend on the origin
    try:
        validate_fence(local)
    except FenceError as error:
        raise ScenarioFileError(f"{where}: {error}") from None
    return zones


def load_scenario_file(path: str | Path) -> ScenarioSpec:
    path = str(path)
    document = read_yaml(path, ScenarioFileError)
    return parse_scenario({} if document is None else document, path)


def resolve_scenario(text: str) -> ScenarioSpec:
    """A named scenario (chi0w, A, B, C; any case) or a YAML file."""
    for name, spec in NAMED_SCENARIOS.items():
        if text.lower() == name.lower():
            return spec
    if Path(text).exists() or text.endswith((".yaml", ".yml")):
        return load_scenario_file(text)
    raise ScenarioFileError(f"{text}: not a scenario file, nor one of the named scenarios "
                            f"({', '.join(NAMED_SCENARIOS)})")


def scenario_name(x0: tuple[float, ...], target: tuple[float, float]) -> str:
    """The name of a named initial condition with the point at the origin, else 'custom'."""
    for name, state in NAMED_INITIAL_CONDITIONS.items():
        if tuple(x0) == tuple(state) and tuple(target) == (0.0, 0.0):
            return name
    return "custom"
