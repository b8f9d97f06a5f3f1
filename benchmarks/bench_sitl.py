"""Speed of the SITL: a full 1600 s lockstep mission over UDP with the real controller.

    python benchmarks/bench_sitl.py              # 3 runs (default)
    python benchmarks/bench_sitl.py --runs 5 --json

Each run is ``homing-sitl --spawn-controller --x0 chi0w --lambda 0.05`` as a
separate process (the controller is its child): 16,001 ODOMETRY /
HIL_ACTUATOR_CONTROLS round trips over loopback UDP, BATTERY_STATUS at 1 Hz,
the GCS link in use, the tlog and the CSV written; no plot. The figure is the
median of the mission's wall time (first ODOMETRY to last reply, what homing-sitl
reports as wall_s); the whole process, start-up included, is shown beside it.

Target (the issue): <= 5 s of wall time for the mission, i.e. >= 320x real time,
on the project's 2-core machine. Exits 1 if the median misses it, 2 if a run
fails or misses more than a few replies. Timings on a shared, noisy machine: the
load average at the start is printed beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe, print_run  # benchmarks/machine.py

ROOT = Path(__file__).resolve().parents[1]
TARGET_WALL_S = 5.0
MISSION_S = 1600.0


def one_run(run_dir: Path, timeout: float, extra: list[str]) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                    if os.environ.get("PYTHONPATH") else "")}
    argv = [sys.executable, "-m", "sim_bridge", "--spawn-controller", "--x0", "chi0w", "--lambda", "0.05",
            "--duration", str(MISSION_S), "--run-dir", str(run_dir), "--no-plot", "--quiet", "--json", *extra]
    start = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)
    process_s = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"homing-sitl failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    record = json.loads(proc.stdout)
    record["process_s"] = process_s
    return record


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="number of missions (default: 3)")
    parser.add_argument("--target", type=float, default=TARGET_WALL_S,
                        help=f"wall-time target for the mission in s (default: {TARGET_WALL_S:g})")
    parser.add_argument("--timeout", type=float, default=120.0, help="per-run timeout in s (default: 120)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--sensors", default=None, metavar="PRESET",
                        help="homing-sitl --sensors (default: ideal); e.g. acoustic for the full sensor model")
    parser.add_argument("--vehicle", default=None, help="homing-sitl --vehicle (default: paper)")
    args = parser.parse_args(argv)

    info = describe()
    records = []
    with tempfile.TemporaryDirectory(prefix="bench-sitl-") as tmp:
        for k in range(args.runs):
            try:
                extra = [*(["--sensors", args.sensors] if args.sensors else []),
                         *(["--vehicle", args.vehicle] if args.vehicle else [])]
                records.append(one_run(Path(tmp) / f"run{k}", args.timeout, extra))
            except (RuntimeError, subprocess.TimeoutExpired) as error:
                print(f"bench_sitl: run {k + 1} failed: {error}", file=sys.stderr)
                return 2
    walls = [r["wall_s"] for r in records]
    median = statistics.median(walls)
    result = {
        "machine": info,
        "runs": args.runs,
        "mission_s": MISSION_S,
        "steps": records[0]["steps"],
        "wall_s": walls,
        "median_wall_s": median,
        "median_real_time_factor": MISSION_S / median,
        "median_process_s": statistics.median(r["process_s"] for r in records),
        "replies_missed": [r["replies_missed"] for r in records],
        "j_ise": records[0]["j_ise"],
        "j_e": records[0]["j_e"],
        "target_wall_s": args.target,
        "ok": median <= args.target,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print_run("bench_sitl.py", argv)
        print(f"1600 s lockstep mission over UDP (chi0w, lambda 0.05, {result['steps']} round trips, "
              f"vehicle {args.vehicle or 'paper'}, sensors {args.sensors or 'ideal'}), {args.runs} runs with the "
              "real controller:")
        print("| run | mission wall time (s) | x real time | whole process (s) | replies missed |")
        print("|---|---|---|---|---|")
        for k, r in enumerate(records):
            print(f"| {k + 1} | {r['wall_s']:.2f} | {MISSION_S / r['wall_s']:.0f} | {r['process_s']:.2f} | "
                  f"{r['replies_missed']} |")
        print(f"median: {median:.2f} s ({MISSION_S / median:.0f}x real time), target <= {args.target:g} s "
              f"(>= {MISSION_S / args.target:.0f}x): {'OK' if result['ok'] else 'MISSED'}")
    if any(r["replies_missed"] > 5 for r in records):
        print("bench_sitl: too many replies missed", file=sys.stderr)
        return 2
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
