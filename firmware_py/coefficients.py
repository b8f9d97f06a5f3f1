"""Coefficient tables: load, validate, look up by lambda (no numpy).

Schema ``homing-coefficients/1`` (YAML)::

    schema: homing-coefficients/1
    name: <text>
    provenance: {source: ..., ...}          # mapping, required
    series_order: N                          # integer >= 1
    angle_convention: bearing_from_recovery_point
    saturation: {lower: -60.0, upper: 60.0}
    scenario: {...}                          # optional, what it was optimised for
    rows:
      - lambda: 0.05                         # unique, 0 < lambda < 1
        theta: [b0, b1, c1, ..., bN, cN]     # 2N + 1 finite numbers
        prediction: {distances_m: [...], reach_time_s: [...],   # optional, for the battery policy
                     homing_power_w: W, wait_power_w: W, hold_power_w: W,
                     current: {...}}         # schema 2 only: the same under a current (below)
        ...                                  # other per-row extras kept as-is

Schema ``homing-coefficients/2`` is schema 1 with the predictions under a current
(firmware_py.sea_current_prediction) in each prediction block::

        current: {distances_m: [R_f, d1, ...], along_mps: [...], across_mps: [...],
                  reach_time_s: [[[...]]], reach_energy_j: [[[...]]],   # [distance][along][across]; null: never
                  hold_speeds_mps: [...], hold_power_w: [...]}

Schema ``homing-coefficients/3`` is schema 2 with the extended law
(firmware_py.law.LawShape: a = sat(h(alpha, theta) + (r / r_s) h(alpha, phi) + (u / u_s) h(alpha, psi)),
evaluated every hold_s and held); at least one of the three fields::

    rate_series: {order: M, scale_radps: r_s}    # optional: the yaw-rate series
    surge_series: {order: K, scale_mps: u_s}     # optional: the surge series
    hold_s: 0.5                                  # optional, (0, 5] s: the law is sampled and held
    rows:
      - lambda: ...
        theta: [...]
        rate_theta: [2M + 1 finite numbers]      # exactly when rate_series
        surge_theta: [2K + 1 finite numbers]     # exactly when surge_series

A loader that knows only schemas 1-2 refuses a schema-3 file rather than fly its theta
without the rest of the law.

All three schemas load; a schema-1 table flies as before (still-water predictions only).

Any defect raises CoefficientFileError with one line naming the file, the row
and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from firmware_py.law import (
    MAX_HOLD_S,
    PAPER_SHAPE,
    SCALE_RANGES,
    FourierLaw,
    LawShape,
    SampledLaw,
)
from firmware_py.policy import SetPrediction
from firmware_py.sea_current_prediction import CurrentEnvelope
from firmware_py.yamlfile import read_yaml

SCHEMA = "homing-coefficients/1"
#: Schema 1 plus the predictions under a current (sim_bridge.eval.predictions writes it).
SCHEMA_WITH_CURRENT = "homing-coefficients/2"
#: Schema 2 plus the extended law: series in r and u, a hold.
SCHEMA_EXTENDED = "homing-coefficients/3"
SCHEMAS = (SCHEMA, SCHEMA_WITH_CURRENT, SCHEMA_EXTENDED)
EXTENDED_FIELDS = ("rate_series", "surge_series", "hold_s")
ANGLE_CONVENTION = "bearing_from_recovery_point"
#: Two lambdas closer than this are the same row.
LAMBDA_TOLERANCE = 1e-9


class CoefficientFileError(ValueError):
    """A coefficient file that cannot be used; the message is one line."""


@dataclass(frozen=True)
class CoefficientRow:
    lam: float
    theta: tuple[float, ...]
    extra: Mapping[str, Any] = field(default_factory=dict)
    prediction: SetPrediction | None = None  # offline energy/time model (sim_bridge.eval.predictions)
    rate_theta: tuple[float, ...] = ()  # schema 3: the yaw-rate series phi (2M + 1 numbers)
    surge_theta: tuple[float, ...] = ()  # schema 3: the surge series psi (2K + 1 numbers)


@dataclass(frozen=True)
class CoefficientTable:
    path: str
    name: str
    series_order: int
    lower: float
    upper: float
    rows: tuple[CoefficientRow, ...]
    provenance: Mapping[str, Any] = field(default_factory=dict)
    scenario: Mapping[str, Any] = field(default_factory=dict)
    shape: LawShape = PAPER_SHAPE  # schema 3: what the law reads beyond alpha, and its hold

    def law(self, lam: float, lower: float | None = None, upper: float | None = None,
            failed_side: Any = "starboard", period_s: float = 0.1) -> FourierLaw | SampledLaw:
        """A fresh law of row ``lam`` (the extended law for a schema-3 table: with its series, and
        sampled and held if the shape has a hold, for a caller every ``period_s``), saturated to
        the table's limits unless others are given. KeyError for a missing row."""
        row = self.row(lam)
        law = FourierLaw(row.theta, self.lower if lower is None else lower, self.upper if upper is None else upper,
                         failed_side, row.rate_theta, row.surge_theta, self.shape)
        return SampledLaw(law, self.shape.hold_s, period_s) if self.shape.hold_s else law

    def vector(self, lam: float) -> tuple[float, ...]:
        """Row ``lam``'s coefficients as a design vector, theta ++ phi ++ psi (LawShape.split)."""
        row = self.row(lam)
        return (*row.theta, *row.rate_theta, *row.surge_theta)

    @property
    def predictions(self) -> tuple[SetPrediction, ...]:
        """The rows' predictions; empty unless every row has one."""
        if any(row.prediction is None for row in self.rows):
            return ()
        return tuple(row.prediction for row in self.rows)  # type: ignore[misc]

    @property
    def lambdas(self) -> tuple[float, ...]:
        return tuple(row.lam for row in self.rows)

    def row(self, lam: float) -> CoefficientRow:
        """The row for ``lam``; KeyError listing the available lambdas otherwise."""
        for row in self.rows:
            if abs(row.lam - lam) <= LAMBDA_TOLERANCE:
                return row
        have = ", ".join(f"{x:g}" for x in self.lambdas)
        raise KeyError(f"{self.path}: no row for lambda={lam:g}; it has lambda in [{have}]")


def _fail(path: str, where: str, message: str) -> CoefficientFileError:
    return CoefficientFileError(f"{path}: {where}: {message}")


def _number(value: Any) -> float | None:
    """A finite float, or None (bools are not numbers here)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


PREDICTION_FIELDS = ("distances_m", "reach_time_s", "homing_power_w", "wait_power_w", "hold_power_w")


def _grid(path: str, where: str, raw: Any, shape: tuple[int, int, int]) -> tuple:
    """A [distance][along][across] grid of numbers >= 0, null = never (inf)."""
    ok = isinstance(raw, list) and len(raw) == shape[0] and all(
        isinstance(p, list) and len(p) == shape[1] and all(isinstance(r, list) and len(r) == shape[2] for r in p)
        for p in raw)
    if not ok:
        raise _fail(path, where, f"expected a {shape[0]} x {shape[1]} x {shape[2]} grid (distance, along, across)")
    out = []
    for plane in raw:
        rows = []
        for row in plane:
            values = []
            for item in row:
                number = math.inf if item is None else _number(item)
                if number is None or number < 0:
                    raise _fail(path, where, f"expected numbers >= 0 or null (never), got {item!r}")
                values.append(number)
            rows.append(tuple(values))
        out.append(tuple(rows))
    return tuple(out)


CURRENT_AXES = ("distances_m", "along_mps", "across_mps", "hold_speeds_mps", "hold_power_w")


def _current(path: str, where: str, raw: Any) -> CurrentEnvelope:
    where = f"{where}.current"
    if not isinstance(raw, dict):
        raise _fail(path, where, "expected a mapping")
    values: dict[str, Any] = {}
    for key in (*CURRENT_AXES, "reach_time_s", "reach_energy_j"):
        if key not in raw:
            raise _fail(path, f"{where}.{key}", "required field is missing")
    for key in CURRENT_AXES:
        item = raw[key]
        numbers = [_number(v) for v in item] if isinstance(item, list) else [None]
        if any(v is None for v in numbers):
            raise _fail(path, f"{where}.{key}", f"expected a list of finite numbers, got {item!r}")
        values[key] = tuple(numbers)
    shape = (len(values["distances_m"]), len(values["along_mps"]), len(values["across_mps"]))
    for key in ("reach_time_s", "reach_energy_j"):
        values[key] = _grid(path, f"{where}.{key}", raw[key], shape)
    try:
        return CurrentEnvelope(**values)
    except ValueError as error:
        raise _fail(path, where, str(error)) from None


def _prediction(path: str, where: str, lam: float, raw: Any, schema: str) -> SetPrediction:
    where = f"{where}.prediction"
    if not isinstance(raw, dict):
        raise _fail(path, where, "expected a mapping")
    values: dict[str, Any] = {}
    if "current" in raw:
        if schema == SCHEMA:
            raise _fail(path, f"{where}.current", f"needs schema {SCHEMA_WITH_CURRENT!r} (the file says {schema!r})")
        values["current"] = _current(path, where, raw["current"])
    for key in PREDICTION_FIELDS:
        if key not in raw:
            raise _fail(path, f"{where}.{key}", "required field is missing")
        item = raw[key]
        if key.endswith("_w"):
            number = _number(item)
            if number is None:
                raise _fail(path, f"{where}.{key}", f"expected a finite number, got {item!r}")
            values[key] = number
        else:
            numbers = [_number(v) for v in item] if isinstance(item, list) else [None]
            if any(v is None for v in numbers):
                raise _fail(path, f"{where}.{key}", f"expected a list of finite numbers, got {item!r}")
            values[key] = tuple(numbers)
    try:
        return SetPrediction(lam=lam, **values)
    except ValueError as error:
        raise _fail(path, where, str(error)) from None


def parse_table(document: Any, path: str = "<memory>") -> CoefficientTable:
    """Validate a parsed YAML document and build the table."""
    if not isinstance(document, dict):
        raise _fail(path, "top level", "expected a mapping")
    for key in ("schema", "provenance", "series_order", "angle_convention", "saturation", "rows"):
        if key not in document:
            raise _fail(path, key, "required field is missing")
    if document["schema"] not in SCHEMAS:
        raise _fail(path, "schema", f"expected one of {', '.join(map(repr, SCHEMAS))}, got {document['schema']!r}")
    if not isinstance(document["provenance"], dict) or not document["provenance"]:
        raise _fail(path, "provenance", "expected a non-empty mapping")
    order = document["series_order"]
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise _fail(path, "series_order", f"expected an integer >= 1, got {order!r}")
    if document["angle_convention"] != ANGLE_CONVENTION:
        raise _fail(path, "angle_convention",
                    f"expected {ANGLE_CONVENTION!r}, got {document['angle_convention']!r}")
    saturation = document["saturation"]
    if not isinstance(saturation, dict):
        raise _fail(path, "saturation", "expected a mapping with lower and upper")
    lower, upper = _number(saturation.get("lower")), _number(saturation.get("upper"))
    if lower is None or upper is None or not lower < upper:
        raise _fail(path, "saturation",
                    f"expected finite lower < upper, got {saturation.get('lower')!r}, {saturation.get('upper')!r}")
    scenario = document.get("scenario", {})
    if not isinstance(scenario, dict):
        raise _fail(path, "scenario", "expected a mapping")
    shape = _law_shape(path, document)
    raw_rows = document["rows"]
    if not isinstance(raw_rows, list) or not raw_rows:
        raise _fail(path, "rows", "expected a non-empty list")

    rows: list[CoefficientRow] = []
    for index, raw in enumerate(raw_rows):
        where = f"rows[{index}]"
        if not isinstance(raw, dict):
            raise _fail(path, where, "expected a mapping with lambda and theta")
        if "lambda" not in raw:
            raise _fail(path, f"{where}.lambda", "required field is missing")
        lam = _number(raw["lambda"])
        if lam is None or not 0.0 < lam < 1.0:
            raise _fail(path, f"{where}.lambda", f"expected a number in (0, 1), got {raw['lambda']!r}")
        where = f"rows[{index}] (lambda={lam:g})"
        if any(abs(lam - row.lam) <= LAMBDA_TOLERANCE for row in rows):
            raise _fail(path, f"{where}.lambda", "duplicate lambda")
        values = _series(path, where, raw, "theta", order, "N")
        extras = []
        for key, series, extra_order, letter in (("rate_theta", "rate_series", shape.rate_order, "M"),
                                                 ("surge_theta", "surge_series", shape.surge_order, "K")):
            if extra_order:
                extras.append(_series(path, where, raw, key, extra_order, letter))
            elif key in raw:
                raise _fail(path, f"{where}.{key}", f"needs {series} (schema {SCHEMA_EXTENDED!r})")
            else:
                extras.append(())
        extra = {key: value for key, value in raw.items()
                 if key not in ("lambda", "theta", "rate_theta", "surge_theta", "prediction")}
        if "prediction" in raw and shape.extended:  # the policy would fly theta alone (firmware_py.adaptive)
            raise _fail(path, f"{where}.prediction", "the battery policy flies the paper's law only (schemas 1-2), "
                                                     "not this table's extended law")
        prediction = _prediction(path, where, lam, raw["prediction"], document["schema"]) if "prediction" in raw \
            else None
        rows.append(CoefficientRow(lam, values, extra, prediction, *extras))

    return CoefficientTable(
        path=path, name=str(document.get("name", Path(path).stem)), series_order=order,
        lower=lower, upper=upper, rows=tuple(rows),
        provenance=document["provenance"], scenario=scenario, shape=shape,
    )


def _series(path: str, where: str, raw: Mapping[str, Any], key: str, order: int, letter: str) -> tuple[float, ...]:
    """A row's 2*order + 1 finite numbers under ``key``."""
    if key not in raw:
        raise _fail(path, f"{where}.{key}", "required field is missing")
    series = raw[key]
    if not isinstance(series, list) or len(series) != 2 * order + 1:
        got = len(series) if isinstance(series, list) else type(series).__name__
        raise _fail(path, f"{where}.{key}", f"expected {2 * order + 1} numbers ({letter}={order}), got {got}")
    values = []
    for k, item in enumerate(series):
        number = _number(item)
        if number is None:
            raise _fail(path, f"{where}.{key}[{k}]", f"expected a finite number, got {item!r}")
        values.append(number)
    return tuple(values)


def _law_shape(path: str, document: Mapping[str, Any]) -> LawShape:
    """A schema-3 table's LawShape (rate_series, surge_series, hold_s); the paper's for schemas 1-2."""
    keys = [key for key in EXTENDED_FIELDS if key in document]
    if document["schema"] != SCHEMA_EXTENDED:
        if keys:
            raise _fail(path, keys[0], f"needs schema {SCHEMA_EXTENDED!r} (the file says {document['schema']!r})")
        return PAPER_SHAPE
    if not keys:
        raise _fail(path, "schema", f"{SCHEMA_EXTENDED!r} needs at least one of {', '.join(EXTENDED_FIELDS)}")
    values: dict[str, Any] = {}
    for key, scale in (("rate_series", "scale_radps"), ("surge_series", "scale_mps")):
        if key not in document:
            continue
        spec = document[key]
        if not isinstance(spec, dict):
            raise _fail(path, key, f"expected a mapping with order and {scale}")
        order = spec.get("order")
        if isinstance(order, bool) or not isinstance(order, int) or order < 1:
            raise _fail(path, f"{key}.order", f"expected an integer >= 1, got {order!r}")
        prefix = key.split("_")[0]
        low, high, unit = SCALE_RANGES[f"{prefix}_scale"]
        number = _number(spec.get(scale))
        if number is None or not low <= number <= high:
            raise _fail(path, f"{key}.{scale}", f"expected a number in [{low:g}, {high:g}] {unit}, "
                                                f"got {spec.get(scale)!r}")
        values[f"{prefix}_order"], values[f"{prefix}_scale"] = order, number
    if "hold_s" in document:
        hold = _number(document["hold_s"])
        if hold is None or not 0.0 < hold <= MAX_HOLD_S:
            raise _fail(path, "hold_s", f"expected a number in (0, {MAX_HOLD_S:g}] s, got {document['hold_s']!r}")
        values["hold_s"] = hold
    return LawShape(**values)


def load_table(path: str | Path) -> CoefficientTable:
    """Read and validate a coefficient file; CoefficientFileError on any defect."""
    path = str(path)
    return parse_table(read_yaml(path, CoefficientFileError), path)


def default_table_path() -> Path:
    """The paper's Table B.8, installed with the package."""
    from coeffs import PAPER_TABLE
    return PAPER_TABLE
