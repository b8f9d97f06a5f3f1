"""The vehicle's install (``pip install .``, no extra) in a fresh virtualenv runs the service and
nothing else: pymavlink and pyyaml, no numpy; a simulator command there names its missing extra."""

from __future__ import annotations

import os
import subprocess
import venv

import pytest
from repo import ROOT


def test_the_vehicles_install_runs_the_service_and_nothing_else(tmp_path):
    """``pip install .`` in a fresh virtualenv: pymavlink and pyyaml, no numpy; the service imports and
    answers --version; homing-design names its missing extra."""
    env_dir = tmp_path / "vehicle"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    done = subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-warn-script-location", str(ROOT)],
                          capture_output=True, text=True, timeout=900, env={**clean, "TMPDIR": str(tmp_path)},
                          cwd=tmp_path)
    if done.returncode != 0 and ("Could not find a version" in done.stderr or "Failed to establish" in done.stderr):
        pytest.skip(f"no package index reachable: {done.stderr.strip().splitlines()[-1]}")
    assert done.returncode == 0, done.stderr[-2000:]
    listed = subprocess.run([str(python), "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True,
                            check=True, env=clean).stdout.lower()
    assert "pymavlink==" in listed and "pyyaml==" in listed and "numpy==" not in listed, listed
    check = subprocess.run([str(python), "-c", "import firmware_py.service.run, sys; "
                            "assert 'numpy' not in sys.modules and 'sim_bridge' not in sys.modules"],
                           capture_output=True, text=True, env=clean, cwd=tmp_path, timeout=120)
    assert check.returncode == 0, check.stderr
    version = subprocess.run([str(env_dir / "bin" / "homing-controller"), "--version"], capture_output=True,
                             text=True, env=clean, cwd=tmp_path, timeout=120)
    assert version.returncode == 0 and version.stdout.startswith("homing-controller "), version.stderr
    design = subprocess.run([str(env_dir / "bin" / "homing-design"), "--help"], capture_output=True, text=True,
                            env=clean, cwd=tmp_path, timeout=120)
    assert design.returncode == 2 and "pip install 'auv-ftc-homing[sim]'" in design.stderr, design.stderr
