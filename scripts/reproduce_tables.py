"""Print the paper's Tables 3 and 4 (and Table 2's reference costs) beside ours, as markdown.

    python scripts/reproduce_tables.py
"""

from coeffs import PAPER_TABLE
from firmware_py.coefficients import load_table
from firmware_py.law import FourierLaw, ReferenceLaw
from firmware_py.model.paper import CHI_0W, J_E_REF, J_ISE_REF, TABLE_3, TABLE_4
from firmware_py.model.plant import Scenario
from sim_bridge.eval.evaluator import simulate


def main() -> None:
    table = load_table(PAPER_TABLE)
    scenario = Scenario(x0=CHI_0W)
    print("Table 3 (from chi_0w, 1600 s): paper / ours\n")
    print("| lambda | J_ISE(std) | J_E(std) | J_Tot(std) |\n|---|---|---|---|")
    for lam, (ise, e, tot) in TABLE_3.items():
        r = simulate(FourierLaw(table.row(lam).theta), scenario, lam)
        print(f"| {lam:.2f} | {ise:.3f} / {r.j_ise_std:.3f} | {e:.3f} / {r.j_e_std:.3f} | {tot:.3f} / {r.j_tot_std:.3f} |")
    print("\nTable 4 (proposed law): paper / ours\n")
    print("| lambda | time to reach 1.5 m (min) | J_ISE (m^2 s), paper / 10 | J_E (J) |\n|---|---|---|---|")
    for lam, (minutes, ise, e) in TABLE_4.items():
        r = simulate(FourierLaw(table.row(lam).theta), scenario, lam)
        print(f"| {lam:.2f} | {minutes:.2f} / {r.t_reach_s / 60:.2f} | {ise / 10:.4e} / {r.j_ise:.4e} "
              f"| {e:.4e} / {r.j_e:.4e} |")
    r = simulate(ReferenceLaw(), scenario)
    print("\nTable 2, reference law (35)-(36): paper / ours\n")
    print(f"| J_ISE(ref) (m^2 s) | J_E(ref) (J) |\n|---|---|\n| {J_ISE_REF:.4e} / {r.j_ise:.4e} | {J_E_REF:.4e} / {r.j_e:.4e} |")


if __name__ == "__main__":
    main()
