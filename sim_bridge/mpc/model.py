"""The plant model inside the MPC, in casadi: firmware_py.model.medusa's dynamics (eqs. 1-13,
Euler at the plant's own dT) and power model (eqs. 27-34, REPRODUCTION.md §2) with the
parameters of the scenario's MedusaParams, and the paper's costs over one sampling
interval. Only the MPC (sim_bridge.mpc.law) imports this; it needs the ``mpc`` extra.

The decision variable is the thrust fraction tau = |a| a / a_s^2 of the working thruster
(a_s = the larger magnitude of the command limits), so the thrust K |a| a = K a_s^2 tau is
linear in it and the dynamics are the plant's exactly (the damping's |u| u terms are
kept as they are: C^1, which IPOPT handles). The plant receives a = sign(tau) a_s sqrt|tau|.

Smoothing, in the power model only (its effect on J_E is what the MPC mispredicts):

* the command inside the power model is a_s tau / (tau^2 + EPS_TAU^2)^(1/4)
  (sign(tau) sqrt|tau| has an infinite slope at 0);
* the propeller's inflow angle beta = atan2(v_a, v_b) is never formed: its sine and cosine
  are v_a / h, v_b / h with h = sqrt(v_a^2 + v_b^2 + EPS_SPEED^2), and the lift and drag
  coefficients use the double-angle forms of them;
* the clip at 0 (no regeneration) is the soft max (P + sqrt(P^2 + POWER_CLIP_W^2)) / 2;
* a command of exactly 0 disables the plant's driver (0 W); the model gives the
  windmilling propeller's R_a I^2 there instead.

Measured mismatch against medusa.thruster_power (u in [-0.3, 1.2] m/s, r in
[-0.8, 0.8] rad/s, a in [-60, 60] with a grid of 0.1 and tiny commands down to 1e-6;
tests/integration/test_mpc.py::test_power_model_matches_the_plant): at most 0.0174 W for a != 0 (at
|a| ~ 1, u = 1.2, r = -0.8: the tau smoothing acts below |a| ~ a_s sqrt(EPS_TAU) = 1.9),
1.1e-4 relative where the plant draws more than 1 W, and 0.023 W at a = 0 (the disabled
driver). For comparison, the thruster draws about 21-25 W at a = 60, and the hotel load
is 26 W: over a 60 s window the model's J_E is off by at most ~1.5 J.
"""

from __future__ import annotations

import math

import casadi as ca

from firmware_py.model.vehicle import MedusaParams
from firmware_py.side import Side

EPS_TAU = 1e-3  # -, smoothing of sqrt|tau| inside the power model
EPS_SPEED = 1e-3  # m/s, smoothing of the propeller's inflow speed |(v_a, v_b)|
POWER_CLIP_W = 0.01  # W, width of the soft clip of the thruster power at 0
#: The stated tolerance of the power model against the plant's (W): a != 0, and a = 0.
POWER_TOLERANCE_W = 0.02
POWER_TOLERANCE_AT_ZERO_W = 0.025


def command_scale(lower: float, upper: float) -> float:
    """a_s: the command at tau = +-1."""
    scale = max(abs(lower), abs(upper))
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"command limits must be finite and not both 0, got [{lower!r}, {upper!r}]")
    return scale


def tau_of_command(a: float, scale: float) -> float:
    """tau = |a| a / a_s^2."""
    return abs(a) * a / (scale * scale)


def command_of_tau(tau: float, scale: float) -> float:
    """a = sign(tau) a_s sqrt|tau|, exactly (what the plant receives)."""
    return math.copysign(scale * math.sqrt(abs(tau)), tau)


def thruster_power(u, r, a, p: MedusaParams):
    """Electrical power (W) of the port thruster at surge u, yaw rate r and command a, as
    medusa.thruster_power with the smoothing above (casadi expressions or numbers)."""
    n = p.n_max * a / 100.0  # rev/s
    omega = 2.0 * math.pi * n  # rad/s
    v_a = u - p.l_y * r  # advance speed
    v_b = p.k1 * 0.5 * p.d_p * omega  # blade speed
    speed2 = v_a * v_a + v_b * v_b
    h = ca.sqrt(speed2 + EPS_SPEED * EPS_SPEED)
    sin_b, cos_b = v_a / h, v_b / h  # beta = atan2(v_a, v_b)
    sin_2b, cos_2b = 2.0 * sin_b * cos_b, cos_b * cos_b - sin_b * sin_b
    lift_angle = 2.0 * (p.zeta - p.o_L)  # 2 (gamma - o_L) = lift_angle - 2 beta
    drag_angle = 2.0 * (p.zeta - p.o_D)
    c_lift = p.C_L_max * (math.sin(lift_angle) * cos_2b - math.cos(lift_angle) * sin_2b)
    c_drag = ((p.C_D_max - p.C_D_min) * (1.0 - (math.cos(drag_angle) * cos_2b + math.sin(drag_angle) * sin_2b)) * 0.5
              + p.C_D_min)
    c_torque = -0.5 * p.k1 * (-c_lift * sin_b - c_drag * cos_b)
    torque = c_torque * speed2 * p.torque_factor
    current = (p.b_friction * omega + torque) / p.K_t
    power = p.R_a * current * current + p.K_e * n * current
    return 0.5 * (power + ca.sqrt(power * power + POWER_CLIP_W * POWER_CLIP_W))


def smooth_command(tau, scale: float):
    """The command the power model sees for tau: a_s tau / (tau^2 + EPS_TAU^2)^(1/4)."""
    return scale * tau / (tau * tau + EPS_TAU * EPS_TAU) ** 0.25


def derivatives(state, thrust, p: MedusaParams, side: Side, current: tuple[float, float]):
    """d chi / dt of medusa.derivatives with the working thruster's thrust (N) alone."""
    psi, u, v, r = state[2], state[3], state[4], state[5]
    cos_psi, sin_psi = ca.cos(psi), ca.sin(psi)
    damp_u = -p.X_u - p.X_uu * ca.fabs(u)
    damp_v = -p.Y_v - p.Y_vv * ca.fabs(v)
    damp_r = -p.N_r - p.N_rr * ca.fabs(r)
    moment = side.mirror * p.L * thrust  # port thruster working (starboard failed): +L F
    return ca.vertcat(
        u * cos_psi - v * sin_psi + current[0],
        u * sin_psi + v * cos_psi + current[1],
        r,
        (thrust + p.m_v * v * r - damp_u * u) / p.m_u,
        (-p.m_u * u * r - damp_v * v) / p.m_v,
        (moment + p.m_uv * u * v - damp_r * r) / p.m_r,
    )


def interval_function(p: MedusaParams, dt: float, steps: int, side: Side, current: tuple[float, float],
                      scale: float) -> ca.Function:
    """casadi Function (state[6], tau, target[2], weights[2]) -> (state after ``steps`` Euler
    steps of dt with tau held, cost): the cost is the plant's sum over those samples,
    sum_j (w_ise d_j^2 + w_e P_j) dt, P_j the electrical power with the hotel load, each
    sample taken before its step (firmware_py.model.plant)."""
    state = ca.SX.sym("state", 6)
    tau = ca.SX.sym("tau")
    target = ca.SX.sym("target", 2)
    weights = ca.SX.sym("weights", 2)
    thrust = p.K * scale * scale * tau
    a_power = smooth_command(tau, scale)
    cost = 0.0
    s = state
    for _ in range(steps):
        dx, dy = s[0] - target[0], s[1] - target[1]
        power = thruster_power(s[3], side.mirror * s[5], a_power, p) + p.P_hotel
        cost += (weights[0] * (dx * dx + dy * dy) + weights[1] * power) * dt
        s = s + dt * derivatives(s, thrust, p, side, current)
    return ca.Function("interval", [state, tau, target, weights], [s, cost],
                       ["state", "tau", "target", "weights"], ["next", "cost"])


def power_function(p: MedusaParams, scale: float) -> ca.Function:
    """casadi Function (u, r, tau) -> the model's thruster power (W), for checks."""
    u, r, tau = ca.SX.sym("u"), ca.SX.sym("r"), ca.SX.sym("tau")
    return ca.Function("power", [u, r, tau], [thruster_power(u, r, smooth_command(tau, scale), p)])
