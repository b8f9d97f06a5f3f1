"""How much of the MPC's improvement over Table B.8's law can a law that reads more
than alpha have at all, and the warm start of the extended law's design.

For one start (chi_0w by default) and each lambda, CMA-ES (with IPOP restarts) minimises that start's
J_Tot(std) over 1600 s, in the batch evaluator (sim_bridge.eval.batch, tested equal to homing-eval's closed
loop), warm from Table B.8's row, for law shapes (firmware_py.law.LawShape) of growing reach:

* ``paper``: a = sat(h(alpha, theta)) itself (11 numbers, N = 5), tuned for this start alone;
* ``rate``: + (r / 0.1 rad/s) h(alpha, phi), M = 5 (22 numbers);
* ``rate+surge``: + (u / 0.2 m/s) h(alpha, psi), K = 5 (33 numbers);
* ``rate+surge+hold``: the same, evaluated every 0.5 s and held (LawShape.hold_s): a clock.

A candidate that does not come within 3 m of the point before T_f costs 1 more (the arrival
constraint (15)), so what is found arrives. A min-max design over every start (homing-design)
cannot do better at this start than the shape's optimum for it; what the search finds with a finite
budget is at or above that optimum, so a shortfall is evidence about the shape, not a proof.

``--seed-table FILE`` writes the best vectors of the last shape as a homing-coefficients/3 table
(one row per lambda) for ``homing-design --warm-start``.

    python experiments/law_family_bound.py --json bound.json --seed-table seed.yaml     # 4 shapes x 3 lambdas
    python experiments/law_family_bound.py --evals 300 --lambdas 0.5 --shapes paper rate   # a smoke run
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from machine import print_run  # noqa: E402

from firmware_py.coefficients import SCHEMA_EXTENDED, default_table_path, load_table  # noqa: E402
from firmware_py.law import LawShape  # noqa: E402
from firmware_py.model.costs import j_tot_std  # noqa: E402
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS  # noqa: E402
from firmware_py.model.plant import Scenario  # noqa: E402
from sim_bridge.design.report import coefficient_fields, shape_fields  # noqa: E402
from sim_bridge.eval.batch import evaluate_batch  # noqa: E402
from sim_bridge.table_writer import write_table  # noqa: E402

SHAPES = {
    "paper": LawShape(),
    "rate": LawShape(rate_order=5),
    "rate+surge": LawShape(rate_order=5, surge_order=5),
    "rate+surge+hold": LawShape(rate_order=5, surge_order=5, hold_s=0.5),
}
ARRIVAL_RADIUS_M = 3.0
#: J_Tot(std) of the MPC `best` configuration from chi_0w (experiments/mpc_table4.py, README Table 4).
MPC_BEST_CHI0W = {0.05: 0.7045, 0.5: 0.7909, 0.95: 0.8074}


def costs(vectors: np.ndarray, lam: float, shape: LawShape, scenario: Scenario, backend: str):
    """(J_Tot(std), arrived, t_reach_s, final distance) of each vector (P, n) from the scenario's start."""
    theta, rate, surge = shape.split(np.atleast_2d(vectors))
    result = evaluate_batch(None if len(theta) == 1 else np.repeat(np.array([scenario.x0]), len(theta), 0), theta,
                            scenario, rate_theta=rate if shape.rate_order else None,
                            surge_theta=surge if shape.surge_order else None, shape=shape, backend=backend)
    return (j_tot_std(result.j_ise, result.j_e, lam), ~np.isnan(result.t_reach_s), result.t_reach_s,
            result.final_distance_m)


def bound(table, start: str, lam: float, shape_name: str, evals: int, sigma: float, restarts: int,
          backend: str, seed: int = 1) -> dict:
    import cma

    shape = SHAPES[shape_name]
    scenario = Scenario(x0=NAMED_INITIAL_CONDITIONS[start], reach_radius=ARRIVAL_RADIUS_M)
    x0 = np.array([*table.row(lam).theta, *np.zeros(sum(shape.sizes()))])
    b8 = costs(np.array(table.row(lam).theta), lam, SHAPES["paper"], scenario, backend)
    start_cost = costs(x0, lam, shape, scenario, backend)
    best_value, best = float(start_cost[0][0] + (0.0 if start_cost[1][0] else 1.0)), x0
    started, used, popsize = time.perf_counter(), 0, None
    for k in range(restarts + 1):  # IPOP: each restart from the best, twice the population
        options = {"seed": seed + k, "maxfevals": evals // (restarts + 1), "verbose": -9}
        if popsize:
            options["popsize"] = popsize
        es = cma.CMAEvolutionStrategy(list(best), sigma, options)
        while not es.stop():
            xs = np.array(es.ask())
            tot, arrived, _, _ = costs(xs, lam, shape, scenario, backend)
            penalised = tot + np.where(arrived, 0.0, 1.0)
            es.tell(list(xs), list(penalised))
            used += len(xs)
            i = int(np.argmin(penalised))
            if penalised[i] < best_value:
                best_value, best = float(penalised[i]), xs[i].copy()
        popsize = 2 * es.popsize
    tot, arrived, t_reach, final = costs(best, lam, shape, scenario, backend)
    return {"start": start, "lambda": lam, "shape": shape_name, "evaluations": used,
            "wall_s": time.perf_counter() - started, "b8": float(b8[0][0]), "best": float(tot[0]),
            "arrived": bool(arrived[0]), "t_reach_s": None if np.isnan(t_reach[0]) else float(t_reach[0]),
            "final_distance_m": float(final[0]), "vector": [float(v) for v in best]}


def seed_document(records: list[dict], shape_name: str, command: str) -> dict:
    shape = SHAPES[shape_name]
    rows = [{"lambda": r["lambda"], **coefficient_fields(r["vector"], shape),
             "provenance": {"start": r["start"], "j_tot_std": round(r["best"], 6), "evaluations": r["evaluations"]}}
            for r in sorted(records, key=lambda r: r["lambda"]) if r["shape"] == shape_name]
    return {"schema": SCHEMA_EXTENDED, "name": f"seed-{shape_name}", **shape_fields(shape),
            "provenance": {"source": "experiments/law_family_bound.py: CMA-ES for one start alone (a warm start "
                                     "for homing-design, not a design)", "command": command,
                           "date": datetime.date.today().isoformat()},
            "series_order": 5, "angle_convention": "bearing_from_recovery_point",
            "saturation": {"lower": -60.0, "upper": 60.0}, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()), help="coefficient table (default: B.8)")
    parser.add_argument("--start", default="chi0w", choices=list(NAMED_INITIAL_CONDITIONS))
    parser.add_argument("--lambdas", nargs="+", type=float, default=[0.05, 0.5, 0.95])
    parser.add_argument("--shapes", nargs="+", default=list(SHAPES), choices=list(SHAPES))
    parser.add_argument("--evals", type=int, default=150_000, help="CMA-ES evaluations per run (default 150000)")
    parser.add_argument("--sigma", type=float, default=20.0, help="CMA-ES initial step (default 20)")
    parser.add_argument("--restarts", type=int, default=3, help="IPOP restarts (default 3)")
    parser.add_argument("--backend", default="auto", choices=("auto", "numba", "numpy"))
    parser.add_argument("--json", metavar="FILE")
    parser.add_argument("--seed-table", metavar="FILE", help="write the last shape's vectors as a schema-3 table")
    args = parser.parse_args(argv)
    table = load_table(args.coeffs)
    started = time.perf_counter()
    records = [bound(table, args.start, lam, shape, args.evals, args.sigma, args.restarts, args.backend)
               for lam in args.lambdas for shape in args.shapes]
    print_run("law_family_bound.py", argv, f"; {len(records)} runs in {time.perf_counter() - started:.0f} s")
    print()
    print(f"From {args.start}, 1600 s; J_Tot(std), each shape tuned for this start alone (CMA-ES, {args.evals} "
          f"evaluations, {args.restarts} restarts, warm from B.8), arriving within {ARRIVAL_RADIUS_M:g} m:")
    print()
    print("| λ | shape | B.8's row | best found | improvement | MPC `best` | share of the MPC's improvement "
          "| time to 3 m (min) | at T_f (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in records:
        b8, best = r["b8"], r["best"]
        mpc = MPC_BEST_CHI0W.get(r["lambda"]) if args.start == "chi0w" else None
        share = "" if mpc is None or b8 <= mpc else f"{(b8 - best) / (b8 - mpc):.0%}"
        t = r["t_reach_s"]
        print(f"| {r['lambda']:g} | {r['shape']} | {b8:.4f} | {best:.4f} | {100 * (best / b8 - 1):+.2f} % "
              f"| {'' if mpc is None else f'{mpc:.4f}'} | {share} | {'never' if t is None else f'{t / 60:.2f}'} "
              f"| {r['final_distance_m']:.1f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=1) + "\n", encoding="utf-8")
    if args.seed_table:
        command = "python experiments/law_family_bound.py " + " ".join(argv if argv is not None else sys.argv[1:])
        write_table(args.seed_table, seed_document(records, args.shapes[-1], command),
                    "# A warm start for homing-design (experiments/law_family_bound.py), not a design.\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
