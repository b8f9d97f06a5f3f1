"""Offline energy and time predictions for every row of a coefficient table.

For each coefficient set: the worst-case time to reach the arrival radius as a
function of the starting distance (over a ring of initial headings), the mean
electrical power while homing, and the mean power while waiting at the point,
with the law circling and in hold mode. The service's battery policy
(firmware_py.policy) reads these; it never runs the plant.

    python -m sim_bridge.predictions coeffs/table_b8.yaml [--output FILE]

rewrites the table with a ``prediction`` block in each row and a
``predictions`` provenance block at the top.
"""

from __future__ import annotations

import argparse
import datetime
import math
import sys

import yaml

from firmware_py.coefficients import CoefficientFileError, load_table
from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.policy import SetPrediction
from sim_bridge.evaluator import simulate
from sim_bridge.plant import Scenario
from sim_bridge.table_writer import write_table
from sim_bridge.vehicle import PAPER, Vehicle, VehicleFileError, load_vehicle

DISTANCES_M = (25.0, 50.0, 100.0, 150.0)
HEADINGS = 8
WAIT_WINDOW_S = 600.0


def predict_row(theta, lower, upper, arrival_radius_m=3.0, release_radius_m=6.0, distances_m=DISTANCES_M,
                headings=HEADINGS, dt=0.1, lam=0.0, vehicle: Vehicle = PAPER) -> SetPrediction:
    """Worst-case reach time per distance, mean homing and waiting powers (W)."""
    law = FourierLaw(tuple(theta), lower, upper)
    reach_times, homing_energy, homing_time, wait_power, hold_power = [], 0.0, 0.0, [], []
    for d in distances_m:
        worst = 0.0
        for k in range(headings):
            psi = 2.0 * math.pi * k / headings
            # rotational invariance: the start on the x axis at distance d covers the ring
            horizon = 60.0 + 15.0 * d + WAIT_WINDOW_S
            scenario = Scenario.for_vehicle(vehicle, x0=(d, 0.0, psi, 0.0, 0.0, 0.0), duration=horizon, dt=dt,
                                            reach_radius=arrival_radius_m)
            run = simulate(law, scenario, record=True)
            if run.t_reach_s is None:
                raise RuntimeError(f"lambda {lam:g}: does not reach {arrival_radius_m} m from {d} m, "
                                   f"heading {psi:.2f} rad within {horizon:.0f} s")
            i_reach = int(round(run.t_reach_s / dt))
            powers = [sample.power_w for sample in run.trajectory]
            worst = max(worst, run.t_reach_s)
            homing_energy += sum(powers[:i_reach]) * dt
            homing_time += i_reach * dt
            window = int(WAIT_WINDOW_S / dt)
            wait_power.append(sum(powers[i_reach:i_reach + window]) / window)
            # waiting in hold mode from the state where it arrived
            arrived = run.trajectory[i_reach].state
            hold_run = simulate(law, Scenario.for_vehicle(vehicle, x0=arrived, duration=WAIT_WINDOW_S, dt=dt,
                                                          reach_radius=arrival_radius_m),
                                hold=HoldGate(arrival_radius_m, release_radius_m))
            hold_power.append(hold_run.j_e / (WAIT_WINDOW_S + dt))
        reach_times.append(worst)
    return SetPrediction(
        lam=lam, distances_m=(arrival_radius_m, *distances_m), reach_time_s=(0.0, *reach_times),
        homing_power_w=homing_energy / homing_time, wait_power_w=max(wait_power), hold_power_w=max(hold_power))


def prediction_record(p: SetPrediction) -> dict:
    return {"distances_m": [round(d, 3) for d in p.distances_m], "reach_time_s": [round(t, 1) for t in p.reach_time_s],
            "homing_power_w": round(p.homing_power_w, 4), "wait_power_w": round(p.wait_power_w, 4),
            "hold_power_w": round(p.hold_power_w, 4)}


def leading_comments(path: str) -> str:
    lines = []
    with open(path, encoding="utf-8") as stream:
        for line in stream:
            if not line.startswith("#"):
                break
            lines.append(line)
    return "".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim_bridge.predictions", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("table", help="coefficient file to extend")
    parser.add_argument("--output", help="where to write (default: rewrite the input)")
    parser.add_argument("--arrival-radius", type=float, default=3.0, help="m (default 3)")
    parser.add_argument("--release-radius", type=float, default=6.0, help="hold release radius, m (default 6)")
    parser.add_argument("--distances", default=",".join(f"{d:g}" for d in DISTANCES_M),
                        help="starting distances in m (default: %(default)s)")
    parser.add_argument("--headings", type=int, default=HEADINGS, help="initial headings per distance (default 8)")
    parser.add_argument("--vehicle", default=PAPER.name, metavar="NAME|FILE",
                        help=f"vehicle file or packaged vehicle (default: {PAPER.name})")
    args = parser.parse_args(argv)
    distances = tuple(float(d) for d in args.distances.split(","))
    try:
        table = load_table(args.table)
        vehicle = load_vehicle(args.vehicle)
    except (CoefficientFileError, VehicleFileError) as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
    with open(args.table, encoding="utf-8") as stream:
        document = yaml.safe_load(stream)
    for raw, row in zip(document["rows"], table.rows):
        prediction = predict_row(row.theta, table.lower, table.upper, args.arrival_radius, args.release_radius,
                                 distances, args.headings, lam=row.lam, vehicle=vehicle)
        raw["prediction"] = prediction_record(prediction)
        print(f"lambda {row.lam:.2f}: reach {prediction.reach_time_s[-1]:.0f} s from {prediction.distances_m[-1]:.0f} m, "
              f"homing {prediction.homing_power_w:.2f} W, circling {prediction.wait_power_w:.2f} W, "
              f"hold {prediction.hold_power_w:.2f} W", file=sys.stderr)
    document["predictions"] = {
        "method": f"sim_bridge.predictions: MEDUSA 3-DOF model (vehicle {vehicle.name}), Euler dT 0.1 s, "
                  f"{args.headings} initial headings per "
                  "distance (worst case), mean powers over the homing runs and a "
                  f"{WAIT_WINDOW_S:.0f} s waiting window",
        "arrival_radius_m": args.arrival_radius, "release_radius_m": args.release_radius,
        "computed": datetime.date.today().isoformat(),
        "command": f"python -m sim_bridge.predictions {args.table}"
                   + ("" if vehicle.name == PAPER.name else f" --vehicle {args.vehicle}"),
    }
    write_table(args.output or args.table, document, leading_comments(args.table))  # only a table that loads
    return 0


if __name__ == "__main__":
    sys.exit(main())
