"""Pickup-grid cases flown in-process once per test session (sim_bridge.eval.pickup_grid.fly: the
automatic choice with its rollouts and all 19 fixed sets), shared by the tests that judge the same
case in-process and over UDP. The four measured cases are flown two at a time, in two worker
processes, the first time one of a pair is asked for: the two short ones (pickup at 782 s and
1234 s) in every run, the two long ones (3180 s and 3621 s, against a 0.9 v_f current; minutes
on a slow machine) with ``-m long``."""

from __future__ import annotations

import functools

from firmware_py.coefficients import default_table_path, load_table
from sim_bridge.eval import pickup_grid as G
from sim_bridge.eval.executors import LocalExecutor

TABLE = load_table(default_table_path())
HEAD = 0.9 * G.V_F
CHI0W_HEAD = G.Case("chi0w", 0.9, 45.0, G.current_vector(0.9, 45.0), 3621.0, 100.9e3)  # against the way home
#: The issue's table: auto had ended 32.4, 28.3, 12.6 and 7.3 m out.
ISSUE_CASES = {
    "chi0w-head": CHI0W_HEAD,
    "A-minus-x": G.Case("A", 0.9, 180.0, (-HEAD, 0.0), 3180.0, 88.5e3),
    "chi0w-still": G.Case("chi0w", 0.0, 0.0, (0.0, 0.0), 1234.0, 30.7e3),
    "B-plus-x": G.Case("B", 0.9, 0.0, (HEAD, 0.0), 782.0, 24.5e3),
}
WORKERS = 2


#: The cases of ISSUE_CASES that take minutes (pickups after 3000 s against a 0.9 v_f current).
LONG_CASES = ("chi0w-head", "A-minus-x")


@functools.lru_cache(maxsize=2)
def _fly_together(names: tuple[str, ...]) -> dict[G.Case, G.Outcome]:
    cases = [ISSUE_CASES[name] for name in names]
    with LocalExecutor(WORKERS) as executor:
        return dict(zip(cases, G.run_grid(cases, str(default_table_path()), executor=executor)))


@functools.lru_cache(maxsize=None)
def fly(case: G.Case) -> G.Outcome:
    for name, known in ISSUE_CASES.items():
        if case == known:
            group = LONG_CASES if name in LONG_CASES else tuple(n for n in ISSUE_CASES if n not in LONG_CASES)
            return _fly_together(group)[case]
    return G.fly(case, TABLE)
