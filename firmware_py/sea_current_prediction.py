"""A coefficient set's predictions under a current (pure; SI; no numpy): how long it takes
and how much energy it draws to reach the arrival radius, as functions of the distance
and of the current's components along the line of sight (positive: towards the point)
and across it (positive: to the right, looking from the vehicle at the point), and what
waiting in hold mode draws as a function of the current's speed.

Computed offline by sim_bridge.eval.predictions with the batch evaluator (worst case over the
initial headings); looked up here by linear interpolation: in the two current components,
clamped to the grid (``within_grid`` says when a lookup had to be), and in the distance,
from 0 at the arrival radius (the first grid distance) and beyond the last distance along
its last segment. A cell that never reaches is infinite, and so is any lookup that needs it.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Sequence

INF = math.inf


def _cell(grid: Sequence[float], value: float, clamp: bool) -> tuple[int, float]:
    """(k, w): value lies between grid[k] and grid[k + 1] with weight w on grid[k + 1];
    clamped to the grid (w in [0, 1]) or extrapolated along the last segment."""
    if value <= grid[0] and clamp:
        return 0, 0.0
    k = min(max(bisect.bisect_right(grid, value) - 1, 0), len(grid) - 2)
    w = (value - grid[k]) / (grid[k + 1] - grid[k])
    return k, (min(max(w, 0.0), 1.0) if clamp else max(w, 0.0))


def _mix(a: float, b: float, w: float) -> float:
    if w == 0.0:
        return a
    if w == 1.0:
        return b
    if a == INF or b == INF:
        return INF
    return a + w * (b - a)


@dataclass(frozen=True)
class CurrentEnvelope:
    distances_m: tuple[float, ...]  # increasing; the first is the arrival radius (0 s, 0 J there)
    along_mps: tuple[float, ...]  # increasing
    across_mps: tuple[float, ...]  # increasing
    reach_time_s: tuple[tuple[tuple[float, ...], ...], ...]  # [distance][along][across], INF: never
    reach_energy_j: tuple[tuple[tuple[float, ...], ...], ...]  # same shape; hotel load included
    hold_speeds_mps: tuple[float, ...]  # increasing, from 0
    hold_power_w: tuple[float, ...]  # mean power while waiting in hold mode at each current speed

    def __post_init__(self) -> None:
        for name in ("distances_m", "along_mps", "across_mps", "hold_speeds_mps"):
            axis = getattr(self, name)
            if len(axis) < 2 or any(not math.isfinite(v) for v in axis) or any(b <= a for a, b in zip(axis, axis[1:])):
                raise ValueError(f"{name}: need >= 2 finite, increasing values, got {axis!r}")
        shape = (len(self.distances_m), len(self.along_mps), len(self.across_mps))
        for name in ("reach_time_s", "reach_energy_j"):
            grid = getattr(self, name)
            if (len(grid) != shape[0] or any(len(p) != shape[1] for p in grid)
                    or any(len(row) != shape[2] for p in grid for row in p)):
                raise ValueError(f"{name}: expected a {shape[0]} x {shape[1]} x {shape[2]} grid")
            if any(not (v == INF or (math.isfinite(v) and v >= 0)) for p in grid for row in p for v in row):
                raise ValueError(f"{name}: values must be >= 0 or never (inf)")
        if len(self.hold_power_w) != len(self.hold_speeds_mps) or any(
                not (math.isfinite(v) and v >= 0) for v in self.hold_power_w):
            raise ValueError("hold_power_w: one finite power >= 0 per hold speed")

    def within_grid(self, along_mps: float, across_mps: float) -> bool:
        return (self.along_mps[0] <= along_mps <= self.along_mps[-1]
                and self.across_mps[0] <= across_mps <= self.across_mps[-1])

    @staticmethod
    def _at(plane, ka: int, wa: float, kc: int, wc: float) -> float:
        low = _mix(plane[ka][kc], plane[ka][kc + 1], wc)
        high = _mix(plane[ka + 1][kc], plane[ka + 1][kc + 1], wc)
        return _mix(low, high, wa)

    def reach(self, distance_m: float, along_mps: float, across_mps: float) -> tuple[float, float]:
        """(time in s, energy in J) to reach the arrival radius from ``distance_m``; INF: never.
        The cells are found once for both grids (the policy asks this of every set every second)."""
        if distance_m <= self.distances_m[0]:
            return 0.0, 0.0
        k, w = _cell(self.distances_m, distance_m, False)
        ka, wa = _cell(self.along_mps, along_mps, True)
        kc, wc = _cell(self.across_mps, across_mps, True)
        out = []
        for grid in (self.reach_time_s, self.reach_energy_j):
            a, b = self._at(grid[k], ka, wa, kc, wc), self._at(grid[k + 1], ka, wa, kc, wc)
            out.append(INF if a == INF or b == INF else a + w * (b - a))
        return out[0], out[1]

    def holds_across_mps(self) -> float:
        """The fastest current across the line of sight (m/s, on the grid, from either side, none
        along it) in which the set still reaches the point from the grid's farthest distance: how
        hard a cross current it can hold its line against (0: none but still water)."""
        ka, wa = _cell(self.along_mps, 0.0, True)
        far = self.reach_time_s[-1]
        held = 0.0
        for speed in sorted({abs(v) for v in self.across_mps}):
            sides = [self._at(far, ka, wa, *_cell(self.across_mps, side, True)) for side in (speed, -speed)]
            if INF in sides:
                break
            held = speed
        return held

    def hold_power(self, speed_mps: float) -> float:
        """Mean power (W) while waiting in hold mode in a current of this speed (clamped to the grid)."""
        k, w = _cell(self.hold_speeds_mps, abs(speed_mps), True)
        return self.hold_power_w[k] + w * (self.hold_power_w[k + 1] - self.hold_power_w[k])
