"""The run folder (sim_bridge.sitl.runlog): CSV and plot."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sim_bridge.sitl import runlog

# --- run folder -------------------------------------------------------------------

def test_run_folder_csv_and_plot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    first = runlog.make_run_dir(None, "chi 0w/x")
    second = runlog.make_run_dir(None, "chi 0w/x")
    assert first != second and first.parent == Path("runs") and "chi_0w_x" in first.name
    rows = [runlog.Row(t_s=0.1 * i, x_m=10.0 - 0.01 * i, y_m=0.0, psi_rad=0.3 * i, u_mps=0.1, v_mps=0.0,
                       r_radps=0.0, a_port=30.0, a_stbd=0.0, power_w=40.0, cmd_port=30.0, cmd_stbd=0.0,
                       distance_m=10.0 - 0.01 * i, energy_used_j=4.0 * i, battery_pct=100.0, current_n_mps=0.0,
                       current_e_mps=-0.05, reply=1)
            for i in range(50)]
    runlog.write_csv(first / "states.csv", rows)
    back = runlog.read_csv(first / "states.csv")
    header = list(back[0])
    assert len(back) == 50 and len(header) == len(runlog.CSV_COLUMNS)
    units = ("_s", "_m", "_rad", "_mps", "_radps", "_pct", "_w", "_j", "_flag")
    assert all(name.endswith(units) for name in header), header  # every column says its unit
    assert back[10]["x_m"] == pytest.approx(9.9) and back[10]["reply_flag"] == 1.0
    assert back[10]["a_port_pct"] == 30.0 and back[10]["cmd_port_pct"] == 30.0
    assert all(-math.pi <= r["psi_rad"] <= math.pi for r in back)  # wrapped (the rows go to 14.7 rad)
    assert back[49]["psi_rad"] == pytest.approx(math.remainder(14.7, 2 * math.pi))
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure
    labels = []
    save = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda fig, *a, **k: (labels.extend(ax.get_ylabel() for ax in fig.axes),
                                                                   save(fig, *a, **k))[1])
    png = runlog.plot_run(first / "p.png", rows, (0.0, 0.0), 1.5, "t")
    assert png and Path(png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "thruster command (% of full thrust)" in labels


def test_the_plot_draws_keep_out_zones_filled_and_keep_in_zones_outlined(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from firmware_py.fence import CircleZone, Fence, PolygonZone
    rows = [runlog.Row(t_s=0.1 * i, x_m=30.0 - 0.1 * i, y_m=0.0, psi_rad=3.1, u_mps=0.1, v_mps=0.0, r_radps=0.0,
                       a_port=30.0, a_stbd=0.0, power_w=40.0, cmd_port=30.0, cmd_stbd=0.0, distance_m=30.0 - 0.1 * i,
                       energy_used_j=4.0 * i, battery_pct=100.0, current_n_mps=0.0, current_e_mps=0.0, reply=1)
            for i in range(50)]
    zones = Fence((PolygonZone(((17.0, -3.0), (17.0, 3.0), (23.0, 3.0), (23.0, -3.0)), False),),
                  (CircleZone((0.0, 0.0), 80.0, True),))
    patches = []
    save = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda fig, *a, **k: (patches.extend(fig.axes[0].patches),
                                                                   save(fig, *a, **k))[1])
    png = runlog.plot_run(tmp_path / "p.png", rows, (0.0, 0.0), 1.5, "t", zones)
    assert png and Path(png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    keep_out = [p for p in patches if p.get_label() == "keep-out zone"]
    keep_in = [p for p in patches if p.get_label() == "keep-in zone"]
    assert len(keep_out) == 1 and keep_out[0].get_fill() and keep_out[0].get_hatch()
    assert len(keep_in) == 1 and not keep_in[0].get_fill()
    # drawn east right, north up: the square's corners as (y, x)
    assert sorted(map(tuple, keep_out[0].get_xy()[:4].tolist())) == [(-3.0, 17.0), (-3.0, 23.0), (3.0, 17.0), (3.0, 23.0)]
