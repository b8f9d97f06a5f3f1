"""Every coefficient table shipped in coeffs/ is one the service can fly: it loads with
the service's loader, each designed row says where it came from and reproduces the
worst case its provenance claims, and each row flown by the scalar closed loop (the
law code the controller runs) brings the vehicle home from the paper's worst start."""

from __future__ import annotations

import numpy as np
import pytest

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import load_vehicle
from firmware_py.side import Side
from sim_bridge.design import monte_carlo_sample, validation_round_seed
from sim_bridge.eval.batch import evaluate_table_row
from sim_bridge.eval.evaluator import simulate

TABLES = sorted(coeffs.DIRECTORY.glob("*.yaml"))
DESIGNED = [p for p in TABLES if p.name.startswith("designed_")]


def test_the_shipped_tables_are_the_paper_and_designed_ones():
    assert coeffs.PAPER_TABLE in TABLES and DESIGNED


def designed_world(table) -> dict:
    """The vehicle and current a table was designed for (the paper's: Table 2, still water)."""
    record = table.scenario
    return {"params": load_vehicle(record.get("vehicle", "paper")).params,
            "actuator": load_vehicle(record.get("vehicle", "paper")).actuator,
            "vehicle": record.get("vehicle", "paper"), "current": tuple(record.get("current_mps", (0.0, 0.0)))}


@pytest.mark.slow
@pytest.mark.parametrize("path", TABLES, ids=lambda p: p.name)
def test_every_row_reaches_home_from_chi0w_in_the_scalar_loop(path):
    table = load_table(path)
    side = table.scenario.get("failed_side", Side.STARBOARD)
    scenario = Scenario(reach_radius=3.0, failed_side=side, **designed_world(table))
    for row in table.rows:
        result = simulate(table.law(row.lam, failed_side=side), scenario, row.lam)  # the extended law's too
        assert result.t_reach_s is not None and result.t_reach_s < scenario.duration, (path.name, row.lam)
        # and remains there (15) where the table promises it: the paper's, and designs with --final-radius
        final_radius = 3.0 if path == coeffs.PAPER_TABLE else table.scenario.get("final_radius_m")
        if final_radius is not None:
            assert result.final_distance_m < final_radius, (path.name, row.lam)


@pytest.mark.slow
@pytest.mark.parametrize("path", DESIGNED, ids=lambda p: p.name)
def test_designed_rows_carry_provenance_that_reproduces(path):
    table = load_table(path)
    scenario_record = table.scenario
    scenario = Scenario(duration=scenario_record["horizon_s"], dt=scenario_record["dt_s"],
                        reach_radius=scenario_record["arrival_radius_m"], failed_side=scenario_record["failed_side"],
                        **designed_world(table))
    current = scenario.current
    sample = monte_carlo_sample(table.provenance["sample"]["size"], table.provenance["sample"]["seed"],
                                table.provenance["sample"]["initial_radius_m"], current=current)
    for row in table.rows:
        prov = row.extra["provenance"]
        for key in ("lambda", "seed", "sample_size", "optimiser", "worst_case_j_tot_std", "date", "scenario"):
            assert key in prov, (path.name, row.lam, key)
        assert prov["lambda"] == row.lam and prov["start"]["kind"] in ("cold", "warm", "chained")
        starts = sample
        if "validation" in prov:  # the design sample grew by these starts of the validation sample
            v = prov["validation"]
            radius = table.provenance["sample"]["initial_radius_m"]
            starts = np.concatenate([sample, [monte_carlo_sample(v["size"], validation_round_seed(v["seed"], i),
                                                                 radius, current=current)[k] for i, k in v["added"]]])
            assert len(v["added"]) == v["starts_added"]
        assert prov["sample_size"] == len(starts)
        costs = evaluate_table_row(starts, table, row.lam, scenario)
        worst = float(np.max(costs.j_tot_std(row.lam)))
        assert worst == pytest.approx(prov["worst_case_j_tot_std"], abs=1e-6), (path.name, row.lam)
        assert not np.isnan(costs.t_reach_s).any()
        bound = prov["scenario"].get("latest_arrival_s") or scenario.duration
        assert np.max(costs.t_reach_s) <= bound
