"""The layout shows the architecture, and its layers point one way: the flight code's libraries
(firmware_py) below its model (firmware_py.model), its MAVLink adapter (firmware_py.mavlink) and its
runtime (firmware_py.service); the simulator's parts (sim_bridge.*) above; no package cycle, no
engine importing a command line, no private name imported across modules."""

from __future__ import annotations

import ast
import collections
from pathlib import Path

from repo import ROOT

PACKAGES = ("firmware_py", "sim_bridge")


def modules():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            yield name, path


def imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] in PACKAGES:
            yield node.module, [alias.name for alias in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in PACKAGES:
                    yield alias.name, []


def unit(module: str) -> str:
    """The layer a module belongs to: a sub-package, or firmware_py's libraries."""
    parts = module.split(".")
    if parts[0] == "firmware_py":
        return "firmware_py." + parts[1] if len(parts) > 2 and parts[1] in ("model", "mavlink", "service") \
            else "firmware_py"
    return ".".join(parts[:2]) if len(parts) > 1 else parts[0]


def test_no_package_cycle():
    edges = collections.defaultdict(set)
    for name, path in modules():
        if path.name == "__main__.py":  # an entry point may start anything
            continue
        for target, _ in imports(path):
            if unit(target) != unit(name):
                edges[unit(name)].add(unit(target))

    def reaches(start, goal, seen=()):
        return any(step == goal or (step not in seen and reaches(step, goal, (*seen, step))) for step in edges[start])

    cycles = sorted(u for u in list(edges) if reaches(u, u))
    assert not cycles, {u: sorted(edges[u]) for u in cycles}
    assert "firmware_py.model" not in edges["firmware_py"] and "firmware_py.service" not in edges["firmware_py"]


def test_no_engine_imports_a_command_line():
    offending = [f"{name} imports {target}" for name, path in modules()
                 if not name.startswith("sim_bridge.cli") and path.name != "__main__.py"
                 for target, _ in imports(path) if target.startswith("sim_bridge.cli")]
    assert not offending, offending


def test_no_private_name_is_imported_across_modules():
    offending = [f"{name}: from {target} import {', '.join(n for n in names if n.startswith('_'))}"
                 for name, path in modules() for target, names in imports(path)
                 if any(n.startswith("_") and not n.startswith("__") for n in names)]
    assert not offending, offending
