"""homing-eval, run as a real process."""

import json
import subprocess
import sys

import pytest


def homing_eval(*args):
    return subprocess.run([sys.executable, "-m", "sim_bridge.cli.eval", *args], capture_output=True, text=True,
                          timeout=60)


def test_json_output_has_the_contract_keys():
    proc = homing_eval("--x0", "70.26,70.26,5.14", "--lambda", "0.05", "--json")
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    for key in ("j_ise", "j_e", "j_ise_std", "j_e_std", "j_tot_std", "t_reach_s", "final_distance_m"):
        assert key in record
    assert record["j_ise"] == pytest.approx(3.7879e6, rel=3e-3)
    assert record["t_reach_s"] == pytest.approx(1108.8, rel=0.01)


def test_options_change_the_run():
    base = json.loads(homing_eval("--x0", "A", "--duration", "200", "--json").stdout)
    port = json.loads(homing_eval("--x0", "A", "--duration", "200", "--failed-side", "port", "--json").stdout)
    current = json.loads(homing_eval("--x0", "A", "--duration", "200", "--current", "0,-0.0596", "--json").stdout)
    target = json.loads(homing_eval("--x0", "A", "--duration", "200", "--target", "-80,-20", "--json").stdout)
    ref = json.loads(homing_eval("--x0", "A", "--duration", "200", "--law", "reference", "--json").stdout)
    assert len({r["j_ise"] for r in (base, port, current, target, ref)}) == 5
    assert target["t_reach_s"] is not None and base["t_reach_s"] is None
    assert ref["j_tot_std"] is None and ref["law"] == "reference"


def test_human_readable_table():
    proc = homing_eval("--x0", "chi0w", "--lambda", "0.95")
    assert proc.returncode == 0
    assert "J_ISE" in proc.stdout and "time to reach" in proc.stdout and "min" in proc.stdout


@pytest.mark.parametrize("args, fragment", [
    (["--x0", "1,2"], "--x0"),
    (["--x0", "chi0w", "--dt", "0"], "--dt"),
    (["--x0", "chi0w", "--lambda", "0.33"], "lambda=0.33"),
    (["--x0", "chi0w", "--coeffs", "/no/such/file.yaml"], "/no/such/file.yaml"),
    (["--x0", "chi0w", "--failed-side", "bow"], "--failed-side"),
    (["--x0", "chi0w", "--current", "nan,0"], "--current"),
    ([], "--x0"),
])
def test_bad_arguments_exit_2_with_one_line(args, fragment):
    proc = homing_eval(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0]
