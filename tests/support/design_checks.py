"""What the design tool's tests share: small settings, the in-process executor, the comparisons."""

from __future__ import annotations

import numpy as np
import pytest

import coeffs
from firmware_py.coefficients import load_table
from firmware_py.model.costs import j_tot_std
from sim_bridge import design as D
from sim_bridge.eval.executors import (
    LocalExecutor,
)

pytest.importorskip("cma", reason="homing-design's default optimiser needs cma (extras 'design' and 'test')")

TABLE = load_table(coeffs.PAPER_TABLE)


EXECUTOR = LocalExecutor()  # in-process


def small(**changes) -> D.DesignSettings:
    """8 starts within 12 m, 250 s horizon: ~10 ms per generation."""
    base = dict(lambdas=[0.5], samples=8, seed=3, initial_radius=12.0, duration=250.0, max_evals=60)
    base.update(changes)
    return D.DesignSettings(**base)


def stop_after(generations):
    """A progress hook that interrupts a run (as Ctrl-C would) once a lambda has this many generations."""
    def interrupt(state, costs, s):
        if state.generations == generations:
            raise KeyboardInterrupt
    return interrupt


def strip_times(results):
    """The results without wall/CPU times (the only thing allowed to differ between runs)."""
    out = []
    for r in results:
        r = {k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")}
        r["history"] = [h[:5] for h in r["history"]]
        out.append(r)
    return out


LATEST = 100.0  # s: a latest arrival that a few of the first validation round's starts miss


def _incumbent(settings, theta, lam=0.5):
    """A LambdaState whose incumbent is theta, scored on settings' sample."""
    problem = D.Problem(lam, settings.sample(), settings.scenario(), settings.lower, settings.upper,
                        settings.penalty, settings.latest_arrival, settings.final_radius)
    state = D.LambdaState(lam=lam, optimiser=None, start={})
    state.rescore(np.asarray(theta, float), D.evaluate_population(problem, theta, EXECUTOR))
    return state, problem


def _expected_choice(settings, theta, starts, sample_worst, lam=0.5):
    """Independently: the broken starts, then those above the sample's worst case, costliest first."""
    a = EXECUTOR.map_costs(np.atleast_2d(theta), starts, settings.scenario(), settings.lower, settings.upper)
    tot = j_tot_std(a.j_ise[0], a.j_e[0], lam)
    broken = ~(a.t_reach_s[0] <= settings.latest_arrival)
    by_cost = list(np.argsort(-tot, kind="stable"))
    return ([int(k) for k in by_cost if broken[k]] + [int(k) for k in by_cost if tot[k] > sample_worst
                                                      and not broken[k]]), broken


def _executor_inputs():
    settings = small(samples=5)
    thetas = np.array([TABLE.row(0.5).theta, D.reference_start(5), np.zeros(11)])
    return thetas, settings.sample(), settings.scenario()


def _assert_same(a, b):
    for name in ("j_ise", "j_e", "t_reach_s", "final_distance_m"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))  # bit for bit (NaN == NaN)
