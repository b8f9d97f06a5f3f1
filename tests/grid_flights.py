"""Pickup-grid cases flown in-process once per test session (sim_bridge.pickup_grid.fly: the
automatic choice with its rollouts and all 19 fixed sets; ~30 s for the long head-current
case), shared by the tests that judge the same case in-process and over UDP."""

from __future__ import annotations

import functools

from firmware_py.coefficients import default_table_path, load_table
from sim_bridge import pickup_grid as G

TABLE = load_table(default_table_path())


@functools.lru_cache(maxsize=None)
def fly(case: G.Case) -> G.Outcome:
    return G.fly(case, TABLE)
