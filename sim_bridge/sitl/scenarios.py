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

Any defect raises ScenarioFileError with one line naming the file and the key.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import INTEGRATORS
from firmware_py.model.vehicle import packaged_vehicles
from firmware_py.yamlfile import read_yaml
from sim_bridge.values import (
    current_variation,
    initial_state,
    lambda_choice,
    non_negative,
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
}
TEXT_FIELDS = ("schema", "name", "description")
#: Settings that name a file (a vehicle may also be a packaged vehicle's name).
FILE_FIELDS = ("coeffs", "vehicle")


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
    unknown = sorted(set(document) - set(FIELDS) - set(TEXT_FIELDS), key=str)
    if unknown:
        raise ScenarioFileError(f"{path}: {unknown[0]}: unknown setting (known: {', '.join([*TEXT_FIELDS, *FIELDS])})")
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
                and (key == "coeffs" or value not in packaged_vehicles()):
            value = str((Path(path).parent / value).resolve())  # a file named relative to the scenario file
        values[dest] = value
    name = document.get("name", Path(path).stem if path != "<memory>" else "scenario")
    if not isinstance(name, str) or not name.strip():
        raise ScenarioFileError(f"{path}: name: expected a non-empty text, got {name!r}")
    description = document.get("description", "")
    return ScenarioSpec(name.strip(), values, path, str(description))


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
