"""homing-predictions: the battery policy's offline predictions for every row of a coefficient
table (sim_bridge.eval.predictions), written into the table.

    homing-predictions coeffs/table_b8.yaml [--output FILE] [--vehicle dsor]
                       [--executor dask --scheduler ADDRESS] [--accuracy 200]

rewrites the table (schema homing-coefficients/2) with a ``prediction`` block in each
row and a ``predictions`` provenance block at the top. ``--accuracy N`` then flies N
held-out random (distance, current, heading) cases and reports how far the prediction
was from each (median and worst), without writing anything else.
"""

from __future__ import annotations

import argparse
import datetime
import sys

import yaml

from firmware_py.coefficients import (
    SCHEMA_WITH_CURRENT,
    CoefficientFileError,
    load_table,
)
from firmware_py.model.vehicle import PAPER, VehicleFileError, load_vehicle
from sim_bridge.cli.common import OneLineParser, add_executor_arguments
from sim_bridge.eval.executors import make_executor
from sim_bridge.eval.predictions import (
    CURRENT_FRACTIONS,
    DISTANCES_M,
    DT,
    HEADINGS,
    HOLD_FRACTIONS,
    HORIZON_S,
    V_F,
    WAIT_WINDOW_S,
    accuracy,
    accuracy_text,
    predict_row,
    prediction_record,
)
from sim_bridge.table_writer import write_table


def leading_comments(path: str) -> str:
    lines = []
    with open(path, encoding="utf-8") as stream:
        for line in stream:
            if not line.startswith("#"):
                break
            lines.append(line)
    return "".join(lines)



def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="homing-predictions", description=__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("table", help="coefficient file to extend")
    parser.add_argument("--output", help="where to write (default: rewrite the input)")
    parser.add_argument("--arrival-radius", type=float, default=3.0, help="m (default 3)")
    parser.add_argument("--release-radius", type=float, default=6.0, help="hold release radius, m (default 6)")
    parser.add_argument("--headings", type=int, default=HEADINGS, help="initial headings per cell (default 8)")
    parser.add_argument("--distances", default=",".join(f"{d:g}" for d in DISTANCES_M),
                        help="start distances in m (default: %(default)s)")
    parser.add_argument("--currents", default=",".join(f"{f:g}" for f in CURRENT_FRACTIONS),
                        help="current components along and across the line of sight, in v_f; must hold 0 "
                             "(default: %(default)s)")
    parser.add_argument("--horizon", type=float, default=HORIZON_S, help=f"s (default {HORIZON_S:g})")
    parser.add_argument("--vehicle", default=PAPER.name, metavar="NAME|FILE",
                        help=f"vehicle file or packaged vehicle (default: {PAPER.name})")
    parser.add_argument("--accuracy", type=int, default=0, metavar="N",
                        help="instead of computing: check the table's predictions on N held-out cases")
    add_executor_arguments(parser)
    args = parser.parse_args(argv)
    try:
        distances = tuple(float(d) for d in args.distances.split(","))
        fractions = tuple(float(f) for f in args.currents.split(","))
    except ValueError as error:
        parser.exit(2, f"{parser.prog}: error: --distances / --currents: {error}\n")
    if 0.0 not in fractions or list(fractions) != sorted(set(fractions)):
        parser.exit(2, f"{parser.prog}: error: --currents: expected increasing values holding 0, got {args.currents}\n")
    try:
        table = load_table(args.table)
        vehicle = load_vehicle(args.vehicle)
    except (CoefficientFileError, VehicleFileError) as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
    if table.shape.extended:  # the predictions feed the battery policy, which flies the paper's law only
        parser.exit(2, f"{parser.prog}: error: {args.table}: schema: predictions are for tables of the "
                       "paper's law (schemas 1-2); this one's law is extended (schema 3)\n")
    if args.accuracy:
        print(accuracy_text(accuracy(table, vehicle, args.accuracy)))
        return 0
    with open(args.table, encoding="utf-8") as stream:
        document = yaml.safe_load(stream)
    with make_executor(args.executor, args.workers, args.scheduler, args.backend) as executor:
        for raw, row in zip(document["rows"], table.rows):
            prediction = predict_row(row.theta, table.lower, table.upper, executor, args.arrival_radius,
                                     args.release_radius, vehicle, lam=row.lam, distances_m=distances,
                                     fractions=fractions, headings=args.headings, horizon_s=args.horizon)
            raw["prediction"] = prediction_record(prediction)
            print(f"lambda {row.lam:.2f}: reach {prediction.reach_time_s[-1]:.0f} s from "
                  f"{prediction.distances_m[-1]:.0f} m, homing {prediction.homing_power_w:.2f} W, circling "
                  f"{prediction.wait_power_w:.2f} W, hold {prediction.hold_power_w:.2f} W", file=sys.stderr)
        where = executor.describe()
    document["schema"] = SCHEMA_WITH_CURRENT
    document["predictions"] = {
        "method": f"sim_bridge.eval.predictions: MEDUSA 3-DOF model (vehicle {vehicle.name}), Euler dT {DT:g} s, batch "
                  f"evaluator ({where}); worst case over {args.headings} initial headings per cell; distances "
                  f"{', '.join(f'{d:g}' for d in distances)} m; current along and across the line of sight "
                  f"{', '.join(f'{f:g}' for f in fractions)} x v_f ({V_F} m/s); horizon {args.horizon:g} s; "
                  f"hold power over a {WAIT_WINDOW_S:.0f} s window at {', '.join(f'{f:g}' for f in HOLD_FRACTIONS)}"
                  " x v_f",
        "arrival_radius_m": args.arrival_radius, "release_radius_m": args.release_radius,
        "computed": datetime.date.today().isoformat(),
        "command": f"homing-predictions {' '.join(argv if argv is not None else sys.argv[1:])}",
    }
    write_table(args.output or args.table, document, leading_comments(args.table))  # only a table that loads
    return 0


if __name__ == "__main__":
    sys.exit(main())
