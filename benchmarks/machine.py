"""What machine a benchmark ran on, for the figures it prints, a process's CPU time, and the
table of its checks against their targets (one place for all scripts)."""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            for line in stream:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def describe() -> dict:
    """CPU, cores, load, OS and Python: enough to tell two runs' machines apart."""
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "load_average_1min": round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None,
        "platform": platform.platform(),
        "python": platform.python_version(),
    }


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far (s), from /proc."""
    with open(f"/proc/{pid}/stat", encoding="utf-8") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime


def print_run(script: str, argv: list[str] | None, extra: str = "") -> None:
    """The two lines above a benchmark's table: the machine (and its load now), and the
    command that reproduces the run (``argv``: the script's arguments, None = sys.argv)."""
    info = describe()
    print(f"Machine: {info['cpu']}, {info['usable_cores']} of {info['cores']} cores, {info['platform']}, "
          f"Python {info['python']}; load average {info['load_average_1min']}{extra}")
    here = Path(__file__).resolve().parent
    folder = "experiments" if not (here / script).exists() and (here.parent / "experiments" / script).exists() \
        else "benchmarks"  # the studies in experiments/ print their line through here too
    print(f"Command: python {folder}/{script} {' '.join(argv if argv is not None else sys.argv[1:])}".rstrip())


def print_checks(rows) -> int:
    """Print (measure, value, target, met: bool | None) rows as a markdown table; the exit
    status: 0 unless a target was missed (None = information only)."""
    print("| measure | value | target | met |")
    print("|---|---|---|---|")
    for name, value, target, ok in rows:
        print(f"| {name} | {value} | {target} | {'-' if ok is None else 'yes' if ok else 'NO'} |")
    return 0 if all(ok is not False for *_, ok in rows) else 1
