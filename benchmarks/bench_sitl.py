"""Speed of the lockstep SITL, as ratios measured in one run: the mission over UDP with the real
controller against the same mission in-process, and against a bare UDP ping-pong between two
processes (the transport's floor); optionally beside CPU-bound jobs and several missions at once.

    python benchmarks/bench_sitl.py                 # 3 quiet missions + the two baselines
    python benchmarks/bench_sitl.py --load 1        # ... and 3 more beside one CPU-bound job
    python benchmarks/bench_sitl.py --parallel      # ... and as many missions at once as cores
    python benchmarks/bench_sitl.py --duration 100 --runs 1   # a short smoke (what the tests run)
    python benchmarks/bench_sitl.py --baseline ../base        # ... and the core's step against another tree's

Each mission is ``homing-sitl --spawn-controller --x0 chi0w --lambda 0.05`` as a separate process
(the controller is its child, on free loopback ports): one ODOMETRY / HIL_ACTUATOR_CONTROLS round
trip per 0.1 s step, BATTERY_STATUS at 1 Hz, the GCS link in use, the tlog and the CSV written; no
plot. Its figure is the mission's wall time (first ODOMETRY to last reply, homing-sitl's wall_s)
and both processes' CPU time. The in-process mission is ``simulate()`` of the same scenario and law
in this process; the ping-pong is the same number of round trips between two processes that each
sleep in select(); the controller's step is the controller core (``Controller.lockstep``, no I/O)
stepped in this process through the first quiet mission's own states (its states.csv). The floor
and the step together are what no SITL of this design can go below: their sum against the
in-process mission says how far the 15x target is from reach on this machine.
A CPU-bound job is ``python -c 'while True: pass'``. With ``--baseline PATH`` (a checkout of another
commit, e.g. the one before a change) the controller core of this tree and of PATH are stepped through
those same states, each in a fresh process, in turns, ``--runs`` times each (at least 3): the medians'
ratio is this tree's step against the baseline's.

Targets (checked, exit 1 if one is missed; 2 if a run fails or misses replies):
* SITL mission <= 15x the in-process mission (medians);
* with --load 1: <= 1.5x the quiet SITL mission of this run;
* with --parallel: the missions at once give >= 1.3x the throughput of one alone (2 cores);
* with --baseline: the controller core's steps <= 1.05x the baseline's (medians).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import select
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe, print_checks, print_run  # benchmarks/machine.py

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "support"))  # helpers_core (for the controller's step)

from bench_foundation import bench_mission  # noqa: E402  (the in-process mission, as bench_foundation times it)

from firmware_py.model.plant import Scenario  # noqa: E402

MISSION_S = 1600.0
RATIO_IN_PROCESS_MAX = 15.0
LOADED_OVER_QUIET_MAX = 1.5
PARALLEL_THROUGHPUT_MIN = 1.3
BASELINE_RATIO_MAX = 1.05
HOG = "while True: pass"


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # every waited-for descendant: the controller too
    return usage.ru_utime + usage.ru_stime


def sitl_argv(run_dir: Path, duration: float, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "sim_bridge", "--spawn-controller", "--x0", "chi0w", "--lambda", "0.05",
            "--duration", str(duration), "--run-dir", str(run_dir), "--no-plot", "--quiet", "--json", *extra]


def environment() -> dict:
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else "")}


def finish(proc: subprocess.Popen, timeout: float) -> dict:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise RuntimeError(f"homing-sitl took more than {timeout:g} s") from None
    if proc.returncode != 0:
        raise RuntimeError(f"homing-sitl failed ({proc.returncode}): {err.strip()[-2000:]}")
    return json.loads(out)


def sitl_missions(tmp: Path, label: str, runs: int, at_once: int, duration: float, timeout: float,
                  extra: list[str]) -> list[dict]:
    """``runs`` rounds of ``at_once`` missions started together; each record with its round's wall."""
    records = []
    for k in range(runs):
        cpu0, start = children_cpu(), time.perf_counter()
        procs = [subprocess.Popen(sitl_argv(tmp / f"{label}{k}-{j}", duration, extra), stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, env=environment(), cwd=ROOT)
                 for j in range(at_once)]
        round_records = [finish(p, timeout) for p in procs]
        round_wall, cpu = time.perf_counter() - start, children_cpu() - cpu0
        for r in round_records:
            r["round_wall_s"], r["round_cpu_s"] = round_wall, cpu / at_once
        records += round_records
    return records


ECHO = """
import select, socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
while True:
    select.select([s], [], [])
    data, peer = s.recvfrom(2048)
    if data == b"stop":
        break
    s.sendto(data, peer)
"""


def ping_pong(round_trips: int) -> float:
    """Wall time of ``round_trips`` 60-byte UDP round trips on loopback between two processes,
    each sleeping in select() between datagrams (s)."""
    echo = subprocess.Popen([sys.executable, "-c", ECHO], stdout=subprocess.PIPE, text=True)
    try:
        port = int(echo.stdout.readline())
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.connect(("127.0.0.1", port))
        payload = bytes(60)
        start = time.perf_counter()
        for _ in range(round_trips):
            sock.send(payload)
            select.select([sock], [], [])
            sock.recv(2048)
        wall = time.perf_counter() - start
        sock.send(b"stop")
        sock.close()
        return wall
    finally:
        echo.wait(timeout=10)


def start_hogs(n: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(n)]


def stop_hogs(hogs: list[subprocess.Popen]) -> None:
    for hog in hogs:
        hog.kill()
        hog.wait()


def controller_steps(states_csv: Path) -> float:
    """Wall time (s) of the controller core's lockstep steps through a mission's true states (ideal
    sensors: what its ODOMETRY carried), armed, lambda 0.05, in this process: the controller's own
    share of a SITL step, without the link."""
    import csv

    from bench_fence import armed_core
    from helpers_core import odometry

    with states_csv.open() as f:
        rows = [(float(r["t_s"]), tuple(float(r[k]) for k in ("x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps")))
                for r in csv.DictReader(f)]
    samples = [odometry(t, state) for t, state in rows]  # step i's ODOMETRY: the state at t_i, stamped t_i
    core = armed_core(None)
    start = time.perf_counter()
    for odo in samples:
        core.lockstep(odo)
    return time.perf_counter() - start


#: The controller core of the tree at argv[1] stepped through the states of argv[2] (ideal sensors, armed,
#: lambda 0.05, no I/O), in a process of its own; prints the steps' wall time (s).
TREE_STEPS = """
import csv, sys, time
root, states = sys.argv[1], sys.argv[2]
sys.path[:0] = [root, root + "/tests/support", root + "/benchmarks"]
from bench_fence import armed_core
from helpers_core import odometry
with open(states) as f:
    rows = [(float(r["t_s"]), tuple(float(r[k]) for k in ("x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps")))
            for r in csv.DictReader(f)]
samples = [odometry(t, state) for t, state in rows]
core = armed_core(None)
start = time.perf_counter()
for odo in samples:
    core.lockstep(odo)
print(time.perf_counter() - start)
"""


def tree_steps(tree: Path, states_csv: Path, timeout: float) -> float:
    """Wall time (s) of the controller core of ``tree`` stepped through ``states_csv``, in a fresh process
    that imports nothing but that tree (firmware_py, its tests/support and benchmarks)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", TREE_STEPS, str(tree), str(states_csv)], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=tree)
    if proc.returncode != 0:
        raise RuntimeError(f"the controller's steps in {tree} failed: {proc.stderr.strip()[-2000:]}")
    return float(proc.stdout.split()[-1])


def against_baseline(baseline: Path, states_csv: Path, runs: int, timeout: float) -> tuple[list[float], list[float]]:
    """(this tree's, the baseline's) step times, measured in turns (baseline first), ``runs`` each."""
    ours, theirs = [], []
    for _ in range(runs):
        theirs.append(tree_steps(baseline, states_csv, timeout))
        ours.append(tree_steps(ROOT, states_csv, timeout))
    return ours, theirs


def check_replies(records: list[dict]) -> bool:
    return all(r["replies_missed"] <= 5 for r in records)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="missions per condition (default: 3)")
    parser.add_argument("--duration", type=float, default=MISSION_S,
                        help=f"simulated mission length in s (default: {MISSION_S:g}, the paper's T_f)")
    parser.add_argument("--load", type=int, default=0, metavar="N",
                        help="also fly the missions beside N CPU-bound jobs (default: 0, quiet only)")
    parser.add_argument("--parallel", action="store_true",
                        help="also fly as many missions at once as there are usable cores")
    parser.add_argument("--timeout", type=float, default=600.0, help="per-mission timeout in s (default: 600)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--sensors", default=None, metavar="PRESET",
                        help="homing-sitl --sensors (default: ideal); e.g. acoustic for the full sensor model")
    parser.add_argument("--vehicle", default=None, help="homing-sitl --vehicle (default: paper)")
    parser.add_argument("--baseline", metavar="PATH", default=None,
                        help="a checkout of another commit: its controller core stepped through the same states "
                             "as this tree's, in turns (at least 3 runs each), and the ratio of the medians")
    args = parser.parse_args(argv)
    baseline = None if args.baseline is None else Path(args.baseline).resolve()
    if baseline is not None and not (baseline / "firmware_py" / "controller.py").is_file():
        parser.error(f"--baseline {args.baseline}: not a checkout of this project (no firmware_py/controller.py)")
    extra = [*(["--sensors", args.sensors] if args.sensors else []),
             *(["--vehicle", args.vehicle] if args.vehicle else [])]
    info = describe()
    cores = info["usable_cores"] or 1
    steps = int(round(args.duration / Scenario().dt)) + 1

    result: dict = {"machine": info, "runs": args.runs, "mission_s": args.duration, "steps": steps}
    try:
        with tempfile.TemporaryDirectory(prefix="bench-sitl-") as tmp:
            folder = Path(tmp)
            in_process = bench_mission(max(3, args.runs), args.duration)
            floor = ping_pong(steps)
            quiet = sitl_missions(folder, "quiet", args.runs, 1, args.duration, args.timeout, extra)
            core_step = controller_steps(folder / "quiet0-0" / "states.csv")
            ours = theirs = None
            if baseline is not None:
                ours, theirs = against_baseline(baseline, folder / "quiet0-0" / "states.csv", max(3, args.runs),
                                                args.timeout)
            loaded = parallel = []
            if args.load:
                hogs = start_hogs(args.load)
                try:
                    loaded = sitl_missions(folder, "load", args.runs, 1, args.duration, args.timeout, extra)
                finally:
                    stop_hogs(hogs)
            if args.parallel:
                parallel = sitl_missions(folder, "parallel", args.runs, cores, args.duration, args.timeout, extra)
    except (RuntimeError, subprocess.TimeoutExpired) as error:
        print(f"bench_sitl: {error}", file=sys.stderr)
        return 2

    def median(records, key="wall_s"):
        return statistics.median(r[key] for r in records)

    quiet_wall = median(quiet)
    result.update({
        "in_process_wall_s": in_process,
        "ping_pong_wall_s": floor,
        "wall_s": [r["wall_s"] for r in quiet],
        "median_wall_s": quiet_wall,
        "median_cpu_s": median(quiet, "round_cpu_s"),
        "median_real_time_factor": args.duration / quiet_wall,
        "ratio_to_in_process": quiet_wall / in_process,
        "ratio_to_ping_pong": quiet_wall / floor,
        "controller_steps_wall_s": core_step,
        "floor_and_step_ratio_to_in_process": (floor + core_step) / in_process,
        "replies_missed": [r["replies_missed"] for r in quiet + loaded + parallel],
        "j_ise": quiet[0]["j_ise"],
        "j_e": quiet[0]["j_e"],
    })
    rows = [("in-process mission (simulate), median s", f"{in_process:.3f}", "-", None),
            (f"UDP ping-pong, {steps} round trips (s)", f"{floor:.3f}", "-", None),
            ("SITL mission, median s (both processes' CPU s, start-up included)",
             f"{quiet_wall:.2f} ({result['median_cpu_s']:.2f})", "-", None),
            ("SITL / in-process", f"{result['ratio_to_in_process']:.1f}x", f"<= {RATIO_IN_PROCESS_MAX:g}x",
             result["ratio_to_in_process"] <= RATIO_IN_PROCESS_MAX),
            ("SITL / ping-pong floor", f"{result['ratio_to_ping_pong']:.1f}x", "-", None),
            (f"the controller core's {steps} steps alone, in this process (s)", f"{core_step:.3f}", "-", None),
            ("(ping-pong + the controller's steps) / in-process: the design's floor",
             f"{result['floor_and_step_ratio_to_in_process']:.1f}x", "-", None)]
    if ours is not None:
        ratio = statistics.median(ours) / statistics.median(theirs)
        result.update({"baseline": str(baseline), "baseline_steps_wall_s": theirs, "tree_steps_wall_s": ours,
                       "steps_over_baseline": ratio})
        rows += [(f"the controller core's {steps} steps, a process each: this tree, median s ({len(ours)} runs)",
                  f"{statistics.median(ours):.3f}", "-", None),
                 (f"the same, {baseline.name} (the baseline), median s", f"{statistics.median(theirs):.3f}", "-", None),
                 ("this tree / the baseline", f"{ratio:.3f}x", f"<= {BASELINE_RATIO_MAX:g}x", ratio <= BASELINE_RATIO_MAX)]
    if loaded:
        ratio = median(loaded) / quiet_wall
        result.update({"load_jobs": args.load, "loaded_wall_s": [r["wall_s"] for r in loaded],
                       "loaded_over_quiet": ratio})
        rows += [(f"SITL mission beside {args.load} CPU-bound job(s), median s", f"{median(loaded):.2f}", "-", None),
                 ("loaded / quiet", f"{ratio:.2f}x", f"<= {LOADED_OVER_QUIET_MAX:g}x" if args.load == 1 else "-",
                  ratio <= LOADED_OVER_QUIET_MAX if args.load == 1 else None)]
    if parallel:
        # throughput: simulated seconds flown per wall second, ``cores`` missions at once against one alone
        together = median(parallel)
        gain = cores * quiet_wall / together
        result.update({"parallel_missions": cores, "parallel_wall_s": [r["wall_s"] for r in parallel],
                       "parallel_throughput": gain})
        rows += [(f"{cores} missions at once, median mission s", f"{together:.2f}", "-", None),
                 ("throughput against one alone", f"{gain:.2f}x",
                  f">= {PARALLEL_THROUGHPUT_MIN:g}x" if cores >= 2 else "-",
                  gain >= PARALLEL_THROUGHPUT_MIN if cores >= 2 else None)]
    if args.json:
        result["ok"] = all(ok is not False for *_, ok in rows)
        print(json.dumps(result))
        status = 0 if result["ok"] else 1
    else:
        print_run("bench_sitl.py", argv)
        print(f"{args.duration:g} s lockstep mission over UDP (chi0w, lambda 0.05, {steps} round trips, vehicle "
              f"{args.vehicle or 'paper'}, sensors {args.sensors or 'ideal'}), {args.runs} run(s) per condition:")
        status = print_checks(rows)
        print(f"J_ISE {result['j_ise']:.6g}, J_E {result['j_e']:.6g}; replies missed {result['replies_missed']}")
    if not check_replies(quiet + loaded + parallel):
        print("bench_sitl: too many replies missed", file=sys.stderr)
        return 2
    return status


if __name__ == "__main__":
    sys.exit(main())
