"""Where the vehicle is between position fixes (pure; SI; time injected).

The navigation stream gives heading and water-relative body velocities at every sample,
but a position only when a fix arrives (an acoustic fix once a second, say). Between
fixes the estimator propagates the last position with the vehicle's own velocity and
heading (dead reckoning, FTC_NAV_PROP = 1), or keeps the last fix as it is (0). A fix
that arrives FTC_FIX_LAT late is moved on by what the vehicle has done since it was
measured. A fix farther than FTC_FIX_GATE from the estimate is an outlier and is
rejected, unless FIX_GATE_RETRIES fixes in a row disagree (the estimate is then the one
that is wrong, and it takes the fix). FTC_FIX_GAIN < 1 blends a fix with the
estimate instead of taking it (smoothing noisy fixes). The position is valid while the
last accepted fix is at most FTC_FIX_TOUT old, on the source's clock and on the controller's
(``now``): a source clock that only creeps forward (each sample 1 us after the last) must not
keep a fix fresh that the controller received long ago.

Dead reckoning leaves out the current (the velocities are relative to the water); at a
few cm/s over a second between fixes that is a few cm.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass
from typing import Mapping

from firmware_py.params import FLOAT, INT, ParamDef

PARAMS = (
    ParamDef("FTC_NAV_PROP", INT, 1, 0, 1, "",
             "1: between position fixes, propagate the position with the vehicle's heading and velocities; "
             "0: keep the last fix."),
    ParamDef("FTC_FIX_TOUT", FLOAT, 5.0, 0.1, 600.0, "s",
             "Position timeout: no accepted position fix for this long -> thruster off and NAV_FAILSAFE at once."),
    ParamDef("FTC_FIX_LAT", FLOAT, 0.0, 0.0, 30.0, "s",
             "Latency of the position fixes: a fix is moved on by what the vehicle did since it was measured."),
    ParamDef("FTC_FIX_GATE", FLOAT, 0.0, 0.0, 1e4, "m",
             "Outlier gate: a fix this far from the estimate is rejected (0: every fix is taken)."),
    ParamDef("FTC_FIX_GAIN", FLOAT, 1.0, 0.05, 1.0, "",
             "Weight of a fix against the propagated estimate (1: take the fix)."),
)
#: After this many rejected fixes in a row the estimate, not the fixes, is taken to be wrong.
FIX_GATE_RETRIES = 3
#: Samples further apart than this (s) are not propagated across (a gap in the stream).
MAX_PROPAGATION_STEP_S = 2.0


@dataclass(frozen=True)
class NavigationSettings:
    propagate: bool = True
    fix_timeout_s: float = 5.0
    fix_latency_s: float = 0.0
    gate_m: float = 0.0
    gain: float = 1.0

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> "NavigationSettings":
        return cls(propagate=bool(params["FTC_NAV_PROP"]), fix_timeout_s=params["FTC_FIX_TOUT"],
                   fix_latency_s=params["FTC_FIX_LAT"], gate_m=params["FTC_FIX_GATE"], gain=params["FTC_FIX_GAIN"])


class PositionEstimator:
    def __init__(self, settings: NavigationSettings = NavigationSettings()):
        self.settings = settings
        self.x = self.y = 0.0
        self.have_position = False
        self.t: float | None = None  # time of the last sample
        self.t_fix: float | None = None  # time of the last accepted fix (source clock)
        self.fix_seen: float | None = None  # when it was accepted (controller clock; None: not given)
        self.rejected_in_a_row = 0
        self.fixes = self.rejected = 0
        self.moved_x = self.moved_y = 0.0  # dead-reckoned displacement since the start (never corrected)
        self._motion: tuple[float, float, float] | None = None  # (psi, u, v) of the last sample, held until now
        self._track: collections.deque = collections.deque()  # (t, moved_x, moved_y), for the latency

    def update(self, t: float, fix: tuple[float, float] | None, psi: float, u: float, v: float,
               now: float | None = None) -> tuple[float, float] | None:
        """The position estimate at ``t`` after this sample (fix: (x, y) or None); None while
        there is no valid position (never had one, or the last fix is older than the timeout on
        the source clock ``t`` or on the controller clock ``now``, when it is given)."""
        s = self.settings
        if fix is not None and not s.propagate and s.gain >= 1.0 and not s.gate_m > 0.0:
            # nothing propagated, and a fix taken as it is (the closed loop on the truth: a fix at every
            # step): the general path's outcome, without its steps
            self.t, self._motion = t, (psi, u, v)
            self.x, self.y = fix
            self.have_position = True
            self.rejected_in_a_row = 0
            self.t_fix, self.fix_seen = t, now
            self.fixes += 1
            return self.position_now(t, now)
        if self.t is not None and s.propagate and self._motion is not None:
            dt = t - self.t
            if 0.0 < dt <= MAX_PROPAGATION_STEP_S:  # the last sample's motion held since (as the plant's Euler step)
                last_psi, last_u, last_v = self._motion
                c, sn = math.cos(last_psi), math.sin(last_psi)
                dx, dy = dt * (last_u * c - last_v * sn), dt * (last_u * sn + last_v * c)
                self.moved_x += dx
                self.moved_y += dy
                if self.have_position:
                    self.x += dx
                    self.y += dy
        self.t = t
        self._motion = (psi, u, v)
        if s.fix_latency_s > 0.0 and s.propagate:
            track = self._track
            track.append((t, self.moved_x, self.moved_y))
            while len(track) > 1 and track[1][0] <= t - s.fix_latency_s + 1e-9:
                track.popleft()
        if fix is not None:
            self._take(t, fix, now)
        return self.position_now(t, now)

    def position_now(self, t: float, now: float | None) -> tuple[float, float] | None:
        """The position at ``t`` (source clock) and ``now`` (the controller's, when given), None while it is
        not valid: never one, or the last fix older than FTC_FIX_TOUT on either clock."""
        timeout = self.settings.fix_timeout_s
        if not self.have_position or self.t_fix is None or t - self.t_fix > timeout:
            return None
        if now is not None and self.fix_seen is not None and now - self.fix_seen > timeout:
            return None
        return self.x, self.y

    def _take(self, t: float, fix: tuple[float, float], now: float | None = None) -> None:
        s = self.settings
        x, y = fix
        if s.fix_latency_s > 0.0 and s.propagate and self._track:
            then_t, then_x, then_y = self._track[0]  # about when the fix was measured
            if then_t <= t - s.fix_latency_s + 1e-9:
                x += self.moved_x - then_x  # what the vehicle did since
                y += self.moved_y - then_y
        if not self.have_position:
            self.x, self.y, self.have_position = x, y, True
        else:
            if s.gate_m > 0.0 and math.hypot(x - self.x, y - self.y) > s.gate_m \
                    and self.rejected_in_a_row < FIX_GATE_RETRIES:
                self.rejected_in_a_row += 1
                self.rejected += 1
                return
            if s.gain >= 1.0 or self.rejected_in_a_row >= FIX_GATE_RETRIES:
                self.x, self.y = x, y  # taken as it is (exactly: a fix at every sample is the truth's path)
            else:
                self.x += s.gain * (x - self.x)
                self.y += s.gain * (y - self.y)
        self.rejected_in_a_row = 0
        self.t_fix, self.fix_seen = t, now
        self.fixes += 1
