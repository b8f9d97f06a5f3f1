"""Compiled kernel of sim_bridge.eval.batch (optional: needs numba, extra ``fast``).

One loop per trajectory, parallel over trajectories (prange). Each line is the
scalar form of the numpy kernel in sim_bridge.eval.batch, in the same order of
operations, so the two backends agree to rounding of the transcendental calls.
Import this module only through sim_bridge.eval.batch (it fails without numba).

error_model="numpy": a division by zero gives inf/NaN as in the numpy kernel
instead of a per-division check and exception (the kernel guards d = 0 and
command = 0 itself).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, error_model="numpy")
def _derivatives(psi, u, v, r, force, c):
    """firmware_py.model.medusa.derivatives for the working thruster's force (N)."""
    cos_psi = math.cos(psi)
    sin_psi = math.sin(psi)
    return _derivatives_trig(cos_psi, sin_psi, u, v, r, force, c)


@njit(cache=True, error_model="numpy")
def _derivatives_trig(cos_psi, sin_psi, u, v, r, force, c):
    dx = u * cos_psi - v * sin_psi + c.current_x  # + 0.0 matters: -0.0 -> +0.0
    dy = u * sin_psi + v * cos_psi + c.current_y
    du = (force + v * c.m_v * r - (c.neg_X_u - abs(u) * c.X_uu) * u) / c.m_u
    dv = (u * c.neg_m_u * r - (c.neg_Y_v - abs(v) * c.Y_vv) * v) / c.m_v
    dr = (force * c.yaw_arm + u * c.m_uv * v - (c.neg_N_r - abs(r) * c.N_rr) * r) / c.m_r
    return dx, dy, r, du, dv, dr


@njit(cache=True, error_model="numpy")
def _thruster_step(command, queue, head, reference, speed, delay_steps, dead_zone, max_change, decay, mean_gain, lag):
    """firmware_py.model.actuator.Thruster.step for one trajectory: (drive, mean speed, head, reference, speed)."""
    if delay_steps > 0:
        drive = queue[head]
        queue[head] = command
        head = (head + 1) % delay_steps
    else:
        drive = command
    if -dead_zone < drive < dead_zone:
        drive = 0.0
    if max_change != math.inf:
        change = drive - reference
        if change > max_change:
            drive = reference + max_change
        elif change < -max_change:
            drive = reference - max_change
        reference = drive
    if not lag:
        return drive, drive, head, reference, speed
    start = speed - drive
    return drive, drive + start * mean_gain, head, reference, drive + start * decay


@njit(cache=True, error_model="numpy")
def _series(poly_cos, poly_sin, row, order, cos_alpha, sin_alpha):
    """h(alpha) = P(cos a) + sin a * Q(cos a) by Horner, row ``row`` of the polynomials."""
    value = poly_cos[row, order]
    for k in range(order - 1, -1, -1):
        value = value * cos_alpha + poly_cos[row, k]
    if order > 0:
        q_sum = poly_sin[row, order - 1]
        for k in range(order - 2, -1, -1):
            q_sum = q_sum * cos_alpha + poly_sin[row, k]
        value = value + q_sum * sin_alpha
    return value


@njit(cache=True, parallel=True, error_model="numpy")
def _kernel(states, poly_cos, poly_sin, c, n_steps, lower, upper, use_rk4, substeps,
            ise_sum, power_sum, reach_step, reach_power, thrusters, delay_steps, dead_zone, max_change, decay, mean_gain, lag,
            has_rate, rate_cos, rate_sin, has_surge, surge_cos, surge_sin, hold_steps):
    count = states.shape[0]
    order = poly_cos.shape[1] - 1
    row_step = 0 if poly_cos.shape[0] == 1 else 1  # one shared law, or one per trajectory
    rate_order = rate_cos.shape[1] - 1
    rate_step = 0 if rate_cos.shape[0] == 1 else 1
    surge_order = surge_cos.shape[1] - 1
    surge_step = 0 if surge_cos.shape[0] == 1 else 1
    dt = c.dt
    h = dt / substeps
    half_h = 0.5 * h
    sixth_h = h / 6.0
    for m in prange(count):
        row = m * row_step  # (an int expression: `0 if .. else m` would unify to float)
        rate_row = m * rate_step
        surge_row = m * surge_step
        command = 0.0
        x, y, psi, u, v, r = states[m, 0], states[m, 1], states[m, 2], states[m, 3], states[m, 4], states[m, 5]
        ise = 0.0
        energy = 0.0
        first_reach = -1
        energy_at_reach = math.nan
        queue = np.zeros(max(delay_steps, 1))  # the working thruster's last commands (firmware_py.model.actuator)
        head = 0
        reference = 0.0
        spin = 0.0  # the propeller's speed at the start of the step
        for i in range(n_steps + 1):
            dx = x - c.x_r
            dy = y - c.y_r
            d2 = dx * dx + dy * dy
            ise += d2
            if first_reach < 0 and d2 < c.reach2:
                first_reach = i

            cos_psi = math.cos(psi)
            sin_psi = math.sin(psi)
            if d2 > 0.0:
                dist = math.sqrt(d2)
                cos_alpha = (cos_psi * dx + sin_psi * dy) / dist
                sin_alpha = (sin_psi * dx - cos_psi * dy) / dist
            else:  # at the point itself: atan2 of signed zeros, as relative_angle()
                alpha = psi - math.atan2(dy, dx)
                cos_alpha = math.cos(alpha)
                sin_alpha = math.sin(alpha)

            if i % hold_steps == 0:  # a held law (firmware_py.law.SampledLaw) keeps its last command
                command = _series(poly_cos, poly_sin, row, order, cos_alpha, sin_alpha)
                if has_rate:  # + r or u times its series (over its scale, mirrored: sim_bridge.eval.batch._scaled_polynomials)
                    command = command + _series(rate_cos, rate_sin, rate_row, rate_order, cos_alpha, sin_alpha) * r
                if has_surge:
                    command = command + _series(surge_cos, surge_sin, surge_row, surge_order, cos_alpha, sin_alpha) * u
                if command != command:  # saturate(): NaN -> thruster off
                    command = 0.0
                else:
                    command = max(min(command, upper), lower)
            propeller = command  # the ideal thruster: the propeller is the command
            drive = command
            if thrusters:  # the propeller over the first integration step
                drive, propeller, head, reference, spin = _thruster_step(
                    command, queue, head, reference, spin, delay_steps, dead_zone, max_change, decay, mean_gain, lag)

            if drive != 0.0:  # exactly 0: driver off, 0 W
                adv = r * c.advance_yaw_gain + u
                blade = propeller * c.blade_speed_per_command
                adv2 = adv * adv
                blade2 = blade * blade
                speed = math.sqrt(adv2 + blade2)
                torque = ((adv * c.torque_p3 + blade * c.torque_p2q) * adv2
                          + (adv * c.torque_pq2 + blade * c.torque_q3) * blade2) / speed
                amps = propeller * c.current_per_command + torque
                power = (amps * c.R_a + propeller * c.emf_per_command) * amps
                if power > 0.0:  # no regeneration
                    energy += power
            if first_reach == i:
                energy_at_reach = energy  # the thrusters' sum up to and with the step of arrival

            if i == n_steps:
                break
            force = abs(propeller) * c.thrust_gain * propeller
            if not use_rk4:
                d = _derivatives_trig(cos_psi, sin_psi, u, v, r, force, c)
                x = x + d[0] * dt
                y = y + d[1] * dt
                psi = psi + d[2] * dt
                u = u + d[3] * dt
                v = v + d[4] * dt
                r = r + d[5] * dt
            else:
                for sub in range(substeps):
                    if thrusters and sub > 0:  # the propeller moves on at every substep
                        drive, propeller, head, reference, spin = _thruster_step(
                            command, queue, head, reference, spin, delay_steps, dead_zone, max_change, decay,
                            mean_gain, lag)
                        force = abs(propeller) * c.thrust_gain * propeller
                    k1 = _derivatives(psi, u, v, r, force, c)
                    k2 = _derivatives(psi + k1[2] * half_h, u + k1[3] * half_h, v + k1[4] * half_h,
                                      r + k1[5] * half_h, force, c)
                    k3 = _derivatives(psi + k2[2] * half_h, u + k2[3] * half_h, v + k2[4] * half_h,
                                      r + k2[5] * half_h, force, c)
                    k4 = _derivatives(psi + k3[2] * h, u + k3[3] * h, v + k3[4] * h, r + k3[5] * h, force, c)
                    x = x + (k1[0] + k2[0] * 2.0 + k3[0] * 2.0 + k4[0]) * sixth_h
                    y = y + (k1[1] + k2[1] * 2.0 + k3[1] * 2.0 + k4[1]) * sixth_h
                    psi = psi + (k1[2] + k2[2] * 2.0 + k3[2] * 2.0 + k4[2]) * sixth_h
                    u = u + (k1[3] + k2[3] * 2.0 + k3[3] * 2.0 + k4[3]) * sixth_h
                    v = v + (k1[4] + k2[4] * 2.0 + k3[4] * 2.0 + k4[4]) * sixth_h
                    r = r + (k1[5] + k2[5] * 2.0 + k3[5] * 2.0 + k4[5]) * sixth_h
        states[m, 0], states[m, 1], states[m, 2] = x, y, psi
        states[m, 3], states[m, 4], states[m, 5] = u, v, r
        ise_sum[m] = ise
        power_sum[m] = energy
        reach_step[m] = first_reach
        reach_power[m] = energy_at_reach


def run(states: np.ndarray, poly_cos: np.ndarray, poly_sin: np.ndarray, constants, n_steps: int,
        lower: float, upper: float, use_rk4: bool, substeps: int,
        ise_sum: np.ndarray, power_sum: np.ndarray, reach_step: np.ndarray, reach_power: np.ndarray,
        actuator=None, rate=None, surge=None, hold_steps: int = 1) -> None:
    """Integrate states (M, 6) in place; fill sum d^2, sum P and the first reach step.
    ``actuator``: firmware_py.model.actuator.ActuatorConstants at the integration step, or None (ideal).
    ``rate``, ``surge``: the extended law's (cos, sin) polynomials (sim_bridge.eval.batch._scaled_polynomials),
    or None; ``hold_steps``: control periods between the law's evaluations."""
    if poly_sin.shape[1] == 0:  # N = 0: give numba a non-empty array to index
        poly_sin = np.zeros((poly_sin.shape[0], 1))
    a = actuator
    rate_cos, rate_sin = (np.zeros((1, 1)), np.zeros((1, 1))) if rate is None else rate
    surge_cos, surge_sin = (np.zeros((1, 1)), np.zeros((1, 1))) if surge is None else surge
    if rate_sin.shape[1] == 0:
        rate_sin = np.zeros((rate_sin.shape[0], 1))
    if surge_sin.shape[1] == 0:
        surge_sin = np.zeros((surge_sin.shape[0], 1))
    _kernel(states, poly_cos, poly_sin, constants, int(n_steps), float(lower), float(upper),
            bool(use_rk4), int(substeps), ise_sum, power_sum, reach_step, reach_power, a is not None,
            0 if a is None else int(a.delay_steps), 0.0 if a is None else float(a.dead_zone),
            math.inf if a is None else float(a.max_change), 0.0 if a is None else float(a.decay),
            0.0 if a is None else float(a.mean_gain), False if a is None else bool(a.lag),
            rate is not None, rate_cos, rate_sin, surge is not None, surge_cos, surge_sin, int(hold_steps))
