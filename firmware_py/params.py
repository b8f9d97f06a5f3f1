"""Onboard parameters: declarations, validation, persistence (pure Python).

Each module declares the parameters it uses next to its code (PX4 style) as a
tuple ``PARAMS`` of :class:`ParamDef`; ``firmware_py.service.param_registry`` collects them. A
:class:`ParamStore` holds the values, validates every change (type, range,
cross-parameter checks) and can be saved to / loaded from a YAML file
atomically. Nothing here knows MAVLink: firmware_py.mavlink maps ``"float"``/``"int"``
to the wire (every parameter REAL32 there; integer values stay integral).
"""

from __future__ import annotations

import math
import os
import secrets
import stat
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from firmware_py.yamlfile import read_yaml

FLOAT = "float"
INT = "int"
PARAM_FILE_SCHEMA = "homing-controller-params/1"
#: MAVLink param ids are at most 16 characters.
MAX_NAME_LENGTH = 16


class ParamError(ValueError):
    """A rejected parameter value or a bad parameter file; the message is one line."""


@dataclass(frozen=True)
class ParamDef:
    name: str
    type: str  # FLOAT or INT
    default: float
    min: float
    max: float
    unit: str
    description: str
    #: For an enumerated INT parameter: its values are this enum's (translated once, by ParamStore.enum).
    enum: type[IntEnum] | None = None

    def __post_init__(self) -> None:
        if not (0 < len(self.name) <= MAX_NAME_LENGTH) or not self.name.isascii():
            raise ValueError(f"bad parameter name {self.name!r}")
        if self.type not in (FLOAT, INT):
            raise ValueError(f"{self.name}: type must be {FLOAT!r} or {INT!r}")
        if self.enum is not None and (self.type != INT or sorted(m.value for m in self.enum)
                                      != list(range(int(self.min), int(self.max) + 1))):
            raise ValueError(f"{self.name}: an enumerated parameter is an INT whose range is the enum's values")
        if self.check(self.default) is not None:
            raise ValueError(f"{self.name}: default {self.default!r} is invalid: {self.check(self.default)}")

    def check(self, value: Any) -> str | None:
        """Why ``value`` is not acceptable for this parameter (None if it is)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"expected a number, got {value!r}"
        if not math.isfinite(value):
            return f"expected a finite number, got {value!r}"
        if self.type == INT and value != int(value):
            return f"expected an integer, got {value!r}"
        if not self.min <= value <= self.max:
            return f"{value:g} is outside [{self.min:g}, {self.max:g}]"
        return None

    def coerce(self, value: float) -> float | int:
        return int(value) if self.type == INT else float(value)


#: A cross-parameter check: gets the candidate values (name -> value) and may
#: return a corrected mapping (e.g. a lambda snapped to its table row); raises
#: ParamError to reject.
Fixup = Callable[[dict[str, float]], dict[str, float]]


class ParamStore:
    """Parameter values with validation. ``values`` maps name -> int | float."""

    def __init__(self, defs: Iterable[ParamDef], fixups: Iterable[Fixup] = (),
                 defaults: Mapping[str, float] | None = None) -> None:
        self.defs = tuple(defs)
        self.by_name = {d.name: d for d in self.defs}
        self.index = {d.name: i for i, d in enumerate(self.defs)}
        self.fixups = tuple(fixups)
        values = {d.name: d.coerce(d.default) for d in self.defs}
        if defaults:
            values = self._validated(values, dict(defaults), "default")
        #: The defaults in force (declared, overridden by the configuration's param_defaults).
        self.defaults = dict(values)
        self.values: dict[str, float] = values

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def __len__(self) -> int:
        return len(self.defs)

    def enum(self, name: str) -> IntEnum:
        """The value of an enumerated parameter as its enum member (e.g. FTC_FAIL_SIDE -> Side)."""
        return self.by_name[name].enum(int(self.values[name]))  # type: ignore[misc]

    def _validated(self, base: dict[str, float], changes: Mapping[str, Any], what: str) -> dict[str, float]:
        candidate = dict(base)
        for name, value in changes.items():
            definition = self.by_name.get(name)
            if definition is None:
                raise ParamError(f"unknown parameter {name!r}")
            problem = definition.check(value)
            if problem is not None:
                raise ParamError(f"{what + ' ' if what else ''}{name}: {problem}")
            candidate[name] = definition.coerce(value)
        for fixup in self.fixups:
            candidate = fixup(candidate)
        return candidate

    def set(self, name: str, value: Any) -> float:
        """Validate and apply one change; returns the stored value (ParamError if rejected)."""
        self.values = self._validated(self.values, {name: value}, "")
        return self.values[name]

    def update(self, changes: Mapping[str, Any], what: str = "") -> None:
        """Validate and apply several changes at once (all or nothing)."""
        self.values = self._validated(self.values, changes, what)

    def changed_from_defaults(self) -> dict[str, float]:
        return {d.name: self.values[d.name] for d in self.defs if self.values[d.name] != self.defaults[d.name]}


# --- persistence -----------------------------------------------------------

#: write_atomic's temporaries: ``.tmp-<name>.<random>`` beside the file.
TEMP_PREFIX = ".tmp-"


def _written_file(path: str | Path) -> Path:
    """Where a write to ``path`` lands: a symlink is written through, so its target is replaced
    (and the link kept), not the link itself."""
    path = Path(path)
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def remove_stale_temporaries(path: str | Path) -> list[Path]:
    """Delete what a write_atomic killed mid-write left beside ``path`` (the file
    itself is intact: the rename never happened). Call before the first write."""
    path = _written_file(path)
    removed = []
    for stale in path.parent.glob(f"{TEMP_PREFIX}{path.name}.*"):
        try:
            stale.unlink()
            removed.append(stale)
        except OSError:
            pass
    return removed


def write_atomic(path: str | Path, text: str, private: bool = False) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically, as write_atomic_bytes."""
    write_atomic_bytes(path, text.encode("utf-8"), private)


def _create_temporary(path: Path, mode: int) -> tuple[int, Path]:
    """A new, empty temporary beside ``path`` (open for writing), created with ``mode`` less the umask."""
    while True:
        tmp = path.with_name(f"{TEMP_PREFIX}{path.name}.{secrets.token_hex(4)}")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, mode), tmp
        except FileExistsError:
            continue


def write_atomic_bytes(path: str | Path, data: bytes, private: bool = False) -> None:
    """Write ``data`` to ``path`` atomically: temp file in the same folder, fsync, rename.

    A symlink is written through to its target. The file keeps the mode of the one it
    replaces; a new file gets the umask's mode (0666 less the umask), or 0600 if ``private``.
    """
    path = _written_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        keep = stat.S_IMODE(os.stat(path).st_mode)
    except FileNotFoundError:
        keep = None
    fd, tmp = _create_temporary(path, 0o600 if private else 0o666)
    try:
        with os.fdopen(fd, "wb") as stream:
            if keep is not None:
                os.fchmod(stream.fileno(), keep)
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:
        pass


def check_writable(path: str | Path) -> str | None:
    """Whether write_atomic can write ``path``. A place that cannot hold the file at all (its
    folder neither exists nor can be made: a configuration error) raises ParamError (one
    line), so the start is refused instead of failing every later save. A folder that exists
    but cannot be written now (a read-only or full file system) returns why: the service then
    starts, says so, and does not resume homing (it could not remember a disarm)."""
    path = Path(path)
    try:
        path = _written_file(path)
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParamError(f"{path}: the parameter file cannot be written there: {error.strerror or error}") from None
    try:
        fd, tmp = _create_temporary(path, 0o600)  # what write_atomic would do
        os.close(fd)
        os.unlink(tmp)
    except OSError as error:
        return f"{path.parent}: cannot be written now: {error.strerror or error}"
    return None


def save(store: ParamStore, path: str | Path) -> None:
    """Persist the values that differ from the defaults in force (PX4 style), so a
    default changed later (in the config's param_defaults or in a new version)
    applies to every parameter the operator has not set."""
    lines = ["# homing-controller parameters; written by the controller on every change.",
             f"schema: {PARAM_FILE_SCHEMA}", "values:"]
    changed = store.changed_from_defaults()
    for d in store.defs:
        if d.name in changed:
            value = changed[d.name]
            lines.append(f"  {d.name}: {value!r}" if d.type == FLOAT else f"  {d.name}: {int(value)}")
    if not changed:
        lines[-1] = "values: {}"
    write_atomic(path, "\n".join(lines) + "\n")


def read_file(path: str | Path) -> dict[str, Any] | None:
    """The name -> value mapping of a parameter file; None if it does not exist.

    ParamError (one line naming the file) if it cannot be read or parsed.
    """
    path = str(path)
    if not os.path.lexists(path):  # first start: nothing persisted yet
        return None
    document = read_yaml(path, ParamError)
    if not isinstance(document, dict) or document.get("schema") != PARAM_FILE_SCHEMA:
        raise ParamError(f"{path}: schema: expected {PARAM_FILE_SCHEMA!r}")
    unknown = set(document) - {"schema", "values"}
    if unknown:
        raise ParamError(f"{path}: {sorted(unknown)[0]}: unknown key")
    values = document.get("values") or {}
    if not isinstance(values, dict):
        raise ParamError(f"{path}: values: expected a mapping of parameter names to numbers")
    return values


def load_into(store: ParamStore, path: str | Path) -> bool:
    """Apply a parameter file to ``store`` (all or nothing). False if there is no file."""
    values = read_file(path)
    if values is None:
        return False
    try:
        store.update(values, "value of")
    except ParamError as error:
        raise ParamError(f"{path}: {error}") from None
    return True
