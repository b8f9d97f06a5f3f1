"""The paper's costs: the sums J_ISE (20) and J_E (21), their standardised forms
with Table 2's denominators and J_Tot(std) (REPRODUCTION.md). Written once;
the scalar closed loop, the SITL, the batch evaluator and the design tool all
use these (floats or numpy arrays alike).
"""

from __future__ import annotations

from firmware_py.model.paper import J_E_REF, J_ISE_REF


def j_tot_std(j_ise, j_e, lam):
    """(1 - lam) J_ISE / J_ISE(ref) + lam J_E / J_E(ref); floats or arrays."""
    return (1.0 - lam) * (j_ise / J_ISE_REF) + lam * (j_e / J_E_REF)


def standardised(j_ise: float, j_e: float, lam: float | None) -> dict[str, float | None]:
    """J_ISE(std), J_E(std) and J_Tot(std) (None without a lambda: the reference law)."""
    return {"j_ise_std": j_ise / J_ISE_REF, "j_e_std": j_e / J_E_REF,
            "j_tot_std": None if lam is None else j_tot_std(j_ise, j_e, lam)}



class CostSums:
    """J_ISE (20) and J_E (21) summed at t_i = i dT, i = 0..n, and the first t_i
    inside the reach radius, with the energy used up to then."""

    __slots__ = ("dt", "reach2", "j_ise", "j_e", "t_reach_s", "energy_to_reach_j")

    def __init__(self, dt: float, reach_radius: float) -> None:
        self.dt = dt
        self.reach2 = reach_radius ** 2
        self.j_ise = 0.0  # m^2 s
        self.j_e = 0.0  # J
        self.t_reach_s: float | None = None
        self.energy_to_reach_j: float | None = None

    def add(self, t_s: float, distance2: float, power_w: float) -> None:
        """One sample: squared distance (m^2) and electrical power (W) at t_s."""
        self.j_ise += distance2 * self.dt
        self.j_e += power_w * self.dt
        if self.t_reach_s is None and distance2 < self.reach2:
            self.t_reach_s = t_s
            self.energy_to_reach_j = self.j_e
