"""Speed of the foundation: one law evaluation, one mission, the batch evaluator.

    python benchmarks/bench_foundation.py            # full: 10,000 trajectories x 16,000 steps
    python benchmarks/bench_foundation.py --quick    # ~10 s: 8,192 x 2,000 steps, same targets

Prints the machine and a markdown table of medians over repeats, and exits 1
if a target is missed (2 if a result disagrees with the scalar evaluator):

* FourierLaw.command, one call: <= 3 us;
* simulate(), one 1600 s mission (Euler, dt 0.1 s, chi_0w): <= 0.15 s;
* evaluate_batch with the power model, per trajectory-step, for each backend
  that is installed: <= 100 ns;
* what the current-aware battery policy adds onboard per control step (the
  position and current estimators on every sample, the policy deciding once a
  second and blending theta every step), pure Python: <= 20 us; and the same with
  the policy's rollouts (mean and longest step; for information).

Timings on a shared, noisy machine: medians, not minima; the load average at
the start is printed beside them.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
#: The extended law's design: a record, not shipped (README).
EXTENDED_TABLE = Path(__file__).resolve().parents[1] / "docs" / "design" / "acceptance" / "designed_extended_n5.yaml"

from machine import cpu_seconds, describe  # benchmarks/machine.py

import coeffs  # noqa: E402
from firmware_py.adaptive import AdaptiveFourierLaw  # noqa: E402
from firmware_py.coefficients import load_table  # noqa: E402
from firmware_py.hold import HoldGate  # noqa: E402
from firmware_py.law import FourierLaw, SampledLaw, thruster_pair  # noqa: E402
from firmware_py.model.plant import Plant, Scenario  # noqa: E402
from firmware_py.model.rollout import automatic_law  # noqa: E402
from firmware_py.model.vehicle import load_vehicle  # noqa: E402
from firmware_py.navigation import PositionEstimator  # noqa: E402
from firmware_py.planner import Standing  # noqa: E402
from firmware_py.sea_current_estimate import CurrentEstimator, in_line_of_sight  # noqa: E402
from firmware_py.service.rollout_helper import HelperPlanner, RolloutHelper  # noqa: E402
from sim_bridge.eval.batch import evaluate_batch, numba_available  # noqa: E402
from sim_bridge.eval.evaluator import simulate  # noqa: E402
from sim_bridge.world.sensors import SENSOR_PRESETS, NavigationSensors  # noqa: E402

LAW_TARGET_US = 3.0
EXTENDED_LAW_TARGET_US = 5.0
MISSION_TARGET_S = 0.15
BATCH_TARGET_NS = 100.0
ESTIMATION_TARGET_US = 20.0
AGREEMENT = 1e-9  # relative, batch vs scalar, on the spot-checked trajectories


def machine() -> dict:
    info = describe()
    info["numpy"] = np.__version__
    info["numba"] = None
    if numba_available():
        import numba
        info["numba"] = f"{numba.__version__} ({numba.get_num_threads()} threads)"
    return info


def extended_law() -> FourierLaw:
    """The extended law of the shipped schema-3 table, every series in: what one
    evaluation costs onboard when its hold expires."""
    table = load_table(EXTENDED_TABLE)
    law = table.law(table.lambdas[0])
    return law.law if isinstance(law, SampledLaw) else law


def bench_law(repeats: int, number: int, law=None) -> float:
    """Median time of one law.command call (us; default the paper's FourierLaw), over varied states
    (moving: r and u matter to an extended law)."""
    law = FourierLaw(load_table(coeffs.PAPER_TABLE).row(0.05).theta) if law is None else law
    states = [(100.0 * math.cos(b), 100.0 * math.sin(b), 1.7 * b, 0.0, 0.0, 0.1 * math.sin(3 * b), 0.3 + 0.1 * b)
              for b in np.linspace(-3.0, 3.0, 16)]
    command = law.command

    def calls() -> None:
        for x, y, psi, x_r, y_r, r, u in states:
            command(x, y, psi, x_r, y_r, r, u)

    times = timeit.repeat(calls, number=max(1, number // len(states)), repeat=repeats)
    return statistics.median(times) / (max(1, number // len(states)) * len(states)) * 1e6


def bench_mission(repeats: int, duration: float = 1600.0) -> float:
    """Median wall time of one mission from chi_0w, 1600 s unless ``duration`` (s)."""
    law = FourierLaw(load_table(coeffs.PAPER_TABLE).row(0.05).theta)
    scenario = Scenario(duration=duration)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        simulate(law, scenario, 0.05)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def bench_onboard_estimation(repeats: int, rollouts: str | None = None) -> dict:
    """The control step's estimators and battery policy alone (composed here to time just them), over
    the samples of a recorded 1600 s mission from chi_0w on GNSS sensors (a fix every other step) in a
    0.5 v_f current with a 60 kJ battery. ``rollouts``: None (off), "in-step" (firmware_py.planner's
    rounds a slice per control step) or "helper" (the service's: a helper process,
    firmware_py.service.rollout_helper); the planner's defaults (the first round 120 s in, then every
    300 s, 1000 model steps per control step). The steps run back to back; with the helper, the
    loop waits outside its timing while the helper computes a round, as at 10 Hz the helper's
    ~1 s is ~10 of the round's ~300 control steps: back to back, the loop would run while the
    helper does nearly all the time, and share the core's caches with it.

    Returns the median over repeats of the mean per control step (µs) and the longest single
    step (µs), and with the helper its CPU per control step (µs, from /proc)."""
    table = load_table(coeffs.PAPER_TABLE)
    scenario = Scenario(current=(0.02, -0.025), battery_energy_j=60e3, reach_radius=3.0)
    plant, driver = Plant(scenario), FourierLaw(table.row(0.5).theta)
    measure = NavigationSensors(SENSOR_PRESETS["gnss"], scenario.dt, 0).measure
    samples = []
    for step in range(scenario.steps + 1):
        fix_x, fix_y, psi, u, v, r = measure(step, plant.state)
        samples.append((plant.t_s, None if fix_x != fix_x else (fix_x, fix_y), psi, u, v, r, plant.energy_left_j))
        x, y, true_psi = plant.state[:3]
        plant.command(*thruster_pair(driver.command(x, y, true_psi, 0.0, 0.0), scenario.failed_side))
        plant.step()
    means, longest, helper_us = [], 0.0, []
    clock = time.perf_counter  # the waits for the helper are outside the timed steps
    # The service forks its helper once, at start; the first writes to each page shared with it
    # after that are copied once (a one-time cost of the first repeat here: the median drops it).
    helper = None
    if rollouts == "helper":
        helper = RolloutHelper()
        helper.start()
    for _ in range(repeats):
        position, current = PositionEstimator(), CurrentEstimator()
        if rollouts is None:
            law = AdaptiveFourierLaw(table, scenario.failed_side)
        else:
            law = automatic_law(table, scenario, HoldGate(3.0, 6.0))
            if helper is not None:
                planner = law.planner
                law.planner = HelperPlanner(planner.model, planner.thetas, planner.settings, helper)
                helper_cpu0 = cpu_seconds(helper.process.pid)
        total = 0.0
        for t, fix, psi, u, v, r, energy in samples:
            while helper is not None and law.planner.computing:
                pass  # spinning, not sleeping: a sleep here would time the next steps cold, unlike the others
            begin = clock()
            here = position.update(t, fix, psi, u, v)
            estimate = current.update(t, fix, psi, u, v)
            if here is not None:
                along_across = in_line_of_sight(estimate, here[0], here[1], 0.0, 0.0)
                def standing(t=t, here=here, psi=psi, u=u, v=v, r=r, estimate=estimate, energy=energy):
                    return Standing(t, (here[0], here[1], psi, u, v, r), False,
                                    (estimate.north_mps, estimate.east_mps) if math.isfinite(estimate.north_mps)
                                    else None, energy, 1600.0 - t)
                law.observe(t, energy, math.hypot(*here), 1600.0 - t, True, along_across, standing)
            spent = clock() - begin
            total += spent
            longest = max(longest, spent)
        means.append(total / len(samples))
        if rollouts is not None:
            assert law.planner.rounds == 5, law.planner.rounds  # at 120, 420, ..., 1320 s
        if helper is not None:
            assert law.planner.late_rounds == 0
            helper_us.append((cpu_seconds(helper.process.pid) - helper_cpu0) / len(samples) * 1e6)
    if helper is not None:
        helper.close()
    return {"mean_us": statistics.median(means) * 1e6, "longest_us": longest * 1e6,
            "helper_us": statistics.median(helper_us) if helper_us else None}


def batch_inputs(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Starts 100 m from home in all directions and headings, one table row each."""
    rng = np.random.default_rng(seed)
    bearing = rng.uniform(-math.pi, math.pi, count)
    x0 = np.zeros((count, 6))
    x0[:, 0], x0[:, 1] = 100.0 * np.cos(bearing), 100.0 * np.sin(bearing)
    x0[:, 2] = rng.uniform(-math.pi, math.pi, count)
    thetas = np.array([row.theta for row in load_table(coeffs.PAPER_TABLE).rows])
    return x0, thetas[np.arange(count) % len(thetas)]


def bench_batch(backend: str, count: int, duration: float, repeats: int, vehicle=None) -> dict:
    """Median ns per trajectory-step (steps = duration / dt) and a scalar spot check."""
    vehicle = vehicle or load_vehicle("paper")
    scenario = Scenario.for_vehicle(vehicle, duration=duration)
    x0, theta = batch_inputs(count)
    start = time.perf_counter()
    evaluate_batch(x0[:4], theta[:4], Scenario.for_vehicle(vehicle, duration=1.0), backend=backend)  # warm up
    warm_up = time.perf_counter() - start
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = evaluate_batch(x0, theta, scenario, backend=backend)
        times.append(time.perf_counter() - start)
    steps = count * scenario.steps
    worst = 0.0
    for k in range(min(3, count)):  # the numbers must be right, not just fast
        ref = simulate(FourierLaw(tuple(theta[k])), Scenario.for_vehicle(vehicle, x0=tuple(x0[k]), duration=duration))
        worst = max(worst, abs(result.j_ise[k] / ref.j_ise - 1.0), abs(result.j_e[k] / ref.j_e - 1.0))
        if (ref.t_reach_s is None) != bool(np.isnan(result.t_reach_s[k])) or (
                ref.t_reach_s is not None and ref.t_reach_s != result.t_reach_s[k]):
            worst = math.inf
    return {"backend": backend, "trajectories": count, "steps": scenario.steps,
            "ns_per_trajectory_step": statistics.median(times) / steps * 1e9,
            "best_ns_per_trajectory_step": min(times) / steps * 1e9,
            "median_wall_s": statistics.median(times), "warm_up_s": warm_up, "worst_relative_error": worst}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller batch (8,192 x 2,000 steps), ~10 s")
    parser.add_argument("--trajectories", type=int, help="batch size M (default 10,000; quick 8,192)")
    parser.add_argument("--duration", type=float, help="batch mission length in s (default 1600; quick 200)")
    parser.add_argument("--repeats", type=int, help="repeats per measurement (default 5 / 3 for the batch)")
    parser.add_argument("--backends", default="numpy,numba", help="comma-separated batch backends")
    parser.add_argument("--vehicle", default="paper",
                        help="the batch's vehicle (default paper; dsor has the thruster dynamics on)")
    parser.add_argument("--json", type=Path, help="also write the results to this file")
    args = parser.parse_args(argv)

    count = args.trajectories or (8_192 if args.quick else 10_000)
    duration = args.duration or (200.0 if args.quick else 1600.0)
    repeats = args.repeats or (3 if args.quick else 5)
    batch_repeats = args.repeats or 3
    info = machine()
    rows = []  # (measure, value text, target text, ok)

    law_us = bench_law(repeats, 20_000 if args.quick else 100_000)
    rows.append(("FourierLaw.command, one call", f"{law_us:.2f} µs", f"≤ {LAW_TARGET_US:g} µs",
                 law_us <= LAW_TARGET_US))
    extended_us = bench_law(repeats, 20_000 if args.quick else 100_000, extended_law())
    rows.append((f"the extended law ({EXTENDED_TABLE.name}: N = 5, M = 5, K = 5), one evaluation",
                 f"{extended_us:.2f} µs", f"≤ {EXTENDED_LAW_TARGET_US:g} µs", extended_us <= EXTENDED_LAW_TARGET_US))
    mission_s = bench_mission(repeats)
    rows.append(("simulate(), one 1600 s mission (Euler, χ0w)", f"{mission_s:.3f} s", f"≤ {MISSION_TARGET_S:g} s",
                 mission_s <= MISSION_TARGET_S))
    estimation_us = bench_onboard_estimation(repeats)["mean_us"]
    rows.append(("onboard estimation + battery policy, per control step (GNSS, 0.5 v_f, 60 kJ)",
                 f"{estimation_us:.1f} µs", f"≤ {ESTIMATION_TARGET_US:g} µs", estimation_us <= ESTIMATION_TARGET_US))
    if not args.quick:
        helped = bench_onboard_estimation(max(1, repeats // 2), rollouts="helper")
        rows.append(("the same with the policy's rollouts in the service's helper process (5 rounds), per control "
                     "step in the loop: mean / longest", f"{helped['mean_us']:.1f} µs / {helped['longest_us']:.0f} µs",
                     f"≤ {ESTIMATION_TARGET_US:g} µs", helped["mean_us"] <= ESTIMATION_TARGET_US))
        rows.append(("  the helper's CPU per control step (its rounds, in its own process)",
                     f"{helped['helper_us']:.0f} µs", "(info)", None))
        rolled = bench_onboard_estimation(max(1, repeats // 2), rollouts="in-step")
        rows.append(("the same with the rollouts in the control step (homing-eval's way), mean / longest",
                     f"{rolled['mean_us']:.0f} µs / {rolled['longest_us'] / 1000:.1f} ms", "(info)", None))
    batches = []
    for backend in [b.strip() for b in args.backends.split(",") if b.strip()]:
        if backend == "numba" and not numba_available():
            rows.append(("evaluate_batch, numba", "not installed", f"≤ {BATCH_TARGET_NS:g} ns", None))
            continue
        result = bench_batch(backend, count, duration, batch_repeats, load_vehicle(args.vehicle))
        batches.append(result)
        rows.append((f"evaluate_batch, {backend}, {count:,} × {result['steps']:,} steps (with power"
                     + ("" if args.vehicle == "paper" else f", vehicle {args.vehicle}") + ")",
                     f"{result['ns_per_trajectory_step']:.1f} ns/trajectory-step "
                     f"({result['median_wall_s']:.2f} s; warm-up {result['warm_up_s']:.2f} s)",
                     f"≤ {BATCH_TARGET_NS:g} ns", result["ns_per_trajectory_step"] <= BATCH_TARGET_NS))

    if any(b["backend"] == "numba" for b in batches):
        import numba
        info["numba"] += f", threading layer {numba.threading_layer()}"
    print(f"Machine: {info['cpu']}, {info['cores']} cores ({info['usable_cores']} usable), "
          f"load average {info['load_average_1min']} at start")
    print(f"Python {info['python']}, numpy {info['numpy']}, numba {info['numba'] or 'not installed'}")
    print(f"Medians over {repeats} repeats ({batch_repeats} for the batch).\n")
    print("| measure | median | target | |")
    print("|---|---|---|---|")
    for measure, value, target, ok in rows:
        status = "n/a" if ok is None else "ok" if ok else "**MISSED**"
        print(f"| {measure} | {value} | {target} | {status} |")

    wrong = [b for b in batches if not b["worst_relative_error"] <= AGREEMENT]
    for b in wrong:
        print(f"\nERROR: {b['backend']} disagrees with simulate(): relative error {b['worst_relative_error']:.3g}")
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "law_us": law_us, "extended_law_us": extended_us,
                                         "mission_s": mission_s,
                                         "estimation_us": estimation_us,
                                         "batch": batches}, indent=2) + "\n", encoding="utf-8")
    if wrong:
        return 2
    return 0 if all(ok is not False for *_, ok in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
