"""homing-eval: one closed-loop run of a homing law on the MEDUSA model, with the paper's costs."""

from __future__ import annotations

import dataclasses
import json
import sys

from firmware_py.coefficients import (
    CoefficientFileError,
    default_table_path,
    load_table,
)
from firmware_py.fence import FenceError
from firmware_py.geo import to_local
from firmware_py.geofence import Geofence
from firmware_py.hold import HoldGate
from firmware_py.model.closed_loop import RouteSetup
from firmware_py.model.rollout import automatic_law
from firmware_py.plan_file import PlanError
from sim_bridge.cli.common import (
    LAWS,
    OneLineParser,
    add_obstacle_arguments,
    add_scenario_arguments,
    law_from_args,
    obstacles_from_args,
    scenario_from_args,
)
from sim_bridge.eval.evaluator import closed_loop, run_closed_loop
from sim_bridge.eval.records import collision_line, result_record
from sim_bridge.mpc.settings import CONFIGURATIONS, configuration
from sim_bridge.values import positive


def build_parser() -> OneLineParser:
    parser = OneLineParser(prog="homing-eval", description=__doc__)
    add_scenario_arguments(parser, laws=(*LAWS, "mpc"))
    mpc = parser.add_argument_group("--law mpc (the paper's MPC, Section 4.3; needs the mpc extra: casadi)")
    mpc.add_argument("--mpc-config", choices=tuple(CONFIGURATIONS), default="best",
                     help="pinned configuration: paper (reference-law seed and cost-to-go) or best (the Fourier "
                          "law's) (default: best)")
    mpc.add_argument("--mpc-window", type=positive, default=None, metavar="S",
                     help="prediction window in s (default: the configuration's, 60)")
    mpc.add_argument("--mpc-sampling", type=positive, default=None, metavar="S",
                     help="one command per this many s, the shooting nodes (default: 1)")
    mpc.add_argument("--mpc-period", type=positive, default=None, metavar="S",
                     help="re-solve period in s: this much of each plan is applied (default: 10)")
    parser.add_argument("--battery-energy", type=positive, default=None, metavar="J",
                        help="usable battery energy at start in J (default: unlimited); when it runs out "
                             "the thruster and the hotel load stop")
    parser.add_argument("--hold-release", type=positive, default=None, metavar="M",
                        help="hold mode: thruster off inside the reach radius, homing again beyond this "
                             "radius in m (default: off, the paper's law keeps circling)")
    add_obstacle_arguments(parser)
    parser.add_argument("--avoid", choices=("on", "off"), default="on",
                        help="with --plan: home along a route round the zones, the controller's own avoidance (on, its "
                             "FTC_OA_EN default), or along the straight line (off) (default: on)")
    parser.add_argument("--oa-margin", type=float, default=None, metavar="M",
                        help="the route's margin from the zones in m (default: the controller's FTC_OA_MARGIN)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def format_table(record: dict) -> str:
    def fmt(value, spec):
        return "n/a" if value is None else format(value, spec)
    t_reach = record["t_reach_s"]
    rows = [
        ("law", record["law"] + ("" if record["lambda"] is None else f" (lambda = {record['lambda']})")),
        ("J_ISE, eq. (20)", f"{record['j_ise']:.5g} m^2 s"),
        ("J_E, eq. (21)", f"{record['j_e']:.5g} J"),
        ("J_ISE(std)", f"{record['j_ise_std']:.4f}"),
        ("J_E(std)", f"{record['j_e_std']:.4f}"),
        ("J_Tot(std)", fmt(record["j_tot_std"], ".4f")),
        (f"time to reach {record['scenario']['reach_radius_m']:g} m",
         "never" if t_reach is None else f"{t_reach:.1f} s ({t_reach / 60:.2f} min)"),
        ("final distance", f"{record['final_distance_m']:.2f} m"),
    ]
    if record["lambda"] == "auto":
        changes = ", ".join(f"{value:g} at {t:.0f} s" for t, value in record["lambda_changes"]) or "none"
        rows.append(("lambda changes", changes))
    mpc = record.get("mpc")
    if mpc is not None:
        rows.append(("MPC", f"{mpc['settings']['name']}: {mpc['decisions']} decisions, {mpc['failed_decisions']} "
                            f"failed ({mpc['failed_solves']} of {mpc['solves']} starts failed)"))
        rows.append(("time per decision", f"median {mpc['decision_time_median_s']:.3f} s, "
                                          f"p95 {mpc['decision_time_p95_s']:.3f} s"))
    if record["energy_left_j"] is not None:
        empty = record["battery_exhausted_s"]
        rows.append(("battery", f"{record['energy_left_j']:.0f} J left" if empty is None
                     else f"ran out at {empty:.1f} s"))
    if "collisions" in record:
        rows.append(("obstacles", collision_line(record)))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def mpc_law_from_args(args, parser: OneLineParser):
    """(MpcLaw, lambda) of the command line. Raises CoefficientFileError / KeyError / ValueError with one line."""
    try:
        from sim_bridge.mpc.law import MpcLaw  # the optional extra
    except ImportError as error:
        parser.error(f"--law mpc needs casadi (pip install '.[mpc]'): {error}")
    if args.lam == "auto":
        raise ValueError("--law mpc takes a lambda in (0, 1), not auto")
    settings = configuration(args.mpc_config, args.mpc_window, args.mpc_sampling, args.mpc_period)
    table = load_table(args.coeffs or default_table_path())
    fourier = None
    if settings.base_law == "fourier" or "fourier" in settings.seeds:
        fourier = table.law(args.lam, failed_side=args.failed_side)
    return MpcLaw(settings, args.lam, args.failed_side, fourier, table.lower, table.upper), args.lam


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    obstacles = None
    try:
        scenario = dataclasses.replace(scenario_from_args(args), battery_energy_j=args.battery_energy)
        law, lam = mpc_law_from_args(args, parser) if args.law == "mpc" else law_from_args(args)
        hold = None if args.hold_release is None else HoldGate(scenario.reach_radius, args.hold_release)
        if lam == "auto":  # as the service flies it: with rollouts in this scenario's vehicle
            law = automatic_law(law.table, scenario, hold)
        if args.law == "mpc":
            law.check(scenario)
        obstacles = obstacles_from_args(args, args.origin)
        if obstacles is not None:  # the service's own check: the zones, the recovery point and rally points
            Geofence(obstacles.origin).check(obstacles.plan, scenario.target)
    except KeyError as error:  # lambda not in the table: the message lists what it has
        parser.error(error.args[0])
    except FenceError as error:  # the fence refused as the service refuses it (a ValueError, said first)
        parser.error(f"{obstacles.source}: fence refused: {error}" if obstacles is not None else str(error))
    except (CoefficientFileError, PlanError, ValueError) as error:
        parser.error(str(error))
    auto = lam == "auto"
    judge = None if obstacles is None else obstacles.judge()
    route = None
    if obstacles is not None and args.avoid == "on":
        rally = tuple(to_local(p.lat_deg, p.lon_deg, obstacles.origin) for p in obstacles.plan.rally)
        margin = () if args.oa_margin is None else (("FTC_OA_MARGIN", args.oa_margin),)
        route = RouteSetup(obstacles.fence, judge.index, rally, margin)
    loop = closed_loop(law, scenario, hold=hold, route=route)
    result = run_closed_loop(loop, scenario, None if auto else lam, judge)
    record = result_record(result.summary(), scenario, args.law, lam)
    if judge is not None:
        record.update(judge.record())
    if route is not None:
        avoidance = loop.avoidance
        record["avoidance"] = {"replans": 0 if avoidance is None else avoidance.replans,
                               "work": 0 if avoidance is None else avoidance.work,
                               "said": [[t, severity, text] for t, severity, text in loop.said],
                               "pickup": None if loop.pickup is None or loop.pickup.point is None
                               else list(loop.pickup.point)}
    if auto:
        record["lambda_final"] = law.lam
        record["lambda_changes"] = [[t, value] for t, value in law.changes]
    if args.law == "mpc":
        record["mpc"] = {"settings": law.settings.record(), **law.stats.summary()}
    print(json.dumps(record) if args.json else format_table(record))
    return 0


if __name__ == "__main__":
    sys.exit(main())
