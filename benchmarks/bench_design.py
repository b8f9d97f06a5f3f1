"""homing-design's two benchmarks: evaluation throughput per executor, and the
optimiser comparison that chose CMA-ES.

    python benchmarks/bench_design.py throughput            # local in-process, 2 processes, Dask, numpy
    python benchmarks/bench_design.py optimisers            # CMA-ES vs elitist GA, lambda = 0.5
    python benchmarks/bench_design.py all --json out.json
    python benchmarks/bench_design.py all --quick           # small sizes, ~1 min

throughput: one generation's worth of cost evaluations (P candidates x M
starts x 16,000 steps: the 1600 s horizon at dT = 0.1 s), median over
repeats, in cost evaluations per second (each over the M starts) and
trajectories of 16,000 steps per second, for every executor; the start-up of
worker processes and clusters is excluded (shown apart).

optimisers: the same cold start (the reference law's projection), the same
sample (M starts, seed 1) and the same budget in cost evaluations for CMA-ES
and the GA at two population sizes each, two optimiser seeds each; best
worst-case J_Tot(std) against evaluations and CPU-seconds (this process's CPU
time, numba threads included: everything runs in-process), then the final
theta's worst case on the full 100-start sample and on 1000 held-out starts,
beside Table B.8's row.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import coeffs  # noqa: E402
from firmware_py.coefficients import load_table  # noqa: E402
from sim_bridge import design as D  # noqa: E402
from sim_bridge.eval.executors import DaskExecutor, LocalExecutor, usable_cores  # noqa: E402


def machine() -> dict:
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            cpu = next(line.split(":", 1)[1].strip() for line in stream if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import numba
    return {"cpu": cpu, "cores": usable_cores(), "load_average": list(os.getloadavg()),
            "python": sys.version.split()[0], "numpy": np.__version__, "numba": numba.__version__,
            "nice": os.nice(0)}


def throughput(candidates: int, starts: int, duration: float, repeats: int) -> list[dict]:
    settings = D.DesignSettings(samples=starts, duration=duration, max_evals=1)
    x0, scenario = settings.sample(), settings.scenario()
    rng = np.random.default_rng(0)
    thetas = D.reference_start(5) + 3.0 * rng.standard_normal((candidates, 11))
    steps = scenario.steps
    configs = [
        ("local, in-process (numba threads on every core)", lambda: LocalExecutor(1)),
        (f"local, {usable_cores()} processes x 1 numba thread", lambda: LocalExecutor(usable_cores())),
        (f"dask LocalCluster, {usable_cores()} workers x 1 thread", lambda: DaskExecutor(workers=usable_cores())),
        ("local, in-process, numpy backend", lambda: LocalExecutor(1, backend="numpy")),
    ]
    executors, startups = [], []
    for label, make in configs:
        t0 = time.perf_counter()
        try:
            executor = make()
        except ImportError as error:
            print(f"skip {label}: {error}", file=sys.stderr)
            continue
        executor.warm_up(scenario)  # every worker: compile / load the kernel
        executors.append((label, executor))
        startups.append(time.perf_counter() - t0)
    # round robin, so that the machine's noise falls on every executor alike
    times = {label: [] for label, _ in executors}
    outputs = {}
    for round_ in range(repeats):
        for label, executor in executors:
            if "numpy" in label and round_ >= max(1, repeats // 3):
                continue
            t = time.perf_counter()
            outputs[label] = executor.map_costs(thetas, x0, scenario, -60.0, 60.0)
            times[label].append(time.perf_counter() - t)
    rows = []
    reference = outputs[executors[0][0]]
    for (label, executor), startup in zip(executors, startups):
        executor.close()
        out = outputs[label]
        same = bool(np.array_equal(out.j_ise, reference.j_ise) and np.array_equal(out.j_e, reference.j_e))
        wall = statistics.median(times[label])
        rows.append({"executor": label, "startup_s": round(startup, 2), "generation_s": round(wall, 4),
                     "evals_per_s": candidates / wall, "trajectories_per_s": candidates * starts / wall,
                     "ns_per_trajectory_step": wall / (candidates * starts * (steps + 1)) * 1e9,
                     "bit_identical_to_first": same, "repeats": len(times[label]),
                     "spread_s": [round(min(times[label]), 4), round(max(times[label]), 4)]})
        print(f"{label}: {candidates / wall:.1f} evals/s", file=sys.stderr)
    return rows


def optimisers(budget: int, starts: int, seeds: list[int], configs: list[tuple[str, int | None]],
               lam: float = 0.5) -> dict:
    executor = LocalExecutor(1)
    base = D.DesignSettings(lambdas=[lam], samples=starts, seed=1, max_evals=budget, tol=0.0)
    full = dataclasses.replace(base, samples=100)
    held = D.monte_carlo_sample(1000, 2, 100.0)
    b8 = load_table(coeffs.PAPER_TABLE).row(lam).theta
    runs = []
    for name, popsize in configs:
        for seed in seeds:
            settings = dataclasses.replace(base, optimiser=name, popsize=popsize, seed=seed)
            settings.lambdas = [lam]
            # the same sample (seed 1) for everyone; the seed only changes the optimiser's stream
            x0 = base.sample()
            cpu0, wall0 = time.process_time(), time.perf_counter()
            marks = []

            def hook(state, costs, s, marks=marks, cpu0=cpu0):
                marks.append((state.evaluations, time.process_time() - cpu0, state.best_penalised))

            r = D.design(settings, executor, progress=hook, sample=x0)[0]
            cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
            at = {}
            for frac in (0.1, 0.25, 0.5, 1.0):
                target = frac * budget
                at[f"{frac:g}"] = min((m[2] for m in marks if m[0] <= target), default=None)
            def worst(theta, starts, settings=full):
                return D.evaluate_theta(theta, lam, starts, settings, executor)["worst_j_tot_std"]

            runs.append({"optimiser": name, "popsize": popsize or (11 if name == "cmaes" else 200),
                         "seed": seed, "evaluations": r["evaluations"], "cpu_s": round(cpu, 1),
                         "wall_s": round(wall, 1), "best_by_fraction_of_budget": at,
                         "worst_on_sample": r["worst_j_tot_std"],
                         "worst_on_100": worst(r["theta"], full.sample()),
                         "worst_on_1000_heldout": worst(r["theta"], held),
                         "trace": marks[:: max(1, len(marks) // 60)] + marks[-1:], "theta": r["theta"]})
            print(f"{name} pop {popsize} seed {seed}: {r['worst_j_tot_std']:.5f} in {cpu:.0f} CPU s", file=sys.stderr)
    return {"lambda": lam, "budget_evals": budget, "sample": starts,
            "table_b8": {"worst_on_sample": D.evaluate_theta(b8, lam, base.sample(), base, executor)["worst_j_tot_std"],
                         "worst_on_100": D.evaluate_theta(b8, lam, full.sample(), full, executor)["worst_j_tot_std"],
                         "worst_on_1000_heldout": D.evaluate_theta(b8, lam, held, full, executor)["worst_j_tot_std"]},
            "runs": runs}


def markdown(result: dict) -> str:
    out = []
    if "machine" in result:
        m = result["machine"]
        out.append(f"Machine: {m['cpu']}, {m['cores']} cores, load {m['load_average'][0]:.2f} at start, "
                   f"nice {m['nice']}; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}.\n")
    if "throughput" in result:
        t = result["throughput_setup"]
        out.append(f"Throughput: {t['candidates']} candidates x {t['starts']} starts x {t['steps']} steps per call.\n")
        out.append("| executor | cost evaluations / s | trajectories (16,000 steps) / s | ns / trajectory-step | "
                   "start-up | bit-identical |")
        out.append("|---|---|---|---|---|---|")
        for r in result["throughput"]:
            out.append(f"| {r['executor']} | {r['evals_per_s']:.1f} | {r['trajectories_per_s']:.0f} | "
                       f"{r['ns_per_trajectory_step']:.1f} | {r['startup_s']:.1f} s | "
                       f"{'yes' if r['bit_identical_to_first'] else 'NO'} |")
        out.append("")
    if "optimisers" in result:
        o = result["optimisers"]
        b = o["table_b8"]
        out.append(f"Optimisers: lambda = {o['lambda']}, sample {o['sample']} starts (seed 1), budget "
                   f"{o['budget_evals']} cost evaluations, cold start (reference law projected). Table B.8: "
                   f"{b['worst_on_sample']:.5f} on the sample, {b['worst_on_100']:.5f} on 100 starts, "
                   f"{b['worst_on_1000_heldout']:.5f} on 1000 held-out.\n")
        fr = list(o["runs"][0]["best_by_fraction_of_budget"])
        out.append("| optimiser | pop | seed | " + " | ".join(f"best at {float(f) * o['budget_evals']:.0f} evals"
                                                            for f in fr)
                   + " | CPU s | on 100 starts | on 1000 held-out |")
        out.append("|---|---|---|" + "---|" * len(fr) + "---|---|---|")
        for r in o["runs"]:
            cells = " | ".join("-" if v is None else f"{v:.5f}" for v in r["best_by_fraction_of_budget"].values())
            out.append(f"| {r['optimiser']} | {r['popsize']} | {r['seed']} | {cells} | {r['cpu_s']:.0f} | "
                       f"{r['worst_on_100']:.5f} | {r['worst_on_1000_heldout']:.5f} |")
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=("throughput", "optimisers", "all"))
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--budget", type=int, default=None, help="optimisers: cost evaluations per run (default 4000)")
    parser.add_argument("--starts", type=int, default=None, help="optimisers: sample size (default 30)")
    parser.add_argument("--seeds", default="1,2")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    result: dict = {"machine": machine()}
    if args.what in ("throughput", "all"):
        candidates, starts, duration, repeats = (11, 20, 200.0, 3) if args.quick else (11, 100, 1600.0, 15)
        result["throughput_setup"] = {"candidates": candidates, "starts": starts, "steps": int(duration / 0.1)}
        result["throughput"] = throughput(candidates, starts, duration, repeats)
    if args.what in ("optimisers", "all"):
        budget = args.budget or (300 if args.quick else 4000)
        starts = args.starts or (10 if args.quick else 30)
        configs = [("cmaes", None), ("cmaes", 24), ("ga", 50), ("ga", 200)]
        result["optimisers"] = optimisers(budget, starts, [int(s) for s in args.seeds.split(",")], configs)
    text = markdown(result)
    print(text)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as stream:
            json.dump(result, stream, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
