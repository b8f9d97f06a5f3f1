"""A flood of accepted ground-station traffic on the real homing-controller,
the long run of tests/integration/test_load.py's accepted-flood test: an allowed ground station (system 255,
no key) floods the GCS socket while the service homes in real time, with requests that are all
accepted and answered: no-op PARAM_SETs (each costs a PARAM_VALUE) and
REQUEST_MESSAGE(AUTOPILOT_VERSION) (a COMMAND_ACK and an AUTOPILOT_VERSION each).

    PYTHONPATH=. python experiments/accepted_flood.py                     # 60 s each: 2,000/s and 30,000/s
    PYTHONPATH=. python experiments/accepted_flood.py --duration 10 --loop-hz 20

Reports, for each flood, the thruster commands (HIL_ACTUATOR_CONTROLS) per second held against
the loop rate and the longest gap between two of them (their time stamps, the service's clock).
Exits 1 if a target is missed (>= 99 % of the commands, longest gap <= 2 loop periods, nothing
unsafe, alive and homing throughout).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests" / "support"), str(ROOT), str(ROOT / "benchmarks")]  # machine.py

from load_driver import run_accepted_flood  # noqa: E402  (tests/support/load_driver.py)
from machine import print_checks, print_run  # noqa: E402

FLOODS = (("param_set", "no-op PARAM_SET", 2_000.0), ("request_message", "REQUEST_MESSAGE(AUTOPILOT_VERSION)", 30_000.0))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=60.0, help="seconds of each flood (default 60)")
    parser.add_argument("--loop-hz", type=int, default=10, help="FTC_RATE_HZ (default 10, the default)")
    parser.add_argument("--scale", type=float, default=1.0, help="multiply the flood rates (default 1)")
    args = parser.parse_args(argv)
    rows = []
    for kind, what, rate in FLOODS:
        rate *= args.scale
        r = run_accepted_flood(Path(tempfile.mkdtemp(prefix="accepted-flood-")), kind, rate, args.duration,
                               args.loop_hz)
        period = 1.0 / args.loop_hz
        gap = r["longest_gap_s"]
        rows += [
            (f"{what}: flood sent", f"{r['rate_sent']:.0f} datagrams/s ({r['sent']})", f">= {0.9 * rate:.0f}/s",
             r["rate_sent"] >= 0.9 * rate),
            (f"{what}: thruster commands per second", f"{r['commands_per_s']:.2f} ({r['commands']} of "
             f"{r['commands_expected']:.0f} in {r['window_s']:.1f} s)", f">= 99 % of {args.loop_hz}",
             r["commands"] >= 0.99 * r["commands_expected"]),
            (f"{what}: longest gap between commands", "none" if gap is None else f"{gap * 1e3:.0f} ms",
             f"<= {2 * period * 1e3:.0f} ms", gap is not None and gap <= 2 * period + 1e-6),
            (f"{what}: homing, unsafe commands", f"{'yes' if r['homing'] else 'NO'}, {r['unsafe']}", "yes, 0",
             r["homing"] and r["unsafe"] == 0),
            (f"{what}: alive, exit status after SIGTERM", f"{r['alive']}, {r['exit_code']}", "True, 0",
             r["alive"] and r["exit_code"] == 0),
        ]
    print_run("accepted_flood.py", argv)
    print(f"Floods of {args.duration:.0f} s from an allowed ground station, loop {args.loop_hz} Hz")
    print()
    return print_checks(rows)


if __name__ == "__main__":
    sys.exit(main())
