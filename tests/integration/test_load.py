"""Load, bounded for CI: 6 s of 3,000 datagrams a second of irrelevant,
malformed and unauthorised traffic on each link of the real service while it homes in
real time at 50 Hz (tests/load_driver.py). The loop keeps its rate (no missed tick, jitter
bounded), navigation is used at the first step after it arrives, nothing unsafe is
commanded, nothing unauthorised takes effect, memory stays flat.
The 2 ms p99 jitter target is a timing figure and is checked by the benchmark
(experiments/load_service.py: 0.89 ms over 120 s), not here: on a shared CI machine one
host stall of 5 ms in a 6 s window already moves a p99. This test bounds the jitter at
JITTER_BOUND_MS, which a loop that cannot keep up under the flood (tens of ms) still breaks.
The rate is the benchmark's 10,000 a second divided by three: what a machine five times slower,
or one running other jobs beside the tests, drains with room (at 10,000 a second, with the other
half of the suite on the second core, the queue behind the flood grew to seconds).
"""

from __future__ import annotations

import pytest
from load_driver import run_accepted_flood, run_load

pytestmark = pytest.mark.sitl


JITTER_BOUND_MS = 10.0
FLOOD_RATE = 3_000  # datagrams a second on each link


def kept_its_rate(r: dict) -> bool:
    return (r["jitter_p99_ms_service"] <= JITTER_BOUND_MS and r["jitter_p99_ms_ticks"] <= JITTER_BOUND_MS
            and r["ticks"] >= 0.95 * r["ticks_expected"] and r["overruns"] <= 1)


def test_a_flood_on_both_links_while_homing(tmp_path):
    r = run_load(tmp_path / "1", duration=6.0, rate=FLOOD_RATE, loop_hz=50, seed=0)
    if not kept_its_rate(r):
        # A shared 2-core CI machine stalls a process for 5-10 ms now and then (seen once in
        # ~10 runs, with another job at nice 19): one more try, for the timing criteria only.
        # A loop that cannot keep up under the flood misses them both times.
        r = run_load(tmp_path / "2", duration=6.0, rate=FLOOD_RATE, loop_hz=50, seed=1)
    assert r["rate_sent_per_link"] >= 0.9 * FLOOD_RATE, r  # the test did load it
    assert r["alive"] and r["exit_code"] == 0
    assert r["drops"]["DROP_BAD"] >= 0.3 * r["sent_per_link"], r  # and the flood arrived
    assert r["drops"]["DROP_SYS"] > 0
    # the loop kept its rate
    assert r["jitter_p99_ms_service"] <= JITTER_BOUND_MS, r
    assert r["jitter_p99_ms_ticks"] <= JITTER_BOUND_MS, r
    assert r["ticks"] >= 0.95 * r["ticks_expected"], r
    assert r["overruns"] <= 1, r
    # navigation used within one step of arrival, every time
    assert r["nav_checks"] >= 60 and r["nav_late"] == [], r
    # nothing unsafe, nothing unauthorised (DISARM / PARAM_SET from system 100 in the flood)
    assert r["unsafe"] == 0
    assert r["armed_homing"], r
    # memory flat: VmRSS from 1 s into the flood to its end
    assert r["rss_end_kb"] - r["rss_start_kb"] <= 512, r


@pytest.mark.parametrize("kind, rate", [("param_set", 2_000), ("request_message", 30_000)])
def test_a_flood_of_accepted_ground_station_traffic_holds_the_command_rate(tmp_path, kind, rate):
    """An allowed ground station's no-op PARAM_SETs at 2000/s stopped every
    thruster command for 5.2 s; REQUEST_MESSAGE(AUTOPILOT_VERSION) at ~30,000/s let 7 of 50 through,
    with a 1.8 s gap. The loop (10 Hz) must keep its rate. The long run: experiments/accepted_flood.py."""
    r = run_accepted_flood(tmp_path, kind, rate, duration=4.0)
    assert r["rate_sent"] >= 0.5 * rate, r  # the test did flood it (a shared machine may send a little less)
    assert r["alive"] and r["exit_code"] == 0, r
    assert r["commands"] >= 0.9 * r["commands_expected"], r
    assert r["longest_gap_s"] <= 0.3, r  # three periods: a host stall, never the flood
    assert r["homing"] and r["unsafe"] == 0, r
