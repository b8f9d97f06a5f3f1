"""Benchmark: what the route round a fence costs the controller, as ratios measured in one run.

    PYTHONPATH=. python benchmarks/bench_route.py            # 5 searches, 10,000 slices a costly fence, 60 s services
    PYTHONPATH=. python benchmarks/bench_route.py --quick    # 2 searches, 1,000 slices, 20 s services

Measured against the targets:

* on the costliest legal fences (sim_bridge.world.costly_fences: 250 buoys in a grid, a ring of buoys,
  a narrow harbour with 100 buoys, five 50-vertex stars, a mix with a keep-in polygon): searches from
  several starts at margins of 2, 8 and 16 m, sliced as the control step slices them
  (ROUTE_WORK_PER_STEP units a step), until at least ``--slices`` slices a fence: the slowest slice (max
  and p99.9) <= a tenth of the control period (10 ms at 10 Hz), the microseconds a unit of work costs,
  and each search's steps and total time (the bound FTC_OA_SRCH caps it); beside the wall time of a slice,
  its CPU time (what the machine's other jobs do not change);
* each costly fence uploaded to the real service homing at 10 Hz in real time: no overrun, the longest
  step (FTC_STEPMX) and the most fence work in a step (FTC_OA_WMX) over the run;
* ten 20-vertex stars strewn along the line from (110, 110) m to the recovery point: a whole search
  (one go) against the control period, and the control steps it takes;
* the service's CPU at 10 Hz homing round those stars (config ``fence:``; the odometry does not follow
  the route, so the service replans whenever it is off it: a worst case) <= 1.5 x its CPU in open
  water, the two runs back to back.

Prints the machine and a markdown table; exits 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import gc
import math
import random
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "support"))
sys.path.insert(0, str(ROOT))

from bench_fence import cpu_ratio  # noqa: E402  (benchmarks/)
from helpers_mavlink import Service  # noqa: E402
from machine import print_checks, print_run  # noqa: E402

from firmware_py.avoidance import PARAMS, ROUTE_WORK_PER_STEP, search_work_bound  # noqa: E402
from firmware_py.fence import Fence, FenceIndex, PolygonZone  # noqa: E402
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic  # noqa: E402
from firmware_py.mavlink.dialect import mavlink  # noqa: E402
from firmware_py.mavlink.units import deg_e7  # noqa: E402
from firmware_py.route_zones import zones_of  # noqa: E402
from sim_bridge.world import costly_fences  # noqa: E402
from firmware_py.route import Route  # noqa: E402
from firmware_py.route_search import RouteSearch  # noqa: E402

PERIOD_S = 0.1
SLICE_TARGET = 0.1  # of a control period
CPU_TARGET = 1.5
START, GOAL = (110.0, 110.0), (0.0, 0.0)
DEFAULTS = {d.name: d.default for d in PARAMS}
MARGIN = DEFAULTS["FTC_OA_MARGIN"]
#: The starts on the costly fences: beyond them all, and two closer in (m).
COSTLY_STARTS = (costly_fences.START, (250.0, -120.0), (160.0, 140.0))
COSTLY_MARGINS = (2.0, 8.0, 16.0)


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
    whole, slices, work, steps, route = [], [], 0, 0, None
    for _ in range(count):
        began = time.perf_counter()
        search = RouteSearch(fence, START, GOAL, MARGIN, index)
        route = search.run()
        whole.append(time.perf_counter() - began)
        work = search.work
        search, steps = RouteSearch(fence, START, GOAL, MARGIN, index), 0
        while True:
            began = time.perf_counter()
            done = search.advance(ROUTE_WORK_PER_STEP)
            slices.append(time.perf_counter() - began)
            steps += 1
            if done is not None:
                break
    assert isinstance(route, Route) and len(route.points) > 3, route
    return {"whole_s": statistics.median(whole), "slice_max_s": max(slices), "slice_p50_s": statistics.median(slices),
            "work": work, "steps": steps, "corners": len(route.points) - 2, "length_m": route.length_m}


def costly_slices(min_slices: int) -> list[dict]:
    """Per costly fence: searches from COSTLY_STARTS at COSTLY_MARGINS, bounded as the avoidance bounds them,
    sliced at ROUTE_WORK_PER_STEP, repeated until ``min_slices`` slices; the slices' times and the searches'."""
    bound = search_work_bound(DEFAULTS)
    rows = []
    for name, build in costly_fences.COSTLY.items():
        fence = build()
        index = FenceIndex(fence)
        index.prepare_clearance()  # as the upload's check thread does
        zones_of(index)
        gc.freeze()  # what the service does once it has started: the index lives as long as the process
        slices, cpu, searches, outcomes, units = [], [], [], {}, 0
        while len(slices) < min_slices:
            for start in COSTLY_STARTS:
                for margin in COSTLY_MARGINS:
                    search = RouteSearch(fence, start, GOAL, margin, index, bound)
                    took, steps = 0.0, 0
                    while True:
                        began, began_cpu = time.perf_counter(), time.thread_time()
                        done = search.advance(ROUTE_WORK_PER_STEP)
                        spent = time.perf_counter() - began
                        slices.append(spent)
                        cpu.append(time.thread_time() - began_cpu)
                        took, steps = took + spent, steps + 1
                        if done is not None:
                            break
                    units += search.work
                    searches.append((took, steps))
                    kind = "route" if isinstance(done, Route) else "bound" if "bound" in done.reason else "no route"
                    outcomes[kind] = outcomes.get(kind, 0) + 1
        ordered, cpu = sorted(slices), sorted(cpu)
        rows.append({"fence": name, "slices": len(slices), "max_s": ordered[-1],
                     "p999_s": ordered[min(len(ordered) - 1, int(0.999 * len(ordered)))],
                     "cpu_max_s": cpu[-1], "cpu_p999_s": cpu[min(len(cpu) - 1, int(0.999 * len(cpu)))],
                     "median_s": statistics.median(ordered), "us_per_unit": 1e6 * sum(slices) / units,
                     "search_median_s": statistics.median(t for t, _ in searches),
                     "search_max_s": max(t for t, _ in searches), "steps_max": max(n for _, n in searches),
                     "outcomes": outcomes})
    return rows


def fence_items(fence: Fence) -> list[tuple]:
    """The MISSION_ITEM_INTs of ``fence`` (command, param1, lat, lon)."""
    items = []
    for zone in fence.polygons:
        command = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if zone.inclusion
                   else mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        items += [(command, float(len(zone.vertices)), *to_geodetic(x, y, DEFAULT_ORIGIN)) for x, y in zone.vertices]
    for c in fence.circles:
        command = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if c.inclusion else mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
        items.append((command, float(c.radius), *to_geodetic(*c.centre, DEFAULT_ORIGIN)))
    return items


def upload_while_homing(fence: Fence, duration: float) -> dict:
    """``fence`` uploaded to the real service homing at 10 Hz in real time a third into a run of ``duration``
    s, the odometry flowing from the costly fences' start towards the point all along; the loop's
    overruns and longest step (its statistics line) and the most fence work in a step (FTC_OA_WMX)."""
    items = fence_items(fence)
    with tempfile.TemporaryDirectory() as folder:
        s = Service(Path(folder), [], config="param_defaults: {FTC_RATE_HZ: 10}\n",
                    launcher=[sys.executable, "-m", "firmware_py"])
        try:
            s.connect_gcs()
            x, y = costly_fences.START
            s.send_odometry(x, y, math.pi)
            s.arm()
            end = time.monotonic() + duration
            upload_at, acked, work = end - 2.0 * duration / 3.0, None, 0
            next_send = time.monotonic()
            while time.monotonic() < end:
                now = time.monotonic()
                if now >= next_send:
                    x -= 0.05
                    s.send_odometry(x, y, math.pi)
                    next_send += 0.1
                if upload_at is not None and now >= upload_at:
                    s.gcs.mav.mission_count_send(1, 1, len(items), mavlink.MAV_MISSION_TYPE_FENCE)
                    upload_at = None
                for m in s.gcs.drain(0.0):
                    kind = m.get_type()
                    if kind == "MISSION_REQUEST_INT" and m.mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
                        command, p1, lat, lon = items[m.seq]
                        s.gcs.mav.mission_item_int_send(1, 1, m.seq, 0, command, 0, 1, p1, 0, 0, 0, deg_e7(lat),
                                                        deg_e7(lon), 0.0, mavlink.MAV_MISSION_TYPE_FENCE)
                    elif kind == "MISSION_ACK" and acked is None:
                        acked = m.type == mavlink.MAV_MISSION_ACCEPTED
                    elif kind == "NAMED_VALUE_INT" and m.name == "FTC_OA_WMX":
                        work = max(work, m.value)
                s.plant.drain(0.0)
                time.sleep(max(0.0, min(next_send, end, time.monotonic() + 0.002) - time.monotonic()))
            assert s.terminate() == 0, s.stderr
            overruns, step_max = re.findall(r"overruns=(\d+) step_max=([\d.]+)ms", s.stdout)[-1]
        finally:
            s.close()
    return {"accepted": acked, "overruns": int(overruns), "step_max_ms": float(step_max), "work_max": work}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--searches", type=int, default=5)
    parser.add_argument("--slices", type=int, default=10_000, help="slices timed on each costly fence (default 10000)")
    parser.add_argument("--duration", type=float, default=60.0, help="each service run, s (default 60)")
    parser.add_argument("--upload-s", type=float, default=30.0, help="each costly fence's upload run, s (default 30)")
    parser.add_argument("--quick", action="store_true", help="2 searches, 1000 slices, 20 s and 10 s services")
    args = parser.parse_args(argv)
    count, slices, duration, upload_s = ((2, 1000, 20.0, 10.0) if args.quick
                                         else (args.searches, args.slices, args.duration, args.upload_s))
    print_run("bench_route.py", argv)
    rows = []
    for row in costly_slices(slices):
        slice_ms, p999_ms = 1e3 * row["max_s"], 1e3 * row["p999_s"]
        outcomes = ", ".join(f"{n} {kind}" for kind, n in sorted(row["outcomes"].items()))
        rows += [
            (f"{row['fence']}: slowest slice, p99.9 ({row['slices']} slices; median {1e3 * row['median_s']:.2f} ms; "
             f"CPU {1e3 * row['cpu_max_s']:.2f} ms, {1e3 * row['cpu_p999_s']:.2f} ms)",
             f"{slice_ms:.2f} ms, {p999_ms:.2f} ms", f"<= {1e3 * SLICE_TARGET * PERIOD_S:g} ms",
             slice_ms <= 1e3 * SLICE_TARGET * PERIOD_S and p999_ms <= 1e3 * SLICE_TARGET * PERIOD_S),
            (f"{row['fence']}: us a unit of work; a search's time (median, max) and most steps ({outcomes})",
             f"{row['us_per_unit']:.3f} us; {1e3 * row['search_median_s']:.0f} ms, {1e3 * row['search_max_s']:.0f} ms; "
             f"{row['steps_max']} steps", "-", None)]
    for name, build in costly_fences.COSTLY.items():
        run = upload_while_homing(build(), upload_s)
        rows.append((f"{name} uploaded homing at 10 Hz ({upload_s:g} s): overruns; longest step; most work a step",
                     f"{run['overruns']}; {run['step_max_ms']:.2f} ms; {run['work_max']} units",
                     "0 overruns, accepted", run["overruns"] == 0 and run["accepted"] is True))
    plan = searches(count)
    cpu = cpu_ratio(duration, route_fence())
    slice_ratio = plan["slice_max_s"] / PERIOD_S
    return print_checks(rows + [
        ("route, 10 x 20 fence", f"{plan['corners']} corners, {plan['length_m']:.0f} m, {plan['work']} units of work",
         "-", None),
        ("whole search / control period", f"{plan['whole_s'] / PERIOD_S:.2f} ({1e3 * plan['whole_s']:.1f} ms)",
         "-", None),
        (f"control steps to a route ({ROUTE_WORK_PER_STEP} units a step)", str(plan["steps"]), "-", None),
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
