"""The numpy kernel of sim_bridge.eval.batch: one chunk of trajectories integrated in place with
in-place ufuncs on preallocated buffers (no buffer is allocated inside the loop). Each line
mirrors one expression of firmware_py.model.medusa / the law, in the numba kernel's order
(sim_bridge.eval.batch_numba). Import it only through sim_bridge.eval.batch.
"""

from __future__ import annotations

import math

import numpy as np

from firmware_py.model.actuator import ActuatorConstants
from sim_bridge.eval.batch import STATE_SIZE, PlantConstants


def run_chunk(states, poly_cos, poly_sin, c: PlantConstants, n_steps: int, lower: float, upper: float,
                     use_rk4: bool, substeps: int, ise_sum, power_sum, reach_step, reach_power,
                     act: ActuatorConstants | None = None, rate=None, surge=None, hold_steps: int = 1) -> None:
    """Integrate one chunk in place (states (m, 6) is overwritten with the final
    states) and accumulate sum_i d_i^2, sum_i P_i and the first reach step.

    Every line mirrors one expression of firmware_py.model.medusa / the law; ``t1``,
    ``t2``, ``t3`` are scratch buffers. No buffer is allocated inside the loop.
    """
    mul, add, sub, div = np.multiply, np.add, np.subtract, np.divide
    m = states.shape[0]
    order = poly_cos.shape[1] - 1
    if poly_cos.shape[0] == 1:  # shared law: Python floats broadcast for free
        cos_terms = [float(v) for v in poly_cos[0]]
        sin_terms = [float(v) for v in poly_sin[0]]
    else:  # one contiguous row of m coefficients per power
        cos_terms = list(np.ascontiguousarray(poly_cos.T))
        sin_terms = list(np.ascontiguousarray(poly_sin.T))

    extras = []  # the extended law's series: (cos terms, sin terms, order, state row 5 = r or 3 = u)
    for polys, row in ((rate, 5), (surge, 3)):
        if polys is not None:  # laid out as the main series
            if polys[0].shape[0] == 1:
                terms = [float(v) for v in polys[0][0]], [float(v) for v in polys[1][0]]
            else:
                terms = list(np.ascontiguousarray(polys[0].T)), list(np.ascontiguousarray(polys[1].T))
            extras.append((*terms, polys[0].shape[1] - 1, row))
    if extras:
        extra_value, extra_q = np.empty((2, m))

    state = np.ascontiguousarray(states.T)  # (6, m): rows x, y, psi, u, v, r
    deriv = np.empty_like(state)
    dx, dy, d2, dist, cos_psi, sin_psi, cos_alpha, sin_alpha, command, force, t1, t2, t3 = np.empty((13, m))
    thrusters = None if act is None else _ThrusterArrays(act, m)
    power_command = thrust_command = command  # the ideal thruster: the propeller is the command
    if thrusters is not None:
        power_command, thrust_command = np.empty((2, m))
    adv, blade, adv2, blade2, amps, power = np.empty((6, m))
    unreached = np.ones(m, dtype=bool)
    hit = np.empty(m, dtype=bool)
    n_unreached = m
    if use_rk4:
        h = c.dt / substeps
        k1, k2, k3, k4, stage = np.empty((5, STATE_SIZE, m))

    for i in range(n_steps + 1):
        x, y, psi, u, v, r = state
        # Cost terms at t_i and first entry into the reach radius.
        sub(x, c.x_r, out=dx)
        sub(y, c.y_r, out=dy)
        mul(dx, dx, out=d2)
        mul(dy, dy, out=t1)
        add(d2, t1, out=d2)
        add(ise_sum, d2, out=ise_sum)
        d2_min = d2.min()  # NaN if any is NaN
        newly = None
        if n_unreached and not d2_min >= c.reach2:
            np.less(d2, c.reach2, out=hit)
            np.logical_and(hit, unreached, out=hit)
            if hit.any():
                newly = np.flatnonzero(hit)
                reach_step[newly] = i
                unreached[newly] = False
                n_unreached -= len(newly)

        # Relative angle: cos/sin(psi - phi) with (cos phi, sin phi) = (dx, dy) / d.
        np.cos(psi, out=cos_psi)
        np.sin(psi, out=sin_psi)
        np.sqrt(d2, out=dist)
        mul(cos_psi, dx, out=cos_alpha)
        mul(sin_psi, dy, out=t1)
        add(cos_alpha, t1, out=cos_alpha)
        mul(sin_psi, dx, out=sin_alpha)
        mul(cos_psi, dy, out=t1)
        sub(sin_alpha, t1, out=sin_alpha)
        div(cos_alpha, dist, out=cos_alpha)  # 0/0 where d = 0: patched just below
        div(sin_alpha, dist, out=sin_alpha)
        if not d2_min > 0.0:  # at the point itself (or NaN): phi = atan2(dy, dx) as the scalar law
            _patch_zero_distance(psi, dx, dy, d2, cos_alpha, sin_alpha)

        # h = P(cos a) + sin a * Q(cos a) (Horner), then saturation (26); a held law keeps its last.
        if i % hold_steps == 0:
            _series_numpy(cos_terms, sin_terms, order, cos_alpha, sin_alpha, command, t1)
            for extra_cos, extra_sin, extra_order, row in extras:  # + r or u times its series (over its scale)
                _series_numpy(extra_cos, extra_sin, extra_order, cos_alpha, sin_alpha, extra_value, extra_q)
                mul(extra_value, state[row], out=extra_value)
                add(command, extra_value, out=command)
            np.minimum(command, upper, out=command)
            np.maximum(command, lower, out=command)  # both propagate NaN...
            if np.isnan(command.min()):  # ...and saturate() turns NaN into 0 (thruster off)
                command[np.isnan(command)] = 0.0
        if thrusters is not None:  # the propeller over the first integration step (firmware_py.model.actuator)
            thrusters.step(command, power_command, thrust_command)

        # Working thruster's electrical power (W), eqs. (27)-(34).
        mul(r, c.advance_yaw_gain, out=adv)
        add(adv, u, out=adv)  # p = u - l_y r (port) or u + l_y r (starboard)
        mul(power_command, c.blade_speed_per_command, out=blade)  # q
        mul(adv, adv, out=adv2)
        mul(blade, blade, out=blade2)
        add(adv2, blade2, out=t3)
        np.sqrt(t3, out=t3)  # hypot(p, q)
        mul(adv, c.torque_p3, out=t1)
        mul(blade, c.torque_p2q, out=t2)
        add(t1, t2, out=t1)
        mul(t1, adv2, out=t1)  # p^2 (k3 p + k2 q)
        mul(adv, c.torque_pq2, out=t2)
        mul(blade, c.torque_q3, out=power)
        add(t2, power, out=t2)
        mul(t2, blade2, out=t2)  # q^2 (k1 p + k0 q)
        add(t1, t2, out=t1)
        div(t1, t3, out=t1)  # torque / K_t (A); 0/0 only where the command is 0 (patched)
        mul(power_command, c.current_per_command, out=amps)
        add(amps, t1, out=amps)  # I
        mul(amps, c.R_a, out=power)
        mul(power_command, c.emf_per_command, out=t2)
        add(power, t2, out=power)
        mul(power, amps, out=power)  # I (R_a I + K_e n)
        np.fmax(power, 0.0, out=power)  # no regeneration (and NaN -> 0, as `power > 0` does)
        if not power_command.all():  # command exactly 0: driver off, 0 W
            power[power_command == 0.0] = 0.0
        add(power_sum, power, out=power_sum)
        if newly is not None:
            reach_power[newly] = power_sum[newly]

        if i == n_steps:
            break
        # Thrust F = K |a| a, eqs. (6)-(7), held over the control period.
        _thrust(thrust_command, c.thrust_gain, force)
        if use_rk4 and thrusters is not None:  # the propeller moves on at every substep
            for k in range(substeps):
                if k:
                    thrusters.step(command, power_command, thrust_command)
                    _thrust(thrust_command, c.thrust_gain, force)
                _rk4_numpy(state, force, c, h, 1, k1, k2, k3, k4, stage, cos_psi, sin_psi, t1)
        elif use_rk4:
            _rk4_numpy(state, force, c, h, substeps, k1, k2, k3, k4, stage, cos_psi, sin_psi, t1)
        else:
            _derivatives_numpy(state, force, c, deriv, cos_psi, sin_psi, t1)
            mul(deriv, c.dt, out=deriv)
            add(state, deriv, out=state)
    states[...] = state.T


def _series_numpy(cos_terms, sin_terms, order: int, cos_alpha, sin_alpha, out, scratch) -> None:
    """out = P(cos a) + sin a * Q(cos a) by Horner, P and Q as lists of floats or rows."""
    mul, add = np.multiply, np.add
    if order:
        mul(cos_alpha, cos_terms[order], out=out)
        add(out, cos_terms[order - 1], out=out)
        for k in range(order - 2, -1, -1):
            mul(out, cos_alpha, out=out)
            add(out, cos_terms[k], out=out)
        np.copyto(scratch, sin_terms[order - 1])
        for k in range(order - 2, -1, -1):
            mul(scratch, cos_alpha, out=scratch)
            add(scratch, sin_terms[k], out=scratch)
        mul(scratch, sin_alpha, out=scratch)
        add(out, scratch, out=out)
    else:
        np.copyto(out, cos_terms[0])


def _thrust(speed, gain: float, out) -> None:
    """F = K |a| a (N), eqs. (6)-(7), of the propeller's speed a."""
    np.abs(speed, out=out)
    np.multiply(out, gain, out=out)
    np.multiply(out, speed, out=out)


class _ThrusterArrays:
    """firmware_py.model.actuator.Thruster for m trajectories at once (the working thruster; all step together)."""

    def __init__(self, act: ActuatorConstants, m: int):
        self.c = act
        self.queue = np.zeros((act.delay_steps, m))  # the last delay_steps commands, oldest at self.head
        self.head = 0
        self.reference = np.zeros(m)  # after the rate limit
        self.speed = np.zeros(m)  # the propeller's, at the start of the step
        self.drive = np.empty(m)
        self.scratch = np.empty(m)

    def step(self, command, power_out, mean_out) -> None:
        """One integration step for ``command`` (not changed): mean_out, the propeller's mean speed
        over the step (it drives the thrust); power_out, the same where the driver is on, else 0."""
        c, drive = self.c, self.drive
        if c.delay_steps:
            np.copyto(drive, self.queue[self.head])
            self.queue[self.head] = command
            self.head = (self.head + 1) % c.delay_steps
        else:
            np.copyto(drive, command)
        if c.dead_zone > 0.0:
            drive[np.abs(drive) < c.dead_zone] = 0.0
        if c.max_change != math.inf:
            change = np.subtract(drive, self.reference, out=self.scratch)
            up, down = change > c.max_change, change < -c.max_change
            drive[up] = self.reference[up] + c.max_change
            drive[down] = self.reference[down] - c.max_change
            np.copyto(self.reference, drive)
        if c.lag:
            start = np.subtract(self.speed, drive, out=self.scratch)  # s_k - c
            np.multiply(start, c.mean_gain, out=mean_out)
            np.add(drive, mean_out, out=mean_out)
            np.multiply(start, c.decay, out=self.speed)
            np.add(drive, self.speed, out=self.speed)
        else:
            np.copyto(mean_out, drive)
        np.copyto(power_out, mean_out)
        power_out[drive == 0.0] = 0.0


def _patch_zero_distance(psi, dx, dy, d2, cos_alpha, sin_alpha) -> None:
    """Where d = 0 the unit vector is undefined: use atan2(dy, dx) (0 or +-pi by
    the signs of the zeros), exactly as relative_angle() does."""
    where = ~(d2 > 0.0)
    alpha = psi[where] - np.arctan2(dy[where], dx[where])
    cos_alpha[where] = np.cos(alpha)
    sin_alpha[where] = np.sin(alpha)


def _derivatives_numpy(state, force, c: PlantConstants, out, cos_psi, sin_psi, scratch) -> None:
    """d chi / dt of firmware_py.model.medusa.derivatives into ``out`` (6, m), with
    cos_psi, sin_psi already holding cos/sin of state[2]."""
    mul, add, sub, div = np.multiply, np.add, np.subtract, np.divide
    _, _, _, u, v, r = state
    dx, dy, dpsi, du, dv, dr = out
    t1 = scratch
    mul(u, cos_psi, out=dx)
    mul(v, sin_psi, out=t1)
    sub(dx, t1, out=dx)
    add(dx, c.current_x, out=dx)  # even when 0: -0.0 + 0.0 is +0.0, and atan2 sees signed zeros
    mul(u, sin_psi, out=dy)
    mul(v, cos_psi, out=t1)
    add(dy, t1, out=dy)
    add(dy, c.current_y, out=dy)
    np.copyto(dpsi, r)
    # (F + m_v v r - (-X_u - X_|u| |u|) u) / m_u
    mul(v, c.m_v, out=du)
    mul(du, r, out=du)
    add(force, du, out=du)
    np.abs(u, out=t1)
    mul(t1, c.X_uu, out=t1)
    sub(c.neg_X_u, t1, out=t1)
    mul(t1, u, out=t1)
    sub(du, t1, out=du)
    div(du, c.m_u, out=du)
    # (-m_u u r - (-Y_v - Y_|v| |v|) v) / m_v
    mul(u, c.neg_m_u, out=dv)
    mul(dv, r, out=dv)
    np.abs(v, out=t1)
    mul(t1, c.Y_vv, out=t1)
    sub(c.neg_Y_v, t1, out=t1)
    mul(t1, v, out=t1)
    sub(dv, t1, out=dv)
    div(dv, c.m_v, out=dv)
    # (+-L F + m_uv u v - (-N_r - N_|r| |r|) r) / m_r
    mul(force, c.yaw_arm, out=dr)
    mul(u, c.m_uv, out=t1)
    mul(t1, v, out=t1)
    add(dr, t1, out=dr)
    np.abs(r, out=t1)
    mul(t1, c.N_rr, out=t1)
    sub(c.neg_N_r, t1, out=t1)
    mul(t1, r, out=t1)
    sub(dr, t1, out=dr)
    div(dr, c.m_r, out=dr)


def _rk4_numpy(state, force, c: PlantConstants, h: float, substeps: int, k1, k2, k3, k4, stage,
               cos_psi, sin_psi, scratch) -> None:
    """firmware_py.model.medusa.step_rk4 in place on state (6, m); cos_psi and sin_psi
    are reused as scratch (the law has already used them)."""
    mul, add = np.multiply, np.add
    half_h, sixth_h = 0.5 * h, h / 6.0
    for _ in range(substeps):
        for k_in, k_out, weight in ((None, k1, 0.0), (k1, k2, half_h), (k2, k3, half_h), (k3, k4, h)):
            if k_in is None:
                source = state
            else:
                mul(k_in, weight, out=stage)
                add(state, stage, out=stage)
                source = stage
            np.cos(source[2], out=cos_psi)
            np.sin(source[2], out=sin_psi)
            _derivatives_numpy(source, force, c, k_out, cos_psi, sin_psi, scratch)
        # state += h/6 (k1 + 2 k2 + 2 k3 + k4), summed left to right as the scalar code.
        mul(k2, 2.0, out=stage)
        add(k1, stage, out=stage)
        mul(k3, 2.0, out=k2)
        add(stage, k2, out=stage)
        add(stage, k4, out=stage)
        mul(stage, sixth_h, out=stage)
        add(state, stage, out=state)
