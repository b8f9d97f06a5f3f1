"""homing-envelope: the table of time and energy to reach under current,
its polar plot and JSON, through the design tool's executor."""

from __future__ import annotations

import json
import math

import pytest

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import PAPER
from sim_bridge.cli import envelope as EC
from sim_bridge.eval import envelope as E
from sim_bridge.eval.batch import numba_available
from sim_bridge.eval.evaluator import simulate
from sim_bridge.eval.executors import LocalExecutor
from sim_bridge.eval.predictions import V_F

TABLE = load_table(default_table_path())
#: numba where it is installed (the kernels are tested equal in test_batch): 30x less CPU than numpy here
BACKEND = "numba" if numba_available() else "numpy"


def test_the_envelope_is_the_closed_loop_under_each_current():
    with LocalExecutor(backend=BACKEND) as executor:
        result = E.envelope(TABLE, PAPER, (0.5,), (25.0,), (0.9,), 4, 2, 3000.0, 3.0, executor)
    cells = {(c["current_fraction"], c["direction_deg"]): c for c in result["cells"]}
    assert set(cells) == {(0.0, 0.0), (0.9, 0.0), (0.9, 90.0), (0.9, 180.0), (0.9, 270.0)}
    following, head = cells[(0.9, 0.0)]["time_s"], cells[(0.9, 180.0)]["time_s"]
    assert following < cells[(0.0, 0.0)]["time_s"] < head
    # One cell by the scalar closed loop: the vehicle 25 m north of the point (line of sight south),
    # a head current flows north; the worst of the two headings (0 and pi).
    row = TABLE.row(0.5)
    times = []
    for psi in (0.0, math.pi):
        scenario = Scenario(x0=(25.0, 0.0, psi, 0.0, 0.0, 0.0), duration=3000.0, reach_radius=3.0,
                            current=(0.9 * V_F, 0.0))
        times.append(simulate(FourierLaw(row.theta, TABLE.lower, TABLE.upper), scenario).t_reach_s)
    assert head == pytest.approx(max(times), abs=0.11)


def test_the_command_prints_the_table_draws_the_plot_and_writes_json(tmp_path, capsys):
    out = tmp_path / "env.json"
    assert EC.main(["--lambdas", "0.05,0.95", "--distances", "20", "--currents", "0.9", "--directions", "4",
                   "--headings", "2", "--horizon", "600", "--plot", str(tmp_path / "env.png"),
                   "--json", str(out), "--backend", BACKEND]) == 0
    text = capsys.readouterr().out
    assert "| 0.05 | 0.9 v_f |" in text and "| 0.95 | still |" in text and "180°" in text
    cells = json.loads(out.read_text())["cells"]
    assert len(cells) == 2 * (1 + 4)
    pytest.importorskip("matplotlib")
    assert (tmp_path / "env.png").stat().st_size > 10_000


def test_bad_input_is_one_line_naming_it(capsys):
    with pytest.raises(SystemExit) as exit_:
        EC.main(["--lambdas", "0.33"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "0.33" in err
    with pytest.raises(SystemExit):
        EC.main(["--currents", "-1"])
    assert "--currents" in capsys.readouterr().err
