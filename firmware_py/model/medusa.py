"""MEDUSA-class AUV at the surface: 3-DOF dynamics (eqs. 1-13) and the thruster
power model (eqs. 27-34, as corrected in REPRODUCTION.md §2).

One file for the vehicle's equations, as in Fossen's PythonVehicleSimulator; its
parameters are a ``MedusaParams`` (firmware_py.model.vehicle) read from a vehicle file
with the unit beside each, and the model is a plain function of (state,
commands, params), python-control style.

State chi = (x, y, psi, u, v, r): x, y in m (local NED, x north, y east), psi
in rad (yaw from north), u, v in m/s (body surge, sway), r in rad/s.
Commands a_port, a_stbd are the dimensionless references in [-100, 100].
The two stern thrusters sit at +-L from the symmetry axis: a forward-pushing
port thruster turns the vehicle clockwise (r > 0).

Pure Python ``math`` on purpose: one trajectory step costs a few microseconds,
far less than numpy's per-call overhead on scalars. The vectorised copy for
batch work is ``sim_bridge.eval.batch`` and is tested equal to this one.
"""

from __future__ import annotations

import math

from firmware_py.model.vehicle import PAPER, MedusaParams
from firmware_py.side import Side

State = tuple[float, float, float, float, float, float]


#: The paper's Table 2 (firmware_py/model/vehicles/paper.yaml): every function's default.
DEFAULT_PARAMS = PAPER.params


def thrust(command: float, p: MedusaParams = DEFAULT_PARAMS) -> float:
    """F = K |a| a (N), eqs. (6)-(7)."""
    return p.K * abs(command) * command


def derivatives(state: State, a_port: float, a_stbd: float, p: MedusaParams = DEFAULT_PARAMS,
                current: tuple[float, float] = (0.0, 0.0)) -> State:
    """d chi / dt of eqs. (1)-(3), (8)-(13) with both thrusters and a constant
    inertial current (v_cx, v_cy) in m/s (Section 4.4.2)."""
    _, _, psi, u, v, r = state
    f_port = p.K * abs(a_port) * a_port
    f_stbd = p.K * abs(a_stbd) * a_stbd
    cos_psi = math.cos(psi)
    sin_psi = math.sin(psi)
    damp_u = -p.X_u - p.X_uu * abs(u)
    damp_v = -p.Y_v - p.Y_vv * abs(v)
    damp_r = -p.N_r - p.N_rr * abs(r)
    return (
        u * cos_psi - v * sin_psi + current[0],
        u * sin_psi + v * cos_psi + current[1],
        r,
        (f_port + f_stbd + p.m_v * v * r - damp_u * u) / p.m_u,
        (-p.m_u * u * r - damp_v * v) / p.m_v,
        (p.L * (f_port - f_stbd) + p.m_uv * u * v - damp_r * r) / p.m_r,
    )


def step_euler(state: State, a_port: float, a_stbd: float, dt: float, p: MedusaParams = DEFAULT_PARAMS,
               current: tuple[float, float] = (0.0, 0.0)) -> State:
    """chi_{i+1} = chi_i + dt f(chi_i, a_i), eq. (18)."""
    x, y, psi, u, v, r = state
    dx, dy, dpsi, du, dv, dr = derivatives(state, a_port, a_stbd, p, current)
    return (x + dt * dx, y + dt * dy, psi + dt * dpsi, u + dt * du, v + dt * dv, r + dt * dr)


def step_rk4(state: State, a_port: float, a_stbd: float, dt: float, p: MedusaParams = DEFAULT_PARAMS,
             current: tuple[float, float] = (0.0, 0.0), substeps: int = 4) -> State:
    """Classical RK4 over dt in ``substeps`` substeps, commands held (zero-order hold)."""
    h = dt / substeps
    for _ in range(substeps):
        k1 = derivatives(state, a_port, a_stbd, p, current)
        k2 = derivatives(tuple(s + 0.5 * h * k for s, k in zip(state, k1)), a_port, a_stbd, p, current)
        k3 = derivatives(tuple(s + 0.5 * h * k for s, k in zip(state, k2)), a_port, a_stbd, p, current)
        k4 = derivatives(tuple(s + h * k for s, k in zip(state, k3)), a_port, a_stbd, p, current)
        state = tuple(s + h / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
                      for s, q1, q2, q3, q4 in zip(state, k1, k2, k3, k4))
    return state  # type: ignore[return-value]


def thruster_power(u: float, r: float, command: float, p: MedusaParams = DEFAULT_PARAMS) -> float:
    """Electrical power (W, >= 0) of one stern thruster at surge u (m/s), yaw
    rate r (rad/s) and command a, eqs. (27)-(34) with REPRODUCTION.md §2:
    P = R_a I^2 + K_e n I, clipped at 0 (no regeneration).

    Written for the port thruster (advance speed u - l_y r); the starboard one
    is its mirror image, so call it with -r. A command of exactly 0 means the
    driver is disabled (propeller freewheeling): no current, no power.
    """
    if command == 0.0:
        return 0.0
    n = p.n_max * command / 100.0  # rev/s, eq. (4)
    omega = 2.0 * math.pi * n  # rad/s, eq. (5)
    v_advance = u - p.l_y * r
    v_blade = p.k1 * 0.5 * p.d_p * omega
    beta = math.atan2(v_advance, v_blade)
    gamma = p.zeta - beta
    c_lift = p.C_L_max * math.sin(2.0 * (gamma - p.o_L))
    c_drag = (p.C_D_max - p.C_D_min) * (1.0 - math.cos(2.0 * (gamma - p.o_D))) * 0.5 + p.C_D_min
    c_torque = -0.5 * p.k1 * (-c_lift * math.sin(beta) - c_drag * math.cos(beta))
    torque = c_torque * (v_advance * v_advance + v_blade * v_blade) * p.torque_factor
    current = (p.b_friction * omega + torque) / p.K_t
    power = p.R_a * current * current + p.K_e * n * current
    return power if power > 0.0 else 0.0


def electrical_power(state: State, a_port: float, a_stbd: float, p: MedusaParams = DEFAULT_PARAMS) -> float:
    """Total electrical power (W): both thrusters plus the hotel load P_p."""
    u, r = state[3], state[5]
    return thruster_power(u, r, a_port, p) + thruster_power(u, -r, a_stbd, p) + p.P_hotel


def applied_commands(a_port: float, a_stbd: float, failed_side: Side) -> tuple[float, float]:
    """What the thrusters actually do: a failed thruster produces nothing."""
    return (a_port, 0.0) if failed_side is Side.STARBOARD else (0.0, a_stbd)


def mirror_state(state: State) -> State:
    """Reflection y -> -y, psi -> -psi, v -> -v, r -> -r (port/starboard symmetry)."""
    x, y, psi, u, v, r = state
    return (x, -y, -psi, u, -v, -r)
