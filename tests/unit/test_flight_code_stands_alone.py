"""The flight code stands alone: firmware_py never imports the simulator (sim_bridge) nor what only
the simulator's extras install (numpy, numba, cma, casadi, matplotlib, dask), not even lazily; the
service runs with them unimportable; the vehicle's install (``pip install .``, no extra) runs it; and
a simulator command without its extra says which one in one line."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
from repo import ROOT

FORBIDDEN = ("sim_bridge", "numpy", "numba", "cma", "casadi", "matplotlib", "dask", "distributed")


def imported_modules(path: Path):
    """Every module a file imports, at its top or inside a function: (line, module)."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module


def test_no_flight_module_imports_the_simulator_or_its_extras():
    offending = [f"{path.relative_to(ROOT)}:{line}: {module}"
                 for path in sorted((ROOT / "firmware_py").rglob("*.py"))
                 for line, module in imported_modules(path) if module.split(".")[0] in FORBIDDEN]
    assert not offending, offending


def test_the_service_and_the_rollouts_run_with_the_simulator_and_numpy_unimportable():
    code = ("import sys\n"
            "for name in %r: sys.modules[name] = None\n"
            "import firmware_py.service.run, firmware_py.model.rollout, firmware_py.model.closed_loop\n"
            "from firmware_py.coefficients import default_table_path, load_table\n"
            "from firmware_py.model.closed_loop import ClosedLoop\n"
            "from firmware_py.model.plant import Scenario\n"
            "loop = ClosedLoop(load_table(default_table_path()).law(0.5), Scenario(duration=10.0))\n"
            "assert loop.advance(1000) == 101\n"
            "assert not [m for m in sys.modules if m.startswith('sim_bridge.')]\n") % (FORBIDDEN,)
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120, cwd=ROOT,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("command, extra", [("homing_design", "sim"), ("homing_envelope", "sim"),
                                            ("homing_predictions", "sim")])
def test_a_simulator_command_without_its_extra_says_so_in_one_line(command, extra):
    code = f"import sys; sys.modules['numpy'] = None; from sim_bridge.cli import launch; sys.exit(launch.{command}())"
    done = subprocess.run([sys.executable, "-c", code, "--help"], capture_output=True, text=True, timeout=120,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and f"pip install 'auv-ftc-homing[{extra}]'" in done.stderr, done.stderr


def test_homing_eval_and_the_sitl_need_no_extra():
    for command in ("homing_eval", "homing_sitl"):
        code = f"import sys; sys.modules['numpy'] = None; from sim_bridge.cli import launch; sys.exit(launch.{command}())"
        done = subprocess.run([sys.executable, "-c", code, "--help"], capture_output=True, text=True, timeout=120,
                              cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        assert done.returncode == 0 and "usage:" in done.stdout, done.stderr
