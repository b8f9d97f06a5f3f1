"""homing-envelope: what a coefficient table can do in a current, for a vehicle
(sim_bridge.eval.envelope): the worst case over the initial headings of the time and the energy
to reach the arrival radius, per set, start distance, current speed and direction; printed as a
table, drawn as a polar plot, and optionally written as JSON.

    homing-envelope [--coeffs FILE] [--vehicle dsor] [--lambdas 0.05,0.5,0.95]
                    [--distances 50,100] [--currents 0.5,0.9] [--directions 16]
                    [--plot envelope.png] [--json envelope.json] [--executor dask ...]
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from firmware_py.coefficients import (
    CoefficientFileError,
    default_table_path,
    load_table,
)
from firmware_py.model.vehicle import PAPER, VehicleFileError, load_vehicle
from sim_bridge.cli.common import OneLineParser, add_executor_arguments
from sim_bridge.eval.envelope import (
    DEFAULT_DIRECTIONS,
    DEFAULT_DISTANCES_M,
    DEFAULT_FRACTIONS,
    DEFAULT_HORIZON_S,
    DEFAULT_LAMBDAS,
    envelope,
    plot,
    table_text,
)
from sim_bridge.eval.executors import make_executor
from sim_bridge.eval.predictions import V_F


def _floats(text: str, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{what}: expected positive numbers, got {text!r}")
    return values


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="homing-envelope", description=__doc__.splitlines()[0])
    parser.add_argument("--coeffs", default=str(default_table_path()), help="coefficient table (default: B.8)")
    parser.add_argument("--vehicle", default=PAPER.name, metavar="NAME|FILE", help="vehicle (default: paper)")
    parser.add_argument("--lambdas", type=lambda t: _floats(t, "--lambdas"), default=DEFAULT_LAMBDAS,
                        help="the table's rows to show (default: 0.05,0.5,0.95)")
    parser.add_argument("--distances", type=lambda t: _floats(t, "--distances"), default=DEFAULT_DISTANCES_M,
                        help="start distances in m (default: 50,100)")
    parser.add_argument("--currents", type=lambda t: _floats(t, "--currents"), default=DEFAULT_FRACTIONS,
                        help=f"current speeds in v_f = {V_F} m/s, besides still water (default: 0.5,0.9)")
    parser.add_argument("--directions", type=int, default=DEFAULT_DIRECTIONS, help="current directions (default 16)")
    parser.add_argument("--headings", type=int, default=8, help="initial headings per cell, worst case (default 8)")
    parser.add_argument("--horizon", type=float, default=DEFAULT_HORIZON_S, help="s (default 12000)")
    parser.add_argument("--arrival-radius", type=float, default=3.0, help="m (default 3)")
    parser.add_argument("--plot", default="envelope.png", help="polar plot file, from the largest distance "
                                                               "('none': no plot; default envelope.png)")
    parser.add_argument("--json", default=None, metavar="FILE", help="write every cell here")
    add_executor_arguments(parser)
    args = parser.parse_args(argv)
    if args.directions < 1 or args.headings < 1:
        parser.error("--directions and --headings must be >= 1")
    try:
        table = load_table(args.coeffs)
        vehicle = load_vehicle(args.vehicle)
        for lam in args.lambdas:
            table.row(lam)
    except (CoefficientFileError, VehicleFileError) as error:
        parser.error(str(error))
    except KeyError as error:
        parser.error(error.args[0])
    with make_executor(args.executor, args.workers, args.scheduler, args.backend) as executor:
        result = envelope(table, vehicle, args.lambdas, args.distances, args.currents, args.directions,
                          args.headings, args.horizon, args.arrival_radius, executor)
        where = executor.describe()
    result["provenance"] = {"table": args.coeffs, "vehicle": vehicle.name, "executor": where,
                            "arrival_radius_m": args.arrival_radius, "headings": args.headings,
                            "horizon_s": args.horizon, "v_f_mps": V_F}
    print(f"homing-envelope: {args.coeffs}, vehicle {vehicle.name}, arrival radius {args.arrival_radius:g} m, "
          f"worst of {args.headings} headings, {where}")
    print()
    print(table_text(result, args.lambdas, args.distances, args.currents, args.directions))
    if args.plot != "none":
        drawn = plot(result, args.plot, args.lambdas, max(args.distances), args.currents, args.directions,
                     f"{vehicle.name}, from {max(args.distances):g} m; current direction relative to the "
                     "line of sight (0 = towards the point)")
        print(f"plot: {drawn}" if drawn else "plot: none (matplotlib is not installed)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as stream:
            json.dump(result, stream, indent=1)
            stream.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
