"""systemd's notification protocol: the addresses, the watchdog's timeout and owner, the pings'
cadence on an injected clock, and the datagrams as a real AF_UNIX socket receives them."""

from __future__ import annotations

import os
import socket
import tempfile

import pytest

from firmware_py.service.sd_notify import (
    Notifier,
    datagram,
    socket_address,
    status_field,
    watchdog_timeout,
)


@pytest.fixture
def listener():
    """A bound AF_UNIX datagram socket (a short path: sun_path holds 107 bytes) and its path."""
    with tempfile.TemporaryDirectory(prefix="sdn") as folder:
        path = os.path.join(folder, "notify")
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        sock.bind(path)
        sock.settimeout(2.0)
        yield sock, path
        sock.close()


def received(sock) -> list[bytes]:
    out = []
    sock.setblocking(False)
    try:
        while True:
            out.append(sock.recv(4096))
    except BlockingIOError:
        return out
    finally:
        sock.settimeout(2.0)


def test_the_socket_address_is_a_path_or_an_abstract_name():
    assert socket_address("/run/systemd/notify") == "/run/systemd/notify"
    assert socket_address("@/org/freedesktop/systemd1/notify/42") == "\0/org/freedesktop/systemd1/notify/42"
    for none in (None, "", "@", "relative/path", "vsock:2:1234"):
        assert socket_address(none) is None


def test_the_watchdog_timeout_is_its_microseconds_for_its_own_process_only():
    assert watchdog_timeout({"WATCHDOG_USEC": "5000000"}, 7) == 5.0
    assert watchdog_timeout({"WATCHDOG_USEC": "5000000", "WATCHDOG_PID": "7"}, 7) == 5.0
    assert watchdog_timeout({"WATCHDOG_USEC": "5000000", "WATCHDOG_PID": "8"}, 7) is None  # a parent's
    for bad in ({}, {"WATCHDOG_USEC": "0"}, {"WATCHDOG_USEC": "-1"}, {"WATCHDOG_USEC": "5s"},
                {"WATCHDOG_USEC": "5000000", "WATCHDOG_PID": "x"}):
        assert watchdog_timeout(bad, 7) is None


def test_a_status_stays_one_field():
    assert status_field("HOMING\n(armed)\rREADY=1") == "STATUS=HOMING (armed) READY=1"
    assert datagram(("READY=1", "STATUS=up")) == b"READY=1\nSTATUS=up"


def test_pings_come_at_half_the_timeout_on_the_given_clock(listener):
    sock, path = listener
    notifier = Notifier(path, 2.0)
    times = [i * 0.1 for i in range(61)]  # a 10 Hz loop for 6 s
    pinged = [t for t in times if notifier.ping(t)]
    assert pinged == pytest.approx([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    assert received(sock) == [b"WATCHDOG=1"] * 7
    assert notifier.next_ping == pytest.approx(7.0)
    # a loop that stops asking stops the pings; it resumes on its own clock, without a burst
    assert notifier.ping(20.0) and not notifier.ping(20.5) and notifier.ping(21.0)


def test_ready_status_and_stopping_reach_the_socket(listener):
    sock, path = listener
    notifier = Notifier(path, None)
    assert notifier.ready("up: real-time 10 Hz")
    assert not notifier.ping(0.0) and notifier.next_ping == float("inf")  # no watchdog: no pings
    assert not notifier.status("up: real-time 10 Hz")  # said already
    assert notifier.status("HOMING (armed)")
    assert notifier.stopping("stopping (SIGTERM)")
    assert received(sock) == [b"READY=1\nSTATUS=up: real-time 10 Hz", b"STATUS=HOMING (armed)",
                              b"STOPPING=1\nSTATUS=stopping (SIGTERM)"]
    notifier.close()


def test_an_abstract_socket_name_is_reached():
    name = f"homing-sd-notify-test-{os.getpid()}"
    with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as sock:
        sock.bind("\0" + name)
        sock.settimeout(2.0)
        notifier = Notifier.from_environment({"NOTIFY_SOCKET": "@" + name, "WATCHDOG_USEC": "1000000"}, pid=1)
        assert notifier.watchdog_s == 1.0
        assert notifier.ping(0.0)
        assert sock.recv(4096) == b"WATCHDOG=1"
        notifier.close()


def test_without_a_socket_nothing_is_opened_or_sent():
    notifier = Notifier.from_environment({"WATCHDOG_USEC": "1000000"}, pid=1)
    assert notifier.address is None and notifier.pings is None
    assert not notifier.ready("up") and not notifier.ping(0.0) and not notifier.status("x")
    assert not notifier.stopping("bye")
    assert notifier._sock is None and notifier.sent == 0 == notifier.failed


def test_a_socket_that_is_gone_is_counted_and_said_once(tmp_path, caplog):
    notifier = Notifier(str(tmp_path / "missing"), 1.0)
    assert not notifier.ping(0.0) and not notifier.ping(1.0)
    assert notifier.failed == 2 and notifier.sent == 0
    said = [r for r in caplog.records if "systemd notification not sent" in r.getMessage()]
    assert len(said) == 1 and "watchdog" in said[0].getMessage()
    notifier.close()


def test_a_full_socket_drops_the_ping_instead_of_blocking(listener):
    sock, path = listener
    notifier = Notifier(path, 1e-3)
    for i in range(10_000):  # nobody reads: the receiver's queue fills; a blocking send would hang here
        notifier.ping(i * 1e-3)
    assert notifier.failed > 0 and notifier.sent > 0
    notifier.close()
