"""Test-side helpers for the controller core in-process: the packaged Table B.8 and an ODOMETRY (SI)
of a plant state."""

from __future__ import annotations

import math

from firmware_py import inputs as I
from firmware_py.coefficients import default_table_path, load_table

TABLE = load_table(default_table_path())


def odometry(t, state):
    x, y, psi, u, v, r = state
    q = (math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))
    return I.Odometry(t=t, frame="LOCAL_NED", child_frame="BODY_FRD", x=x, y=y, z=0.0, q=q, psi=psi, u=u, v=v, r=r)
