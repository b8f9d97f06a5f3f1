"""Controller modes and the navigation failsafe (pure; time is injected).

Modes (HEARTBEAT.custom_mode):

=====  ============  =========  ==============  ==========================================
 id     mode          armed      system_status   thrusters
=====  ============  =========  ==============  ==========================================
 1      STANDBY       no         STANDBY         0
 2      HOMING        yes        ACTIVE          saturated Fourier law to the recovery point
 3      NAV_FAILSAFE  yes        CRITICAL        0 (no valid navigation for FTC_NAV_TOUT, or no
                                                position fix for FTC_FIX_TOUT: ``nav_lost``)
 4      HOLD          yes        ACTIVE          0 inside FTC_ARRIVE_R (FTC_HOLD_EN=1, the default)
 5      FAULT         yes        EMERGENCY       0 (the controller cannot command safely)
=====  ============  =========  ==============  ==========================================

The vehicle is positively buoyant: 0 is the safe command in every mode but HOMING.
NAV_FAILSAFE is left by itself when navigation returns; FAULT latches until disarm.
HOLD is entered within FTC_ARRIVE_R and left beyond FTC_HOLD_REL (``hold.HoldGate``).
It is on by default because it saves energy in every case measured: from chi_0w
over 1600 s, 0.3-2.3 kJ (0.6-4.7 %) with and without a current
(scripts/energy_sweep.py; README "Battery-aware choice and hold").
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Mapping

from firmware_py.hold import HoldGate, hold_step
from firmware_py.params import FLOAT, INT, ParamDef, ParamError

PARAMS = (
    ParamDef("FTC_NAV_TOUT", FLOAT, 1.0, 0.1, 60.0, "s",
             "Navigation timeout: no valid position/yaw for this long -> NAV_FAILSAFE (thrusters 0)."),
    ParamDef("FTC_ARRIVE_R", FLOAT, 3.0, 0.1, 1000.0, "m",
             "Arrival radius R_f around the recovery point (arrival notice; HOLD radius if enabled)."),
    ParamDef("FTC_TF", FLOAT, 1600.0, 1.0, 1.0e6, "s",
             "Pickup horizon T_f after arming (notice when it has passed)."),
    ParamDef("FTC_HOLD_EN", INT, 1, 0, 1, "",
             "1: thrusters 0 (HOLD, drifting) inside FTC_ARRIVE_R, homing again beyond FTC_HOLD_REL; "
             "0: keep circling with the law as in the paper."),
    ParamDef("FTC_HOLD_REL", FLOAT, 6.0, 0.2, 2000.0, "m",
             "Hold release radius: homing re-engages beyond it (must exceed FTC_ARRIVE_R)."),
    ParamDef("FTC_RESUME", INT, 1, 0, 1, "",
             "1: after an unexpected restart (a crash, a kill, systemd's watchdog), resume homing if the "
             "controller was armed (a watchdog restart while armed is said CRITICAL either way)."),
)
_DEFAULTS = {d.name: d.default for d in PARAMS}
#: The hold gate's radii by default (m): FTC_ARRIVE_R and FTC_HOLD_REL's defaults.
DEFAULT_HOLD_RADII = (_DEFAULTS["FTC_ARRIVE_R"], _DEFAULTS["FTC_HOLD_REL"])


class Mode(IntEnum):
    STANDBY = 1
    HOMING = 2
    NAV_FAILSAFE = 3
    HOLD = 4
    FAULT = 5


#: system_status of each mode (firmware_py.mavlink.identity maps these names to MAV_STATE).
MODE_STATUS = {
    Mode.STANDBY: "STANDBY",
    Mode.HOMING: "ACTIVE",
    Mode.NAV_FAILSAFE: "CRITICAL",
    Mode.HOLD: "ACTIVE",
    Mode.FAULT: "EMERGENCY",
}

#: Modes in which the law drives the thruster; every other mode commands 0.
DRIVING_MODES = frozenset({Mode.HOMING})


def hold_fixup(values: dict[str, float]) -> dict[str, float]:
    """FTC_HOLD_REL exceeds FTC_ARRIVE_R: the hold's release radius lies outside the arrival radius."""
    if not values["FTC_HOLD_REL"] > values["FTC_ARRIVE_R"]:
        raise ParamError(f"FTC_HOLD_REL ({values['FTC_HOLD_REL']:g} m) must exceed "
                         f"FTC_ARRIVE_R ({values['FTC_ARRIVE_R']:g} m)")
    return values


def printable(text: str) -> str:
    """``text`` with every character outside printable ASCII written as its escape (a newline as
    \\n, ESC as \\x1b): text from the wire (a parameter name) can neither forge a log line nor
    garble a STATUSTEXT."""
    if text.isascii() and text.isprintable():
        return text
    return "".join(c if " " <= c <= "~" else c.encode("unicode_escape").decode("ascii") for c in text)


@dataclass(frozen=True)
class Event:
    """Something an operator must hear about (STATUSTEXT + one log line).

    severity is a MAV_SEVERITY name without the prefix: EMERGENCY, ALERT,
    CRITICAL, ERROR, WARNING, NOTICE, INFO, DEBUG. ``audit``: something that took
    effect (a mode, the arming, a parameter or the recovery point changed); these are
    never held back by a rate limit, unlike the complaints about rejected input, which
    a flood of requests can multiply. The text is made printable (see printable()).
    """

    severity: str
    text: str
    audit: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "text", printable(self.text))


class ModeMachine:
    """Arming, navigation freshness, hold and fault latch -> the mode.

    ``params`` is read on every update (FTC_NAV_TOUT, FTC_ARRIVE_R, FTC_TF,
    FTC_HOLD_EN), so parameter changes apply at once. Times are seconds on
    the controller's clock (monotonic, or simulated time in lockstep).
    """

    def __init__(self, params: Mapping[str, float]) -> None:
        self.params = params
        self.armed = False
        self.fault: str | None = None
        self.last_nav: float | None = None
        self.hold = False
        self._gate: HoldGate | None = None
        self.mode = Mode.STANDBY
        self.armed_at: float | None = None
        self.arrived = False
        self.horizon_passed = False
        self.homed = False  # HOMING or HOLD was reached since arming (for what a NAV_FAILSAFE exit says)
        self.nav_lost_why: str | None = None  # why navigation was declared lost before its timeout

    # -- inputs --------------------------------------------------------------

    def arm(self, now: float, holding: bool = False) -> None:
        """Armed at ``now``; ``holding``: inside the hold gate already (a rollout from a vehicle that holds:
        it stays off until it drifts past FTC_HOLD_REL)."""
        if not self.armed:
            self.armed = True
            self.armed_at = now
            self.arrived = False
            self.horizon_passed = False
            self.homed = False
            if holding and self.params["FTC_HOLD_EN"]:
                self._gate = HoldGate(self.params["FTC_ARRIVE_R"], self.params["FTC_HOLD_REL"])
                self._gate.holding = True

    def disarm(self, now: float) -> None:
        self.armed = False
        self.fault = None
        self.armed_at = None

    def on_nav(self, now: float) -> None:
        """A valid navigation sample arrived at ``now``."""
        self.last_nav = now
        self.nav_lost_why = None

    def nav_lost(self, why: str) -> None:
        """Navigation is invalid now, before FTC_NAV_TOUT (e.g. no position fix for FTC_FIX_TOUT):
        the next update is NAV_FAILSAFE, and says ``why``."""
        if self.last_nav is not None:
            self.last_nav = None
            self.nav_lost_why = why

    def set_fault(self, reason: str) -> None:
        """The controller cannot command safely (latched until disarm)."""
        if self.fault is None:
            self.fault = reason

    def clock_reset(self, now: float) -> None:
        """The clock went backwards (a simulator restarted): forget time stamps."""
        self.last_nav = None
        if self.armed:
            self.armed_at = now
        self.horizon_passed = False

    # -- outputs -------------------------------------------------------------

    def nav_valid(self, now: float) -> bool:
        return self.last_nav is not None and now - self.last_nav <= self.params["FTC_NAV_TOUT"]

    def update(self, now: float, distance: float | None = None) -> list[Event]:
        """Recompute the mode at ``now``; ``distance`` (m) to the recovery point if known.

        Returns the events (mode changes, arrival, horizon) since the last call.
        """
        events: list[Event] = []
        params, last_nav = self.params, self.last_nav
        nav_ok = last_nav is not None and now - last_nav <= params["FTC_NAV_TOUT"]  # (nav_valid)
        radius = params["FTC_ARRIVE_R"]
        if not (self.armed and params["FTC_HOLD_EN"]):
            self._gate = None
            self.hold = False
        else:
            release, gate = params["FTC_HOLD_REL"], self._gate
            if gate is None or gate.arrive_radius_m != radius or gate.release_radius_m != release:
                gate = self._gate = HoldGate(radius, release)
            self.hold = hold_step(gate, distance if nav_ok else None)

        if not self.armed:
            mode = Mode.STANDBY
        elif self.fault is not None:
            mode = Mode.FAULT
        elif not nav_ok:
            mode = Mode.NAV_FAILSAFE
        elif self.hold:
            mode = Mode.HOLD
        else:
            mode = Mode.HOMING
        if mode != self.mode:
            events.append(self._describe(self.mode, mode, now))
            self.mode = mode
            if mode in (Mode.HOMING, Mode.HOLD):
                self.homed = True

        if self.armed and nav_ok and distance is not None and not self.arrived and distance <= radius:
            self.arrived = True
            events.append(Event("INFO", f"Arrived within {radius:g} m of the recovery point", True))
        if (self.armed and self.armed_at is not None and not self.horizon_passed
                and now - self.armed_at >= self.params["FTC_TF"]):
            self.horizon_passed = True
            events.append(Event("NOTICE", f"Pickup horizon T_f={self.params['FTC_TF']:g} s has passed", True))
        return events

    def _describe(self, old: Mode, new: Mode, now: float) -> Event:
        """The event of a mode change (audit: it took effect)."""
        severity, text = self._change(old, new, now)
        return Event(severity, text, True)

    def _change(self, old: Mode, new: Mode, now: float) -> tuple[str, str]:
        if new == Mode.STANDBY:
            return ("INFO", "Mode STANDBY: disarmed, thrusters 0")
        if new == Mode.FAULT:
            return ("EMERGENCY", f"Mode FAULT: thrusters 0: {self.fault}")
        if new == Mode.NAV_FAILSAFE:
            if self.nav_lost_why is not None:
                return ("CRITICAL", f"Mode NAV_FAILSAFE: {self.nav_lost_why}, thrusters 0")
            if self.last_nav is None:
                return ("CRITICAL", "Mode NAV_FAILSAFE: thrusters 0 until navigation is valid")
            return ("CRITICAL", f"Mode NAV_FAILSAFE: no valid navigation for {now - self.last_nav:.1f} s, "
                                "thrusters 0")
        if new == Mode.HOLD:
            return ("INFO", f"Mode HOLD: within {self.params['FTC_ARRIVE_R']:g} m, thrusters 0")
        if old == Mode.NAV_FAILSAFE and self.homed:
            return ("NOTICE", "Mode HOMING: navigation is back, homing resumed")
        if old == Mode.NAV_FAILSAFE:
            return ("INFO", "Mode HOMING: navigation valid, homing to the recovery point")
        return ("INFO", "Mode HOMING: homing to the recovery point")
