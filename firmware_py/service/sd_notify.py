"""Telling systemd how the service is (sd_notify(3)'s protocol, with the standard library only):
READY=1 once it is up, WATCHDOG=1 at the cadence the unit's WatchdogSec asks for, STATUS= lines
and STOPPING=1, each a datagram to the AF_UNIX socket named by $NOTIFY_SOCKET.

Without $NOTIFY_SOCKET (not under systemd, or a unit that is not Type=notify) nothing is sent and
nothing is opened; without $WATCHDOG_USEC, or with a $WATCHDOG_PID that is not this process, no
WATCHDOG=1 is sent (as sd_watchdog_enabled(3) decides). What to send and when is judged on an
injected clock; only ``Notifier.send`` touches a socket, non-blocking, so a busy service manager
can never hold up the control loop (a datagram it has no room for is dropped, and the first
failure is logged once).
"""

from __future__ import annotations

import logging
import os
import socket
from typing import Mapping

from firmware_py.timing import Every

log = logging.getLogger("homing-controller")

READY, STOPPING, WATCHDOG = "READY=1", "STOPPING=1", "WATCHDOG=1"
#: The share of the watchdog's timeout between two pings: half, as sd_watchdog_enabled(3) advises,
#: so one late ping is not yet a kill.
PING_SHARE = 0.5


def socket_address(value: str | None) -> str | None:
    """The AF_UNIX address that $NOTIFY_SOCKET names: a path ("/run/systemd/notify"), or an abstract
    name ("@name", a leading NUL on the wire); None for none, or for a kind this module does not
    speak (systemd's "vsock:" addresses, for a service manager outside a VM)."""
    if not value:
        return None
    if value.startswith("/"):
        return value
    if value.startswith("@") and len(value) > 1:
        return "\0" + value[1:]
    return None


def watchdog_timeout(env: Mapping[str, str], pid: int) -> float | None:
    """s: the watchdog timeout the service manager set for process ``pid`` ($WATCHDOG_USEC, a positive
    integer of microseconds, when $WATCHDOG_PID is unset or ``pid``); None when there is none for it."""
    owner = env.get("WATCHDOG_PID")
    if owner is not None:
        try:
            if int(owner) != pid:
                return None
        except ValueError:
            return None
    try:
        usec = int(env.get("WATCHDOG_USEC", ""))
    except ValueError:
        return None
    return usec * 1e-6 if usec > 0 else None


def status_field(text: str) -> str:
    """A STATUS= line: the protocol's fields end at a newline, so the text is kept on one line."""
    return "STATUS=" + " ".join(text.split())


def datagram(fields: tuple[str, ...]) -> bytes:
    """The fields of one notification, one per line."""
    return "\n".join(fields).encode("utf-8", "replace")


class Notifier:
    """The notifications of one process. ``address``: socket_address()'s (None: send nothing);
    ``watchdog_s``: watchdog_timeout()'s (None: no pings)."""

    def __init__(self, address: str | None, watchdog_s: float | None = None) -> None:
        self.address = address
        self.watchdog_s = watchdog_s if address is not None else None
        #: the pings' cadence; None: no watchdog to feed
        self.pings = Every(self.watchdog_s * PING_SHARE) if self.watchdog_s else None
        self.sent = 0  # notifications sent
        self.failed = 0  # notifications not sent (the socket missing, full or refusing)
        self._status: str | None = None
        self._sock: socket.socket | None = None

    @classmethod
    def from_environment(cls, env: Mapping[str, str] | None = None, pid: int | None = None) -> Notifier:
        env = os.environ if env is None else env
        return cls(socket_address(env.get("NOTIFY_SOCKET")),
                   watchdog_timeout(env, os.getpid() if pid is None else pid))

    @property
    def next_ping(self) -> float:
        """When the next ping is due, on the clock ping() is given (inf: no watchdog, or no ping asked for
        yet: the first is due at the first ask)."""
        pings = self.pings
        return pings.next if pings is not None and pings.next is not None else float("inf")

    def send(self, *fields: str) -> bool:
        """One notification of ``fields``; False if it was not sent (or there is no socket to send to)."""
        if self.address is None:
            return False
        try:
            if self._sock is None:
                self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)  # close-on-exec, as Python's are
                self._sock.setblocking(False)
            self._sock.sendto(datagram(fields), self.address)
        except OSError as error:
            if not self.failed:  # said once: a loop that cannot notify must not also flood the journal
                log.warning("systemd notification not sent (%s)%s", error.strerror or error,
                            ": the watchdog will stop the service if none gets through" if self.pings else "")
            self.failed += 1
            return False
        self.sent += 1
        return True

    def ready(self, status: str) -> bool:
        self._status = status
        return self.send(READY, status_field(status))

    def ping(self, now: float) -> bool:
        """WATCHDOG=1 if one is due at ``now`` (s, on the caller's clock)."""
        pings = self.pings
        if pings is None or not pings.due(now):
            return False
        return self.send(WATCHDOG)

    def status(self, text: str) -> bool:
        """STATUS= if ``text`` is not what was said last."""
        if self.address is None or text == self._status:
            return False
        self._status = text
        return self.send(status_field(text))

    def stopping(self, status: str) -> bool:
        self._status = status
        return self.send(STOPPING, status_field(status))

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None
