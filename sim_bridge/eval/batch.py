"""Batch evaluation of the saturated Fourier law: many trajectories at once.

``evaluate_batch`` runs M closed loops (each with its own initial state and its
own coefficients theta) and returns the costs of ``sim_bridge.eval.evaluator.simulate``
with a ``FourierLaw``, as arrays: J_ISE (20), J_E (21), the time of first entry
into the reach radius and the final distance. The semantics are the scalar
evaluator's (samples i = 0..n, Euler or RK4 with held commands, constant
current, either failed side, any target, the power model with its
``command == 0 -> 0 W`` rule, clipping at 0 W and the hotel load); the tests
hold the two equal to 1e-9 over the full 1600 s (they agree to ~1e-13).

Two backends share one formulation (so they agree to rounding):

* ``numpy`` (sim_bridge.eval.batch_numpy): vectorised over a chunk of trajectories, in-place
  ufuncs on preallocated buffers; memory is O(chunk_size), whatever M is.
* ``numba`` (optional extra ``fast``): a compiled loop per trajectory,
  parallel over trajectories. ``backend="auto"`` picks it when numba imports.

Where the scalar code spends transcendental calls, the batch code uses exact
identities (the results differ by rounding only, and the closed loop does not
amplify rounding: a 1e-15 relative change of x0 changes J by ~1e-15):

* cos/sin of the relative angle alpha = psi - phi come from cos/sin psi (needed
  by the dynamics anyway) and the unit vector (dx, dy)/d from the recovery
  point to the vehicle;
* h(alpha) = P(cos alpha) + sin alpha * Q(cos alpha), with P and Q the
  Chebyshev sums of eq. (25) rewritten once as ordinary polynomials (Horner);
  a failed port thruster (h(-alpha)) is Q -> -Q;
* the thruster torque of eqs. (28)-(34): with p = v_advance, q = v_blade and
  beta = atan2(p, q), the lift and drag terms are sines and cosines of constant
  angles minus 2 beta, so torque * hypot(p, q) is a homogeneous cubic in
  (p, q) with constant coefficients. The power does not feed back into the
  dynamics, so this only moves J_E by rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from firmware_py.law import DEFAULT_COMMAND_LIMITS, PAPER_SHAPE, LawShape
from firmware_py.model.actuator import actuator_constants
from firmware_py.model.costs import j_tot_std
from firmware_py.model.medusa import MedusaParams
from firmware_py.model.paper import J_E_REF, J_ISE_REF
from firmware_py.model.plant import Scenario
from firmware_py.side import Side

BACKENDS = ("auto", "numpy", "numba")
#: Trajectories per numpy chunk: its ~30 buffers (1 MB; 60 with RK4) stay in a 2 MB L2 cache.
DEFAULT_CHUNK_SIZE = 4096
STATE_SIZE = 6


class PlantConstants(NamedTuple):
    """Every number the batch kernels need, derived once from the scenario.

    All floats (a NamedTuple of floats is also a valid numba argument).
    ``yaw_arm`` and ``advance_yaw_gain`` carry the failed side's sign.
    """

    dt: float  # s
    x_r: float  # m
    y_r: float  # m
    current_x: float  # m/s
    current_y: float  # m/s
    reach2: float  # m^2, reach radius squared
    # Dynamics, eqs. (1)-(13), exactly as firmware_py.model.medusa.derivatives.
    thrust_gain: float  # N, K
    yaw_arm: float  # m, +L (port thruster working) or -L (starboard working)
    m_u: float
    m_v: float
    m_r: float
    m_uv: float
    neg_m_u: float
    neg_X_u: float
    X_uu: float
    neg_Y_v: float
    Y_vv: float
    neg_N_r: float
    N_rr: float
    # Power of the working thruster, eqs. (27)-(34) with REPRODUCTION.md §2.
    advance_yaw_gain: float  # m: v_advance = u + advance_yaw_gain * r
    blade_speed_per_command: float  # m/s: v_blade = k1 R_p omega
    current_per_command: float  # A: friction term b omega / K_t
    emf_per_command: float  # V: K_e n per command unit
    torque_p3: float  # (torque / K_t) * hypot(p, q) = cubic in (p, q); coefficients in A s^2/m^2
    torque_p2q: float
    torque_pq2: float
    torque_q3: float
    R_a: float  # ohm
    P_hotel: float  # W


def plant_constants(scenario: Scenario) -> PlantConstants:
    """The kernels' constants for this scenario (its params, target, side...)."""
    p: MedusaParams = scenario.params
    port_working = scenario.failed_side is Side.STARBOARD
    rev_per_command = p.n_max / 100.0  # rev/s per command unit, eq. (4)
    omega_per_command = 2.0 * math.pi * rev_per_command  # rad/s, eq. (5)
    # Lift and drag as functions of 2 beta: sin(A - 2 beta), cos(B - 2 beta).
    lift_angle = 2.0 * (p.zeta - p.o_L)
    drag_angle = 2.0 * (p.zeta - p.o_D)
    drag_half_span = 0.5 * (p.C_D_max - p.C_D_min)
    sin_a, cos_a = math.sin(lift_angle), math.cos(lift_angle)
    sin_b, cos_b = math.sin(drag_angle), math.cos(drag_angle)
    # torque * rho = 0.5 k1 tf * [C_L p (sinA (q^2-p^2) - 2 cosA p q)
    #                 + q (D (rho^2 - cosB (q^2-p^2) - 2 sinB p q) + C_Dmin rho^2)]
    scale = 0.5 * p.k1 * p.torque_factor / p.K_t
    return PlantConstants(
        dt=float(scenario.dt),
        x_r=float(scenario.target[0]), y_r=float(scenario.target[1]),
        current_x=float(scenario.current[0]), current_y=float(scenario.current[1]),
        reach2=float(scenario.reach_radius) ** 2,
        thrust_gain=p.K,
        yaw_arm=p.L if port_working else -p.L,
        m_u=p.m_u, m_v=p.m_v, m_r=p.m_r, m_uv=p.m_uv, neg_m_u=-p.m_u,
        neg_X_u=-p.X_u, X_uu=p.X_uu, neg_Y_v=-p.Y_v, Y_vv=p.Y_vv, neg_N_r=-p.N_r, N_rr=p.N_rr,
        # The starboard thruster is the port one's mirror image: it sees -r.
        advance_yaw_gain=-p.l_y if port_working else p.l_y,
        blade_speed_per_command=p.k1 * 0.5 * p.d_p * omega_per_command,
        current_per_command=p.b_friction * omega_per_command / p.K_t,
        emf_per_command=p.K_e * rev_per_command,
        torque_p3=scale * (-p.C_L_max * sin_a),
        torque_p2q=scale * (-2.0 * p.C_L_max * cos_a + drag_half_span * (1.0 + cos_b) + p.C_D_min),
        torque_pq2=scale * (p.C_L_max * sin_a - 2.0 * drag_half_span * sin_b),
        torque_q3=scale * (drag_half_span * (1.0 - cos_b) + p.C_D_min),
        R_a=p.R_a, P_hotel=p.P_hotel,
    )


def law_polynomials(theta: np.ndarray, failed_side: Side = Side.STARBOARD) -> tuple[np.ndarray, np.ndarray]:
    """Rewrite eq. (25) as h(alpha) = P(cos alpha) + sin alpha * Q(cos alpha).

    theta: (..., 2N+1) as (b0, b1, c1, ..., bN, cN). Returns the ascending
    coefficients of P, (..., N+1), and of Q, (..., N). cos(j a) = T_j(cos a)
    and sin(j a) = sin a * U_{j-1}(cos a) (Chebyshev polynomials of the first
    and second kind). For a failed port thruster the law is h(-alpha): Q -> -Q.
    """
    theta = np.asarray(theta, dtype=np.float64)
    order = (theta.shape[-1] - 1) // 2
    cheb_t = np.zeros((order + 1, order + 1))  # row j: T_j, ascending powers
    cheb_u = np.zeros((max(order, 1), max(order, 1)))  # row j: U_j
    cheb_t[0, 0] = 1.0
    if order >= 1:
        cheb_t[1, 1] = 1.0
        cheb_u[0, 0] = 1.0
    for j in range(1, order):
        cheb_t[j + 1, 1:] = 2.0 * cheb_t[j, :-1]
        cheb_t[j + 1] -= cheb_t[j - 1]
        cheb_u[j, 1:] = 2.0 * cheb_u[j - 1, :-1]
        if j >= 2:
            cheb_u[j] -= cheb_u[j - 2]
    # Summed term by term (not with a matrix product, whose rounding depends
    # on the shapes), so a shared theta and a repeated one give equal numbers.
    poly_cos = np.zeros(theta.shape[:-1] + (order + 1,))
    poly_sin = np.zeros(theta.shape[:-1] + (order,))
    poly_cos[..., 0] = 0.5 * theta[..., 0]
    for j in range(1, order + 1):
        poly_cos += theta[..., 2 * j - 1, None] * cheb_t[j]
        poly_sin += theta[..., 2 * j, None] * cheb_u[j - 1, :order]
    if Side.parse(failed_side) is Side.PORT:
        poly_sin = -poly_sin
    return np.ascontiguousarray(poly_cos), np.ascontiguousarray(poly_sin)


@dataclass(frozen=True)
class BatchResult:
    """Per-trajectory results, each of shape (M,) (final_state: (M, 6)). SI units."""

    j_ise: np.ndarray  # m^2 s, eq. (20)
    j_e: np.ndarray  # J, eq. (21)
    t_reach_s: np.ndarray  # s, first t_i with distance < reach radius; NaN if never
    final_distance_m: np.ndarray  # m
    final_state: np.ndarray  # (x, y, psi, u, v, r) after the last step
    backend: str  # "numpy" or "numba": what actually ran
    energy_to_reach_j: np.ndarray | None = None  # J drawn up to and with the sample of arrival; NaN if never

    @property
    def j_ise_std(self) -> np.ndarray:
        return self.j_ise / J_ISE_REF

    @property
    def j_e_std(self) -> np.ndarray:
        return self.j_e / J_E_REF

    def j_tot_std(self, lam: float | np.ndarray) -> np.ndarray:
        """(1 - lam) J_ISE(std) + lam J_E(std); lam a scalar or (M,)."""
        return j_tot_std(self.j_ise, self.j_e, np.asarray(lam, dtype=np.float64))

    def __len__(self) -> int:
        return len(self.j_ise)


def numba_available() -> bool:
    """True when the compiled backend can be used."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def evaluate_batch(
    x0: np.ndarray | None,
    theta: np.ndarray,
    scenario: Scenario | None = None,
    lower: float = DEFAULT_COMMAND_LIMITS[0],
    upper: float = DEFAULT_COMMAND_LIMITS[1],
    *,
    rate_theta: np.ndarray | None = None,
    surge_theta: np.ndarray | None = None,
    shape: LawShape = PAPER_SHAPE,
    backend: str = "auto",
    chunk_size: int = DEFAULT_CHUNK_SIZE,
) -> BatchResult:
    """Closed-loop costs of the saturated Fourier law for M trajectories.

    x0: (M, 6) or (6,) initial states (x, y, psi, u, v, r); None takes
    ``scenario.x0`` for every trajectory (otherwise ``scenario.x0`` is unused).
    theta: (M, 2N+1) or (2N+1,) coefficients, one set per trajectory or shared.
    A leading dimension of 1 broadcasts, as in numpy. Everything else (target,
    duration, dt, current, failed side, reach radius, integrator, params)
    comes from ``scenario``. lower, upper: the saturation of eq. (26).
    The extended law (firmware_py.law.LawShape): ``rate_theta`` (M, 2K+1) or (2K+1,),
    the yaw-rate series phi, and ``surge_theta``, the surge series psi, each broadcast like theta and
    required when ``shape`` has that series; ``shape.hold_s``: evaluated every that many seconds
    (rounded up to control periods, as firmware_py.law.SampledLaw) and held.

    backend: "numba" (compiled, parallel over trajectories), "numpy", or
    "auto" (numba if it imports). chunk_size: trajectories per numpy chunk;
    its memory is ~30 buffers (60 with RK4) of chunk_size floats whatever M is (the numba
    kernel keeps no buffers). No trajectory is stored, only (M,)-sized results.
    Raises ValueError on bad shapes or values, ImportError for backend="numba"
    without numba.
    """
    scenario = Scenario() if scenario is None else scenario
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be a sim_bridge.eval.evaluator.Scenario, got {type(scenario).__name__}")
    if scenario.current_variation is not None:
        raise ValueError("the batch evaluator takes a constant current; a varying one runs in firmware_py.model.plant")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    lower, upper = float(lower), float(upper)
    if not (math.isfinite(lower) and math.isfinite(upper) and lower <= upper):
        raise ValueError(f"bad command limits [{lower}, {upper}]: need finite lower <= upper")
    states, poly_cos, poly_sin = _prepare(scenario.x0 if x0 is None else x0, theta, scenario.failed_side)
    rate = surge = None
    for name, series, order in (("rate_theta", rate_theta, shape.rate_order), ("surge_theta", surge_theta,
                                                                               shape.surge_order)):
        if (series is None) != (order == 0):
            raise ValueError(f"{name} must be given exactly when the shape has that series (order {order})")
    if rate_theta is not None:
        rate = _scaled_polynomials(states, rate_theta, shape.rate_order, shape.rate_scale, True,
                                   scenario.failed_side, "rate_theta")
    if surge_theta is not None:
        surge = _scaled_polynomials(states, surge_theta, shape.surge_order, shape.surge_scale, False,
                                    scenario.failed_side, "surge_theta")
    hold_steps = 1
    if shape.hold_s:  # whole control periods, as firmware_py.law.SampledLaw holds them at a fixed rate
        hold_steps = round(shape.hold_s / scenario.dt)
        if hold_steps < 1 or abs(hold_steps * scenario.dt - shape.hold_s) > 1e-9:
            raise ValueError(f"hold_s {shape.hold_s:g} s is not a whole number of control periods of "
                             f"{scenario.dt:g} s")

    if backend == "auto":
        backend = "numba" if numba_available() else "numpy"
    elif backend == "numba" and not numba_available():
        raise ImportError("backend='numba' needs numba: pip install 'auv-ftc-homing[fast]'")

    constants = plant_constants(scenario)
    count = states.shape[0]
    ise_sum = np.zeros(count)
    power_sum = np.zeros(count)
    reach_step = np.full(count, -1, dtype=np.int64)
    reach_power = np.full(count, np.nan)  # the thrusters' power summed up to the step of arrival
    n_steps = scenario.steps
    use_rk4 = scenario.integrator == "rk4"
    # The thrusters' dynamics at the integration step (None: the paper's ideal thruster).
    actuator = None if scenario.actuator.ideal else \
        actuator_constants(scenario.actuator, scenario.dt / (scenario.substeps if use_rk4 else 1))
    if backend == "numba":
        from sim_bridge.eval import batch_numba as _batch_numba
        _batch_numba.run(states, poly_cos, poly_sin, constants, n_steps, lower, upper,
                         use_rk4, scenario.substeps, ise_sum, power_sum, reach_step, reach_power, actuator, rate,
                         surge, hold_steps)
    elif count:
        from sim_bridge.eval.batch_numpy import run_chunk
        shared = poly_cos.shape[0] == 1 and count > 1
        def rows_of(polys, start, stop):
            if polys is None:
                return None
            rows = slice(0, 1) if polys[0].shape[0] == 1 and count > 1 else slice(start, stop)
            return polys[0][rows], polys[1][rows]
        # Equal chunks of at most chunk_size (a short last chunk pays the per-call overhead).
        n_chunks = -(-count // chunk_size)
        bounds = [round(k * count / n_chunks) for k in range(n_chunks + 1)]
        for start, stop in zip(bounds[:-1], bounds[1:]):
            rows = slice(0, 1) if shared else slice(start, stop)
            with np.errstate(divide="ignore", invalid="ignore"):  # once: it costs ~1 us per entry
                run_chunk(states[start:stop], poly_cos[rows], poly_sin[rows], constants, n_steps,
                                 lower, upper, use_rk4, scenario.substeps,
                                 ise_sum[start:stop], power_sum[start:stop], reach_step[start:stop],
                                 reach_power[start:stop], actuator, rows_of(rate, start, stop),
                                 rows_of(surge, start, stop), hold_steps)

    dt = constants.dt
    # The hotel load is drawn at every one of the n + 1 samples.
    j_e = (power_sum + (n_steps + 1) * constants.P_hotel) * dt
    t_reach = np.where(reach_step >= 0, reach_step.astype(np.float64) * dt, np.nan)
    energy_to_reach = np.where(reach_step >= 0, (reach_power + (reach_step + 1) * constants.P_hotel) * dt, np.nan)
    final_distance = np.hypot(states[:, 0] - constants.x_r, states[:, 1] - constants.y_r)
    return BatchResult(j_ise=ise_sum * dt, j_e=j_e, t_reach_s=t_reach, final_distance_m=final_distance,
                       final_state=states, backend=backend, energy_to_reach_j=energy_to_reach)


def evaluate_table_row(x0: np.ndarray | None, table, lam: float, scenario: Scenario | None = None, *,
                       backend: str = "auto") -> BatchResult:
    """evaluate_batch of row ``lam`` of a coefficient table (firmware_py.coefficients) as the table
    flies it: with the extended law's series and hold for a schema-3 table, at its saturation."""
    row, shape = table.row(lam), table.shape
    return evaluate_batch(x0, np.array(row.theta), scenario, table.lower, table.upper,
                          rate_theta=np.array(row.rate_theta) if shape.rate_order else None,
                          surge_theta=np.array(row.surge_theta) if shape.surge_order else None, shape=shape,
                          backend=backend)


def _prepare(x0, theta, failed_side: Side) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate and broadcast: a fresh (M, 6) state array (integrated in
    place) and the law polynomials, (M, N+1) and (M, N), or (1, .) if shared."""
    x0 = np.asarray(x0, dtype=np.float64)
    theta = np.asarray(theta, dtype=np.float64)
    if x0.ndim not in (1, 2) or x0.shape[-1] != STATE_SIZE:
        raise ValueError(f"x0 must have shape (M, 6) or (6,), got {x0.shape}")
    if theta.ndim not in (1, 2) or theta.shape[-1] % 2 != 1:
        raise ValueError(f"theta must have shape (M, 2N+1) or (2N+1,) with an odd last axis, got {theta.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("x0 has a non-finite value")
    if not np.all(np.isfinite(theta)):
        raise ValueError("theta has a non-finite coefficient")
    x0_2d, theta_2d = np.atleast_2d(x0), np.atleast_2d(theta)
    try:
        (count,) = np.broadcast_shapes(x0_2d.shape[:1], theta_2d.shape[:1])
    except ValueError:
        raise ValueError(f"x0 {x0.shape} and theta {theta.shape} disagree on the number of "
                         f"trajectories ({x0_2d.shape[0]} vs {theta_2d.shape[0]})") from None
    states = np.array(np.broadcast_to(x0_2d, (count, STATE_SIZE)), dtype=np.float64, order="C")
    poly_cos, poly_sin = law_polynomials(theta_2d, failed_side)
    if theta_2d.shape[0] != count:  # shared (1, 2N+1): keep one row
        poly_cos, poly_sin = poly_cos[:1], poly_sin[:1]
    return states, poly_cos, poly_sin


def _scaled_polynomials(states: np.ndarray, series, order: int, scale: float, mirrored: bool, failed_side: Side,
                        name: str) -> tuple[np.ndarray, np.ndarray]:
    """An extra series (yaw rate or surge) as polynomials in cos alpha that multiply the plant's own,
    unmirrored r or u: 1 / scale folded in, and for r (``mirrored``) the mirror's sign change
    (firmware_py.law.side_angle). (M, K+1) and (M, K), or (1, .) if shared."""
    series = np.asarray(series, dtype=np.float64)
    if series.ndim not in (1, 2) or series.shape[-1] != 2 * order + 1:
        raise ValueError(f"{name} must have shape (M, {2 * order + 1}) or ({2 * order + 1},), got {series.shape}")
    if not np.all(np.isfinite(series)):
        raise ValueError(f"{name} has a non-finite coefficient")
    series_2d = np.atleast_2d(series)
    count = states.shape[0]
    if series_2d.shape[0] not in (1, count):
        raise ValueError(f"{name} {series.shape} and x0 disagree on the number of trajectories "
                         f"({series_2d.shape[0]} vs {count})")
    poly_cos, poly_sin = law_polynomials(series_2d, failed_side)
    factor = (-1.0 if mirrored and Side.parse(failed_side) is Side.PORT else 1.0) / scale
    return np.ascontiguousarray(poly_cos * factor), np.ascontiguousarray(poly_sin * factor)
