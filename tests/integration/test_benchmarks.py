"""Every script in benchmarks/ (the speed benchmarks) and experiments/ (the studies) runs to its
table in a short form, so none can rot unseen (a renamed function, a changed record, a machine.py
change). The figures are not judged here: at these sizes a target may be missed (exit 1); a crash
may not."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from repo import ROOT

FOLDERS = (ROOT / "benchmarks", ROOT / "experiments")

#: script -> the arguments of its short run (seconds each on the CI machine).
SMOKE = {
    "bench_foundation.py": ["--quick", "--trajectories", "256", "--duration", "10", "--repeats", "1"],
    "bench_sitl.py": ["--runs", "1", "--duration", "100", "--load", "1", "--parallel"],
    "bench_controller.py": ["--duration", "3", "--steps", "300", "--sched", "other"],
    "bench_fence.py": ["--steps", "1000", "--duration", "3", "--upload-s", "4", "--acks", "3"],
    "bench_route.py": ["--searches", "1", "--slices", "50", "--duration", "3", "--upload-s", "4"],
    "route_margin.py": ["--quick"],
    "obstacle_study.py": ["--quick", "--workers", "2", "--policy", "1"],
    "faults_sitl.py": ["--smoke"],
    "fuzz_service.py": ["--examples", "10", "--seconds", "2", "--rate", "500", "--no-sweep"],
    "load_service.py": ["--duration", "3", "--rate", "1000"],
    "accepted_flood.py": ["--duration", "2", "--scale", "0.1"],
    "bench_design.py": ["throughput", "--quick"],
    "design_runs.py": ["grid", "--radii", "2", "--headings", "4", "--lambdas", "0.5"],
    "sea_world.py": ["--smoke"],
    "pickup_grid.py": ["--quick", "--workers", "2"],
    "mpc_table4.py": ["--starts", "C", "--lambdas", "0.5", "--laws", "fourier", "mpc best", "extended", "--duration",
                      "30", "--workers", "2"],
    "law_family_bound.py": ["--evals", "60", "--lambdas", "0.5", "--shapes", "paper", "rate+surge+hold", "--restarts",
                            "0", "--seed-table", "seed.yaml"],
}
HELPERS = {"machine.py"}  # imported by the scripts, not run


def script_path(name: str) -> Path:
    return next(folder / name for folder in FOLDERS if (folder / name).exists())


def test_every_benchmark_and_study_has_a_short_run():
    scripts = {path.name for folder in FOLDERS for path in folder.glob("*.py")} - HELPERS
    assert scripts == set(SMOKE)


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(SMOKE))
def test_benchmark_runs_to_its_table(script, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, str(script_path(script)), *SMOKE[script]], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path, env=env)
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    assert proc.returncode in (0, 1), proc.stderr[-3000:]
    assert "Machine:" in proc.stdout and "|---" in proc.stdout, proc.stdout[-3000:]
