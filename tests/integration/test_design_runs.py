"""homing-design runs long enough to judge (sim_bridge.design): checkpoints, validation rounds, the optimisers."""

from __future__ import annotations

import dataclasses
import json
import sys

import numpy as np
import pytest
from design_checks import (
    EXECUTOR,
    _assert_same,
    _executor_inputs,
    small,
    strip_times,
)

from sim_bridge import design as D
from sim_bridge.eval.executors import (
    DaskExecutor,
    LocalExecutor,
    make_executor,
)

pytest.importorskip("cma", reason="homing-design's default optimiser needs cma (extras 'design' and 'test')")



def test_a_checkpoint_from_python_dash_m_resumes_anywhere(tmp_path):
    """An interrupted python -m sim_bridge.design leaves a checkpoint that homing-design and
    Python load (its state is pickled under sim_bridge.design, not __main__), and back."""
    import signal
    import subprocess
    import time
    checkpoint = tmp_path / "m.ckpt"
    # no early stop (--tol 0, restarts): the run is still going when the signal comes
    args = ["--samples", "4", "--seed", "3", "--initial-radius", "12", "--duration", "250", "--quiet", "--tol", "0",
            "--restarts", "3"]
    # SIGINT back to its default in the child: pytest run as a background job (cmd &) inherits it ignored,
    # and Python then never raises KeyboardInterrupt (the run finished with 0 instead of 130)
    proc = subprocess.Popen([sys.executable, "-m", "sim_bridge.design", *args, "--max-evals", "100000",
                             "--checkpoint", str(checkpoint)], stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not checkpoint.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(60) == 130 and "--resume" in proc.stderr.read()
    proc.stderr.close()
    saved = D.load_checkpoint(checkpoint)
    assert type(saved["current"]) is D.LambdaState and saved["current"].evaluations >= 1
    # and the other way: written here, finished by python -m
    resumed = subprocess.run([sys.executable, "-m", "sim_bridge.design", "--resume", str(checkpoint), "--quiet",
                              "--max-evals", str(saved["current"].evaluations + 22),
                              "--report", str(tmp_path / "r.json")], capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads((tmp_path / "r.json").read_text())["results"][0]["evaluations"] > saved["current"].evaluations


def test_local_processes_equal_in_process():
    thetas, x0, scenario = _executor_inputs()
    expected = EXECUTOR.map_costs(thetas, x0, scenario, -60.0, 60.0)
    assert np.isnan(expected.t_reach_s[2]).any() and not np.isnan(expected.t_reach_s[0]).any()  # NaNs too
    with LocalExecutor(workers=2) as pool:
        _assert_same(pool.map_costs(thetas, x0, scenario, -60.0, 60.0), expected)


def test_dask_local_cluster_equals_local():
    pytest.importorskip("distributed", reason="dask[distributed] not installed (extra 'dask')")
    thetas, x0, scenario = _executor_inputs()
    expected = EXECUTOR.map_costs(thetas, x0, scenario, -60.0, 60.0)
    settings = small(max_evals=34)
    local_run = D.design(dataclasses.replace(settings), EXECUTOR)
    with DaskExecutor(workers=2) as dask:  # a LocalCluster of 2 single-threaded processes
        assert dask.workers == 2
        _assert_same(dask.map_costs(thetas, x0, scenario, -60.0, 60.0), expected)
        dask_run = D.design(dataclasses.replace(settings), dask)
        with make_executor("dask", scheduler=dask.address) as by_address:  # --scheduler ADDRESS
            _assert_same(by_address.map_costs(thetas, x0, scenario, -60.0, 60.0), expected)
    assert strip_times(dask_run) == strip_times(local_run)
