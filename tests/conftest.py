"""Fixtures shared by the tests that start the real homing-controller process."""

from __future__ import annotations

import pytest

from helpers_mavlink import Service


@pytest.fixture
def start(tmp_path):
    """start(*cli_args, config=YAML text) -> a running service; all are stopped at the end."""
    services: list[Service] = []

    def _start(*args: str, config: str | None = None, **kw) -> Service:
        s = Service(tmp_path, list(args), config, **kw)
        services.append(s)
        return s

    yield _start
    for s in services:
        s.close()
