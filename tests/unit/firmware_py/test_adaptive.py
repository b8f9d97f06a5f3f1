"""The battery-driven law in closed loop (in-process; the SITL test over UDP is separate)."""

import json
import subprocess
import sys

import pytest

from coeffs import PAPER_TABLE
from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import load_table, parse_table
from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.model.paper import CHI_0W
from firmware_py.model.plant import Scenario
from firmware_py.policy import PolicySettings
from sim_bridge.eval.evaluator import simulate

TABLE = load_table(PAPER_TABLE)
LOW = Scenario(x0=CHI_0W, battery_energy_j=46_000.0, reach_radius=3.0)
MID = Scenario(x0=CHI_0W, battery_energy_j=50_000.0, reach_radius=3.0)  # the policy changes sets on the way


def test_fixed_fast_set_runs_the_battery_out_on_46_kj():
    result = simulate(FourierLaw(TABLE.row(0.05).theta), LOW)
    assert result.battery_exhausted_s is not None and result.battery_exhausted_s < 1600.0


def test_auto_reaches_keeps_energy_and_is_no_slower_than_the_economical_set():
    auto = AdaptiveFourierLaw(TABLE, "starboard")
    result = simulate(auto, LOW, hold=HoldGate(3.0, 6.0))
    economical = simulate(FourierLaw(TABLE.row(0.95).theta), LOW)
    assert result.battery_exhausted_s is None and result.energy_left_j > 0.0
    assert result.t_reach_s is not None and result.t_reach_s <= economical.t_reach_s
    decision = auto.last_decision  # with the reserve nothing fits, but it expects to be there at T_f
    assert decision.fits is False and decision.predicted_final_m == 0.0


def test_ample_energy_keeps_the_fastest_set_all_the_way():
    auto = AdaptiveFourierLaw(TABLE, "starboard")
    fixed = simulate(FourierLaw(TABLE.row(0.05).theta), Scenario(x0=CHI_0W, battery_energy_j=80_000.0))
    result = simulate(auto, Scenario(x0=CHI_0W, battery_energy_j=80_000.0))
    assert auto.changes == [(0.0, 0.05)]
    assert result.j_ise == pytest.approx(fixed.j_ise, rel=1e-12)  # the very same run


def largest_step_after_changes(blend_s):
    auto = AdaptiveFourierLaw(TABLE, "starboard", PolicySettings(blend_s=blend_s, min_dwell_s=0.0))
    rows = simulate(auto, MID, record=True).trajectory
    changes = [t for t, _ in auto.changes if 0.0 < t < 1590.0]  # mid-mission changes
    assert changes
    return max(abs(rows[i + 1][7] - rows[i][7])
               for t in changes for i in range(int(round(t / 0.1)) - 1, int(round(t / 0.1)) + 60))


def test_changes_never_step_the_command():
    blended, abrupt = largest_step_after_changes(5.0), largest_step_after_changes(0.0)
    assert abrupt > 2.0  # switching theta outright jumps the command...
    assert blended < abrupt / 10  # ...the blend spreads it over 5 s


def test_auto_needs_predictions():
    document = {"schema": "homing-coefficients/1", "provenance": {"x": 1}, "series_order": 1,
                "angle_convention": "bearing_from_recovery_point", "saturation": {"lower": -60, "upper": 60},
                "rows": [{"lambda": 0.5, "theta": [100.0, 20.0, -10.0]}]}
    with pytest.raises(ValueError, match="prediction"):
        AdaptiveFourierLaw(parse_table(document, "t.yaml"), "starboard")


def test_homing_eval_lambda_auto_json():
    proc = subprocess.run([sys.executable, "-m", "sim_bridge.cli.eval", "--x0", "chi0w", "--lambda", "auto",
                           "--battery-energy", "48000", "--reach-radius", "3", "--hold-release", "6", "--json"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    assert record["lambda"] == "auto" and record["battery_exhausted_s"] is None and record["energy_left_j"] > 0
    assert record["lambda_changes"] and record["lambda_final"] in TABLE.lambdas
