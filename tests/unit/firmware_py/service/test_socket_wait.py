"""firmware_py.service.socket_wait: the lockstep wait polls, then sleeps, and never misses a datagram."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from firmware_py.service import socket_wait


@pytest.fixture
def pair():
    a, b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    b.bind(("127.0.0.1", 0))
    yield a, b
    a.close()
    b.close()


@pytest.mark.parametrize("can_spin", [True, False])
def test_a_waiting_datagram_is_found_at_once(pair, monkeypatch, can_spin):
    monkeypatch.setattr(socket_wait, "CAN_SPIN", can_spin)
    a, b = pair
    b.sendto(b"x", a.getsockname())
    time.sleep(0.01)
    assert socket_wait.wait_readable([b, a], 1.0) == [a]


@pytest.mark.parametrize("can_spin", [True, False])
def test_a_datagram_that_comes_after_the_polling_wakes_the_sleep(pair, monkeypatch, can_spin):
    monkeypatch.setattr(socket_wait, "CAN_SPIN", can_spin)
    a, b = pair
    sender = threading.Timer(0.05, lambda: b.sendto(b"x", a.getsockname()))  # well past the 1 ms of polling
    sender.start()
    try:
        assert socket_wait.wait_readable([a], 5.0, spin_s=0.001) == [a]
    finally:
        sender.join()
    assert a.recv(16) == b"x"


def test_nothing_within_the_timeout_is_nothing(pair):
    a, _ = pair
    assert socket_wait.wait_readable([a], 0.02) == []
    assert socket_wait.wait_readable([a], 0.0) == []  # a poll: no spinning, no sleep


def test_one_cpu_never_polls(monkeypatch, pair):
    """On one CPU the poller would hold up the peer it waits for: select() at once."""
    calls = []
    real = socket_wait.select.select

    def counting(r, w, x, timeout=None):
        calls.append(timeout)
        return real(r, w, x, timeout)

    monkeypatch.setattr(socket_wait.select, "select", counting)
    monkeypatch.setattr(socket_wait, "CAN_SPIN", False)
    socket_wait.wait_readable([pair[0]], 0.01)
    assert calls == [0.01]
    calls.clear()
    monkeypatch.setattr(socket_wait, "CAN_SPIN", True)
    socket_wait.wait_readable([pair[0]], 0.01)
    assert len(calls) > 2 and calls[0] == 0.0  # polled, then slept
