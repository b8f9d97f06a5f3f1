"""Service configuration: an optional YAML file, overridden by command-line flags.

Keys (all optional)::

    coefficients: PATH          # coefficient table; default: the packaged Table B.8
    param_file: PATH            # persisted parameters; default below
    default_lambda: 0.5         # lambda used while FTC_LAMBDA = -1 (automatic)
    origin: {lat_deg: 38.6936, lon_deg: -9.2208, alt_m: 0.0}   # local NED origin
    sysid: 1                    # our MAVLink system id (the vehicle's)
    gcs_sysids: [245, ..., 255] # ground stations allowed to command us
    plant: udpin:127.0.0.1:4560
    gcs: udpout:127.0.0.1:14550
    lockstep: false
    signing_key: PATH           # 32-byte MAVLink 2 signing secret (mode 0600, owned by us): commands,
                                # parameter writes and recovery-point changes must be signed with it;
                                # plant input too with the parameter FTC_SIGN_PLANT = 1
    allow_unsigned_plant: false # true: run a plant link that is not on loopback without FTC_SIGN_PLANT
                                # (anyone on that network who speaks as sysid then owns the thrusters)
    param_defaults: {FTC_RATE_HZ: 10, ...}   # defaults for parameters not in param_file
    vehicle: paper              # the vehicle model the battery policy's rollouts fly (firmware_py.planner):
                                # a packaged vehicle (paper, dsor) or a vehicle file (PATH, .yaml)
    fence: PATH                 # a QGroundControl .plan file whose fence and rally points are in force from
                                # the first start until an operator uploads or clears them (the uploaded
                                # ones are kept beside param_file, and win over this from then on)
    runtime_dir: PATH           # a folder that outlives the process but not the boot (a tmpfs such as /run):
                                # the marker of what could not be saved (parameters, the fence, the signing
                                # state); default below
    log_level: INFO

Relative paths are relative to the config file. Any defect raises ConfigError
with one line naming the file, the field and the value.
"""

from __future__ import annotations

import hashlib
import ipaddress
import math
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from firmware_py.geo import DEFAULT_ORIGIN, Origin
from firmware_py.mavlink.link import parse_udp_url
from firmware_py.model.vehicle import DEFAULT_VEHICLE
from firmware_py.params import INT, ParamDef
from firmware_py.yamlfile import read_yaml

#: Parameters of the links' security (declared here, next to signing_key).
PARAMS = (
    ParamDef("FTC_SIGN_PLANT", INT, 0, 0, 1, "",
             "1: navigation and battery input on the plant link must be MAVLink 2 signed with the "
             "signing key (and our thruster commands are signed); needs signing_key. 0: unsigned accepted."),
)

DEFAULT_PLANT = "udpin:127.0.0.1:4560"
DEFAULT_GCS = "udpout:127.0.0.1:14550"
DEFAULT_GCS_SYSIDS = tuple(range(245, 256))
DEFAULT_LAMBDA = 0.5
LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
KEYS = ("coefficients", "param_file", "default_lambda", "origin", "sysid", "gcs_sysids", "plant", "gcs",
        "lockstep", "signing_key", "allow_unsigned_plant", "param_defaults", "log_level", "vehicle", "runtime_dir",
        "fence")


class ConfigError(ValueError):
    """A configuration that cannot be used; the message is one line."""


def on_loopback(url: str) -> bool:
    """Whether a UDP URL's host is a loopback address (127.0.0.0/8, ::1, or a name that resolves
    to one); 0.0.0.0 (every interface) is not."""
    host = parse_udp_url(url)[1].strip("[]")
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        pass
    try:
        return ipaddress.ip_address(socket.gethostbyname(host)).is_loopback
    except OSError:
        return False


def default_param_file() -> Path:
    """$STATE_DIRECTORY/params.yaml under systemd, else ~/.local/state/homing-controller/params.yaml."""
    state = os.environ.get("STATE_DIRECTORY")
    if state:
        return Path(state.split(":")[0]) / "params.yaml"
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return Path(base) / "homing-controller" / "params.yaml"


def default_runtime_dir() -> Path:
    """$RUNTIME_DIRECTORY under systemd (RuntimeDirectory=), else $XDG_RUNTIME_DIR/homing-controller,
    else /tmp/homing-controller-<uid>."""
    runtime = os.environ.get("RUNTIME_DIRECTORY")
    if runtime:
        return Path(runtime.split(":")[0])
    xdg = os.environ.get("XDG_RUNTIME_DIR")
    if xdg:
        return Path(xdg) / "homing-controller"
    return Path("/tmp") / f"homing-controller-{os.getuid()}"


def unsaved_marker(runtime_dir: str | Path, param_file: str | Path) -> Path:
    """The marker that parameters in force could not be saved to ``param_file`` (one per parameter
    file: several services may share the runtime folder)."""
    digest = hashlib.sha1(os.path.abspath(param_file).encode("utf-8", "surrogateescape")).hexdigest()[:16]
    return Path(runtime_dir) / f"params-unsaved-{digest}"


def state_file(param_file: str | Path) -> Path:
    """The armed-state file next to the parameter file."""
    path = Path(param_file)
    return path.with_name(path.stem + ".state.yaml")


def fence_file(param_file: str | Path) -> Path:
    """The fence and rally points in force (a QGroundControl .plan file) next to the parameter file."""
    path = Path(param_file)
    return path.with_name(path.stem + ".fence.plan")


def signing_state_file(param_file: str | Path) -> Path:
    """The signing-state file (timestamps of the signed streams) next to the parameter file."""
    path = Path(param_file)
    return path.with_name(path.stem + ".signing.yaml")


@dataclass
class Config:
    coefficients: Path | None = None  # None: the packaged Table B.8
    param_file: Path = field(default_factory=default_param_file)
    default_lambda: float = DEFAULT_LAMBDA
    origin: Origin = DEFAULT_ORIGIN
    sysid: int = 1
    gcs_sysids: tuple[int, ...] = DEFAULT_GCS_SYSIDS
    plant: str = DEFAULT_PLANT
    gcs: str = DEFAULT_GCS
    lockstep: bool = False
    signing_key: Path | None = None
    allow_unsigned_plant: bool = False
    param_defaults: dict[str, float] = field(default_factory=dict)
    log_level: str = "INFO"
    vehicle: str | Path = DEFAULT_VEHICLE  # a packaged vehicle's name or a vehicle file
    runtime_dir: Path = field(default_factory=default_runtime_dir)
    fence: Path | None = None  # the deployment's .plan file (None: no fence until one is uploaded)


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def _sysid(value: Any) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 255 else None


def read(path: str | Path) -> dict[str, Any]:
    """The validated key -> value mapping of a config file."""
    path = Path(path)
    document = read_yaml(path, ConfigError)
    if document is None:
        return {}
    if not isinstance(document, dict):
        raise ConfigError(f"{path}: top level: expected a mapping of keys {', '.join(KEYS)}")
    base = path.parent

    def fail(key: str, message: str) -> ConfigError:
        return ConfigError(f"{path}: {key}: {message}")

    def a_path(key: str, value: Any) -> Path:
        if not isinstance(value, str) or not value:
            raise fail(key, f"expected a path, got {value!r}")
        p = Path(value).expanduser()
        return p if p.is_absolute() else base / p

    out: dict[str, Any] = {}
    for key, value in document.items():
        if key not in KEYS:
            raise fail(str(key), f"unknown key (known: {', '.join(KEYS)})")
        if key in ("coefficients", "param_file", "signing_key", "runtime_dir", "fence"):
            out[key] = a_path(key, value)
        elif key == "default_lambda":
            if _number(value) is None or not 0.0 < value < 1.0:
                raise fail(key, f"expected a number in (0, 1), got {value!r}")
            out[key] = float(value)
        elif key == "origin":
            if not isinstance(value, dict) or set(value) - {"lat_deg", "lon_deg", "alt_m"} \
                    or not {"lat_deg", "lon_deg"} <= set(value):
                raise fail(key, f"expected {{lat_deg, lon_deg[, alt_m]}}, got {value!r}")
            numbers = {k: _number(v) for k, v in value.items()}
            bad = [k for k, v in numbers.items() if v is None]
            if bad:
                raise fail(f"{key}.{bad[0]}", f"expected a finite number, got {value[bad[0]]!r}")
            try:
                out[key] = Origin(**numbers)
            except ValueError as error:
                raise fail(key, str(error)) from None
        elif key == "sysid":
            if _sysid(value) is None:
                raise fail(key, f"expected an integer in 1..255, got {value!r}")
            out[key] = value
        elif key == "gcs_sysids":
            if not isinstance(value, list) or not value or any(_sysid(v) is None for v in value):
                raise fail(key, f"expected a non-empty list of integers in 1..255, got {value!r}")
            out[key] = tuple(value)
        elif key in ("plant", "gcs"):
            try:
                parse_udp_url(value)
            except ValueError as error:
                raise fail(key, str(error)) from None
            out[key] = value
        elif key in ("lockstep", "allow_unsigned_plant"):
            if not isinstance(value, bool):
                raise fail(key, f"expected true or false, got {value!r}")
            out[key] = value
        elif key == "param_defaults":
            if not isinstance(value, dict):
                raise fail(key, f"expected a mapping of parameter names to numbers, got {value!r}")
            out[key] = dict(value)
        elif key == "vehicle":
            if not isinstance(value, str) or not value:
                raise fail(key, f"expected a packaged vehicle's name or a vehicle file, got {value!r}")
            out[key] = a_path(key, value) if "/" in value or value.endswith((".yaml", ".yml")) else value
        elif key == "log_level":
            if value not in LOG_LEVELS:
                raise fail(key, f"expected one of {', '.join(LOG_LEVELS)}, got {value!r}")
            out[key] = value
    return out


def build(config_file: str | Path | None, overrides: dict[str, Any]) -> Config:
    """The configuration: defaults < config file < ``overrides`` (non-None command-line values)."""
    values = read(config_file) if config_file is not None else {}
    for key, value in overrides.items():
        if value is None:
            continue
        if key in ("plant", "gcs"):
            try:
                parse_udp_url(value)
            except ValueError as error:
                raise ConfigError(f"--{key}: {error}") from None
        if key == "sysid" and _sysid(value) is None:
            raise ConfigError(f"--sysid: expected an integer in 1..255, got {value!r}")
        if key in ("param_file", "signing_key", "coefficients"):
            value = Path(value).expanduser()
        values[key] = value
    config = Config(**values)
    if config.sysid in config.gcs_sysids:
        raise ConfigError(f"{config_file or 'config'}: gcs_sysids: must not contain our own sysid {config.sysid}")
    return config
