"""Issue #16 part 3, a feasibility measurement: how much of the MPC's improvement over Table B.8's law
can a law that reads more than alpha have at all?

For one start at a time (chi_0w by default) and each lambda, CMA-ES minimises that start's
J_Tot(std) over 1600 s in homing-eval's closed loop (sim_bridge.evaluator.simulate), warm from
Table B.8's row, for three law families:

* ``fourier``: the paper's a = sat(F_theta(alpha)) itself (11 numbers, N = 5), optimised for
  this start alone: what per-start tuning buys without a new input;
* ``distance``: a = sat(F_theta(alpha) + exp(-d / 10 m) F_phi(alpha)) (22 numbers): a second
  series that takes over near the point;
* ``yaw-rate``: a = sat(F_theta(alpha) + (r / 0.1 rad/s) F_phi(alpha)) (22 numbers): the
  turn rate, which the MPC's model sees and alpha does not.

Neither is a design: a min-max design over every start (homing-design) cannot do better at
this start than the family's optimum for it. What CMA-ES finds with a finite budget from B.8's
row is at or above that optimum, so it is what the family can at least do there; a shortfall
against half the MPC's improvement is evidence about the family, not a proof.

    python benchmarks/law_family_bound.py --workers 2 --json bound.json     # 3 families x 3 lambdas, ~10 min
    python benchmarks/law_family_bound.py --evals 40 --lambdas 0.5          # a smoke run
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(Path(__file__).resolve().parent)]

from firmware_py.coefficients import default_table_path, load_table  # noqa: E402
from firmware_py.law import fourier_series, relative_angle, saturate, side_angle  # noqa: E402
from machine import print_run  # noqa: E402
from sim_bridge.evaluator import simulate  # noqa: E402
from sim_bridge.paper import NAMED_INITIAL_CONDITIONS  # noqa: E402
from sim_bridge.plant import Scenario  # noqa: E402

FAMILIES = ("fourier", "distance", "yaw-rate")
DISTANCE_SCALE_M = 10.0
YAW_RATE_SCALE = 0.1  # rad/s
#: J_Tot(std) of the MPC `best` configuration from chi_0w (benchmarks/mpc_table4.py, README Table 4).
MPC_BEST_CHI0W = {0.05: 0.7045, 0.5: 0.7909, 0.95: 0.8074}


class ExtendedLaw:
    """a = sat(F_theta(alpha) + g F_phi(alpha)), g the family's extra input; reads the plant's state."""

    def __init__(self, family: str, theta, phi, lower: float, upper: float, failed_side):
        self.family, self.theta, self.phi = family, tuple(theta), tuple(phi)
        self.lower, self.upper, self.failed_side = lower, upper, failed_side

    def attach(self, plant):
        theta, phi, lower, upper, side, family = (self.theta, self.phi, self.lower, self.upper, self.failed_side,
                                                  self.family)

        def command(x, y, psi, x_r, y_r):
            alpha = side_angle(relative_angle(x, y, psi, x_r, y_r), side)
            if family == "distance":
                gain = math.exp(-math.hypot(x - x_r, y - y_r) / DISTANCE_SCALE_M)
            else:
                gain = plant.state[5] / YAW_RATE_SCALE
            return saturate(fourier_series(alpha, theta) + gain * fourier_series(alpha, phi), lower, upper)
        return command


def cost(family: str, vector, lam: float, start: str, table, scenario: Scenario) -> tuple[float, dict]:
    n = len(table.rows[0].theta)
    theta = vector[:n]
    if family == "fourier":
        from firmware_py.law import FourierLaw
        law = FourierLaw(tuple(theta), table.lower, table.upper, scenario.failed_side)
    else:
        law = ExtendedLaw(family, theta, vector[n:], table.lower, table.upper, scenario.failed_side)
    result = simulate(law, scenario, lam)
    return result.j_tot_std, result.summary()


def bound(coeffs: str, start: str, lam: float, family: str, evals: int, seed: int = 1) -> dict:
    import cma

    table = load_table(coeffs)
    scenario = Scenario(x0=NAMED_INITIAL_CONDITIONS[start])
    theta = list(table.row(lam).theta)
    x0 = theta + ([] if family == "fourier" else [0.0] * len(theta))
    base, base_summary = cost(family, x0, lam, start, table, scenario)
    started = time.perf_counter()
    es = cma.CMAEvolutionStrategy(x0, 5.0, {"seed": seed, "maxfevals": evals, "verbose": -9})
    best, best_x = base, list(x0)
    while not es.stop():
        xs = es.ask()
        values = [cost(family, list(x), lam, start, table, scenario)[0] for x in xs]
        es.tell(xs, values)
        k = min(range(len(values)), key=values.__getitem__)
        if values[k] < best:
            best, best_x = values[k], list(xs[k])
    _, summary = cost(family, best_x, lam, start, table, scenario)
    return {"start": start, "lambda": lam, "family": family, "evaluations": es.countevals,
            "wall_s": time.perf_counter() - started, "b8": base_summary, "best": summary, "vector": best_x}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()), help="coefficient table (default: B.8)")
    parser.add_argument("--start", default="chi0w", choices=list(NAMED_INITIAL_CONDITIONS))
    parser.add_argument("--lambdas", nargs="+", type=float, default=[0.05, 0.5, 0.95])
    parser.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    parser.add_argument("--evals", type=int, default=1500, help="CMA-ES evaluations per run (default 1500)")
    parser.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)
    runs = [(args.coeffs, args.start, lam, family, args.evals) for lam in args.lambdas for family in args.families]
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        records = list(pool.map(bound, *zip(*runs)))
    print_run("law_family_bound.py", argv, f"; {len(runs)} runs in {time.perf_counter() - started:.0f} s "
                                            f"with {args.workers} workers")
    print()
    print(f"From {args.start}, 1600 s; J_Tot(std), each family optimised for this start alone (CMA-ES, "
          f"{args.evals} evaluations, warm from B.8):")
    print()
    print("| λ | family | B.8's row | best found | improvement | MPC `best` | share of the MPC's improvement "
          "| time to 1.5 m (min) | at T_f (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in records:
        b8, best = r["b8"]["j_tot_std"], r["best"]["j_tot_std"]
        mpc = MPC_BEST_CHI0W.get(r["lambda"]) if args.start == "chi0w" else None
        share = "" if mpc is None or b8 <= mpc else f"{(b8 - best) / (b8 - mpc):.0%}"
        t = r["best"]["t_reach_s"]
        print(f"| {r['lambda']:g} | {r['family']} | {b8:.4f} | {best:.4f} | {100 * (best / b8 - 1):+.2f} % "
              f"| {'' if mpc is None else f'{mpc:.4f}'} | {share} | {'never' if t is None else f'{t / 60:.2f}'} "
              f"| {r['best']['final_distance_m']:.1f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
