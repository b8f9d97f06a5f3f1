"""Faults, bounded for CI: homing-sitl with the real controller, lockstep,
on a short scenario (15,-10 -> 0,0, 300 s, lambda 0.05; it reaches 1.5 m at ~177 s), under
30 % packet loss in each direction, 200 ms extra delay each way, a 5 s navigation dropout,
the controller killed (SIGKILL) and restarted mid-run (port thruster failed, so the failed
side must survive), and the ground station gone. Each must reach the arrival radius with no
unsafe command and no crash; the restart must keep the parameters and resume armed.
Also: the SITL's safety monitor itself, and atomic persistence under SIGKILL mid-write.
The full study (chi0w, 1600 s, more runs): experiments/faults_sitl.py.
"""

from __future__ import annotations

import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from firmware_py import params as params_mod
from sim_bridge.sitl.safety_monitor import SafetyMonitor

pytestmark = pytest.mark.sitl

from repo import ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
SHORT = ("--x0", "15,-10,1.0", "--duration", "300", "--lambda", "0.05")


def sitl(tmp_path: Path, name: str, *args: str) -> dict:
    proc = subprocess.run([sys.executable, "-m", "sim_bridge", "--spawn-controller", *SHORT, *args, "--run-dir",
                           str(tmp_path / name), "--no-plot", "--quiet", "--json"],
                          capture_output=True, text=True, timeout=120, env=ENV, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    return sitl(tmp_path_factory.mktemp("clean"), "run")


FAULTS = {
    "loss-30-both": ("--loss-up", "0.3", "--loss-down", "0.3", "--seed", "3"),
    "delay-200ms": ("--delay", "0.2"),
    "nav-dropout-5s": ("--nav-dropout", "90,5"),
    "kill-restart": ("--kill-controller", "90,2", "--reply-timeout", "0.05", "--failed-side", "port",
                     "--x0", "15,10,-1.0"),
    "gcs-gone": ("--gcs-loss", "30"),
}


@pytest.mark.parametrize("fault", list(FAULTS))
def test_fault_still_reaches_the_point_safely(tmp_path, clean, fault):
    r = sitl(tmp_path, fault, *FAULTS[fault])
    assert clean["t_reach_s"] is not None and clean["unsafe_commands"] == 0
    assert r["completed"] and r["t_reach_s"] is not None, r
    assert r["t_reach_s"] <= clean["t_reach_s"] + 60.0, (r["t_reach_s"], clean["t_reach_s"])
    assert r["energy_to_reach_j"] <= 1.25 * clean["energy_to_reach_j"]
    assert r["unsafe_commands"] == 0, r["first_unsafe"]
    assert r["commands_checked"] >= 0.5 * r["steps"]  # the monitor saw the commands
    assert r["controller_crashes"] == 0
    if fault == "loss-30-both":
        assert r["lost_up"] > 0.25 * r["steps"] and r["lost_down"] > 0.15 * r["steps"]
    if fault == "nav-dropout-5s":
        assert r["watchdog_steps"] >= 40  # no navigation, no command: the driver cut the thrust
    if fault == "kill-restart":
        assert r["controller_restarts"] == 1 and r["controller_killed_at_s"] == pytest.approx(90.0)
        assert r["replies_missed"] >= 20  # down for 2 s of simulated time
        assert r["params_after_restart_match"] is True  # lambda, failed side, recovery point, radius ...
        assert r["resumed_after_restart"] is True
        rows = (Path(r["run_dir"]) / "states.csv").read_text().splitlines()
        header = rows[0].split(",")
        port = header.index("a_port_pct")
        assert all(float(line.split(",")[port]) == 0.0 for line in rows[1:])  # the failed side, before and after
    if fault == "gcs-gone":
        assert r["gcs_lost_at_s"] == pytest.approx(30.0)


def test_safety_monitor_flags_each_unsafe_command():
    m = SafetyMonitor("starboard", -60.0, 60.0)  # port (channel 0) works
    z = [0.0] * 16
    assert m.check(0.0, [0.6] + z[1:], 128)
    assert m.check(0.0, z, 0)  # zero is always safe, armed or not
    assert not m.check(1.0, [math.nan] + z[1:], 128)
    assert not m.check(2.0, [0.61] + z[1:], 128)
    assert not m.check(3.0, [0.3, 0.1] + z[2:], 128)
    assert not m.check(4.0, [0.3] + z[1:15] + [0.2], 128)
    assert not m.check(5.0, [0.3] + z[1:], 0)
    assert not m.check(6.0, [0.3] + z[1:], 128, stale=True)
    assert m.unsafe == 6 and m.commands == 8
    assert m.reasons == {"non-finite": 1, "outside the saturation": 1, "failed thruster or another channel": 2,
                         "non-zero while disarmed": 1, "non-zero without navigation": 1}
    assert m.first[0] == 1.0
    port_failed = SafetyMonitor("port")
    assert port_failed.check(0.0, [0.0, -0.5] + z[2:], 128) and not port_failed.check(0.0, [0.5] + z[1:], 128)


WRITER = """
import itertools, sys
from firmware_py import params
from firmware_py.service.param_registry import registry
store = params.ParamStore(registry())
print("ready", flush=True)
for i in itertools.count(int(sys.argv[2])):
    store.update({"FTC_HOME_X": 1000.0 + i, "FTC_HOME_Y": -1000.0 - i, "FTC_FAIL_SIDE": 2 if i % 2 else 1})
    params.save(store, sys.argv[1])
"""


def test_a_crash_while_writing_the_parameters_loses_nothing(tmp_path):
    """SIGKILL a process that rewrites the parameter file as fast as it can, 15 times at random
    moments: the file is always one complete version (recovery point and failed side together)."""
    path = tmp_path / "params.yaml"
    rng = random.Random(7)
    seen = set()
    for run in range(15):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path), str(run * 10_000)],
                                stdout=subprocess.PIPE, env=ENV, cwd=ROOT)
        assert proc.stdout.readline() == b"ready\n"
        time.sleep(rng.uniform(0.005, 0.05))
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        proc.stdout.close()
        values = params_mod.read_file(path)
        if values is None:  # killed before the first rename: no file, the defaults apply
            continue
        x = values["FTC_HOME_X"]
        i = int(x - 1000.0)
        assert values["FTC_HOME_Y"] == -x
        assert values.get("FTC_FAIL_SIDE", 1) == (2 if i % 2 else 1)
        seen.add(i // 10_000)
    assert len(seen) >= 10  # most kills came after the run had written (and was rewriting) the file
    # what the kills left beside it is what the service removes at start, and nothing else
    left = {p.name for p in tmp_path.iterdir()} - {"params.yaml"}
    removed = {p.name for p in params_mod.remove_stale_temporaries(path)}
    assert removed == left and sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml"]
