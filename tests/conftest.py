"""Fixtures shared by the tests that start the real homing-controller process, and
the ``slow`` marker on the modules that run real processes or full missions
(``python -m pytest -m "not slow"`` is the quick inner loop; CI runs everything)."""

from __future__ import annotations

import pytest
from helpers_mavlink import Service

#: Modules whose every test starts the real controller or SITL processes (or the benchmarks).
SLOW_MODULES = frozenset({"test_sitl_e2e", "test_sitl_battery_e2e", "test_faults", "test_fuzz", "test_security",
                          "test_service_integration", "test_load", "test_benchmarks",
                          "test_hostile_state_files", "test_pickup_grid", "test_envelope", "test_hostile_service"})


def pytest_collection_modifyitems(items):
    for item in items:
        if item.module.__name__ in SLOW_MODULES or item.get_closest_marker("sitl"):
            item.add_marker(pytest.mark.slow)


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
