"""The pickup grid (sim_bridge.eval.pickup_grid): the automatic coefficient choice
against every fixed set, by the distance to the recovery point at T_f, under unknown
currents, pickup times from 1.1 to 2x the fastest arrival and batteries from 0.8 to 1.2x
the cheapest fixed set's need.

    python experiments/pickup_grid.py                    # 6 starts x 17 currents x 9 = 918 cases, ~25 min on 2 cores
    python experiments/pickup_grid.py --json grid.json   # and every case's record
    python experiments/pickup_grid.py --quick            # 1 start, 1 current, 1 case (the tests run it)

Exit status 1 if any case ends more than the hold release slack (6 m) farther than the
best fixed set.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from machine import print_run  # noqa: E402

from firmware_py.coefficients import default_table_path, load_table  # noqa: E402
from firmware_py.model.vehicle import load_vehicle  # noqa: E402
from sim_bridge.cli.common import add_executor_arguments  # noqa: E402
from sim_bridge.eval import pickup_grid as G  # noqa: E402
from sim_bridge.eval.executors import make_executor, usable_cores  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()), help="coefficient table (default: B.8)")
    parser.add_argument("--vehicle", default="paper")
    add_executor_arguments(parser)
    parser.add_argument("--quick", action="store_true", help="a tiny grid: 1 start, 1 current, 1 case")
    parser.add_argument("--json", metavar="FILE", help="write every case's record here")
    args = parser.parse_args(argv)
    table, vehicle = load_table(args.coeffs), load_vehicle(args.vehicle)
    if args.quick:
        grid = dict(starts=("B",), fractions=(0.5,), directions=(0.0,), horizon_factors=(1.1,),
                    battery_factors=(0.8,))
    else:
        grid = {}
    started = time.perf_counter()
    cases = G.grid_cases(table, vehicle, **grid)
    with make_executor(args.executor, args.workers or usable_cores(), args.scheduler, args.backend) as executor:
        outcomes = G.run_grid(cases, args.coeffs, vehicle, executor)
        where = executor.describe()
    elapsed = time.perf_counter() - started
    summary = G.summary(outcomes)
    print_run("pickup_grid.py", argv, f"; {len(cases)} cases in {elapsed:.0f} s, {where}")
    print(f"Table {Path(args.coeffs).name} ({len(table.rows)} sets), vehicle {vehicle.name}; hold 3 m / release 6 m")
    print()
    slack = f"{G.SLACK_M:g} m"
    print("| distance at T_f, automatic minus | min | p10 | median | p90 | max | auto closer (> 0.5 m) "
          f"| auto farther (> 0.5 m) | cases beyond the best fixed set + {slack}: this set (auto: {summary['failed']}) |")
    print("|---|---|---|---|---|---|---|---|---|")
    q = summary["auto_minus_best_fixed_m"]
    print(f"| best fixed set (per case) | {q['min']:+.1f} | {q['p10']:+.1f} | {q['median']:+.1f} | {q['p90']:+.1f} "
          f"| {q['max']:+.1f} | | | |")
    for lam, q in summary["auto_minus_fixed_m"].items():
        print(f"| λ {lam} | {q['min']:+.1f} | {q['p10']:+.1f} | {q['median']:+.1f} | {q['p90']:+.1f} | {q['max']:+.1f} "
              f"| {summary['auto_closer_than_fixed'][lam]} | {summary['auto_farther_than_fixed'][lam]} "
              f"| {summary['fixed_failed'][lam]} |")
    print()
    print(f"cases: {summary['cases']}, automatic farther than the best fixed set + {G.SLACK_M:g} m: {summary['failed']}")
    worst = sorted(outcomes, key=lambda o: o.excess_m, reverse=True)[:5]
    print()
    print("| worst cases | current (v_f, to deg) | T_f s | battery kJ | auto m | best fixed m (λ) | sets flown |")
    print("|---|---|---|---|---|---|---|")
    for o in worst:
        c = o.case
        best = min(o.fixed_m, key=o.fixed_m.get)
        print(f"| {c.start} | {c.current_fraction:g} to {c.direction_deg:g} | {c.horizon_s:.0f} | {c.battery_j / 1e3:.1f} "
              f"| {o.auto_m:.1f} | {o.fixed_m[best]:.1f} ({best:g}) | {' '.join(map(str, o.auto_lambdas[:8]))}"
              f"{' ...' if len(o.auto_lambdas) > 8 else ''} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": summary, "cases": [G.record(o) for o in outcomes]},
                                              indent=1) + "\n", encoding="utf-8")
    return 0 if summary["failed"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
