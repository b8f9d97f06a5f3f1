"""The ground-station link: what a message from an allowed ground station (``gcs_sysids``) goes to,
by protocol: parameters (firmware_py.mavlink.parameters), commands and modes
(firmware_py.mavlink.commands), the fence and rally points (firmware_py.mavlink.mission); and what goes out, telemetry and text
(firmware_py.mavlink.telemetry), all from the core's published status snapshot."""

from __future__ import annotations

import time
from typing import Callable

from firmware_py.geo import Origin
from firmware_py.inputs import UNEXPECTED_SYSTEM
from firmware_py.mavlink.commands import Commands
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.link import UdpLink
from firmware_py.mavlink.mission import BackgroundChecks, MissionProtocol
from firmware_py.mavlink.parameters import Parameters
from firmware_py.mavlink.telemetry import Telemetry


class GroundStation:
    """The GCS link's protocols for ``core`` (firmware_py.controller.Controller); ``wall()``: the wall
    clock (s) that the mission protocol's retries run on, also in lockstep."""

    def __init__(self, link: UdpLink, core, sysid: int, gcs_sysids, origin: Origin, stats,
                 wall: Callable[[], float] = time.monotonic) -> None:
        self.link = link
        self.core = core
        self.gcs_sysids = frozenset(gcs_sysids)
        self.telemetry = Telemetry(link.mav, sysid, origin, stats, lambda: core.status, core.emit)
        self.parameters = Parameters(link.mav, core, sysid)
        self.commands = Commands(link.mav, core, sysid, self.telemetry)
        self.mission = MissionProtocol(link.mav, core, sysid, wall, BackgroundChecks())
        self.handlers = {**{msg_id: (self.parameters, fn) for msg_id, fn in Parameters.handlers.items()},
                         **{msg_id: (self.commands, fn) for msg_id, fn in Commands.handlers.items()},
                         **{msg_id: (self.mission, fn) for msg_id, fn in MissionProtocol.handlers.items()}}
        # what goes out, as the service calls it
        self.send_heartbeat = self.telemetry.send_heartbeat
        self.statustext = self.telemetry.statustext
        self.streams = self.telemetry.streams

    def telemetry_due(self, now: float) -> None:
        """Send the streams that are due at ``now`` (controller clock)."""
        self.telemetry.telemetry(now)

    def on_message(self, msg, addr, now: float) -> None:
        header = msg._header
        if header.srcSystem not in self.gcs_sysids:
            self.core.drop(UNEXPECTED_SYSTEM)
            return
        if not self.link.signing or msg._signed:  # with signing, only a signed message moves our replies
            self.link.learn_peer(addr)
        handler = self.handlers.get(header.msgId)
        if handler is not None:
            protocol, fn = handler
            self.commands.now = now
            fn(protocol, msg)
            self.core.publish(now)
            self.telemetry.send_home_if_moved()

    #: What this link decodes: the requests above and the ground station's HEARTBEAT.
    MESSAGES = (frozenset(Parameters.handlers) | frozenset(Commands.handlers) | frozenset(MissionProtocol.handlers)
                | {mavlink.MAVLINK_MSG_ID_HEARTBEAT})
