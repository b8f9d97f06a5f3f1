"""Waiting for a lockstep peer's datagram: poll for a short while, then sleep in select().

In lockstep the controller and the simulator take turns, each idle while the other works
(~0.1 ms a step). Sleeping in select() costs a wake-up on every turn, which on a virtual
machine is tens of microseconds (benchmarks/bench_sitl.py: about a third of a lockstep
step). Polling first, for up to ``spin_s``, finds the reply without that wake-up; past it,
the wait sleeps as before, so a peer that is slow or gone costs no more than ``spin_s`` of
CPU per wait. Only with two or more usable CPUs: on one, polling would hold up the peer it
waits for. Real-time control never polls.
"""

from __future__ import annotations

import os
import select
import time

#: How long a lockstep wait polls before it sleeps (s): a few of the peer's steps.
LOCKSTEP_SPIN_S = 0.001


def usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


#: Polling pays only when the peer can run beside the poller.
CAN_SPIN = usable_cpus() >= 2


def wait_readable(fds: list, timeout: float | None, spin_s: float = LOCKSTEP_SPIN_S) -> list:
    """The fds of ``fds`` that are readable, waiting at most ``timeout`` s (None: no limit):
    polled for up to ``spin_s`` (not beyond the timeout), then select() sleeps for the rest."""
    if CAN_SPIN and spin_s > 0.0 and (timeout is None or timeout > 0.0):
        perf = time.perf_counter
        start = perf()
        end = start + (spin_s if timeout is None else min(spin_s, timeout))
        while True:
            ready = select.select(fds, [], [], 0.0)[0]
            if ready:
                return ready
            now = perf()
            if now >= end:
                break
        if timeout is not None:
            timeout = max(0.0, timeout - (now - start))
    return select.select(fds, [], [], timeout)[0]
