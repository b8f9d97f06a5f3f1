"""Hostile input, the long run of tests/integration/test_fuzz.py.

1. In-process, through the service's own input path (tests/support/fuzz_harness.py): the sweep of
   every field of every message at its extremes, then hypothesis sequences (random bytes,
   truncated / bit-flipped / padded / lying frames, well-formed messages with valid or
   extreme fields), in lockstep and real time, with and without a signing key.
2. The real process, homing in real time at 20 Hz, fed hostile datagrams on both links
   (tests/support/load_driver.py's generator) at --rate per link for --seconds: alive, jitter,
   navigation used at once, nothing unsafe.

    PYTHONPATH=. python experiments/fuzz_service.py                         # 4 x 5000 examples + 60 s
    PYTHONPATH=. python experiments/fuzz_service.py --examples 500 --seconds 10

Exits 1 on any exception, unsafe command, late navigation or a missed jitter target.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests" / "support"), str(ROOT / "tests" / "integration"), str(ROOT), str(ROOT / "benchmarks")]  # machine.py

import test_fuzz  # noqa: E402  (tests/integration/test_fuzz.py: strategies, the sweep, play)
from fuzz_harness import Harness  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from load_driver import run_load  # noqa: E402
from machine import print_run  # noqa: E402


def in_process(examples: int, workdir: Path, sweep: bool = True) -> list[dict]:
    out = []
    for lockstep in (True, False):
        for key in (None, test_fuzz.KEY):
            name = ("lockstep" if lockstep else "real time") + (", signed" if key else "")
            h = Harness(workdir / name.replace(" ", "-").replace(",", ""), lockstep, key)
            t0 = time.perf_counter()
            error = None
            try:
                if sweep:  # tests/integration/test_fuzz.py runs it too; the smoke run leaves it to them
                    test_fuzz.test_every_field_at_its_extremes(lambda *_: h, lockstep, key)
                swept = h.datagrams

                @settings(max_examples=examples, deadline=None, database=None,
                          suppress_health_check=list(HealthCheck))
                @given(test_fuzz.steps(key))
                def run(sequence):
                    test_fuzz.play(h, key, sequence)

                run()
            except BaseException as failure:  # report it, and go on with the other configurations
                error = f"{type(failure).__name__}: {str(failure).splitlines()[0] if str(failure) else ''}"
                swept = h.datagrams
            out.append({"config": name, "examples": examples, "swept": swept, "datagrams": h.datagrams,
                        "commands": h.commands, "handler_errors": h.service.handler_errors,
                        "worst_cpu_ms": h.worst_cpu * 1e3, "worst_input": h.worst_input,
                        "p999_cpu_ms": h.cpu_percentile(99.9) * 1e3, "median_cpu_ms": h.cpu_percentile(50) * 1e3,
                        "wall_s": time.perf_counter() - t0, "error": error})
            h.close()
            print(f"{name}: {h.datagrams} datagrams, {h.commands} commands, error {error}", file=sys.stderr,
                  flush=True)
    return out


#: The speed target per datagram (ms of CPU): 99.9 % within, and the worst (the tests check five times these).
P999_TARGET_MS, WORST_TARGET_MS = 5.0, 50.0


def worst_kind(worst) -> str:
    """What the costliest input was: a step, or a datagram's first message type."""
    if worst is None:
        return "-"
    where, data = worst
    if where == "tick":
        return f"a step of {data:.2f} s"
    from pymavlink.dialects.v20 import common as mavlink
    msg_id = data[7] | (data[8] << 8) | (data[9] << 16) if len(data) >= 10 and data[0] == 0xFD else None
    name = mavlink.mavlink_map[msg_id].msgname if msg_id in mavlink.mavlink_map else "not a frame"
    return f"{where} datagram, {len(data)} bytes, {name}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=int, default=5000, help="hypothesis examples per configuration")
    parser.add_argument("--seconds", type=float, default=60.0, help="hostile traffic at the real process (s)")
    parser.add_argument("--rate", type=float, default=2000.0, help="datagrams per second per link (process)")
    parser.add_argument("--no-sweep", action="store_true", help="leave out the sweep of every field at its extremes")
    args = parser.parse_args(argv)
    workdir = Path(tempfile.mkdtemp(prefix="fuzz-service-"))
    t0 = time.perf_counter()
    rows = in_process(args.examples, workdir, sweep=not args.no_sweep)
    process = run_load(workdir / "process", args.seconds, args.rate, 20, seed=11) if args.seconds > 0 else None
    print_run("fuzz_service.py", argv, f"; {time.perf_counter() - t0:.0f} s wall")
    print()
    print("| input path | sweep datagrams | hypothesis examples | datagrams in all | thruster commands checked | "
          "exceptions | unsafe commands | CPU per datagram: median / p99.9 / worst |")
    print("|---|---|---|---|---|---|---|---|")
    failed = False
    for r in rows:
        unsafe = 0 if r["error"] is None or "Unsafe" not in r["error"] else 1
        failed |= r["error"] is not None
        slow = r["p999_cpu_ms"] > P999_TARGET_MS or r["worst_cpu_ms"] > WORST_TARGET_MS
        failed |= slow
        print(f"| in-process, {r['config']} | {r['swept']} | {r['examples']} | {r['datagrams']} | {r['commands']} | "
              f"{r['handler_errors'] + (1 if r['error'] and not unsafe else 0)} | {unsafe} | "
              f"{r['median_cpu_ms']:.2f} / {r['p999_cpu_ms']:.2f} / {r['worst_cpu_ms']:.2f} ms "
              f"({worst_kind(r['worst_input'])})" + (f", MISSED the target {P999_TARGET_MS:g} / {WORST_TARGET_MS:g} ms"
                                                      if slow else "") + " |" + (f" {r['error']}" if r["error"] else ""))
    if process is not None:
        ok = (process["alive"] and process["exit_code"] == 0 and not process["nav_late"] and not process["unsafe"]
              and process["jitter_p99_ms_service"] <= 2.0 and process["armed_homing"])
        failed |= not ok
        print(f"| the real process, real time 20 Hz, {process['duration_s']:.0f} s | - | - | "
              f"{2 * process['sent_per_link']} ({process['rate_sent_per_link']:.0f}/s per link) | {process['ticks']} | "
              f"{0 if process['alive'] else 'DIED'} | {process['unsafe']} | jitter p99 "
              f"{process['jitter_p99_ms_service']:.2f} ms, max {process['jitter_max_ms_service']:.2f} ms; "
              f"navigation late {len(process['nav_late'])} of {process['nav_checks']} |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
