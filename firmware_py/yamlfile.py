"""Reading a YAML file with one-line errors (no numpy). Used by every file loader:
coefficient tables, the service config, SITL scenarios."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


def read_yaml(path: str | Path, error: type[Exception]) -> Any:
    """The parsed document; ``error("<path>: <where>: <what>")`` when it cannot be read or parsed."""
    try:
        with open(path, encoding="utf-8") as stream:
            return yaml.safe_load(stream)
    except OSError as failure:
        raise error(f"{path}: cannot read: {failure.strerror or failure}") from None
    except yaml.YAMLError as failure:
        mark = getattr(failure, "problem_mark", None)
        at = f"line {mark.line + 1}" if mark is not None else "file"
        what = " ".join(str(getattr(failure, "problem", None) or failure).split())  # PyYAML's text spans lines
        raise error(f"{path}: {at}: not valid YAML ({what})") from None
