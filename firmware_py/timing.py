"""Loop timing with the clock injected (pure): fixed-rate schedule with deadline
monitoring, jitter statistics, rate limiters for telemetry and for text, and a verdict
that must persist before it changes."""

from __future__ import annotations

import math

from firmware_py.params import INT, ParamDef

PARAMS = (
    ParamDef("FTC_RATE_HZ", INT, 10, 1, 50, "Hz",
             "Control loop rate in real-time mode (in lockstep every ODOMETRY is one step)."),
)


class Every:
    """Rate limiter on an injected clock: ``due(now)`` is true once per period.

    The first call is due. A period <= 0 disables the stream. If the clock
    falls behind by more than a period, or goes backwards (a simulator reset),
    the schedule re-anchors on ``now`` instead of bursting.
    """

    __slots__ = ("period", "next")

    def __init__(self, period: float, first: float | None = None) -> None:
        """``first``: when it is first due (None: at the first call)."""
        self.period = period
        self.next: float | None = first  # the end of the window in which it is not due

    def due(self, now: float) -> bool:
        if self.period <= 0.0:
            return False
        nxt = self.next
        if nxt is not None and nxt - self.period <= now < nxt:
            return False
        if nxt is None or now - nxt >= self.period or now < nxt - self.period:
            self.next = now + self.period
        else:
            self.next = nxt + self.period
        return True

    def reset(self) -> None:
        self.next = None


class Persistent:
    """A verdict that changes only once its new value has held for ``hold_s`` on an injected
    clock (so one odd sample cannot flip it, nor a noisy one flap it)."""

    __slots__ = ("hold_s", "value", "_pending", "_since")

    def __init__(self, hold_s: float, value: bool = False) -> None:
        self.hold_s, self.value = hold_s, value
        self._pending: bool | None = None
        self._since = 0.0

    def update(self, now: float, raw: bool) -> bool:
        """The verdict after ``raw`` at ``now``."""
        if raw == self.value:
            self._pending = None
        elif self._pending != raw or now < self._since:
            self._pending, self._since = raw, now
        if self._pending is not None and now - self._since >= self.hold_s:
            self.value, self._pending = raw, None
        return self.value

    def reset(self, value: bool = False) -> None:
        self.value, self._pending = value, None


class TokenBucket:
    """At most ``burst`` at once, then ``rate`` a second, on an injected clock; what it
    refused is counted (``held``) until taken with take_held()."""

    __slots__ = ("burst", "rate", "tokens", "time", "held")

    def __init__(self, burst: float, rate: float) -> None:
        self.burst, self.rate = float(burst), float(rate)
        self.tokens = self.burst
        self.time: float | None = None
        self.held = 0

    def _refill(self, now: float) -> None:
        if self.time is not None and now > self.time:
            self.tokens = min(self.burst, self.tokens + (now - self.time) * self.rate)
        self.time = now if self.time is None else max(self.time, now)

    def take(self, now: float) -> bool:
        """True (and a token spent) if one is available at ``now``; else the refusal is counted."""
        self._refill(now)
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        self.held += 1
        return False

    def take_held(self, now: float) -> int:
        """How many were refused since the last call, once a token is available to say so (0
        otherwise, or if none were)."""
        if not self.held:
            return 0
        self._refill(now)
        if self.tokens < 1.0:
            return 0
        self.tokens -= 1.0
        held, self.held = self.held, 0
        return held


class JitterStats:
    """Histogram of loop start delays (s) with 10 us buckets up to 50 ms."""

    def __init__(self, bucket: float = 1e-5, limit: float = 0.05) -> None:
        self.bucket = bucket
        self.counts = [0] * (int(limit / bucket) + 1)  # the last bucket is "limit or more"
        self.count = 0
        self.max = 0.0

    def add(self, jitter: float) -> None:
        jitter = abs(jitter)
        index = int(jitter / self.bucket)
        self.counts[index if index < len(self.counts) else -1] += 1
        self.count += 1
        if jitter > self.max:
            self.max = jitter

    def percentile(self, q: float) -> float:
        """Upper edge of the bucket holding the q-th percentile (0 with no samples)."""
        if self.count == 0:
            return 0.0
        rank = max(1, math.ceil(q / 100.0 * self.count))
        seen = 0
        last = len(self.counts) - 1
        for index, n in enumerate(self.counts):
            seen += n
            if seen >= rank:
                return self.max if index == last else min((index + 1) * self.bucket, self.max)
        return self.max


class FixedRate:
    """A fixed-rate schedule on a monotonic clock with deadline monitoring.

    ``start(now)`` begins a tick and records its jitter (start - scheduled);
    ``finish(now)`` ends it: a tick whose work ends after the next scheduled
    start has missed its deadline (an overrun) and the missed ticks are
    skipped, so a stall never turns into a burst.
    """

    def __init__(self, period: float, now: float) -> None:
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period!r}")
        self.period = period
        self.next = now
        self.scheduled = now
        self.jitter = JitterStats()
        self.overruns = 0
        self.ticks = 0
        self.busy = 0.0  # seconds of work in the last tick
        self.busy_max = 0.0  # ... in the longest tick so far
        self._started = now

    def wait_time(self, now: float) -> float:
        return self.next - now

    def start(self, now: float) -> None:
        self.scheduled = self.next
        self.jitter.add(now - self.scheduled)
        self.next = self.scheduled + self.period
        self.ticks += 1
        self._started = now

    def finish(self, now: float) -> None:
        self.busy = now - self._started
        self.busy_max = max(self.busy_max, self.busy)
        if now > self.next:
            self.overruns += 1
            missed = math.ceil((now - self.next) / self.period)
            self.next += missed * self.period

    def set_period(self, period: float, now: float) -> None:
        if period != self.period:
            self.period = period
            self.next = now + period
