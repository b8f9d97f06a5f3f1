"""Writing a coefficient table (homing-coefficients/1): the YAML text is checked with the
service's own parser before it replaces anything, then written atomically. homing-design
and sim_bridge.eval.predictions write their tables through here."""

from __future__ import annotations

from pathlib import Path

import yaml

from firmware_py.coefficients import parse_table
from firmware_py.params import write_atomic


def write_table(path: str | Path, document: dict, header: str = "") -> None:
    """``header`` (comment lines) then ``document`` as YAML, atomically, and only if the text
    loads with firmware_py.coefficients (CoefficientFileError naming ``path`` if not; nothing written)."""
    text = header + yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=120)
    parse_table(yaml.safe_load(text), str(path))
    write_atomic(path, text)
