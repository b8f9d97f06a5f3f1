"""The tests' layout and fixtures. ``tests/unit/<package>/test_<module>.py``: one module's tests, fast
and in-process; ``tests/integration/``: real processes over real UDP sockets, full missions,
the benchmarks' short runs. Everything under tests/integration is marked ``slow``
(``python -m pytest -m "not slow"`` is the quick inner loop; CI runs everything). The helpers
shared by both are in tests/support (on the path: pyproject's pytest ``pythonpath``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers_mavlink import Service

INTEGRATION = Path(__file__).resolve().parent / "integration"


def pytest_collection_modifyitems(items):
    for item in items:
        if INTEGRATION in Path(item.path).resolve().parents or item.get_closest_marker("sitl"):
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
