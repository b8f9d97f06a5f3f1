"""The avoidance study (sim_bridge.eval.obstacle_study): does any trajectory enter a zone? Four
scenes (a pier across the line, the point inside a breakwater with a 30 m opening, five moored boats,
a bending 40 m channel), both vehicles, currents of 0, 0.5 v_f from 8 directions and 0.9 v_f from 4,
ideal and acoustic navigation; every start flown with the planner and its margin, the same planner
with no margin, the straight line, and in open water.

    python experiments/obstacle_study.py --starts 3                 # 4 x 2 x 13 x 2 x 3 = 624 starts (x4 flights)
    python experiments/obstacle_study.py --starts 3 --json s.json   # and every flight's record
    python experiments/obstacle_study.py --quick                    # 1 scene, 1 start, still water (the tests)
    python experiments/obstacle_study.py --policy 96 --starts 0     # only the battery policy's seeded subset
    python experiments/obstacle_study.py --policy 96 --starts 0 --policy-xcur-k 0   # ... taking any set round a fence

Exit status 1 if the planner with its margin (with or without the battery policy) collides with energy
left where the same start arrives in open water.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from machine import print_run  # noqa: E402

from firmware_py.avoidance import PARAMS  # noqa: E402
from firmware_py.coefficients import default_table_path  # noqa: E402
from firmware_py.policy import PolicySettings  # noqa: E402
from sim_bridge.cli.common import add_executor_arguments  # noqa: E402
from sim_bridge.eval import obstacle_study as S  # noqa: E402
from sim_bridge.eval.executors import make_executor, usable_cores  # noqa: E402

DEFAULTS = {d.name: d.default for d in PARAMS}


def draw_scenes(path, seed: int = 1, start: int = 0) -> None:
    """One start of each scene (the paper vehicle, still water, ideal navigation): the zones, the route
    flown and the straight line's track, as a PNG at ``path`` (needs matplotlib, the ``plot`` extra)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from firmware_py.coefficients import default_table_path
    from sim_bridge.sitl.runlog import draw_zones

    figure, axes = plt.subplots(2, 2, figsize=(11, 11))
    for ax, name in zip(axes.flat, S.SCENES):
        case = S.Case(name, "paper", "ideal", (0.0, 0.0), start, seed, str(default_table_path()))
        for planner, colour in (("straight", "tab:red"), ("route", "tab:blue")):
            trace: list = []
            record = S.fly(case, planner, (), trace)
            fence, track, route = trace
            ax.plot([y for _, y in track], [x for x, _ in track], color=colour, linewidth=0.8,
                    label=f"{planner}: {record['collisions']} collision(s), least clearance "
                          f"{record['min_clearance_m']:.1f} m")
            if route is not None:
                ax.plot([y for _, y in route], [x for x, _ in route], color=colour, linestyle=":", linewidth=1.2)
        draw_zones(ax, fence)
        ax.plot([0.0], [0.0], marker="*", color="k", markersize=10)
        ax.set_title(name)
        ax.set_aspect("equal")
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        ax.legend(loc="best", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()))
    parser.add_argument("--starts", type=int, default=3, help="starts per scene, vehicle, sensor and current")
    parser.add_argument("--margin", type=float, default=DEFAULTS["FTC_OA_MARGIN"],
                        help="the planner's FTC_OA_MARGIN (default: the controller's)")
    parser.add_argument("--seed", type=int, default=1)
    add_executor_arguments(parser)
    parser.add_argument("--quick", action="store_true", help="the pier, the paper vehicle, still water, 1 start")
    parser.add_argument("--policy", type=int, default=0, metavar="N",
                        help="and N starts drawn (seeded) from the study's, flown with the battery policy on the route")
    parser.add_argument("--policy-xcur-k", type=float, default=PolicySettings().cross_current_k, metavar="K",
                        help="the battery policy's FTC_POL_XCUR_K (0: any set round a fence, as before it existed)")
    parser.add_argument("--policy-kj", type=float, default=S.POLICY_BATTERY_J / 1000.0, metavar="KJ",
                        help="the battery of the policy's flights (kJ)")
    parser.add_argument("--json", metavar="FILE", help="write every flight's record here")
    parser.add_argument("--pictures", metavar="PNG", help="draw one start of each scene here, and stop")
    args = parser.parse_args(argv)
    if args.pictures:
        draw_scenes(args.pictures, args.seed)
        print(f"wrote {args.pictures}")
        return 0
    if args.quick:
        cases = S.cases(1, args.coeffs, scenes=("pier",), vehicles=("paper",), sensors=("ideal",),
                        currents=((0.0, 0.0),), seed=args.seed)
    else:
        cases = S.cases(args.starts, args.coeffs, seed=args.seed)
    drawn = []
    if args.policy:
        pool = S.cases(max(args.starts, 3), args.coeffs, seed=args.seed)
        drawn = random.Random(f"policy/{args.seed}").sample(pool, min(args.policy, len(pool)))
    margin = (("FTC_OA_MARGIN", args.margin), ("FTC_POL_XCUR_K", args.policy_xcur_k))
    started = time.perf_counter()
    with make_executor(args.executor, args.workers or usable_cores(), args.scheduler, args.backend) as executor:
        groups = executor.map(S.run_case, [(case, margin) for case in cases])
        policy_groups = (executor.map(S.fly_policy, [(case, margin, args.policy_kj * 1000.0) for case in drawn])
                         if drawn else [])
        where = executor.describe()
    elapsed = time.perf_counter() - started
    records = [r for group in groups for r in group]
    policy_records = [r for group in policy_groups for r in group]
    also = f", and {len(drawn)} starts with the battery policy" if drawn else ""
    print_run("obstacle_study.py", argv,
              f"; {len(cases)} starts, {len(records)} flights{also} in {elapsed:.0f} s, {where}")
    print(f"Table {Path(args.coeffs).name} (lambda {S.LAMBDA}), FTC_OA_MARGIN {args.margin:g} m + FTC_OA_CUR_K "
          f"{DEFAULTS['FTC_OA_CUR_K']:g} s x current + FTC_OA_NAV ({', '.join(f'{k} {v:g} m' for k, v in S.NAV_ALLOWANCE_M.items())}), "
          f"T_f {S.HORIZON_S:g} s, hold {S.ARRIVE_R:g} m / release {S.HOLD_REL:g} m"
          + (f"; battery policy FTC_POL_XCUR_K {args.policy_xcur_k:g}" if drawn else ""))
    print()
    print("| scene | vehicle | planner | runs | collision | collision, battery empty | collision, cannot make way "
          "| no route | cannot make way | arrived | not arrived | least clearance (m) | p5 | median | time / open water "
          "| energy / open water | work per replan (units; median, max) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")

    def fmt(value, spec):
        return "-" if value is None else format(value, spec)
    rows = S.summary(records) + S.summary(policy_records, ("policy",))
    for row in rows:
        print(f"| {row['scene']} | {row['vehicle']} | {row['planner']} | {row['runs']} | {row['collision']} "
              f"| {row['collision, battery empty']} | {row['collision, cannot make way']} | {row['no route']} | {row['cannot make way']} "
              f"| {row['arrived']} | {row['not arrived']} "
              f"| {row['clearance_min_m']:.2f} | {row['clearance_p5_m']:.2f} | {row['clearance_median_m']:.2f} "
              f"| {fmt(row['time_ratio_median'], '.2f')} | {fmt(row['energy_ratio_median'], '.2f')} "
              f"| {fmt(row['work_per_replan_median'], '.0f')}, {fmt(row['work_per_replan_max'], '.0f')} |")
    if drawn:
        flown = [r for r in policy_records if r["planner"] == "policy"]
        print()
        print(f"battery policy (route, FTC_LAMBDA -1, {args.policy_kj:g} kJ): {len(flown)} flights, "
              f"{sum(r['collisions'] > 0 for r in flown)} with a collision, "
              f"{sum(r['battery_exhausted_s'] is not None for r in flown)} ran dry, "
              f"{sum(r['lambda_changes'] > 1 for r in flown)} changed lambda")
    if args.json:
        Path(args.json).write_text(json.dumps({"records": records + policy_records, "summary": rows}))
    # with energy left, where open water arrives: the planner's and the battery policy's on the route
    collided = sum(row["collision"] for row in rows if row["planner"] in ("route", "policy"))
    print()
    print(f"planner with its margin: {collided} collision(s) with energy left in "
          f"{sum(row['runs'] for row in rows if row['planner'] in ('route', 'policy'))} flights")
    return 1 if collided else 0


if __name__ == "__main__":
    sys.exit(main())
