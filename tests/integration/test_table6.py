"""scripts/table6.py: the paper's Table 6 (DSOR simulation) beside the paper and dsor vehicles."""

from __future__ import annotations

import importlib.util
import statistics

from repo import ROOT

from firmware_py.model.vehicle import load_vehicle

SCRIPT = ROOT / "scripts" / "table6.py"
spec = importlib.util.spec_from_file_location("table6", SCRIPT)
table6 = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table6)


def test_the_dsor_vehicle_is_within_8_percent_in_time_and_3_percent_in_energy_where_it_arrives():
    times, energies, never = table6.errors(table6.cells(load_vehicle("dsor"), 1.5))
    assert statistics.mean(times) < 0.08 and statistics.mean(abs(e) for e in energies) < 0.03
    assert never == 3  # the lambda = 0.95 set never gets within 1.5 m through the 8.6 % dead zone (A, B, C)
    paper_times, _, _ = table6.errors(table6.cells(load_vehicle("paper"), 1.5))
    assert statistics.mean(paper_times) > 0.15  # the gap the dsor values close: ~17 % slower than Table 6
