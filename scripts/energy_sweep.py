"""Battery-aware choice against fixed sets, over a sweep of starting energies (in-process model).

    python scripts/energy_sweep.py            # markdown tables for the README

Arrival radius 3 m, T_f = 1600 s, hold mode (3 m / 6 m) for the automatic choice
and without it for the fixed sets (the paper's behaviour), then hold for all.
"""

from coeffs import PAPER_TABLE
from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import load_table
from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import Scenario
from sim_bridge.eval.evaluator import simulate

ENERGIES_J = (42_000.0, 44_000.0, 46_000.0, 48_000.0, 52_000.0)


def outcome(result) -> str:
    reach = "not reached" if result.t_reach_s is None else f"{result.t_reach_s / 60:.1f} min"
    if result.battery_exhausted_s is not None:
        return f"{reach}; empty at {result.battery_exhausted_s:.0f} s"
    return f"{reach}; {result.energy_left_j / 1000:.1f} kJ left"


def main() -> None:
    table = load_table(PAPER_TABLE)
    for name, x0 in NAMED_INITIAL_CONDITIONS.items():
        print(f"\nFrom {name} {tuple(round(v, 2) for v in x0[:3])}:\n")
        print("| usable energy | fixed 0.05 | fixed 0.95 | auto + hold |\n|---|---|---|---|")
        for energy in ENERGIES_J:
            scenario = Scenario(x0=x0, battery_energy_j=energy, reach_radius=3.0)
            cells = [outcome(simulate(FourierLaw(table.row(lam).theta), scenario)) for lam in (0.05, 0.95)]
            cells.append(outcome(simulate(AdaptiveFourierLaw(table, "starboard"), scenario, hold=HoldGate(3.0, 6.0))))
            print(f"| {energy / 1000:.0f} kJ | " + " | ".join(cells) + " |")

    print("\nHold mode (3 m / 6 m) against circling, from chi0w over 1600 s, J_E (J):\n")
    print("| current (m/s) | lambda | circling | hold | saved |\n|---|---|---|---|---|")
    for current in ((0.0, 0.0), (0.0, -0.0331), (0.0, -0.0596)):
        for lam in (0.05, 0.50, 0.95):
            law = FourierLaw(table.row(lam).theta)
            scenario = Scenario(current=current, reach_radius=3.0)
            circling, holding = simulate(law, scenario), simulate(law, scenario, hold=HoldGate(3.0, 6.0))
            print(f"| {current[1]:+.4f} along y | {lam:.2f} | {circling.j_e:.0f} | {holding.j_e:.0f} "
                  f"| {circling.j_e - holding.j_e:.0f} ({100 * (1 - holding.j_e / circling.j_e):.1f} %) |")


if __name__ == "__main__":
    main()
