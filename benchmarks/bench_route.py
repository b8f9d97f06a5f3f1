"""Benchmark: what the route round a fence costs the controller, as ratios measured in one run.

    PYTHONPATH=. python benchmarks/bench_route.py            # 5 searches, 60 s services
    PYTHONPATH=. python benchmarks/bench_route.py --quick    # 2 searches, 20 s services

The fence is 10 keep-out polygons of 20 vertices (stars of 8-15 m) strewn along the straight line from
(110, 110) m to the recovery point at the origin, so the route bends round several. Measured against
the targets:

* a whole search (firmware_py.route.RouteSearch, one go) against the control period, and how many
  control steps it takes at ROUTE_TESTS_PER_STEP segment tests a step;
* the slowest slice of a search (one step's share, what the control step does) <= a tenth of the
  control period (10 ms at 10 Hz): no control step waits for a plan;
* the service's CPU at 10 Hz homing round that fence (config ``fence:``; the odometry does not follow
  the route, so the service replans whenever it is off it: a worst case) <= 1.5 x its CPU in open
  water, the two runs back to back.

Prints the machine and a markdown table; exits 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "support"))
sys.path.insert(0, str(ROOT))

from bench_fence import cpu_ratio  # noqa: E402  (benchmarks/)
from machine import print_checks, print_run  # noqa: E402

from firmware_py.avoidance import PARAMS, ROUTE_TESTS_PER_STEP  # noqa: E402
from firmware_py.fence import Fence, FenceIndex, PolygonZone  # noqa: E402
from firmware_py.route import Route  # noqa: E402
from firmware_py.route_search import RouteSearch  # noqa: E402

PERIOD_S = 0.1
SLICE_TARGET = 0.1  # of a control period
CPU_TARGET = 1.5
START, GOAL = (110.0, 110.0), (0.0, 0.0)
MARGIN = {d.name: d.default for d in PARAMS}["FTC_OA_MARGIN"]


def route_fence(seed: int = 3) -> Fence:
    """Ten 20-vertex stars along the line from START to GOAL, each within 12 m of it."""
    rng = random.Random(seed)
    zones = []
    for k in range(10):
        along = 0.2 + 0.6 * k / 9
        cx, cy = START[0] * along, START[1] * along
        offset = rng.uniform(-12.0, 12.0) / math.sqrt(2.0)
        cx, cy = cx + offset, cy - offset
        radius = rng.uniform(8.0, 15.0)
        zones.append(PolygonZone(tuple((cx + radius * (1.0 if i % 2 == 0 else 0.6) * math.cos(2 * math.pi * i / 20),
                                        cy + radius * (1.0 if i % 2 == 0 else 0.6) * math.sin(2 * math.pi * i / 20))
                                       for i in range(20)), False))
    return Fence(polygons=tuple(zones))


def searches(count: int) -> dict:
    fence = route_fence()
    index = FenceIndex(fence)
    index.clearance(*START)  # its distance grid built once, as the service's is after the first query
    whole, slices, tests, steps, route = [], [], 0, 0, None
    for _ in range(count):
        began = time.perf_counter()
        search = RouteSearch(fence, START, GOAL, MARGIN, index)
        route = search.run()
        whole.append(time.perf_counter() - began)
        tests = search.tests
        search, steps = RouteSearch(fence, START, GOAL, MARGIN, index), 0
        while True:
            began = time.perf_counter()
            done = search.advance(ROUTE_TESTS_PER_STEP)
            slices.append(time.perf_counter() - began)
            steps += 1
            if done is not None:
                break
    assert isinstance(route, Route) and len(route.points) > 3, route
    return {"whole_s": statistics.median(whole), "slice_max_s": max(slices), "slice_p50_s": statistics.median(slices),
            "tests": tests, "steps": steps, "corners": len(route.points) - 2, "length_m": route.length_m}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--searches", type=int, default=5)
    parser.add_argument("--duration", type=float, default=60.0, help="each service run, s (default 60)")
    parser.add_argument("--quick", action="store_true", help="2 searches, 20 s services")
    args = parser.parse_args(argv)
    count, duration = (2, 20.0) if args.quick else (args.searches, args.duration)
    print_run("bench_route.py", argv)
    plan = searches(count)
    cpu = cpu_ratio(duration, route_fence())
    slice_ratio = plan["slice_max_s"] / PERIOD_S
    return print_checks([
        ("route, 10 x 20 fence", f"{plan['corners']} corners, {plan['length_m']:.0f} m, {plan['tests']} segment tests",
         "-", None),
        ("whole search / control period", f"{plan['whole_s'] / PERIOD_S:.2f} ({1e3 * plan['whole_s']:.1f} ms)",
         "-", None),
        (f"control steps to a route ({ROUTE_TESTS_PER_STEP} tests a step)", str(plan["steps"]), "-", None),
        ("slowest slice / control period", f"{slice_ratio:.3f} ({1e3 * plan['slice_max_s']:.2f} ms; median "
         f"{1e3 * plan['slice_p50_s']:.2f} ms)", f"<= {SLICE_TARGET}", slice_ratio <= SLICE_TARGET),
        ("service CPU at 10 Hz, open water", f"{cpu['open_pct']:.2f} %", "-", None),
        ("service CPU at 10 Hz, homing round the fence", f"{cpu['fence_pct']:.2f} %", "-", None),
        ("service CPU round the fence / open water", f"{cpu['ratio']:.3f}x", f"<= {CPU_TARGET}x",
         cpu["ratio"] <= CPU_TARGET),
        ("loop overruns round the fence", str(cpu["overruns"]), "0", cpu["overruns"] == 0),
    ])


if __name__ == "__main__":
    sys.exit(main())
