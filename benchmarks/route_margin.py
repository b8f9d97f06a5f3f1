"""How much of the route's margin the law uses, and the avoidance parameters that follow: every row
of the coefficient table flown round the pier (sim_bridge.world.scenes) in the closed loop with the
controller's avoidance and a fixed margin, in still water and in currents of 0.5 v_f and of 0.9 v_f from
four sides each, on ideal and acoustic navigation, in both vehicles. For each flight the excursion is the margin minus
the least clearance the vehicle kept from the zone: how far it strayed from its route towards the zone
(its loops along the legs, its turns at the corners, the current's drift, the navigation error).

The three parameters (firmware_py.avoidance.margin_for) are derived from the table, over the flights
that kept clear of the pier:
* FTC_OA_MARGIN: the largest excursion in still water on ideal navigation, + 1 m, up to a whole metre;
* FTC_OA_CUR_K: the largest growth of a row's excursion from still water to either current, per m/s
  of that current, up to 10 s (the growth is steeper at 0.9 v_f, where the vehicle barely makes way:
  the largest of the two covers both);
* FTC_OA_NAV (acoustic): the largest growth from ideal to acoustic navigation, same row and current,
  up to a whole metre (the study sets it for acoustic navigation, as an operator would).

The growths are taken only from flights that came within their margin of the pier (excursion >= 0).

    python benchmarks/route_margin.py                # 19 rows x 9 currents x 2 sensors x 2 vehicles, ~12 min on 2 cores
    python benchmarks/route_margin.py --quick        # 1 row, still water, ideal, paper (the tests run it)

Exit status 1 if a default is below what the flights call for.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]

from machine import print_run  # noqa: E402

import math  # noqa: E402

from firmware_py.avoidance import PARAMS  # noqa: E402
from firmware_py.coefficients import default_table_path, load_table  # noqa: E402
from sim_bridge.eval.executors import make_executor, usable_cores  # noqa: E402
from sim_bridge.eval.obstacle_study import NAV_ALLOWANCE_M, V_F, Case, fly_route  # noqa: E402

DEFAULTS = {d.name: d.default for d in PARAMS}
FLOWN_MARGIN_M = 20.0  # wide enough for every condition here: the excursion, not the margin, is measured
FRACTIONS = (0.0, 0.5, 0.9)  # the currents' speeds, in v_f


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()))
    parser.add_argument("--margin", type=float, default=FLOWN_MARGIN_M, help="the fixed margin flown (m)")
    parser.add_argument("--starts", type=int, default=1, help="starts per condition (default 1)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    table = load_table(args.coeffs)
    rows = [row.lam for row in table.rows]
    currents = ((0.0, 0.0),) + tuple((f, d) for f in FRACTIONS[1:] for d in (0.0, 90.0, 180.0, 270.0))
    sensors, vehicles = ("ideal", "acoustic"), ("paper", "dsor")
    if args.quick:
        rows, currents, sensors, vehicles = rows[:1], currents[:1], sensors[:1], vehicles[:1]
    cases = [Case("pier", v, n, c, k, 11, args.coeffs, lam) for lam in rows for c in currents for n in sensors
             for v in vehicles for k in range(args.starts)]
    started = time.perf_counter()
    with make_executor("local", args.workers or usable_cores()) as executor:
        fixed = (("FTC_OA_MARGIN", args.margin), ("FTC_OA_CUR_K", 0.0), ("FTC_OA_NAV", 0.0))
        records = executor.map(fly_route, [(case, fixed) for case in cases])
    elapsed = time.perf_counter() - started
    print_run("route_margin.py", argv, f"; {len(cases)} flights in {elapsed:.0f} s")
    print(f"Table {Path(args.coeffs).name}, margin flown {args.margin:g} m; excursion = margin - least clearance (m)")
    print()
    print("| lambda | vehicle | still, ideal | still, acoustic | 0.5 v_f, ideal | 0.5 v_f, acoustic "
          "| 0.9 v_f, ideal | 0.9 v_f, acoustic |")
    print("|---|---|---|---|---|---|---|---|")
    excursion: dict[tuple, float] = {}  # (lambda, vehicle, v_f fraction, sensors) -> the worst flight that kept clear
    reached = []
    for r in records:
        key = (r["lambda"], r["vehicle"], r["current"][0], r["sensors"])
        if r["collisions"] or r["min_clearance_m"] <= 0.0:
            reached.append(key)
            continue
        excursion[key] = max(excursion.get(key, -math.inf), args.margin - r["min_clearance_m"])
    for lam in rows:
        for vehicle in vehicles:
            cells = []
            for fraction in FRACTIONS:
                for sensor in ("ideal", "acoustic"):
                    key = (lam, vehicle, fraction, sensor)
                    cells.append("zone reached" if key in reached else
                                 f"{excursion[key]:.2f}" if key in excursion else "-")
            print(f"| {lam:g} | {vehicle} | " + " | ".join(cells) + " |")
    still_ideal = [v for (lam, veh, f, sen), v in excursion.items() if f == 0.0 and sen == "ideal"]
    # the growths from a flight that came within its margin of the pier (excursion >= 0): one that never
    # came near it (a slow row the route took wide) measures no excursion to grow from
    growth = [(excursion[(lam, veh, g, "ideal")] - v) / (g * V_F)
              for (lam, veh, f, sen), v in excursion.items() for g in FRACTIONS[1:]
              if f == 0.0 and sen == "ideal" and v >= 0.0 and (lam, veh, g, "ideal") in excursion]
    nav = [excursion[(lam, veh, f, "acoustic")] - v for (lam, veh, f, sen), v in excursion.items()
           if sen == "ideal" and v >= 0.0 and (lam, veh, f, "acoustic") in excursion]
    derived = {"FTC_OA_MARGIN": math.ceil(max(still_ideal) + 1.0) if still_ideal else None,
               "FTC_OA_CUR_K": 10.0 * math.ceil(max(growth) / 10.0) if growth else None,
               "FTC_OA_NAV (acoustic)": float(math.ceil(max(nav))) if nav else None}
    shipped = {"FTC_OA_MARGIN": DEFAULTS["FTC_OA_MARGIN"], "FTC_OA_CUR_K": DEFAULTS["FTC_OA_CUR_K"],
               "FTC_OA_NAV (acoustic)": NAV_ALLOWANCE_M["acoustic"]}
    print()
    print("| parameter | derived from these flights | shipped |")
    print("|---|---|---|")
    low = False
    for name, value in derived.items():
        print(f"| {name} | {'-' if value is None else f'{value:g}'} | {shipped[name]:g} |")
        low |= value is not None and shipped[name] < value
    print()
    print(f"flights that reached the pier (left out of the derivation): {len(reached)}"
          + ("" if not reached else " (" + ", ".join(f"lambda {k[0]:g} {k[1]} {k[2]:g} v_f {k[3]}"
                                                     for k in sorted(set(reached))) + ")"))
    return 1 if low else 0


if __name__ == "__main__":
    sys.exit(main())
