"""Thruster commands from the controller on the plant link, in either timing:
lockstep (wait, bounded in wall time, for the reply that carries the sent
ODOMETRY's time_usec) or real time (take whatever arrives until the step's wall
time). Every HIL_ACTUATOR_CONTROLS from the vehicle's system goes to one
callback, ``on_command(time_usec, controls, mode, flags)``."""

from __future__ import annotations

import select
import time
from typing import Callable

from sim_bridge.sitl.mavlink_io import (
    HIL_ACTUATOR_CONTROLS_ID,
    UdpLink,
    fast_actuator_controls,
)

OnCommand = Callable[[int, tuple, int, int], None]


class CommandReceiver:
    def __init__(self, link: UdpLink, sysid: int):
        self.link = link
        self.sysid = sysid

    def _commands(self, data: bytes) -> list[tuple[int, tuple, int, int]]:
        """(time_usec, controls, mode, flags) of each HIL_ACTUATOR_CONTROLS from the
        vehicle in a datagram (logged): the fast decoder for a lone frame, else pymavlink."""
        fast = fast_actuator_controls(data)
        if fast is not None:
            self.link.tlog.write(data)
            return [fast[1:]] if fast[0] == self.sysid else []
        return [(m.time_usec, m.controls, m.mode, m.flags) for m in self.link.parse(data)
                if m.get_msgId() == HIL_ACTUATOR_CONTROLS_ID and m.get_srcSystem() == self.sysid]

    def await_reply(self, expected_us: int, timeout_s: float, on_command: OnCommand) -> bool:
        """Lockstep: hand over commands until the one answering ``expected_us`` has come
        (True) or ``timeout_s`` of wall time has passed (False)."""
        perf, recv, sock = time.perf_counter, self.link.recv_datagram, [self.link.sock]
        deadline = perf() + timeout_s
        got = False
        while not got:
            data = recv(0)  # what is queued already, without a wait
            if data is None:
                remaining = deadline - perf()
                if remaining <= 0.0:
                    break
                # sleep in select(), never poll: a poller keeps the core that the controller needs
                select.select(sock, [], [], remaining)
                continue
            for stamp, controls, mode, flags in self._commands(data):
                if stamp == expected_us:
                    got = True
                on_command(stamp, controls, mode, flags)
        return got

    def receive_until(self, due_wall: float, on_command: OnCommand) -> None:
        """Real time: hand over every command that arrives until ``due_wall``
        (time.perf_counter), then what is already queued."""
        perf, recv = time.perf_counter, self.link.recv_datagram
        while True:
            remaining = due_wall - perf()
            data = recv(remaining if remaining > 0.0 else 0)
            if data is not None:
                for stamp, controls, mode, flags in self._commands(data):
                    on_command(stamp, controls, mode, flags)
                continue
            if remaining <= 0.0:
                break
