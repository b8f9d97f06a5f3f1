"""Load on the real homing-controller, the long run of tests/integration/test_load.py:
10,000 datagrams a second of irrelevant, malformed and unauthorised traffic on each link
(random bytes, truncated / bit-flipped / lying frames, trailing garbage, messages the
links do not act on, ODOMETRY from another system, DISARM and PARAM_SET from a system
that is not allowed) while the service homes in real time at 20 Hz.

    PYTHONPATH=. python experiments/load_service.py                 # 120 s at 10,000/s per link
    PYTHONPATH=. python experiments/load_service.py --duration 30 --rate 20000

Reports the loop's jitter (the service's own p99 and max, and per tick from its commands'
time stamps), ticks against the schedule, whether every ODOMETRY was used at the first step
after it arrived, unsafe commands, what was dropped, and VmRSS one second in and at the end.
Exits 1 if a target is missed (p99 <= 2 ms, no late navigation, no unsafe command, RSS
growth <= 1 MB, armed and homing throughout).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests" / "support"), str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from load_driver import run_load  # noqa: E402  (tests/support/load_driver.py)
from machine import print_checks, print_run  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=120.0, help="seconds of flood (default 120)")
    parser.add_argument("--rate", type=float, default=10_000.0, help="datagrams per second per link")
    parser.add_argument("--loop-hz", type=int, default=20, help="FTC_RATE_HZ (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    r = run_load(Path(tempfile.mkdtemp(prefix="load-service-")), args.duration, args.rate, args.loop_hz, args.seed)
    growth = r["rss_end_kb"] - r["rss_start_kb"]
    checks = [
        ("flood sent, per link", f"{r['rate_sent_per_link']:.0f} datagrams/s ({r['sent_per_link']} each)",
         f">= {0.9 * args.rate:.0f}/s", r["rate_sent_per_link"] >= 0.9 * args.rate),
        ("loop jitter p99 / max, the service's own (FTC_JIT99 / FTC_JITMX)",
         f"{r['jitter_p99_ms_service']:.3f} / {r['jitter_max_ms_service']:.3f} ms", "p99 <= 2 ms",
         r["jitter_p99_ms_service"] <= 2.0),
        ("loop jitter p99 / max, from the commands' time stamps (load window only)",
         f"{r['jitter_p99_ms_ticks']:.3f} / {r['jitter_max_ms_ticks']:.3f} ms", "p99 <= 2 ms",
         r["jitter_p99_ms_ticks"] <= 2.0),
        ("ticks / expected, overruns", f"{r['ticks']} / {r['ticks_expected']:.0f}, {r['overruns']}",
         ">= 99 %, 0", r["ticks"] >= 0.99 * r["ticks_expected"] and not r["overruns"]),
        ("ODOMETRY used at the first step after arrival", f"{r['nav_checks'] - len(r['nav_late'])} of "
         f"{r['nav_checks']}", "all", not r["nav_late"]),
        ("unsafe thruster commands", f"{r['unsafe']} of {r['ticks']}", "0", r["unsafe"] == 0),
        ("armed and homing throughout (DISARM flood from system 100)",
         f"{'yes' if r['armed_homing'] else 'NO'} ({r['heartbeats']} heartbeats)", "yes", r["armed_homing"]),
        ("VmRSS 1 s in -> end", f"{r['rss_start_kb'] / 1024:.1f} -> {r['rss_end_kb'] / 1024:.1f} MB "
         f"({growth:+d} kB)", "growth <= 1 MB", growth <= 1024),
        ("dropped by the service (whole run)", ", ".join(f"{k}={v}" for k, v in r["drops"].items() if v), "-", None),
        ("service alive, exit status after SIGTERM", f"{r['alive']}, {r['exit_code']}", "True, 0",
         r["alive"] and r["exit_code"] == 0),
    ]
    print_run("load_service.py", argv)
    print(f"Flood {r['duration_s']:.0f} s at {args.rate:.0f} datagrams/s on each link, loop {args.loop_hz} Hz")
    print()
    return print_checks(checks)


if __name__ == "__main__":
    sys.exit(main())
