"""The long homing-design runs behind coeffs/designed_*.yaml, docs/design/*.png and the
acceptance records in docs/design/acceptance/ (cold and strict: kept, not shipped).

    nice -n 19 python experiments/design_runs.py cold      # lambda 0.05, 0.50, 0.95 from a cold start, <= 10 min each
    nice -n 19 python experiments/design_runs.py warm      # the same, warm-started from Table B.8's rows
    nice -n 19 python experiments/design_runs.py strict    # as cold, arriving by 1400 s and within 3 m at T_f
    nice -n 19 python experiments/design_runs.py validated # as strict, growing the sample from 1000 validation starts
    nice -n 19 python experiments/design_runs.py sweep     # 0.05 ... 0.95 (validated), warm from the validated rows
    python experiments/design_runs.py summary              # markdown tables from the reports
    python experiments/design_runs.py verify               # recheck coeffs/designed_*.yaml independently
    python experiments/design_runs.py grid                 # worst case on a 100 x 360 grid of Omega
    nice -n 19 python experiments/design_runs.py all

Every run is one ``homing-design`` process (python -m sim_bridge.design) on
the same sample: 100 starts, seed 1 (Section 4.1), 1600 s, dT = 0.1 s,
starboard failed, arrival radius 3 m; Table B.8's row is evaluated on the same
sample and on 1000 held-out starts (seed 2) beside the designed set
(--compare, --heldout). Reports, logs and checkpoints go to --out (an
interrupted run continues from its checkpoint when the step is run again);
the tables go to coeffs/, the figures to docs/design/.

Budgets: cold runs stop at --cold-evals cost evaluations (deterministic) or at
--cold-time seconds per lambda, whichever comes first; the summary says which.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # machine.py
from machine import print_run  # noqa: E402  (benchmarks/machine.py)

DONE_LAMBDAS = "0.05,0.5,0.95"
COMMON = ["--samples", "100", "--seed", "1", "--compare", "coeffs/table_b8.yaml", "--heldout", "1000",
          "--heldout-seed", "2", "--tol", "0"]
VALIDATION = ["--validation", "1000", "--validation-seed", "3", "--augment", "5", "--validate-every", "20"]
STRICT = ["--latest-arrival", "1400", "--final-radius", "3", "--max-coefficient", "120", "--restarts", "4"]


def run_design(name: str, args: list[str], out: Path, workers: int | None) -> int:
    """One homing-design process; resumes from its checkpoint if there is one."""
    out.mkdir(parents=True, exist_ok=True)
    checkpoint = out / f"{name}.ckpt"
    report = out / f"{name}.json"
    if report.exists() and not checkpoint.exists():
        print(f"{name}: done already ({report})", file=sys.stderr)
        return 0
    command = [sys.executable, "-m", "sim_bridge.design"]
    if checkpoint.exists():  # args are then resume_args(...)
        command += ["--resume", str(checkpoint)] + args
    else:
        command += args + ["--checkpoint", str(checkpoint)]
    command += ["--report", str(report)]
    if workers:
        command += ["--workers", str(workers)]
    print("+ " + " ".join(command), file=sys.stderr)
    with open(out / f"{name}.log", "a", encoding="utf-8") as log:
        code = subprocess.call(command, cwd=ROOT, stderr=log, env={**os.environ, "PYTHONPATH": str(ROOT)})
    if code == 0:
        checkpoint.unlink(missing_ok=True)
    return code


def resume_args(args: list[str]) -> list[str]:
    """On --resume the problem comes from the checkpoint: keep only output and budget options."""
    keep = ("--output", "--plots", "--compare", "--heldout", "--heldout-seed", "--max-evals", "--time-budget",
            "--predictions", "--quiet", "--name")
    out, i = [], 0
    while i < len(args):
        if args[i] in keep:
            out.append(args[i])
            if args[i] not in ("--predictions", "--quiet"):
                out.append(args[i + 1])
                i += 1
        i += 1
    return out


def step_cold(ns) -> int:
    args = ["--lambda", DONE_LAMBDAS, "--no-chain", "--start", "reference", *COMMON,
            "--max-evals", str(ns.cold_evals), "--time-budget", str(ns.cold_time),
            "--output", "docs/design/acceptance/designed_cmaes_n5_cold.yaml", "--name", "designed-cmaes-n5-cold"]
    return run(ns, "cold", args)


def step_warm(ns) -> int:
    args = ["--lambda", DONE_LAMBDAS, "--warm-start", "coeffs/table_b8.yaml", *COMMON,
            "--max-evals", str(ns.warm_evals), "--time-budget", str(ns.warm_time),
            "--output", str(ns.out / "designed_cmaes_n5_warm_b8.yaml"), "--name", "designed-cmaes-n5-warm-b8"]
    return run(ns, "warm", args)


def step_strict(ns) -> int:
    """As cold, with the margins a vehicle needs: arrive by 1400 s, be within 3 m at T_f, |theta_k| <= 120
    (and CMA-ES restarts when it converges before the budget)."""
    args = ["--lambda", DONE_LAMBDAS, "--no-chain", "--start", "reference", *COMMON, *STRICT,
            "--max-evals", str(ns.cold_evals), "--time-budget", str(ns.cold_time),
            "--output", "docs/design/acceptance/designed_cmaes_n5_cold_strict.yaml",
            "--name", "designed-cmaes-n5-cold-strict"]
    return run(ns, "strict", args)


def step_validated(ns) -> int:
    """As strict, with scenario generation: every 20 generations and at convergence the incumbent is
    checked on 1000 validation starts (seed 3, neither the sample nor the held-out starts); the starts
    where the sample understates it join the design sample, 5 at a time."""
    args = ["--lambda", DONE_LAMBDAS, "--no-chain", "--start", "reference", *COMMON, *STRICT, *VALIDATION,
            "--max-evals", str(ns.cold_evals), "--time-budget", str(ns.cold_time),
            "--output", "coeffs/designed_cmaes_n5_validated.yaml", "--name", "designed-cmaes-n5-validated"]
    return run(ns, "validated", args)


def step_sweep(ns) -> int:
    args = ["--lambda", "sweep", "--warm-start", "coeffs/designed_cmaes_n5_validated.yaml", *COMMON, *STRICT,
            *VALIDATION,
            "--max-evals", str(ns.sweep_evals), "--time-budget", str(ns.sweep_time),
            "--output", "coeffs/designed_cmaes_n5.yaml", "--name", "designed-cmaes-n5",
            "--plots", "docs/design", "--predictions"]
    return run(ns, "sweep", args)


def run(ns, name: str, args: list[str]) -> int:
    checkpoint = ns.out / f"{name}.ckpt"
    return run_design(name, resume_args(args) if checkpoint.exists() else args, ns.out, ns.workers)


def summary(out: Path) -> str:
    lines = []
    for name in ("cold", "warm", "strict", "validated", "sweep"):
        path = out / f"{name}.json"
        if not path.exists():
            continue
        report = json.loads(path.read_text())
        lines.append(f"### {name}: `{report['command']}`\n")
        lines.append(f"executor: {report['executor']}; settings: max_evals {report['settings']['max_evals']}, "
                     f"time_budget {report['settings']['time_budget']} s per lambda\n")
        lines.append("| lambda | start | evals | wall s | stop | worst, sample (designed / B.8) | "
                     "worst, 1000 held-out (designed / B.8) | mean, held-out (designed / B.8) | "
                     "constraint broken, designed (sample / held-out) / B.8 (held-out) | max t_reach s, sample "
                     "(designed / B.8) | max final distance m, held-out (designed / B.8) | "
                     "chi0w J_Tot(std) (designed / B.8) |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in report["results"]:
            c = r.get("compare", {})
            cs, ch, cw = c.get("sample", {}), c.get("heldout", {}), c.get("chi0w", {})
            h = r.get("heldout", {})
            base = r.get("sample", r)  # the 100 starts, without the validation starts the design added
            start = r["start"]["kind"] + ("" if "lambda" not in r["start"] else f" ({r['start']['lambda']:g})")
            if r.get("added_starts"):
                start += f", +{r['added_starts']} starts"

            def pair(a, b, fmt=".5f"):
                return f"{a:{fmt}} / {b:{fmt}}" if a is not None and b is not None else "-"
            lines.append(
                f"| {r['lambda']:.2f} | {start} | {r['evaluations']} | {r['wall_s']:.0f} | {r['stop']} | "
                f"{pair(base['worst_j_tot_std'], cs.get('worst_j_tot_std'))} | "
                f"{pair(h.get('worst_j_tot_std'), ch.get('worst_j_tot_std'))} | "
                f"{pair(h.get('mean_j_tot_std'), ch.get('mean_j_tot_std'))} | "
                f"{base['failures']} / {h.get('failures', '-')} / {ch.get('failures', '-')} | "
                f"{pair(base['max_t_reach_s'], cs.get('max_t_reach_s'), '.0f')} | "
                f"{pair(h.get('max_final_distance_m'), ch.get('max_final_distance_m'), '.2f')} | "
                f"{pair(r['chi0w']['j_tot_std'], cw.get('j_tot_std'), '.4f')} |")
        lines.append("")
    return "\n".join(lines)


def verify(paths: list[str]) -> str:
    """Independent check of the shipped tables: load them with the service's loader,
    recompute with sim_bridge.eval.batch.evaluate_batch directly (not through
    sim_bridge.design), beside Table B.8, on the design sample (seed 1, 100 starts)
    and 1000 held-out starts (seed 2)."""
    sys.path.insert(0, str(ROOT))
    import numpy as np

    from firmware_py.coefficients import load_table
    from firmware_py.model.plant import Scenario
    from sim_bridge.eval.batch import evaluate_table_row

    def sample(count, seed):
        u = np.random.Generator(np.random.PCG64(seed)).random((count, 2))
        x0 = np.zeros((count, 6))
        x0[:, 0], x0[:, 2] = 100.0 * u[:, 0], 2 * np.pi * u[:, 1]
        return x0

    scenario = Scenario(duration=1600.0, dt=0.1, reach_radius=3.0)
    b8 = load_table(ROOT / "coeffs" / "table_b8.yaml")
    starts = {"sample": sample(100, 1), "held-out": sample(1000, 2)}
    lines = ["| table | lambda | worst, sample (table / B.8) | mean, sample | worst, held-out (table / B.8) | "
             "mean, held-out (table / B.8) | not within 3 m (sample / held-out) | longest time to 3 m, s |",
             "|---|---|---|---|---|---|---|---|"]
    for path in paths:
        table = load_table(path)
        for row in table.rows:
            cells = {}
            for name, x0 in starts.items():
                mine = evaluate_table_row(x0, table, row.lam, scenario)
                theirs = evaluate_table_row(x0, b8, row.lam, scenario) \
                    if any(abs(r.lam - row.lam) < 1e-9 for r in b8.rows) else None
                cells[name] = (mine.j_tot_std(row.lam), None if theirs is None else theirs.j_tot_std(row.lam),
                               int(np.isnan(mine.t_reach_s).sum()), np.nanmax(mine.t_reach_s))
            s, h = cells["sample"], cells["held-out"]
            def fmt(v, how):
                return "-" if v is None else f"{how(v):.5f}"
            lines.append(f"| {Path(path).name} | {row.lam:.2f} | {s[0].max():.5f} / {fmt(s[1], np.max)} | "
                         f"{s[0].mean():.5f} | {h[0].max():.5f} / {fmt(h[1], np.max)} | "
                         f"{h[0].mean():.5f} / {fmt(h[1], np.mean)} | {s[2]} / {h[2]} | "
                         f"{max(s[3], h[3]):.1f} |")
    return "\n".join(lines)


def grid(paths: list[str], lambdas: list[float], radii: int = 100, headings: int = 360) -> str:
    """The worst case over Omega itself, not over a sample: every table's rows (and B.8's
    row of the same lambda) on a grid of R0 = 1..100 m x psi0 = 0..359 deg (Omega is
    two-dimensional: the problem is invariant under rotation about the point)."""
    sys.path.insert(0, str(ROOT))
    import numpy as np

    from firmware_py.coefficients import load_table
    from firmware_py.model.plant import Scenario
    from sim_bridge.eval.batch import evaluate_table_row

    r, p = np.meshgrid(100.0 * np.arange(1, radii + 1) / radii, 2 * np.pi * np.arange(headings) / headings)
    x0 = np.zeros((r.size, 6))
    x0[:, 0], x0[:, 2] = r.ravel(), p.ravel()
    scenario = Scenario(duration=1600.0, dt=0.1, reach_radius=3.0)
    lines = [f"grid of {radii} x {headings} = {len(x0)} starts (R0 <= 100 m, every {360 / headings:g} deg)", "",
             "| table | lambda | worst J_Tot(std) on the grid | mean | not within 3 m before T_f | arrive after 1400 s | "
             "longest time to 3 m, s | not within 3 m at T_f | farthest at T_f, m |", "|---|---|---|---|---|---|---|---|---|"]
    for path in paths:
        table = load_table(path)
        for row in table.rows:
            if not any(abs(row.lam - lam) < 1e-9 for lam in lambdas):
                continue
            c = evaluate_table_row(x0, table, row.lam, scenario)
            tot, reach = c.j_tot_std(row.lam), c.t_reach_s
            late = int(np.sum(~(reach <= 1400.0)))
            lines.append(f"| {Path(path).name} | {row.lam:.2f} | {tot.max():.5f} | {tot.mean():.5f} | "
                         f"{int(np.isnan(reach).sum())} | {late} | {np.nanmax(reach):.1f} | "
                         f"{int(np.sum(~(c.final_distance_m < 3.0)))} | {c.final_distance_m.max():.3f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("step", choices=("cold", "warm", "strict", "validated", "sweep", "summary", "verify", "grid",
                                         "all"))
    parser.add_argument("--tables", nargs="*", default=None,
                        help="verify, grid: tables to check (default: coeffs/designed_*.yaml; grid adds B.8)")
    parser.add_argument("--lambdas", default=DONE_LAMBDAS, help="grid: the rows to check (default 0.05,0.5,0.95)")
    parser.add_argument("--radii", type=int, default=100, help="grid: start distances, 1..100 m (default 100)")
    parser.add_argument("--headings", type=int, default=360, help="grid: initial headings (default 360)")
    parser.add_argument("--out", type=Path, default=Path("/tmp/homing-design-runs"))
    parser.add_argument("--workers", type=int, default=None, help="homing-design --workers (default: in-process)")
    parser.add_argument("--cold-evals", type=int, default=14000)
    parser.add_argument("--cold-time", type=float, default=590.0)
    parser.add_argument("--warm-evals", type=int, default=6000)
    parser.add_argument("--warm-time", type=float, default=300.0)
    parser.add_argument("--sweep-evals", type=int, default=1500)  # what made coeffs/designed_cmaes_n5.yaml
    parser.add_argument("--sweep-time", type=float, default=75.0)
    ns = parser.parse_args(argv)
    ns.out = ns.out.resolve()
    print_run("design_runs.py", argv)
    if ns.step == "grid":
        print(grid(ns.tables or [str(ROOT / "coeffs" / "table_b8.yaml"),
                                 *sorted(str(p) for p in (ROOT / "coeffs").glob("designed_*.yaml"))],
                   [float(v) for v in ns.lambdas.split(",")], ns.radii, ns.headings))
        return 0
    if ns.step == "verify":
        print(verify(ns.tables or sorted(str(p) for p in (ROOT / "coeffs").glob("designed_*.yaml"))))
        return 0
    steps = {"cold": step_cold, "warm": step_warm, "strict": step_strict, "validated": step_validated,
             "sweep": step_sweep}
    for name in (list(steps) if ns.step == "all" else [ns.step] if ns.step in steps else []):
        code = steps[name](ns)
        if code:
            print(f"{name}: homing-design exited {code}", file=sys.stderr)
            return code
    print(summary(ns.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
