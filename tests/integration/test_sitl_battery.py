"""The battery-aware choice over real UDP: homing-sitl and the real homing-controller on a
46 kJ battery from chi_0w. The two fixed sets it is judged against fly in-process: a fixed set's
lockstep run over UDP is the in-process closed loop to the last digit (tests/integration/test_sitl.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw
from firmware_py.model.plant import Scenario
from sim_bridge.eval.evaluator import simulate

pytestmark = pytest.mark.sitl

from repo import ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
COMMON = ("--spawn-controller", "--x0", "chi0w", "--battery-energy", "46000", "--duration", "1600",
          "--reach-radius", "3", "--no-plot", "--no-tlog", "--quiet", "--json")


def homing_sitl(tmp_path, *args):
    proc = subprocess.run([sys.executable, "-m", "sim_bridge", *COMMON, "--run-dir", str(tmp_path), *args],
                          capture_output=True, text=True, timeout=120, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def test_auto_brings_it_home_on_46_kj_where_the_fast_set_runs_dry(tmp_path):
    table = load_table(coeffs.PAPER_TABLE)
    scenario = Scenario(battery_energy_j=46000.0, reach_radius=3.0, duration=1600.0)
    fast = simulate(FourierLaw(table.row(0.05).theta), scenario, 0.05)
    economical = simulate(FourierLaw(table.row(0.95).theta), scenario, 0.95)
    auto = homing_sitl(tmp_path / "auto", "--lambda", "auto", "--hold-release", "6")

    assert fast.battery_exhausted_s is not None and fast.battery_exhausted_s < 1600.0
    assert economical.t_reach_s is not None
    assert auto["battery_exhausted_s"] is None and auto["energy_left_j"] > 0.0
    assert auto["t_reach_s"] is not None and auto["t_reach_s"] <= economical.t_reach_s
    assert auto["lambda"] == "auto" and auto["lambda_changes"]  # the controller's policy chose, over MAVLink
    assert auto["replies_missed"] == 0
