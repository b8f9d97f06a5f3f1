"""The paper's Table 6 (DSOR-ISR's simulator) beside our 3-DOF model with the `paper` and the
`dsor` vehicles, and what each modelled effect does to the gap (probes: one parameter of the
`dsor` vehicle changed at a time; nothing here is fitted).

    python scripts/table6.py            # the table and the probes, markdown
    python scripts/table6.py --radius 3 # times to another radius

Time is the first time within the radius (1.5 m by default, as the paper's Table 4); energy is
J_E over the paper's 1600 s. A cell that never reaches the radius is "never" and is left out
of the mean errors (their count is given).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw, ReferenceLaw
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS, TABLE_6
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import ActuatorParams, Vehicle, load_vehicle
from sim_bridge.eval.evaluator import simulate

LAWS = ("reference", 0.05, 0.50, 0.95)


def cells(vehicle: Vehicle, radius: float, integrator: str = "euler") -> dict:
    """(start, law) -> (time in min or None, J_E in J)."""
    table = load_table(default_table_path())
    out = {}
    for start in TABLE_6:
        for law_name in LAWS:
            law = ReferenceLaw() if law_name == "reference" else FourierLaw(table.row(law_name).theta)
            scenario = Scenario.for_vehicle(vehicle, x0=NAMED_INITIAL_CONDITIONS[start], reach_radius=radius,
                                            integrator=integrator)
            result = simulate(law, scenario)
            out[start, law_name] = (None if result.t_reach_s is None else result.t_reach_s / 60.0, result.j_e)
    return out


def errors(ours: dict) -> tuple[list[float], list[float], int]:
    """(relative time errors, relative energy errors, cells that never arrive) against Table 6."""
    times = [t / TABLE_6[s][law][0] - 1.0 for (s, law), (t, _) in ours.items() if t is not None]
    energies = [e / TABLE_6[s][law][1] - 1.0 for (s, law), (_, e) in ours.items()]
    return times, energies, sum(t is None for t, _ in ours.values())


def mean_text(values: list[float]) -> str:
    """Signed mean and mean magnitude, in %."""
    if not values:
        return "-"
    return f"{statistics.mean(values) * 100:+.1f} % ({statistics.mean(abs(v) for v in values) * 100:.1f} %)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--radius", type=float, default=1.5, help="arrival radius for the time, m (default 1.5)")
    args = parser.parse_args(argv)
    paper, dsor = load_vehicle("paper"), load_vehicle("dsor")
    ours = {"paper": cells(paper, args.radius), "dsor": cells(dsor, args.radius)}

    def minutes(t):
        return "never" if t is None else f"{t:.2f}"

    print(f"Table 6, time to {args.radius:g} m (min) and energy over 1600 s (J): paper / ours with the `paper` vehicle "
          "/ ours with the `dsor` vehicle\n")
    print("| start | law | time: Table 6 / paper vehicle / dsor vehicle | energy: Table 6 / paper vehicle / dsor vehicle |")
    print("|---|---|---|---|")
    for start in TABLE_6:
        for law in LAWS:
            t6, e6 = TABLE_6[start][law]
            (tp, ep), (td, ed) = ours["paper"][start, law], ours["dsor"][start, law]
            name = "reference" if law == "reference" else f"λ = {law:.2f}"
            print(f"| {start} | {name} | {t6:.2f} / {minutes(tp)} / {minutes(td)} | {e6:.4e} / {ep:.4e} / {ed:.4e} |")
    print("\nMean error against Table 6, signed (and of the magnitudes); cells that never arrive are left out "
          "of the time:\n")
    print("| vehicle | time | energy | cells that never arrive |")
    print("|---|---|---|---|")
    probes = {
        "paper": paper,
        "dsor": dsor,
        "dsor, the paper's lever arm L = 0.25 m": dataclasses.replace(
            dsor, params=dataclasses.replace(dsor.params, L=0.25)),
        "dsor, no dead zone": dataclasses.replace(dsor, actuator=dataclasses.replace(dsor.actuator, dead_zone=0.0)),
        "dsor, ideal thrusters (no lag, delay, dead zone)": dataclasses.replace(dsor, actuator=ActuatorParams()),
        "dsor, the paper's masses 37 / 47 kg": dataclasses.replace(
            dsor, params=dataclasses.replace(dsor.params, m_u=37.0, m_v=47.0)),
        "dsor, the paper's damping": dataclasses.replace(dsor, params=dataclasses.replace(
            dsor.params, X_u=paper.params.X_u, X_uu=paper.params.X_uu, Y_vv=paper.params.Y_vv)),
    }
    for label, vehicle in probes.items():
        result = ours.get(label) or cells(vehicle, args.radius)
        times, energies, never = errors(result)
        print(f"| {label} | {mean_text(times)} | {mean_text(energies)} | {never} of {len(result)} |")
    rk4 = cells(dsor, args.radius, "rk4")
    times, energies, never = errors(rk4)
    print(f"| dsor, RK4 with 4 substeps (instead of Euler at dT) | {mean_text(times)} | {mean_text(energies)} "
          f"| {never} of {len(rk4)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
