"""The battery policy under an unknown current over real UDP: homing-sitl and
the real homing-controller, the sea's current known to the plant only. The controller's
estimate, as it reports it (NAMED_VALUE_FLOAT FTC_CUR_N/E/SD), is within 1 cm/s of the
truth after 2 minutes, and the outcome is what the in-process closed loop predicts."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest
from grid_flights import CHI0W_HEAD, fly

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.hold import HoldGate
from firmware_py.model.plant import Scenario
from firmware_py.model.rollout import automatic_law
from sim_bridge.eval import pickup_grid as G
from sim_bridge.eval.evaluator import simulate
from sim_bridge.world.sensors import SENSOR_PRESETS

pytestmark = pytest.mark.sitl

from repo import ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
TABLE = load_table(default_table_path())


def homing_sitl(tmp_path, case: G.Case, *args) -> dict:
    x, y, psi = G.STARTS[case.start][:3]
    command = [sys.executable, "-m", "sim_bridge", "--spawn-controller", "--lambda", "auto", "--hold-release", "6",
               "--reach-radius", "3", "--x0", f"{x},{y},{psi}", "--current", "{},{}".format(*case.current),
               "--duration", str(case.horizon_s), "--battery-energy", str(case.battery_j), "--run-dir", str(tmp_path),
               "--no-plot", "--no-tlog", "--quiet", "--json", *args]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=240, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def assert_the_estimate_converged(record: dict, current: tuple[float, float], after_s: float = 120.0) -> None:
    estimates = [e for e in record["current_estimates"] if e[0] >= after_s]
    assert len(estimates) > 5, record["current_estimates"][:5]
    errors = [math.hypot(n - current[0], e - current[1]) for _, n, e, _ in estimates]
    assert max(errors) < 0.01, max(errors)


@pytest.mark.long
def test_a_head_current_with_a_short_battery_over_udp(tmp_path):
    case = CHI0W_HEAD
    record = homing_sitl(tmp_path, case)
    assert record["replies_missed"] == 0 and record["completed"]
    assert_the_estimate_converged(record, case.current)
    in_process = fly(case)  # flown once a session (test_pickup_grid flies the same case)
    assert record["final_distance_m"] == pytest.approx(in_process.auto_m, abs=1.0)
    assert record["final_distance_m"] <= in_process.best_fixed_m + G.SLACK_M
    # The same choices (the SITL's first report is the default 0.5, before the first battery report;
    # in-process the energy is known at t = 0): the same last set, about as many changes.
    flown = [round(lam, 2) for _, lam in record["lambda_changes"][1:]]
    assert flown[-1] == in_process.auto_lambdas[-1] and abs(len(flown) - len(in_process.auto_lambdas)) <= 2


def test_a_cross_current_on_gnss_over_udp(tmp_path):
    """Across the way home from A, 0.9 v_f, the cheapest fixed set's battery, on GNSS fixes: the SITL
    against the same flight in-process. 800 s of the grid case's 1535.9 s horizon (the estimate has
    converged by 120 s; the whole horizon cost 68 s of a loaded CI machine for the same comparison)."""
    case = G.Case("A", 0.9, 90.0, G.current_vector(0.9, 90.0), 800.0, 44300.7)
    record = homing_sitl(tmp_path, case, "--sensors", "gnss", "--seed", "4")
    assert record["replies_missed"] == 0 and record["completed"]
    assert_the_estimate_converged(record, case.current)
    scenario = Scenario(x0=G.STARTS["A"], duration=case.horizon_s, current=case.current, reach_radius=3.0,
                        battery_energy_j=case.battery_j)
    hold = HoldGate(3.0, 6.0)
    expected = simulate(automatic_law(TABLE, scenario, hold), scenario, hold=hold, sensors=SENSOR_PRESETS["gnss"],
                        seed=4)
    assert record["final_distance_m"] == pytest.approx(expected.final_distance_m, abs=1.0)
    assert record["j_e"] == pytest.approx(expected.j_e, rel=0.02)
