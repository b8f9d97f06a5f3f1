"""Work done a slice at a time (pure; stdlib only): a generator that yields between its pieces, run on a
fence index's WorkMeter (firmware_py.fence) until it has done a budget of units in a control step. The
route search, the way out of a zone and the refuge's climb are such work (firmware_py.route_search,
firmware_py.route_escape), so no control step waits for them, whatever the fence.
"""

from __future__ import annotations

from typing import Iterator

from firmware_py.fence import WorkMeter


def finish(work: Iterator[None]):
    """Run sliced work (a generator that yields between its pieces) to its end; what it returns."""
    while True:
        try:
            next(work)
        except StopIteration as stop:
            return stop.value


#: The most units one piece of sliced work does between two yields on a fence of up to 250 items (the
#: service's limit): one segment test or index query, one zone's corners, the way out's set-up. A slice
#: overshoots its budget by at most this (tests/unit/firmware_py/test_route_work.py holds it on the costliest
#: fences).
PIECE_MAX_UNITS = 1500


class SlicedWork:
    """Work done a slice at a time on a fence index's WorkMeter: ``advance(budget)`` runs it until it has
    done ``budget`` more units (and the piece under way: one index query or segment test, at most a few
    hundred units on the largest fence), then returns ``result``, None while it is not done. ``work``:
    the units it has done, counted only within its own slices, so it is the same whoever else asks the
    index in between (in lockstep, in-process and in real time alike). ``max_work``: once it has done this
    many units it ends with ``too_long()``."""

    def __init__(self, meter: WorkMeter, max_work: int | None = None):
        self.meter, self.max_work = meter, max_work
        self.work = 0
        self.result = None
        self.exhausted = False  # it ended at max_work
        self._entry = 0
        self._pieces: Iterator[None] = self._run()

    def _run(self) -> Iterator[None]:
        raise NotImplementedError

    def too_long(self):
        raise NotImplementedError

    def spent(self) -> int:
        """The units done so far, the slice under way included (for the work itself to pace its parts)."""
        return self.work + self.meter.units - self._entry

    def advance(self, budget: int):
        """At most ``budget`` (>= 1) more units of work, and the piece under way; the result once there is one."""
        if self.result is None:
            meter = self.meter
            self._entry = entry = meter.units
            stop = entry + max(1, budget)
            limit = None if self.max_work is None else entry + self.max_work - self.work
            for _ in self._pieces:
                if limit is not None and meter.units >= limit and self.result is None:
                    self.result, self.exhausted = self.too_long(), True
                    self._pieces.close()
                    break
                if meter.units >= stop:
                    break
            self.work += meter.units - entry
        return self.result

    def run(self):
        """The work to its end (tests, benchmarks, offline tools)."""
        while self.result is None:
            self.advance(1 << 40)
        return self.result
