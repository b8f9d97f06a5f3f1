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


def test_a_plan_of_100000_vertices_is_refused_at_once_naming_the_file_and_the_count(tmp_path):
    """It hung homing-eval for minutes (the whole fence's quadratic self-intersection check ran before the
    250-item limit was looked at); the 60 s timeout is the hang detector."""
    import math

    from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic
    n = 100_000
    ring = [list(to_geodetic(200.0 * math.cos(2 * math.pi * k / n), 200.0 * math.sin(2 * math.pi * k / n),
                             DEFAULT_ORIGIN)) for k in range(n)]
    path = tmp_path / "huge.plan"
    path.write_text(json.dumps({"fileType": "Plan", "geoFence": {"version": 2, "polygons": [
        {"version": 1, "inclusion": False, "polygon": ring}]}}))
    proc = homing_eval("--x0", "A", "--duration", "10", "--plan", str(path))
    assert proc.returncode == 2
    line = proc.stderr.strip().splitlines()[-1]
    assert str(path) in line and "100000 fence items" in line and "250" in line


def test_a_plan_with_an_integer_of_5000_digits_names_the_file_and_the_field(tmp_path):
    path = tmp_path / "long.plan"
    path.write_text('{"fileType": "Plan", "geoFence": {"version": 2, "circles": [{"version": 1, "inclusion": false, '
                    '"circle": {"center": [38.69, -9.22], "radius": ' + "9" * 5000 + '}}]}}')
    proc = homing_eval("--x0", "A", "--duration", "10", "--plan", str(path))
    assert proc.returncode == 2
    line = proc.stderr.strip().splitlines()[-1]
    assert str(path) in line and "geoFence.circles[0].circle.radius" in line and "5000 digits" in line
