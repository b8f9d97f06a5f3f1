"""Whom a UDP link sends to (firmware_py.mavlink.link.UdpLink): a listening link's peers, with its
clock injected."""

from __future__ import annotations

import socket

from helpers_mavlink import free_udp_port

from firmware_py.mavlink.link import PEER_TIMEOUT_S, UdpLink


def listening(peers: int, clock) -> UdpLink:
    return UdpLink(f"udpin:127.0.0.1:{free_udp_port()}", 1, "gcs", peers=peers, clock=clock)


def test_a_listening_link_sends_to_each_peer_heard_at_most_so_many_the_silent_forgotten():
    now = [0.0]
    link = listening(3, lambda: now[0])
    receivers = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(4)]
    try:
        for r in receivers:
            r.bind(("127.0.0.1", 0))
            r.settimeout(5.0)
        addresses = [r.getsockname() for r in receivers]
        for address in addresses[:3]:
            link.learn_peer(address)
            now[0] += 1.0
        link.write(b"frame")
        assert [r.recv(64) for r in receivers[:3]] == [b"frame"] * 3
        link.learn_peer(addresses[0])  # heard again: now the latest
        link.learn_peer(addresses[3])  # a fourth: the one heard from longest ago (the second) goes
        assert list(link.peers) == [addresses[2], addresses[0], addresses[3]]
        now[0] += PEER_TIMEOUT_S + 0.5
        link.learn_peer(addresses[3])  # the others were silent too long
        assert list(link.peers) == [addresses[3]]
    finally:
        link.close()
        for r in receivers:
            r.close()


def test_a_one_peer_link_follows_the_last_heard_and_an_outgoing_one_its_address():
    link = listening(1, lambda: 0.0)
    out = UdpLink("udpout:127.0.0.1:14550", 1, "gcs")
    try:
        link.learn_peer(("127.0.0.1", 1000))
        link.learn_peer(("127.0.0.1", 1001))
        assert list(link.peers) == [("127.0.0.1", 1001)]
        out.learn_peer(("127.0.0.1", 1000))  # an outgoing link's address is its own
        assert list(out.peers) == [("127.0.0.1", 14550)]
    finally:
        link.close()
        out.close()
