"""Every parameter of the controller, in PARAM_VALUE index order: the ``PARAMS`` that
the modules declare next to their code, collected in one tuple.

It imports the declaring modules (so ``firmware_py.params``, the parameter library they
all use, imports none of them).
"""

from __future__ import annotations

from firmware_py import (
    avoidance,
    battery_monitor,
    geofence,
    law_selector,
    modes,
    navigation,
    pickup,
    planner,
    policy,
    sea_current_estimate,
    timing,
)
from firmware_py.params import ParamDef
from firmware_py.service import config


def registry() -> tuple[ParamDef, ...]:
    """Every parameter of the controller, in PARAM_VALUE index order."""
    defs = (*law_selector.PARAMS, *modes.PARAMS, *policy.PARAMS, *timing.PARAMS, *config.PARAMS, *navigation.PARAMS,
            *sea_current_estimate.PARAMS, *planner.PARAMS, *battery_monitor.PARAMS,
            *geofence.PARAMS, *avoidance.PARAMS, *pickup.PARAMS)
    names = [d.name for d in defs]
    if len(set(names)) != len(names):
        raise RuntimeError(f"duplicate parameter declarations in {names}")
    return defs
