"""The paper's Table 4 comparison, MPC against the Fourier law, from chi_0w
and from Table 5's A, B and C at lambda 0.05, 0.50 and 0.95, over the paper's 1600 s.

    python experiments/mpc_table4.py --workers 2 --json table4.json   # 4 starts x 3 lambdas x 4 laws, ~1 h on 2 cores
    python experiments/mpc_table4.py --starts chi0w --lambdas 0.5     # one start, one lambda

Laws per (start, lambda): the Fourier law of Table B.8's row (as the paper flies it, circling
after arrival), the same with the service's hold (thruster off within 1.5 m, homing again
beyond 6 m), and homing-eval's two pinned MPC configurations (``paper`` and ``best``,
sim_bridge.mpc.settings). Every run is homing-eval's closed loop (sim_bridge.eval.evaluator.simulate)
with the paper's costs; time to reach is to 1.5 m. Compute per decision is the MPC's wall time
per re-solve (its rollouts and every start of its multistart); the Fourier law's is one
evaluation of FourierLaw.command, timed here in the parent process.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The extended law's design: a record, not shipped (README).
EXTENDED_TABLE = ROOT / "docs" / "design" / "acceptance" / "designed_extended_n5.yaml"
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from machine import print_run  # noqa: E402

from firmware_py.coefficients import default_table_path, load_table  # noqa: E402
from firmware_py.hold import HoldGate  # noqa: E402
from firmware_py.law import SampledLaw  # noqa: E402
from firmware_py.model.costs import j_tot_std  # noqa: E402
from firmware_py.model.paper import (  # noqa: E402
    NAMED_INITIAL_CONDITIONS,
    TABLE_4,
    TABLE_4_MPC,
    TABLE_6,
)
from firmware_py.model.plant import Scenario  # noqa: E402
from sim_bridge.cli.common import add_executor_arguments  # noqa: E402
from sim_bridge.eval.evaluator import simulate  # noqa: E402
from sim_bridge.eval.executors import make_executor, usable_cores  # noqa: E402

LAWS = ("fourier", "fourier+hold", "mpc paper", "mpc best", "extended")
HOLD_RELEASE_M = 6.0  # FTC_HOLD_REL's default


def run_case(coeffs: str, start: str, lam: float, law_name: str, duration_s: float = 1600.0,
             extended: str = str(EXTENDED_TABLE)) -> dict:
    """One closed-loop run: its costs, and the MPC's statistics. ``extended``: the schema-3 table
    the law "extended" flies."""
    table = load_table(coeffs)
    scenario = Scenario(x0=NAMED_INITIAL_CONDITIONS[start], duration=duration_s)
    fourier = table.law(lam, failed_side=scenario.failed_side)
    hold = HoldGate(scenario.reach_radius, HOLD_RELEASE_M) if law_name == "fourier+hold" else None
    law = load_table(extended).law(lam, failed_side=scenario.failed_side) if law_name == "extended" else fourier
    if law_name.startswith("mpc"):
        from sim_bridge.mpc.law import MpcLaw
        from sim_bridge.mpc.settings import configuration
        settings = configuration(law_name.split()[1])
        law = MpcLaw(settings, lam, scenario.failed_side, fourier, table.lower, table.upper)
        law.check(scenario)
    started = time.perf_counter()
    result = simulate(law, scenario, lam, hold=hold)
    record = {"start": start, "lambda": lam, "law": law_name, "wall_s": time.perf_counter() - started,
              **result.summary()}
    if law_name.startswith("mpc"):
        record["mpc"] = law.stats.summary()
    return record


def evaluation_us(table_path: str) -> float:
    """Median of 7 timings of one evaluation of the table's law at its first row (µs): FourierLaw.command,
    with the extended law's series for a schema-3 table (its hold aside: each call evaluates)."""
    table = load_table(table_path)
    law = table.law(table.lambdas[0])
    law = law.law if isinstance(law, SampledLaw) else law
    number = 20000
    times = timeit.repeat(lambda: law.command(12.0, -7.0, 1.3, 0.0, 0.0, 0.05, 0.3), number=number, repeat=7)
    return statistics.median(times) / number * 1e6


def minutes(t_reach_s) -> str:
    return "never" if t_reach_s is None else f"{t_reach_s / 60:.2f}"


def run_one(case: tuple):
    """run_case of one (coeffs, start, lambda, law, duration, extended) tuple, for executor.map."""
    return run_case(*case)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()), help="coefficient table (default: B.8)")
    parser.add_argument("--starts", nargs="+", default=list(NAMED_INITIAL_CONDITIONS),
                        choices=list(NAMED_INITIAL_CONDITIONS))
    parser.add_argument("--lambdas", nargs="+", type=float, default=[0.05, 0.5, 0.95])
    parser.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS)
    parser.add_argument("--duration", type=float, default=1600.0, help="T_f in s (default: the paper's 1600; "
                                                                       "the paper's rows are shown only then)")
    parser.add_argument("--extended", default=str(EXTENDED_TABLE),
                        help="the schema-3 table the law 'extended' flies (default: the shipped one)")
    add_executor_arguments(parser)
    parser.add_argument("--json", metavar="FILE", help="write every run's record here")
    args = parser.parse_args(argv)
    cases = [(args.coeffs, s, lam, law, args.duration, args.extended) for s in args.starts for lam in args.lambdas
             for law in args.laws]
    started = time.perf_counter()
    # The slow MPC runs first, so the pool's last minutes are not one MPC run alone.
    order = sorted(cases, key=lambda c: not c[3].startswith("mpc"))
    with make_executor(args.executor, args.workers or usable_cores(), args.scheduler, args.backend) as executor:
        done = dict(zip(order, executor.map(run_one, order)))
        where = executor.describe()
    records = [done[c] for c in cases]
    elapsed = time.perf_counter() - started
    law_us = evaluation_us(args.coeffs)
    extended_us = evaluation_us(args.extended) if "extended" in args.laws else None
    print_run("mpc_table4.py", argv, f"; {len(cases)} runs in {elapsed:.0f} s, {where}")
    print(f"Fourier law: {law_us:.2f} µs per evaluation (median of 7 x 20,000, FourierLaw.command)")
    if extended_us is not None:
        print(f"Extended law ({Path(args.extended).name}): {extended_us:.2f} µs per evaluation")
    for start in args.starts:
        print()
        print(f"From {start}, {args.duration:g} s, time to reach 1.5 m:")
        print()
        print("| λ | law | time to reach (min) | J_ISE (m²·s, eq. 20) | J_E (J) | J_Tot(std) | final distance (m) "
              "| per decision, median / p95 |")
        print("|---|---|---|---|---|---|---|---|")
        paper = args.duration == 1600.0
        for lam in args.lambdas:
            if paper and start == "chi0w" and lam in TABLE_4_MPC:
                t, ise, e = TABLE_4_MPC[lam]
                print(f"| {lam:g} | paper's MPC | {t:.2f} | {ise / 10:.4e} | {e:.4e} | {j_tot_std(ise / 10, e, lam):.4f} "
                      "| | 5.2 s (i7-11800H) |")
            if paper and start == "chi0w" and lam in TABLE_4:
                t, ise, e = TABLE_4[lam]
                print(f"| {lam:g} | paper's Fourier | {t:.2f} | {ise / 10:.4e} | {e:.4e} | {j_tot_std(ise / 10, e, lam):.4f} "
                      "| | |")
            elif paper and start in TABLE_6 and lam in TABLE_6[start]:
                t, e = TABLE_6[start][lam]
                print(f"| {lam:g} | paper's Fourier (Table 6, DSOR's simulator) | {t:.2f} | | {e:.4e} | | | |")
            for r in records:
                if r["start"] != start or r["lambda"] != lam:
                    continue
                mpc = r.get("mpc")
                compute = (f"{mpc['decision_time_median_s']:.3f} / {mpc['decision_time_p95_s']:.3f} s"
                           f" ({mpc['failed_decisions']} of {mpc['decisions']} failed)" if mpc
                           else f"{extended_us:.2f} µs" if r["law"] == "extended" else f"{law_us:.2f} µs")
                print(f"| {lam:g} | {r['law']} | {minutes(r['t_reach_s'])} | {r['j_ise']:.4e} | {r['j_e']:.4e} "
                      f"| {r['j_tot_std']:.4f} | {r['final_distance_m']:.2f} | {compute} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"fourier_evaluation_us": law_us, "extended_evaluation_us": extended_us,
                                               "elapsed_s": elapsed,
                                               "runs": records}, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
