"""Faults in the SITL, measured: homing-sitl with the real controller,
the paper's mission (chi0w -> 0,0, lambda 0.05, 1600 s, arrival radius 1.5 m, starboard
failed, lockstep), clean and under each fault:

* packet loss 10 % and 30 %, plant -> controller (ODOMETRY), controller -> plant (commands),
  and both at once, 5 seeds each;
* 100 ms and 200 ms extra delay in each direction;
* a 5 s navigation dropout at 5 points of the way in;
* the controller killed (SIGKILL) and restarted 2 s (simulated) later at 5 points;
* the ground station gone at 300 s.

For each fault: runs, whether every run reached the radius, extra time and extra energy to
reach it against the clean run (mean and worst), the mission's J_E against the clean one,
unsafe commands (judged by the plant on every command: non-finite, outside the saturation,
on the failed thruster, while disarmed), controller crashes, and what the restarted
controller kept (parameters, armed state).

    PYTHONPATH=. python experiments/faults_sitl.py            # ~3 min on 2 cores
    PYTHONPATH=. python experiments/faults_sitl.py --quick    # 1 seed, fewer points
    PYTHONPATH=. python experiments/faults_sitl.py --smoke    # the clean run and one fault on a 300 s mission (a test runs it)
    ... --realtime                                           # also real time x2, short mission

Prints a markdown table (the README's "Reliability" table) and writes --json FILE.
Exits 1 if any run missed the radius, commanded anything unsafe or crashed.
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # machine.py
from machine import describe, print_run  # noqa: E402

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
MISSION = ("--x0", "chi0w", "--lambda", "0.05", "--duration", "1600")
SHORT = ("--x0", "15,-10,1.0", "--lambda", "0.05", "--duration", "300")


def run(workdir: Path, name: str, args: tuple, mission=MISSION) -> dict:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "sim_bridge", "--spawn-controller", *mission, *args,
                           "--run-dir", str(workdir / name), "--no-plot", "--no-tlog", "--quiet", "--json"],
                          capture_output=True, text=True, timeout=1800, env=ENV, cwd=ROOT)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit {proc.returncode}",
                "wall": time.perf_counter() - t0}
    record = json.loads(proc.stdout)
    record["wall"] = time.perf_counter() - t0
    return record


def faults(quick: bool) -> list[tuple[str, str, list[tuple]]]:
    """(fault, how much, [args of each run])."""
    seeds = [1] if quick else [1, 2, 3, 4, 5]
    points = [600.0] if quick else [200.0, 400.0, 600.0, 800.0, 1000.0]
    out = []
    for p in (0.1, 0.3):
        for direction, flags in (("plant -> controller", ("--loss-up",)), ("controller -> plant", ("--loss-down",)),
                                 ("both ways", ("--loss-up", "--loss-down"))):
            args = [tuple(a for f in flags for a in (f, str(p))) + ("--seed", str(s)) for s in seeds]
            out.append((f"packet loss {p:.0%}, {direction}", f"{p:.0%} of packets, {len(seeds)} seeds", args))
    for d in (0.1, 0.2):
        out.append((f"extra delay {d * 1000:.0f} ms each way", f"{d * 1000:.0f} ms up + {d * 1000:.0f} ms down",
                    [("--delay", str(d))]))
    out.append(("navigation dropout", f"5 s, at {', '.join(f'{t:.0f}' for t in points)} s",
                [("--nav-dropout", f"{t},5") for t in points]))
    out.append(("controller killed (SIGKILL) and restarted", f"down 2 s, at {', '.join(f'{t:.0f}' for t in points)} s",
                [("--kill-controller", f"{t},2", "--reply-timeout", "0.05") for t in points]))
    out.append(("ground station gone", "from 300 s to the end", [("--gcs-loss", "300")]))
    return out


def summarise(fault: str, amount: str, runs: list[dict], clean: dict) -> dict:
    ok = [r for r in runs if "error" not in r]
    reached = [r for r in ok if r["t_reach_s"] is not None]
    dt = [r["t_reach_s"] - clean["t_reach_s"] for r in reached]
    de = [r["energy_to_reach_j"] - clean["energy_to_reach_j"] for r in reached]
    dje = [r["j_e"] - clean["j_e"] for r in ok]
    return {
        "fault": fault, "amount": amount, "runs": len(runs), "errors": [r["error"] for r in runs if "error" in r],
        "reached": len(reached),
        "extra_time_s": (statistics.mean(dt), max(dt)) if dt else None,
        "extra_energy_to_reach_j": (statistics.mean(de), max(de)) if de else None,
        "extra_j_e_j": (statistics.mean(dje), max(dje)) if dje else None,
        "unsafe": sum(r["unsafe_commands"] for r in ok), "commands": sum(r["commands_checked"] for r in ok),
        "crashes": sum(r["controller_crashes"] for r in ok) + len(runs) - len(ok),
        "lost": (sum(r["lost_up"] for r in ok), sum(r["lost_down"] for r in ok)),
        "replies_missed": sum(r["replies_missed"] for r in ok),
        "watchdog_steps": sum(r["watchdog_steps"] for r in ok),
        "restarts": sum(r["controller_restarts"] for r in ok),
        "params_kept": [r["params_after_restart_match"] for r in ok if r["controller_restarts"]],
        "resumed": [r["resumed_after_restart"] for r in ok if r["controller_restarts"]],
        "wall_s": sum(r["wall"] for r in runs),
    }


def fmt_pair(pair, unit: str, digits: int = 1) -> str:
    if pair is None:
        return "-"
    mean, worst = pair
    return f"{mean:+.{digits}f} / {worst:+.{digits}f} {unit}"


def table(rows: list[dict], clean: dict) -> str:
    lines = ["| fault or attack | how much | runs | reached 1.5 m | extra time to reach, mean / worst | "
             "extra energy to reach, mean / worst | unsafe commands | crashes | notes |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines.append(f"| none (clean run) | - | 1 | yes, {clean['t_reach_s'] / 60:.2f} min | - | "
                 f"{clean['energy_to_reach_j'] / 1e3:.1f} kJ to reach | 0 of {clean['commands_checked']} | 0 | "
                 f"J_E {clean['j_e']:.0f} J over {clean['scenario']['duration_s']:g} s |")
    for r in rows:
        notes = []
        if r["lost"][0] or r["lost"][1]:
            notes.append(f"{r['lost'][0] + r['lost'][1]} packets dropped")
        if r["watchdog_steps"]:
            notes.append(f"thrust cut by the driver's watchdog at {r['watchdog_steps']} steps")
        if r["restarts"]:
            notes.append(f"{r['restarts']} restarts, parameters kept {sum(map(bool, r['params_kept']))}/"
                         f"{len(r['params_kept'])}, resumed armed {sum(map(bool, r['resumed']))}/{len(r['resumed'])}")
        if r["errors"]:
            notes.append(f"errors: {r['errors'][0]}")
        reached = "yes" if r["reached"] == r["runs"] else f"{r['reached']} of {r['runs']}"
        lines.append(f"| {r['fault']} | {r['amount']} | {r['runs']} | {reached} | "
                     f"{fmt_pair(r['extra_time_s'], 's')} | {fmt_pair(r['extra_energy_to_reach_j'], 'J', 0)} | "
                     f"{r['unsafe']} of {r['commands']} | {r['crashes']} | {'; '.join(notes)} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="1 seed and 1 point per fault")
    parser.add_argument("--smoke", action="store_true", help="the clean run and the first fault only, 1 seed")
    parser.add_argument("--realtime", action="store_true",
                        help="also: real time x2 on a 300 s mission, clean and with a 5 s dropout (~5 min)")
    parser.add_argument("--json", default=None, metavar="FILE", help="write every run's summary here")
    parser.add_argument("--workdir", default=None)
    args = parser.parse_args(argv)
    workdir = Path(args.workdir or tempfile.mkdtemp(prefix="faults-sitl-"))
    t0 = time.perf_counter()
    mission = SHORT if args.smoke else MISSION  # the smoke: the 300 s mission, as short as says anything
    clean = run(workdir, "clean", (), mission)
    if "error" in clean or clean["t_reach_s"] is None:
        print(f"the clean run failed: {clean.get('error', 'did not reach')}", file=sys.stderr)
        return 1
    rows = []
    for k, (fault, amount, runs) in enumerate(faults(args.quick or args.smoke)[:1 if args.smoke else None]):
        records = [run(workdir, f"f{k}-{j}", a, mission) for j, a in enumerate(runs)]
        rows.append(summarise(fault, amount, records, clean))
        print(f"{fault}: {rows[-1]['reached']}/{rows[-1]['runs']} reached, unsafe {rows[-1]['unsafe']}, "
              f"{rows[-1]['wall_s']:.0f} s", file=sys.stderr, flush=True)
    realtime = None
    if args.realtime:
        rt = ("--realtime", "--speed", "2")
        rclean = run(workdir, "rt-clean", rt, SHORT)
        rdrop = run(workdir, "rt-dropout", rt + ("--nav-dropout", "90,5"), SHORT)
        realtime = (rclean, summarise("navigation dropout, real time x2 (300 s mission)", "5 s at 90 s",
                                      [rdrop], rclean))
    info = describe()
    print_run("faults_sitl.py", argv, f"; {time.perf_counter() - t0:.0f} s wall")
    print(f"Mission: homing-sitl --spawn-controller {' '.join(mission)} (lockstep, starboard failed, 1.5 m)")
    print()
    print(table(rows, clean))
    if realtime is not None:
        rclean, row = realtime
        print()
        print(f"Real time x2, 15,-10 -> 0,0, 300 s: clean reached at {rclean['t_reach_s']} s; 5 s dropout at 90 s: "
              f"extra time {fmt_pair(row['extra_time_s'], 's')}, unsafe {row['unsafe']} of {row['commands']}, "
              f"watchdog steps {row['watchdog_steps']}")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": info, "clean": clean, "faults": rows,
                                               "realtime": realtime}, indent=1, default=str))
    bad = [r for r in rows if r["reached"] != r["runs"] or r["unsafe"] or r["crashes"]]
    if realtime is not None and (realtime[1]["unsafe"] or realtime[1]["crashes"] or not realtime[1]["reached"]):
        bad.append(realtime[1])
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
