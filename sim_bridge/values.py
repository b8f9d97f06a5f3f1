"""Text to values: the parsers that the command lines (argparse types) and the SITL's scenario
files share. Each raises argparse.ArgumentTypeError with one line."""

from __future__ import annotations

import argparse
import math

from firmware_py.geo import Origin
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import MAGNITUDE_LIMIT
from firmware_py.side import Side
from sim_bridge.world.sea_current import CurrentVariation


def _floats(text: str, counts: tuple[int, ...]) -> tuple[float, ...]:
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if len(values) not in counts:
        raise argparse.ArgumentTypeError(f"expected {' or '.join(map(str, counts))} numbers, got {text!r}")
    if not all(math.isfinite(v) and abs(v) <= MAGNITUDE_LIMIT for v in values):
        raise argparse.ArgumentTypeError(f"numbers must be finite, of magnitude <= {MAGNITUDE_LIMIT:g}, got {text!r}")
    return values


def initial_state(text: str) -> tuple[float, ...]:
    """X,Y,PSI[,U,V,R] (m, m, rad, m/s, m/s, rad/s) or a named condition (chi0w, A, B, C)."""
    for name, state in NAMED_INITIAL_CONDITIONS.items():
        if text.lower() == name.lower():
            return state
    values = _floats(text, (3, 6))
    return values + (0.0, 0.0, 0.0) if len(values) == 3 else values


def pair(text: str) -> tuple[float, float]:
    """X,Y."""
    return _floats(text, (2,))  # type: ignore[return-value]


def finite(text: str) -> float:
    """A finite number of magnitude at most MAGNITUDE_LIMIT (1e300 would overflow the physics)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and abs(value) <= MAGNITUDE_LIMIT):
        raise argparse.ArgumentTypeError(f"expected a finite number of magnitude <= {MAGNITUDE_LIMIT:g}, got {text!r}")
    return value


def positive(text: str) -> float:
    """A finite number > 0."""
    value = finite(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def non_negative(text: str) -> float:
    """A finite number >= 0."""
    value = finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def side_option(text: str) -> Side:
    """starboard or port (the failed thruster)."""
    try:
        return Side.parse(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def current_variation(text: str) -> CurrentVariation:
    """SIGMA_MPS,SIGMA_DEG,TAU_S[,SEED] of a Gauss-Markov current."""
    values = _floats(text, (3, 4))
    seed = values[3] if len(values) == 4 else 0.0
    if seed != int(seed):
        raise argparse.ArgumentTypeError(f"the seed must be an integer, got {text!r}")
    try:
        return CurrentVariation(values[0], math.radians(values[1]), values[2], int(seed))
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def lambda_choice(text: str) -> float | str:
    """A lambda of the table, or 'auto'."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'auto', got {text!r}") from None


def origin(text: str) -> Origin:
    """LAT,LON[,ALT] (deg, deg, m) as an Origin; argparse's one-line error otherwise."""
    try:
        values = [float(v) for v in text.split(",")]
        if len(values) not in (2, 3):
            raise ValueError("give LAT,LON or LAT,LON,ALT")
        return Origin(*values)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"{text!r}: {error}") from None
