"""A MAVProxy module: the vehicle's own mode names (the standard modes protocol), so that
MAVProxy shows them (prompt, "Mode HOMING") and its ``mode NAME`` command sets them.

    mavproxy.py --master=udpin:127.0.0.1:14550 --load-module=sim_bridge.sitl.mavproxy_modes
    (or, in a running MAVProxy:  module load sim_bridge.sitl.mavproxy_modes)

Stock MAVProxy names a MAV_TYPE_SUBMARINE's custom modes with ArduSub's table, whatever the
autopilot. This module asks the vehicle for AVAILABLE_MODES (MAV_CMD_REQUEST_MESSAGE, all
modes) and, for a system that answered, uses those names both ways. It works with any
autopilot that speaks the protocol; nothing here knows the homing controller's numbers.
MAVProxy's default dialect (ardupilotmega) lacks AVAILABLE_MODES, so the raw frame is decoded
with pymavlink's development dialect. Only MAVProxy imports this file (nothing in the
package does): it is the one place that knows MAVProxy.
"""

from __future__ import annotations

import time

from MAVProxy.modules.lib import mp_module
from pymavlink import mavutil
from pymavlink.dialects.v20 import development

AVAILABLE_MODES = development.MAVLINK_MSG_ID_AVAILABLE_MODES
#: How often (s) the modes are asked for again while a vehicle has not given them all.
RETRY_S = 3.0


class StandardModesModule(mp_module.MPModule):
    def __init__(self, mpstate):
        super().__init__(mpstate, "mavproxy_modes", "mode names from the vehicle (AVAILABLE_MODES)")
        self.names: dict[int, dict[int, str]] = {}  # sysid -> {custom_mode: name}, complete lists only
        self.partial: dict[int, dict[int, str]] = {}
        self.asked: dict[int, float] = {}
        self.decoder = development.MAVLink(None)
        self.decoder.robust_parsing = True
        self.original_mode_string = mavutil.mode_string_v10
        mavutil.mode_string_v10 = self.mode_string  # what pymavlink names a HEARTBEAT's mode with
        self.patched_links: list = []
        self.add_command("modes", self.cmd_modes, "list the vehicle's modes (AVAILABLE_MODES)")

    # -- names out --------------------------------------------------------------

    def mode_string(self, msg) -> str:
        names = self.names.get(msg.get_srcSystem())
        if names and msg.get_type() == "HEARTBEAT" and msg.custom_mode in names:
            return names[msg.custom_mode]
        return self.original_mode_string(msg)

    def patch_link(self, link) -> None:
        """``mode NAME`` (and its completion) use link.mode_mapping(): the vehicle's names, if it gave them."""
        if link in self.patched_links:
            return
        original = link.mode_mapping

        def mode_mapping():
            names = self.names.get(link.target_system)
            return {name: number for number, name in names.items()} if names else original()

        link.mode_mapping = mode_mapping
        self.patched_links.append(link)

    # -- names in ---------------------------------------------------------------

    def request(self, sysid: int, compid: int) -> None:
        self.asked[sysid] = time.monotonic()
        self.master.mav.command_long_send(sysid, compid, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                          AVAILABLE_MODES, 0, 0, 0, 0, 0, 0)

    def decode(self, m):
        if m.get_type() == "AVAILABLE_MODES":
            return m
        if m.get_type() == f"UNKNOWN_{AVAILABLE_MODES}":
            try:
                return self.decoder.decode(bytearray(m.get_msgbuf()))
            except Exception:
                return None
        return None

    def mavlink_packet(self, m) -> None:
        for link in self.mpstate.mav_master:
            self.patch_link(link)
        sysid = m.get_srcSystem()
        if m.get_type() == "HEARTBEAT" and m.type != mavutil.mavlink.MAV_TYPE_GCS:
            if sysid not in self.names and time.monotonic() - self.asked.get(sysid, -RETRY_S) >= RETRY_S:
                self.request(sysid, m.get_srcComponent())
            return
        modes = self.decode(m)
        if modes is None:
            return
        partial = self.partial.setdefault(sysid, {})
        partial[modes.custom_mode] = modes.mode_name
        if modes.mode_index >= modes.number_modes and len(partial) >= modes.number_modes:
            first = sysid not in self.names
            self.names[sysid] = dict(partial)
            self.partial.pop(sysid, None)
            if first:
                print(f"modes of system {sysid}: {', '.join(self.names[sysid].values())}")

    def cmd_modes(self, args) -> None:
        names = self.names.get(self.target_system)
        if not names:
            print("no AVAILABLE_MODES from the vehicle yet")
            return
        for number, name in names.items():
            print(f"{name:16s} {number}")

    def unload(self) -> None:
        mavutil.mode_string_v10 = self.original_mode_string
        for link in self.patched_links:
            try:
                del link.mode_mapping
            except AttributeError:
                pass


def init(mpstate):
    """MAVProxy's entry point."""
    return StandardModesModule(mpstate)
