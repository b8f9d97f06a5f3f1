"""The sea's current, estimated online from the navigation stream (pure; SI; time injected).

A position fix says where the vehicle is over the ground; its water-relative body
velocities (a DVL in water track, or what the SITL reports) integrated along its heading
say where it would be in still water. The difference grows at the current's speed:

    fix(t) - W(t) = p0 + c t + noise,    W(t) = integral of R(psi) (u, v) dt

so the current c is the slope of that residual against time, fitted per axis by
exponentially weighted least squares (time constant FTC_CUR_TAU: a current that changes
over minutes is followed, the fixes' noise is averaged over about twice that). A fix whose
residual is more than OUTLIER_SIGMAS from the fitted line (once the fit has settled) is an
outlier and is left out. The uncertainty is the slope's standard error from the weighted
fit and the residuals' spread.

Without velocities (NaN or absent: the stream says nothing of the water) W is unknown:
the estimator keeps its last estimate, stops learning and says so (``velocities_known``).
A heading bias b rotates W: it biases the estimate by about |v| b across the track (0.9
cm/s at 0.5 m/s and 1 deg), which no estimator of this kind can see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_py.params import FLOAT, ParamDef

#: s: the time constant of the estimate, FTC_CUR_TAU's default.
DEFAULT_TAU_S = 120.0
PARAMS = (
    ParamDef("FTC_CUR_TAU", FLOAT, DEFAULT_TAU_S, 5.0, 3600.0, "s",
             "Time constant of the current estimate: older fixes weigh exp(-age / FTC_CUR_TAU)."),
)
#: A residual this many standard deviations from the fitted line is an outlier ...
OUTLIER_SIGMAS = 4.0
#: ... the spread taken to be at least this (m): exact fixes must not make rounding an outlier.
MIN_RESIDUAL_SIGMA_M = 0.05
#: ... once the fit has this many fixes' worth of weight.
SETTLED_WEIGHT = 10.0
#: Fixes further apart than this (s) do not say anything about W between them (a dropout).
MAX_INTEGRATION_STEP_S = 2.0


@dataclass(frozen=True)
class CurrentEstimate:
    north_mps: float
    east_mps: float
    sigma_mps: float  # 1-sigma of each component (inf until it is known)
    fixes: int  # fixes used
    velocities_known: bool


class _AxisFit:
    """Exponentially weighted least-squares line y = a + b t (t relative to a moving origin)."""

    __slots__ = ("s0", "s1", "s2", "sy", "sty", "syy_residual", "origin")

    def __init__(self) -> None:
        self.s0 = self.s1 = self.s2 = self.sy = self.sty = 0.0
        self.syy_residual = 0.0  # weighted sum of squared residuals (prediction residuals)
        self.origin: float | None = None

    def decay(self, factor: float) -> None:
        self.s0 *= factor
        self.s1 *= factor
        self.s2 *= factor
        self.sy *= factor
        self.sty *= factor
        self.syy_residual *= factor

    def line(self) -> tuple[float, float] | None:
        det = self.s0 * self.s2 - self.s1 * self.s1
        if self.s0 < 2.0 or det <= 1e-12 * max(1.0, self.s0 * self.s2):
            return None
        slope = (self.s0 * self.sty - self.s1 * self.sy) / det
        return (self.sy - slope * self.s1) / self.s0, slope

    def predict(self, t: float) -> float | None:
        line = self.line()
        return None if line is None else line[0] + line[1] * (t - self.origin)

    def add(self, t: float, y: float, predicted: float | None | bool = False) -> None:
        """Take the point (t, y); ``predicted``: predict(t) on the fit as it stands, if the caller has it
        (False: work it out here)."""
        if self.origin is None:
            self.origin = t
        tau = t - self.origin
        residual = None
        if predicted is False:
            predicted = self.predict(t)
        if predicted is not None:
            residual = y - predicted
            self.syy_residual += residual * residual
        self.s0 += 1.0
        self.s1 += tau
        self.s2 += tau * tau
        self.sy += y
        self.sty += tau * y

    def variance(self) -> float:
        """Of the residuals about the line (inf while unknown)."""
        return self.syy_residual / (self.s0 - 2.0) if self.s0 > 3.0 else math.inf

    def slope_sigma(self) -> float:
        det = self.s0 * self.s2 - self.s1 * self.s1
        var = self.variance()
        if det <= 0.0 or not math.isfinite(var):
            return math.inf
        return math.sqrt(var * self.s0 / det)

    def recentre(self, t: float) -> None:
        """Move the time origin to t (keeps the sums' numbers small over a long mission)."""
        shift = t - self.origin
        self.sy, self.sty = self.sy, self.sty - shift * self.sy
        self.s2 = self.s2 - 2.0 * shift * self.s1 + shift * shift * self.s0
        self.s1 = self.s1 - shift * self.s0
        self.origin = t


class CurrentEstimator:
    def __init__(self, time_constant_s: float = DEFAULT_TAU_S):
        if not (math.isfinite(time_constant_s) and time_constant_s > 0):
            raise ValueError(f"current time constant must be > 0 s, got {time_constant_s!r}")
        self.tau = time_constant_s
        self.t: float | None = None
        self.t_fit: float | None = None  # time of the last fix taken into the fit
        self.water_x = self.water_y = 0.0  # W(t), the still-water track
        self._motion: tuple[float, float, float] | None = None  # (psi, u, v) of the last sample, held until now
        self.north, self.east = _AxisFit(), _AxisFit()
        self.fixes = self.outliers = 0
        self.velocities_known = False
        self.last = CurrentEstimate(0.0, 0.0, math.inf, 0, False)

    def update(self, t: float, fix: tuple[float, float] | None, psi: float, u: float | None,
               v: float | None) -> CurrentEstimate:
        """One navigation sample: a fix (x, y) or None, heading, body velocities (None/NaN: unknown)."""
        known = u is not None and v is not None and math.isfinite(u) and math.isfinite(v) and math.isfinite(psi)
        if self.t is not None and known and self._motion is not None:
            dt = t - self.t
            if 0.0 < dt <= MAX_INTEGRATION_STEP_S:  # the last sample's motion held since (as the plant's Euler step)
                last_psi, last_u, last_v = self._motion
                c, s = math.cos(last_psi), math.sin(last_psi)
                self.water_x += dt * (last_u * c - last_v * s)
                self.water_y += dt * (last_u * s + last_v * c)
            elif dt > MAX_INTEGRATION_STEP_S:  # a gap: W cannot be carried across it; start the fit afresh
                self._restart()
        if self.t_fit is not None and t < self.t_fit:  # time went back: the fit is of another clock
            self._restart()
        self._motion = (psi, u, v) if known else None
        if not known and self.velocities_known:
            self._restart()  # W is lost; what was learnt stays in self.last
        self.velocities_known = known
        self.t = t
        if fix is not None and known and all(math.isfinite(value) for value in fix):
            self._take(t, fix[0] - self.water_x, fix[1] - self.water_y)
        return self.estimate()

    def _restart(self) -> None:
        self.north, self.east = _AxisFit(), _AxisFit()
        self.water_x = self.water_y = 0.0
        self.t_fit = None

    def _take(self, t: float, y_north: float, y_east: float) -> None:
        if self.t_fit is not None:
            factor = math.exp(-(t - self.t_fit) / self.tau)
            self.north.decay(factor)
            self.east.decay(factor)
        self.t_fit = t
        fits = (self.north, self.east)
        predictions = [False, False]  # each fit's predict(t), once worked out (add() needs it too)
        if self.north.s0 >= SETTLED_WEIGHT:
            far = False
            for k, (fit, y) in enumerate(zip(fits, (y_north, y_east))):
                predicted, var = fit.predict(t), fit.variance()
                predictions[k] = predicted
                spread = max(math.sqrt(var), MIN_RESIDUAL_SIGMA_M) if math.isfinite(var) else math.inf
                if predicted is not None and abs(y - predicted) > OUTLIER_SIGMAS * spread:
                    far = True
            if far:
                self.outliers += 1
                return
        for k, (fit, y) in enumerate(zip(fits, (y_north, y_east))):
            if fit.origin is not None and t - fit.origin > 10.0 * self.tau:
                fit.recentre(t)
                predictions[k] = False  # the origin moved: work it out afresh
            fit.add(t, y, predictions[k])
        self.fixes += 1
        north, east = self.north.line(), self.east.line()
        if north is not None and east is not None:
            sigma = max(self.north.slope_sigma(), self.east.slope_sigma())
            self.last = CurrentEstimate(north[1], east[1], sigma, self.fixes, True)

    def estimate(self) -> CurrentEstimate:
        last = self.last
        return CurrentEstimate(last.north_mps, last.east_mps, last.sigma_mps, last.fixes, self.velocities_known)


#: An estimate less certain than this (1-sigma, m/s) is no estimate: the policy then plans on still water.
MAX_USABLE_SIGMA_MPS = 0.03


def in_line_of_sight(estimate: CurrentEstimate, x: float, y: float, x_r: float, y_r: float) -> tuple[float, float] | None:
    """The current's components (along, across) the line of sight from the vehicle at (x, y) to the
    point (x_r, y_r): along positive towards the point, across positive to its right; made pessimistic
    by one sigma against the vehicle (along reduced, across grown). None if the estimate is not usable."""
    if not (estimate.sigma_mps <= MAX_USABLE_SIGMA_MPS) or not estimate.velocities_known and estimate.fixes == 0:
        return None
    dx, dy = x_r - x, y_r - y
    d = math.hypot(dx, dy)
    if not d > 0.0:
        return None
    ex, ey = dx / d, dy / d
    along = estimate.north_mps * ex + estimate.east_mps * ey
    across = -estimate.north_mps * ey + estimate.east_mps * ex
    sigma = estimate.sigma_mps
    return along - sigma, across + math.copysign(sigma, across)
