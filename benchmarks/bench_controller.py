"""Benchmarks of the onboard homing-controller service (the real process, loopback UDP).

    PYTHONPATH=. python benchmarks/bench_controller.py            # 5-minute real-time run
    PYTHONPATH=. python benchmarks/bench_controller.py --quick    # 20 s

Measures, against the targets of the issue:

* resident memory (VmRSS at the end and VmHWM peak, /proc/<pid>/status) <= 60 MB;
* CPU of one core at 10 Hz (utime + stime from /proc/<pid>/stat over the run,
  start-up excluded) <= 3 %, with the battery policy deciding and its rollouts running
  (their first round 120 s after arming, then every 300 s: the default 300 s run holds one);
* p99 loop jitter of the real-time loop (tick start - scheduled start, measured
  by the service on its monotonic clock and logged at exit) <= 2 ms;
* ODOMETRY in -> HIL_ACTUATOR_CONTROLS out, p99 over a lockstep ping-pong
  measured on the benchmark side (send to reply received) <= 1 ms.

The plant side sends ODOMETRY at the loop rate from a simple kinematic model
driven by the controller's own commands; the controller is armed (HOMING), so
the law runs every step. Prints a markdown table with the machine and exits 1
if a target is missed.
"""

from __future__ import annotations

import argparse
import math
import re
import socket
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "support"))
sys.path.insert(0, str(ROOT))

from helpers_mavlink import Service, mavlink, quaternion  # noqa: E402
from machine import cpu_seconds, print_checks, print_run  # benchmarks/machine.py
from pymavlink.dialects.v20 import common as dialect  # noqa: E402

TARGETS = {"rss_mb": 60.0, "cpu_pct": 3.0, "jitter_p99_ms": 2.0, "latency_p99_ms": 1.0}


def proc_status(pid: int) -> dict[str, float]:
    """VmRSS and VmHWM in MB."""
    out = {}
    for line in open(f"/proc/{pid}/status", encoding="utf-8"):
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            out[key] = int(value.split()[0]) / 1024.0
    return out


def children(pid: int) -> list[int]:
    """The service's child processes (its rollout helper)."""
    with open(f"/proc/{pid}/task/{pid}/children", encoding="utf-8") as stream:
        return [int(p) for p in stream.read().split()]


def pss_mb(pid: int) -> float:
    """Proportional set size in MB: a forked helper's pages shared with the service count half."""
    for line in open(f"/proc/{pid}/smaps_rollup", encoding="utf-8"):
        if line.startswith("Pss:"):
            return int(line.split()[1]) / 1024.0
    return math.nan


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q / 100.0 * len(ordered)) - 1))]


def fifo_available() -> bool:
    """Can we run the service under SCHED_FIFO, as the systemd unit does (CPUSchedulingPolicy=fifo)?"""
    import shutil
    import subprocess

    chrt = shutil.which("chrt")
    return bool(chrt) and subprocess.run([chrt, "-f", "20", "true"], capture_output=True).returncode == 0


def realtime_run(workdir: Path, duration: float, rate: int, fifo: bool, extra_config: str = "") -> dict[str, float]:
    """One real-time run of the armed service (``extra_config``: more config lines, e.g. a fence)."""
    launcher = [sys.executable, "-m", "firmware_py"]
    if fifo:
        launcher = ["chrt", "-f", "20", *launcher]  # as deploy/homing-controller.service runs it
    # FTC_BATT_J and a BATTERY_STATUS a second: the battery policy decides, as on a mission
    s = Service(workdir, [], config=f"param_defaults: {{FTC_RATE_HZ: {rate}, FTC_BATT_J: 100000}}\n{extra_config}",
                launcher=launcher)
    try:
        s.connect_gcs()
        s.arm()
        x, y, psi, dt = 70.26, 70.26, 5.14, 1.0 / rate
        a_port = 0.0
        warmup_end = time.monotonic() + 2.0
        cpu0 = t0 = None
        replies = 0
        next_send = next_battery = time.monotonic()
        end = warmup_end + duration
        while True:
            now = time.monotonic()
            if now >= end:
                break
            if cpu0 is None and now >= warmup_end:
                helpers = children(s.proc.pid)
                cpu0, t0 = cpu_seconds(s.proc.pid), now
                helper_cpu0 = sum(cpu_seconds(pid) for pid in helpers)
            if now >= next_send:
                # crude unicycle: surge ~ command, yaw rate ~ command (single stern thruster)
                u, r = 0.008 * a_port, 0.004 * a_port
                psi += r * dt
                x += u * math.cos(psi) * dt
                y += u * math.sin(psi) * dt
                s.send_odometry(x, y, psi)
                next_send += dt
                if now >= next_battery:  # 20 kJ (200 hJ) of the 100 kJ used, 80 % left
                    s.plant.mav.battery_status_send(0, 0, 0, 2000, [15200] + [65535] * 9, 250, 1000, 200, 80)
                    next_battery = now + 1.0
            for m in s.plant.drain(0.0):
                if m.get_type() == "HIL_ACTUATOR_CONTROLS":
                    a_port = m.controls[0] * 100.0
                    replies += 1
            s.gcs.drain(0.0)
            time.sleep(max(0.0, min(next_send, end) - time.monotonic()))
        cpu = cpu_seconds(s.proc.pid) - cpu0
        helper_cpu = sum(cpu_seconds(pid) for pid in helpers) - helper_cpu0
        wall = time.monotonic() - t0
        mem = proc_status(s.proc.pid)
        service_pss, helper_pss = pss_mb(s.proc.pid), sum(pss_mb(pid) for pid in helpers)
        assert s.terminate() == 0, s.stderr
        stats = re.findall(r"jitter_p99=([\d.]+)ms jitter_max=([\d.]+)ms overruns=(\d+)", s.stdout)
        ticks = re.findall(r"ticks=(\d+)", s.stdout)
        p99, jmax, overruns = (float(v) for v in stats[-1])
        return {"rss_mb": mem["VmRSS"], "hwm_mb": mem["VmHWM"], "cpu_pct": 100.0 * (cpu + helper_cpu) / wall,
                "service_cpu_pct": 100.0 * cpu / wall, "helper_cpu_pct": 100.0 * helper_cpu / wall,
                "helpers": len(helpers), "service_pss_mb": service_pss, "helper_pss_mb": helper_pss,
                "jitter_p99_ms": p99, "jitter_max_ms": jmax, "overruns": overruns,
                "ticks": int(ticks[-1]), "replies": replies, "duration_s": wall,
                "rollout_rounds": (s.stdout + s.stderr).count("Rollouts from")}
    finally:
        s.close()


def lockstep_run(workdir: Path, steps: int) -> dict[str, float]:
    s = Service(workdir, ["--lockstep"], launcher=[sys.executable, "-m", "firmware_py"])
    try:
        s.connect_gcs()
        s.arm()
        s.plant.close()  # a lean client of our own from here on: raw socket + dialect
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(2.0)
        mav = dialect.MAVLink(None, 1, 200)
        parser = dialect.MAVLink(None, 255, 0)
        nan21 = [math.nan] + [0.0] * 20
        latencies = []
        t_start = time.perf_counter()
        for i in range(steps):
            psi = 0.001 * i
            msg = mav.odometry_encode(100_000 * (i + 1), mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_FRD,
                                      50.0 - 0.003 * i, 40.0, 0.0, quaternion(psi), 0.3, 0.0, 0.0, 0.0, 0.0,
                                      0.01, nan21, nan21)
            buf = msg.pack(mav)
            mav.seq = (mav.seq + 1) % 256
            t0 = time.perf_counter()
            sock.sendto(buf, ("127.0.0.1", s.plant_port))
            while True:
                data = sock.recv(4096)
                replies = parser.parse_buffer(data) or []
                if any(r.get_type() == "HIL_ACTUATOR_CONTROLS" and r.time_usec == 100_000 * (i + 1)
                       for r in replies):
                    break
            latencies.append(time.perf_counter() - t0)
        total = time.perf_counter() - t_start
        mem = proc_status(s.proc.pid)
        sock.close()
        assert s.terminate() == 0, s.stderr
        return {"latency_p50_ms": 1e3 * percentile(latencies, 50), "latency_p99_ms": 1e3 * percentile(latencies, 99),
                "latency_max_ms": 1e3 * max(latencies), "steps": steps, "steps_per_s": steps / total,
                "rss_lockstep_mb": mem["VmRSS"]}
    finally:
        s.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=300.0, help="real-time run length (s), default 300")
    parser.add_argument("--quick", action="store_true", help="20 s real-time run")
    parser.add_argument("--rate", type=int, default=10, help="loop and ODOMETRY rate (Hz), default 10")
    parser.add_argument("--steps", type=int, default=16000, help="lockstep ping-pong steps, default 16000")
    parser.add_argument("--sched", choices=("fifo", "other", "both"), default="both",
                        help="real-time run under SCHED_FIFO priority 20 (as the systemd unit deploys it), "
                             "default scheduling, or both (default); the targets apply to fifo if available")
    parser.add_argument("--workdir", default=None, help="folder for logs and parameter files (default: temp)")
    args = parser.parse_args(argv)
    duration = 20.0 if args.quick else args.duration
    import tempfile

    workdir = Path(args.workdir or tempfile.mkdtemp(prefix="bench-controller-"))
    lock = lockstep_run(workdir / "lockstep", args.steps)
    fifo = args.sched in ("fifo", "both") and fifo_available()
    if args.sched == "fifo" and not fifo:
        print("SCHED_FIFO is not available here (chrt -f needs CAP_SYS_NICE): measuring default scheduling",
              file=sys.stderr)
    rt = realtime_run(workdir / "realtime", duration, args.rate, fifo)
    other = realtime_run(workdir / "realtime-other", duration, args.rate, False) \
        if args.sched == "both" and fifo else None
    sched = "SCHED_FIFO 20" if fifo else "default scheduling"
    rows = [
        ("Resident memory, real time (VmRSS at end / VmHWM peak)", f"{rt['rss_mb']:.1f} / {rt['hwm_mb']:.1f} MB",
         "<= 60 MB", rt["hwm_mb"] <= TARGETS["rss_mb"]),
        ("Resident memory, lockstep (VmRSS)", f"{lock['rss_lockstep_mb']:.1f} MB", "<= 60 MB",
         lock["rss_lockstep_mb"] <= TARGETS["rss_mb"]),
        ("Proportional memory (PSS), service + its rollout helper",
         f"{rt['service_pss_mb']:.1f} + {rt['helper_pss_mb']:.1f} MB ({rt['helpers']} helper)", "(info)", None),
        (f"CPU of one core at {args.rate} Hz, {sched} ({rt['duration_s']:.0f} s, "
         f"{rt['rollout_rounds']} rounds of the battery policy's rollouts): service + helper",
         f"{rt['service_cpu_pct']:.2f} + {rt['helper_cpu_pct']:.2f} = {rt['cpu_pct']:.2f} %", "<= 3 %",
         rt["cpu_pct"] <= TARGETS["cpu_pct"]),
        (f"Loop jitter p99 / max, {sched} ({rt['ticks']} ticks, {rt['overruns']:.0f} overruns)",
         f"{rt['jitter_p99_ms']:.3f} / {rt['jitter_max_ms']:.3f} ms", "p99 <= 2 ms",
         rt["jitter_p99_ms"] <= TARGETS["jitter_p99_ms"]),
        (f"ODOMETRY -> HIL_ACTUATOR_CONTROLS, lockstep ({lock['steps']} steps) p50 / p99 / max",
         f"{lock['latency_p50_ms']:.3f} / {lock['latency_p99_ms']:.3f} / {lock['latency_max_ms']:.3f} ms",
         "p99 <= 1 ms", lock["latency_p99_ms"] <= TARGETS["latency_p99_ms"]),
        ("Lockstep round trips per second (benchmark client included)", f"{lock['steps_per_s']:.0f} /s",
         "(16,000 steps <= 5 s with the SITL)", None),
    ]
    if other is not None:
        rows[5:5] = [
            (f"CPU of one core at {args.rate} Hz, default scheduling", f"{other['cpu_pct']:.2f} %", "(info)", None),
            (f"Loop jitter p99 / max, default scheduling ({other['ticks']} ticks, {other['overruns']:.0f} overruns)",
             f"{other['jitter_p99_ms']:.3f} / {other['jitter_max_ms']:.3f} ms", "(info)", None),
        ]
    print_run("bench_controller.py", argv, " at the end")
    print()
    return print_checks(rows)


if __name__ == "__main__":
    sys.exit(main())
