"""The ground-station link's parameter protocol: PARAM_REQUEST_LIST and PARAM_REQUEST_READ answered
with PARAM_VALUE, PARAM_SET validated by the core (firmware_py.params) and answered with PARAM_VALUE,
or PARAM_ERROR then PARAM_VALUE for one it refuses."""

from __future__ import annotations

import time

from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.identity import for_us
from firmware_py.params import INT

#: Every parameter is REAL32 on the wire, integer ones too (their values are integral): with
#: MAV_AUTOPILOT_GENERIC, MAVSDK and QGroundControl decode an INT32 PARAM_VALUE bytewise and
#: pymavlink/MAVProxy by C cast, so only REAL32 reads the same everywhere. A PARAM_SET may say
#: REAL32, or INT32 (C cast, as AUTOPILOT_VERSION states) for an integer parameter.
WIRE_PARAM_TYPE = mavlink.MAV_PARAM_TYPE_REAL32
#: MAV_PARAM_ERROR_TYPE_MISMATCH (7) of current common.xml; pymavlink 2.4.50 stops at READ_ONLY (5).
PARAM_ERROR_TYPE_MISMATCH = getattr(mavlink, "MAV_PARAM_ERROR_TYPE_MISMATCH", 7)
#: PARAM_REQUEST_LIST answered at most this often (s, wall clock): it is an amplifier (1 in, N out).
PARAM_LIST_MIN_INTERVAL = 1.0


class Parameters:
    """The parameter protocol for ``core`` (its ParamStore and set_param) on ``mav``."""

    def __init__(self, mav, core, sysid: int) -> None:
        self.mav, self.core, self.sysid = mav, core, sysid
        self.param_list_sent: float | None = None  # when PARAM_REQUEST_LIST was last answered (monotonic)

    def _param_value(self, index: int) -> None:
        store = self.core.params
        d = store.defs[index]
        self.mav.param_value_send(d.name.encode(), float(store.values[d.name]), WIRE_PARAM_TYPE,
                                  len(store.defs), index)

    def _param_error(self, msg, index: int, error: int) -> None:
        """PARAM_ERROR to the requester: a client that knows it (MAVSDK) ends its request at once."""
        h = msg._header
        self.mav.param_error_send(h.srcSystem, h.srcComponent, msg.param_id.encode("ascii", "replace")[:16],
                                  index, error)

    def on_param_request_list(self, msg) -> None:
        if for_us(self.sysid, msg.target_system, msg.target_component):
            wall, last = time.monotonic(), self.param_list_sent
            if last is not None and wall - last < PARAM_LIST_MIN_INTERVAL:
                return  # one request in, the whole list out: answered at most once a second (wall)
            self.param_list_sent = wall
            for index in range(len(self.core.params.defs)):
                self._param_value(index)

    def on_param_request_read(self, msg) -> None:
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        store = self.core.params
        if msg.param_index >= 0:
            if msg.param_index < len(store.defs):
                self._param_value(msg.param_index)
            else:
                self._param_error(msg, msg.param_index, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)
        elif msg.param_id in store.index:
            self._param_value(store.index[msg.param_id])
        else:
            self._param_error(msg, -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)

    def on_param_set(self, msg) -> None:
        if not for_us(self.sysid, msg.target_system, msg.target_component):
            return
        store = self.core.params
        name = msg.param_id
        if name not in store.index:
            self.core.emit("WARNING", f"PARAM_SET: unknown parameter {name}")
            self._param_error(msg, -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST)
            return
        d, index = store.by_name[name], store.index[name]
        types = (WIRE_PARAM_TYPE, mavlink.MAV_PARAM_TYPE_INT32) if d.type == INT else (WIRE_PARAM_TYPE,)
        if msg.param_type not in types:
            self.core.emit("WARNING", f"PARAM_SET {name}={msg.param_value:g} rejected: "
                                      f"type {msg.param_type}, expected {WIRE_PARAM_TYPE} (REAL32)")
            self._param_error(msg, index, PARAM_ERROR_TYPE_MISMATCH)
        elif not self.core.set_param(name, msg.param_value):  # C cast: the float is the value
            self._param_error(msg, index, mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE)
        self._param_value(index)  # after PARAM_ERROR: the value in force, for clients that wait on it

    handlers = {
        mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: on_param_request_list,
        mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ: on_param_request_read,
        mavlink.MAVLINK_MSG_ID_PARAM_SET: on_param_set,
    }
