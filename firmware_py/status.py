"""What the controller core publishes after each step and each command: a typed, read-only
snapshot (as PX4 modules read uORB topics) that the ground-station side reads instead of the
core's insides. SI units; the wire's are firmware_py.mavlink's."""

from __future__ import annotations

from typing import NamedTuple

from firmware_py.geofence import FenceReport
from firmware_py.inputs import Battery, NavSample
from firmware_py.modes import Mode
from firmware_py.policy import Decision
from firmware_py.sea_current_estimate import CurrentEstimate
from firmware_py.step import ControlOutput


class Status(NamedTuple):
    """Immutable (a named tuple: built once a step, it costs a fraction of a frozen dataclass)."""

    t: float  # s, the controller clock when it was published
    mode: Mode
    armed: bool
    system_status: str  # a MODE_STATUS name (firmware_py.modes), CRITICAL while no set fits the battery
    nav: NavSample | None  # the navigation sample in use, None while navigation is not valid
    output: ControlOutput  # the last step's
    battery: Battery  # the battery state believed (firmware_py.battery_monitor)
    battery_reported: bool  # a BATTERY_STATUS has come
    battery_fresh: bool  # and the one believed is recent (firmware_py.controller.BATTERY_TIMEOUT)
    can_arm: bool  # an arm would be accepted (the law can be built)
    counters: tuple[tuple[str, int], ...]  # (NAMED_VALUE_INT name, count) of each drop reason
    malformed: int  # undecodable input (SYS_STATUS errors_comm)
    current: CurrentEstimate | None  # the sea's current as estimated, once known
    outlook: Decision | None  # what the battery policy expects (FTC_LAMBDA = -1, armed)
    home: tuple[float, float]  # m, local NED: the recovery point
    saturation: tuple[float, float]  # % (FTC_SAT_MIN, FTC_SAT_MAX)
    working_channel: int  # the working thruster's actuator channel (0 port, 1 starboard)
    fence: FenceReport  # the fence in force and its breach verdict (firmware_py.geofence)
    #: m, local NED: the point the law homes to along a route round the fence (firmware_py.avoidance),
    #: None without one (no fence, FTC_OA_EN = 0, no route yet)
    route_target: tuple[float, float] | None = None
    #: units, the most geometric work one control step has done round the fence (firmware_py.fence.WorkMeter:
    #: the breach verdict, the route search, the leg checks, the pickup survey)
    route_work_max: int = 0
