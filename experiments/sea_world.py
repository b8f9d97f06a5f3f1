"""The shipped coefficient tables in the sea world: the `dsor` vehicle
(DSOR-ISR's published model and thrusters), navigation sensors, and a current with slow
Gauss-Markov variation, flown by the controller's own estimator (the in-process closed
loop, sim_bridge.eval.evaluator.simulate with sensors) over a grid of starts.

    python experiments/sea_world.py                     # 4 radii x 8 bearings x 8 headings, ~3 min on 2 cores
    python experiments/sea_world.py --sensors acoustic --current 0.0596
    python experiments/sea_world.py --smoke             # a handful of starts (the tests run it)

A current breaks the problem's symmetry under rotation, so the grid covers the start's
bearing from the point as well as its distance and heading. For each table and lambda:
the worst and mean J_Tot(std), how many starts get within 3 m before T_f, the longest
time to 3 m, and how many are within 3 m at T_f; the same grid in the paper's world
(paper vehicle, ideal sensors, still water) beside it.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from machine import print_run  # noqa: E402

from firmware_py.coefficients import load_table  # noqa: E402
from firmware_py.model.plant import Scenario  # noqa: E402
from firmware_py.model.vehicle import load_vehicle  # noqa: E402
from sim_bridge.cli.common import add_executor_arguments  # noqa: E402
from sim_bridge.eval.evaluator import simulate  # noqa: E402
from sim_bridge.eval.executors import make_executor, usable_cores  # noqa: E402
from sim_bridge.world.sea_current import CurrentVariation  # noqa: E402
from sim_bridge.world.sensors import SENSOR_PRESETS  # noqa: E402

TABLES = ("table_b8.yaml", "designed_cmaes_n5.yaml", "designed_cmaes_n5_validated.yaml", "designed_cmaes_n5_dsor.yaml")
LAMBDAS = (0.05, 0.50, 0.95)
ARRIVAL_M = 3.0
V_F = 0.0662  # m/s, the paper's v_f (Section 4.4.2)


def grid(radii: int, bearings: int, headings: int) -> list[tuple[float, ...]]:
    starts = []
    for i in range(radii):
        r = 100.0 * (i + 1) / radii
        for j in range(bearings):
            b = 2.0 * math.pi * j / bearings
            for k in range(headings):
                starts.append((r * math.cos(b), r * math.sin(b), 2.0 * math.pi * k / headings, 0.0, 0.0, 0.0))
    return starts


def fly(job: tuple) -> tuple:
    """(table, lambda, world) -> one start's (J_Tot(std), time to 3 m or None, final distance)."""
    table_path, lam, x0, world, seed = job
    table = load_table(table_path)
    law = table.law(lam)
    if world["sea"]:
        vehicle = load_vehicle(world["vehicle"])
        variation = CurrentVariation(world["current_sigma"], math.radians(world["current_sigma_deg"]),
                                     world["current_tau"], seed)
        scenario = Scenario.for_vehicle(vehicle, x0=x0, reach_radius=ARRIVAL_M, current=(0.0, -world["current"]),
                                        current_variation=variation)
        result = simulate(law, scenario, lam, sensors=SENSOR_PRESETS[world["sensors"]], seed=seed)
    else:
        result = simulate(law, Scenario(x0=x0, reach_radius=ARRIVAL_M), lam)
    return table_path, lam, world["sea"], result.j_tot_std, result.t_reach_s, result.final_distance_m


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--radii", type=int, default=4)
    parser.add_argument("--bearings", type=int, default=8)
    parser.add_argument("--headings", type=int, default=8)
    parser.add_argument("--vehicle", default="dsor")
    parser.add_argument("--sensors", default="gnss", choices=tuple(SENSOR_PRESETS))
    parser.add_argument("--current", type=float, default=0.5 * V_F, help="mean current toward -Y, m/s (0.5 v_f)")
    parser.add_argument("--current-sigma", type=float, default=0.005, help="m/s of Gauss-Markov magnitude")
    parser.add_argument("--current-sigma-deg", type=float, default=15.0)
    parser.add_argument("--current-tau", type=float, default=300.0, help="s")
    add_executor_arguments(parser)
    parser.add_argument("--tables", nargs="+", default=list(TABLES), metavar="FILE",
                        help="coefficient tables: names in coeffs/ or paths (default: the shipped ones)")
    parser.add_argument("--smoke", action="store_true", help="2 radii x 2 bearings x 1 heading, one table")
    args = parser.parse_args(argv)
    if args.smoke:
        args.radii, args.bearings, args.headings = 2, 2, 1
    tables = args.tables[:1] if args.smoke else args.tables
    starts = grid(args.radii, args.bearings, args.headings)
    sea = {"sea": True, "vehicle": args.vehicle, "sensors": args.sensors, "current": args.current,
           "current_sigma": args.current_sigma, "current_sigma_deg": args.current_sigma_deg,
           "current_tau": args.current_tau}
    paper = {"sea": False}
    paths = {t: t if Path(t).exists() else str(ROOT / "coeffs" / t) for t in tables}
    rows = {t: [lam for lam in LAMBDAS if lam in load_table(paths[t]).lambdas] for t in tables}  # the rows it has
    jobs = [(paths[t], lam, x0, world, seed) for t in tables for lam in rows[t]
            for world in (sea, paper) for seed, x0 in enumerate(starts)]
    t0 = time.perf_counter()
    with make_executor(args.executor, args.workers or usable_cores(), args.scheduler, args.backend) as executor:
        results = executor.map(fly, jobs)
        where = executor.describe()
    wall = time.perf_counter() - t0
    print_run("sea_world.py", argv, f"; {wall:.0f} s wall, {len(jobs)} missions, {where}")
    print(f"Sea world: vehicle {args.vehicle}, sensors {args.sensors}, current {args.current * 100:.2f} cm/s toward -Y "
          f"(sigma {args.current_sigma * 100:.1f} cm/s, {args.current_sigma_deg:g} deg, tau {args.current_tau:g} s); "
          f"grid {args.radii} radii x {args.bearings} bearings x {args.headings} headings = {len(starts)} starts, "
          f"T_f 1600 s, arrival {ARRIVAL_M:g} m. Paper world: paper vehicle, ideal sensors, still water.\n")
    print("| table | lambda | worst J_Tot(std), sea / paper | mean, sea / paper | reach 3 m before T_f, sea / paper | "
          "longest time to 3 m (s), sea / paper | within 3 m at T_f, sea / paper |")
    print("|---|---|---|---|---|---|---|")
    for table in tables:
        for lam in rows[table]:
            cells = {}
            for world in (True, False):
                mine = [r for r in results if Path(r[0]).name == Path(table).name and r[1] == lam and r[2] is world]
                tot = [r[3] for r in mine]
                reach = [r[4] for r in mine if r[4] is not None]
                cells[world] = (max(tot), statistics.fmean(tot), len(reach), len(mine),
                                max(reach) if reach else None, sum(r[5] < ARRIVAL_M for r in mine))
            s, p = cells[True], cells[False]
            longest = " / ".join("-" if c[4] is None else f"{c[4]:.0f}" for c in (s, p))
            print(f"| {Path(table).name} | {lam:.2f} | {s[0]:.5f} / {p[0]:.5f} | {s[1]:.5f} / {p[1]:.5f} | "
                  f"{s[2]} / {p[2]} of {s[3]} | {longest} | {s[5]} / {p[5]} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
