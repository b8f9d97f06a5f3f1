"""Benchmark: what a fence costs the controller, as ratios measured in one run.

    PYTHONPATH=. python benchmarks/bench_fence.py              # 20,000 steps in-process, 60 s services
    PYTHONPATH=. python benchmarks/bench_fence.py --quick      # 5,000 steps, 20 s services
    PYTHONPATH=. python benchmarks/bench_fence.py --steps 1000 --duration 3 --upload-s 4 --acks 3   # the tests' smoke run

The fence is 10 polygons x 20 vertices (one keep-in polygon around the mission area, nine keep-out
star-shaped polygons beside the track), the size of #26's target. Measured against the targets:

* the control step (firmware_py.controller.Controller.lockstep: armed, homing, the breach verdict
  and the avoidance's steering round the fence on every step: firmware_py.avoidance) with the fence
  <= 1.25 x the same step without one, on a track that follows the route with the law's loops: the
  two cores are stepped in turns, in blocks, over the same track, and the medians of the blocks
  compared; and, for information, the same on a spiral that leaves the route (a new search every
  OFF_ROUTE_S);
* the service's CPU at 10 Hz (the real process, real time, utime + stime from /proc) with the
  fence (config ``fence:``) <= 1.2 x its CPU without one: the two runs back to back;
* the check of the largest fence (firmware_py.fence.validate_fence: the exact self-intersection test of
  one 250-vertex star) <= 50 ms, the median of 5;
* the loop while the largest fence the service takes (one 250-vertex star, radii 1000 m and 1 m:
  the costliest index to build) is uploaded to it, homing at 10 Hz: no overrun, and the loop's
  worst jitter against its p99 over the same run (the check runs in a worker thread);
* a small upload's MISSION_ACK (a 4-vertex square, and a clear by MISSION_COUNT 0), each sent just
  after a HEARTBEAT (the start of the service's 1 Hz round), in real time at 10 Hz and in lockstep:
  the last item to the ACK <= one control period (100 ms), the worst of --acks of each.

Prints the machine and a markdown table; exits 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "support"))
sys.path.insert(0, str(ROOT))

from bench_controller import realtime_run  # noqa: E402  (benchmarks/)
from helpers_core import TABLE, odometry  # noqa: E402
from helpers_mavlink import Service, mavlink  # noqa: E402
from helpers_mission import ZONE, last_item_to_ack, polygon  # noqa: E402
from machine import print_checks, print_run  # noqa: E402

from firmware_py import law_selector  # noqa: E402
from firmware_py.controller import Controller  # noqa: E402
from firmware_py.fence import Fence, PolygonZone, validate_fence  # noqa: E402
from firmware_py.geo import DEFAULT_ORIGIN, to_geodetic  # noqa: E402
from firmware_py.mavlink.units import deg_e7  # noqa: E402
from firmware_py.params import ParamStore  # noqa: E402
from firmware_py.plan_file import Plan, plan_to_json, to_geo_fence  # noqa: E402
from firmware_py.service.param_registry import registry  # noqa: E402

STEP_TARGET = 1.25
CPU_TARGET = 1.2
VALIDATE_TARGET_MS = 50.0
ACK_TARGET_MS = 100.0  # one control period at 10 Hz
VERTICES = 20


def star(cx: float, cy: float, radius: float, inclusion: bool = False) -> PolygonZone:
    """A star-shaped polygon of VERTICES vertices around (cx, cy) m, radii between 0.6 and 1 x radius."""
    points = []
    for k in range(VERTICES):
        angle = 2.0 * math.pi * k / VERTICES
        r = radius * (1.0 if k % 2 == 0 else 0.6)
        points.append((cx + r * math.cos(angle), cy + r * math.sin(angle)))
    return PolygonZone(tuple(points), inclusion)


def benchmark_fence() -> Fence:
    """One keep-in polygon of 400 m radius around the origin, nine keep-out ones of 8 m radius in a
    ring at 120 m (the χ0w track runs from (70, 70) to the origin, clear of them)."""
    keep_out = [star(120.0 * math.cos(a), 120.0 * math.sin(a), 8.0)
                for a in (2.0 * math.pi * (k + 0.5) / 9 for k in range(9))]
    return Fence(polygons=(star(0.0, 0.0, 400.0, inclusion=True), *keep_out))


def armed_core(plan: Plan | None) -> Controller:
    store = ParamStore(registry(), law_selector.param_fixups(TABLE))
    store.update({"FTC_LAMBDA": 0.05})  # a fixed set: the step, not the battery policy's rollouts
    core = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN)
    if plan is not None:
        core.replace_plan(plan)
    core.arm(0.0)
    return core


def along_route(steps: int) -> list:
    """ODOMETRY samples from χ0w along the line to the origin (the route here: the zones are clear of it),
    looping ±2 m across it as the law does (what the step sees on a flight)."""
    ux, uy = math.cos(0.785), math.sin(0.785)
    samples = []
    for i in range(steps):
        along, across = 99.4 * (1.0 - i / (1.2 * steps)), 2.0 * math.sin(0.05 * i)
        samples.append(odometry(0.1 * (i + 1), (along * ux - across * uy, along * uy + across * ux, 5.14 + 0.01 * i,
                                                0.5, 0.0, 0.02)))
    return samples


def track(steps: int) -> list:
    """ODOMETRY samples along a closing spiral from χ0w towards the origin: off its route most of the
    way, so the avoidance plans afresh every OFF_ROUTE_S (a vehicle swept about)."""
    samples = []
    for i in range(steps):
        t = 0.1 * (i + 1)
        radius = 99.4 * (1.0 - i / (1.2 * steps))
        angle = 0.785 + 0.002 * i
        samples.append(odometry(t, (radius * math.cos(angle), radius * math.sin(angle), 5.14 + 0.01 * i,
                                    0.5, 0.0, 0.02)))
    return samples


def step_ratio(steps: int, block: int = 500, path=along_route) -> dict:
    plan = Plan(fence=to_geo_fence(benchmark_fence(), DEFAULT_ORIGIN))
    cores = {"open": armed_core(None), "fence": armed_core(plan)}
    samples = path(steps)
    times: dict[str, list[float]] = {"open": [], "fence": []}
    for start in range(0, steps, block):
        chunk = samples[start:start + block]
        for name in (("open", "fence") if (start // block) % 2 == 0 else ("fence", "open")):
            core = cores[name]
            began = time.perf_counter()
            for odo in chunk:
                core.lockstep(odo)
            times[name].append((time.perf_counter() - began) / len(chunk))
    open_us, fence_us = (1e6 * statistics.median(times[n]) for n in ("open", "fence"))
    assert cores["fence"].geofence.present and cores["fence"].status.fence.breach_count == 0
    return {"open_us": open_us, "fence_us": fence_us, "ratio": fence_us / open_us}


def cpu_ratio(duration: float, fence: Fence | None = None) -> dict:
    """The service's CPU at 10 Hz with ``fence`` (default: benchmark_fence) in force, against none."""
    with tempfile.TemporaryDirectory() as folder:
        workdir = Path(folder)
        plan_path = workdir / "bench.plan"
        zones = benchmark_fence() if fence is None else fence
        plan_path.write_text(json.dumps(plan_to_json(Plan(fence=to_geo_fence(zones, DEFAULT_ORIGIN)))))
        open_run = realtime_run(workdir / "open", duration, 10, fifo=False)
        fence_run = realtime_run(workdir / "fence", duration, 10, fifo=False, extra_config=f"fence: {plan_path}\n")
    return {"open_pct": open_run["service_cpu_pct"], "fence_pct": fence_run["service_cpu_pct"],
            "ratio": fence_run["service_cpu_pct"] / open_run["service_cpu_pct"], "overruns": fence_run["overruns"],
            "jitter_max_ms": fence_run["jitter_max_ms"]}


def largest_star(n: int = 250) -> list[tuple[float, float]]:
    """The costliest fence the service takes: one star of ``n`` vertices, radii 1000 m and 1 m, around
    a point 2 km away (local m)."""
    return [(2000.0 + (1000.0 if k % 2 == 0 else 1.0) * math.cos(2 * math.pi * k / n),
             (1000.0 if k % 2 == 0 else 1.0) * math.sin(2 * math.pi * k / n)) for k in range(n)]


def validate_ms(repeats: int = 5) -> float:
    """Median wall time (ms) of validate_fence on the largest star (the exact self-intersection test)."""
    fence = Fence(polygons=(PolygonZone(tuple(largest_star()), False),))
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        validate_fence(fence)
        times.append(1e3 * (time.perf_counter() - started))
    return statistics.median(times)


def largest_fence_upload(duration: float) -> dict:
    """Upload the costliest fence (largest_star) to the real service homing at 10 Hz, the odometry
    flowing all along."""
    points = largest_star()
    n = len(points)
    items = [to_geodetic(x, y, DEFAULT_ORIGIN) for x, y in points]
    with tempfile.TemporaryDirectory() as folder:
        s = Service(Path(folder), [], config="param_defaults: {FTC_RATE_HZ: 10}\n",
                    launcher=[sys.executable, "-m", "firmware_py"])
        try:
            s.connect_gcs()
            s.arm()
            x, end, acked_after = 70.0, time.monotonic() + duration, None
            started = None
            next_send = time.monotonic()
            while time.monotonic() < end:
                now = time.monotonic()
                if now >= next_send:
                    x -= 0.05
                    s.send_odometry(x, 70.0, 3.9)
                    next_send += 0.1
                if started is None and now > end - 0.6 * duration:
                    s.gcs.mav.mission_count_send(1, 1, n, mavlink.MAV_MISSION_TYPE_FENCE)
                    started = now
                for m in s.gcs.drain(0.0):
                    if m.get_type() == "MISSION_REQUEST_INT" and m.mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
                        lat, lon = items[m.seq]
                        s.gcs.mav.mission_item_int_send(1, 1, m.seq, 0, mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                                                        0, 1, float(n), 0, 0, 0, deg_e7(lat), deg_e7(lon), 0.0,
                                                        mavlink.MAV_MISSION_TYPE_FENCE)
                    elif m.get_type() == "MISSION_ACK" and acked_after is None:
                        assert m.type == mavlink.MAV_MISSION_ACCEPTED, m
                        acked_after = time.monotonic() - started
                s.plant.drain(0.0)
                time.sleep(max(0.0, min(next_send, end, time.monotonic() + 0.002) - time.monotonic()))
            assert s.terminate() == 0, s.stderr
            p99, jmax, overruns = (float(v) for v in re.findall(
                r"jitter_p99=([\d.]+)ms jitter_max=([\d.]+)ms overruns=(\d+)", s.stdout)[-1])
        finally:
            s.close()
    return {"ack_s": acked_after, "p99_ms": p99, "max_ms": jmax, "overruns": int(overruns)}


def small_upload_acks(repeats: int, lockstep: bool) -> dict:
    """The s from the last item to the MISSION_ACK of ``repeats`` uploads of a 4-vertex square and as
    many clears by MISSION_COUNT 0, in turns, to the real service (real time at 10 Hz, or lockstep)."""
    with tempfile.TemporaryDirectory() as folder:
        s = Service(Path(folder), ["--lockstep"] if lockstep else [], config="param_defaults: {FTC_RATE_HZ: 10}\n",
                    launcher=[sys.executable, "-m", "firmware_py"])
        try:
            s.connect_gcs()
            times = {"square": [], "clear": []}
            for _ in range(repeats):
                times["square"].append(last_item_to_ack(s.gcs, polygon(ZONE)))
                times["clear"].append(last_item_to_ack(s.gcs, []))
            assert s.terminate() == 0, s.stderr
        finally:
            s.close()
    return {name: (1e3 * statistics.median(t), 1e3 * max(t)) for name, t in times.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20_000, help="in-process control steps per core (default 20000)")
    parser.add_argument("--duration", type=float, default=60.0, help="each service run, s (default 60)")
    parser.add_argument("--upload-s", type=float, default=None,
                        help="the largest fence's upload run, s (default: the larger of 10 and --duration / 2)")
    parser.add_argument("--acks", type=int, default=10,
                        help="uploads of a small fence (and as many clears) timed to their ACK, each mode (default 10)")
    parser.add_argument("--quick", action="store_true", help="5000 steps, 20 s services")
    args = parser.parse_args(argv)
    steps, duration = (5000, 20.0) if args.quick else (args.steps, args.duration)
    print_run("bench_fence.py", argv)
    step = step_ratio(steps)
    swept = step_ratio(steps, path=track)
    cpu = cpu_ratio(duration)
    checked_ms = validate_ms()
    largest = largest_fence_upload(max(10.0, duration / 2) if args.upload_s is None else args.upload_s)
    acks = {mode: small_upload_acks(args.acks, mode == "lockstep") for mode in ("real time", "lockstep")}
    what = {"square": "a 4-vertex square's last item", "clear": "a MISSION_COUNT 0"}
    ack_rows = [(f"{mode}: {what[name]} to its ACK, median / worst of {args.acks}", f"{median:.1f} / {worst:.1f} ms",
                 f"<= {ACK_TARGET_MS:g} ms", worst <= ACK_TARGET_MS)
                for mode, figures in acks.items() for name, (median, worst) in figures.items()]
    return print_checks([
        ("control step, no fence", f"{step['open_us']:.1f} us", "-", None),
        ("control step, 10 x 20 fence", f"{step['fence_us']:.1f} us", "-", None),
        ("control step with / without", f"{step['ratio']:.3f}x", f"<= {STEP_TARGET}x", step["ratio"] <= STEP_TARGET),
        ("the same off its route (a spiral: a new search every 3 s)", f"{swept['ratio']:.3f}x "
         f"({swept['fence_us']:.1f} against {swept['open_us']:.1f} us)", "-", None),
        ("service CPU at 10 Hz, no fence", f"{cpu['open_pct']:.2f} %", "-", None),
        ("service CPU at 10 Hz, 10 x 20 fence", f"{cpu['fence_pct']:.2f} %", "-", None),
        ("service CPU with / without", f"{cpu['ratio']:.3f}x", f"<= {CPU_TARGET}x", cpu["ratio"] <= CPU_TARGET),
        ("largest fence's check (250-vertex star), median of 5", f"{checked_ms:.1f} ms",
         f"<= {VALIDATE_TARGET_MS:g} ms", checked_ms <= VALIDATE_TARGET_MS),
        ("largest fence upload: MISSION_COUNT to ACK", "never" if largest["ack_s"] is None
         else f"{largest['ack_s']:.2f} s", "-", largest["ack_s"] is not None),
        ("loop overruns during it", str(largest["overruns"]), "0", largest["overruns"] == 0),
        ("loop jitter max / p99 over that run", f"{largest['max_ms']:.2f} / {largest['p99_ms']:.2f} ms", "-", None),
        *ack_rows,
    ])


if __name__ == "__main__":
    sys.exit(main())
