"""The paper's costs: the sums J_ISE (20) and J_E (21), their standardised forms
with Table 2's denominators and J_Tot(std) (REPRODUCTION.md). Written once;
the scalar closed loop, the SITL, the batch evaluator and the design tool all
use these (floats or numpy arrays alike).
"""

from __future__ import annotations

from sim_bridge.paper import J_E_REF, J_ISE_REF


def j_tot_std(j_ise, j_e, lam):
    """(1 - lam) J_ISE / J_ISE(ref) + lam J_E / J_E(ref); floats or arrays."""
    return (1.0 - lam) * (j_ise / J_ISE_REF) + lam * (j_e / J_E_REF)


def standardised(j_ise: float, j_e: float, lam: float | None) -> dict[str, float | None]:
    """J_ISE(std), J_E(std) and J_Tot(std) (None without a lambda: the reference law)."""
    return {"j_ise_std": j_ise / J_ISE_REF, "j_e_std": j_e / J_E_REF,
            "j_tot_std": None if lam is None else j_tot_std(j_ise, j_e, lam)}

