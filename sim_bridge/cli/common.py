"""What the command lines share: the one-line error parser, the scenario options of homing-eval and
homing-sitl (same names, same meanings), the obstacles (--plan), the plant and execution options."""

from __future__ import annotations

import argparse
import re

from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import (
    CoefficientFileError,
    default_table_path,
    load_table,
)
from firmware_py.fence import FenceError, validate_fence
from firmware_py.geo import DEFAULT_ORIGIN, Origin
from firmware_py.geofence import MAX_FENCE_ITEMS
from firmware_py.law import ReferenceLaw
from firmware_py.model.paper import NAMED_INITIAL_CONDITIONS
from firmware_py.model.plant import INTEGRATORS, Scenario
from firmware_py.model.vehicle import DEFAULT_VEHICLE, load_vehicle, packaged_vehicles
from firmware_py.plan_file import load_plan
from firmware_py.side import SIDE_LABELS, Side
from sim_bridge.values import (
    current_variation,
    initial_state,
    lambda_choice,
    origin,
    pair,
    positive,
    positive_int,
    side_option,
)
from sim_bridge.world.obstacles import Obstacles, obstacles_of

LAWS = ("fourier", "reference")


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit status 2, and
    negative coordinate lists (``--x0 -86,-19,1.57``) are values, not options."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_scenario_arguments(parser: argparse.ArgumentParser, x0_required: bool = True,
                           laws: tuple[str, ...] = LAWS) -> None:
    """The scenario options of homing-eval (also used by homing-sitl, which flies ``LAWS`` only)."""
    names = ", ".join(NAMED_INITIAL_CONDITIONS)
    parser.add_argument("--law", choices=laws, default="fourier", help="control law (default: fourier)")
    parser.add_argument("--lambda", dest="lam", type=lambda_choice, default=0.5,
                        help="row of the coefficient table, or 'auto': chosen from the battery by the "
                             "service's policy (default: 0.5)")
    parser.add_argument("--coeffs", default=None, help="coefficient file (default: the paper's Table B.8)")
    parser.add_argument("--x0", type=initial_state, required=x0_required,
                        default=None if x0_required else NAMED_INITIAL_CONDITIONS["chi0w"],
                        help=f"initial state X,Y,PSI[,U,V,R] in m, rad, m/s, rad/s, or one of: {names}")
    add_plant_arguments(parser)
    parser.add_argument("--current-variation", type=current_variation, default=None,
                        metavar="SIGMA_MPS,SIGMA_DEG,TAU_S[,SEED]",
                        help="slow random variation of the current about --current: Gauss-Markov magnitude "
                             "(sigma in m/s) and direction (sigma in deg), correlation time in s, seed (default 0); "
                             "default: constant")


def add_plant_arguments(parser: argparse.ArgumentParser, reach_radius: bool = True) -> None:
    """The plant and horizon options of homing-eval: --target, --duration, --dt,
    --current, --failed-side, --reach-radius (unless ``reach_radius=False``) and
    --integrator (also used by homing-design, which has its own --arrival-radius)."""
    parser.add_argument("--target", type=pair, default=(0.0, 0.0),
                        help="recovery point X,Y in m, local NED (default: 0,0)")
    parser.add_argument("--duration", type=positive, default=1600.0,
                        help="horizon T_f in s (default: 1600)")
    parser.add_argument("--dt", type=positive, default=0.1, help="control period in s (default: 0.1)")
    parser.add_argument("--current", type=pair, default=(0.0, 0.0),
                        help="constant current VX,VY in m/s, inertial north/east (default: 0,0)")
    parser.add_argument("--failed-side", type=side_option, default=Side.STARBOARD,
                        metavar="{" + ",".join(SIDE_LABELS) + "}",
                        help="the thruster that failed (default: starboard)")
    if reach_radius:
        parser.add_argument("--reach-radius", type=positive, default=1.5,
                            help="radius in m for the time to reach (default: 1.5)")
    parser.add_argument("--integrator", choices=INTEGRATORS, default="euler",
                        help="euler (the paper's scheme) or rk4 (4 substeps) (default: euler)")
    parser.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME|FILE",
                        help=f"vehicle file, or a packaged vehicle: {', '.join(packaged_vehicles())} "
                             f"(default: {DEFAULT_VEHICLE}, the paper's Table 2 with ideal thrusters)")


def add_obstacle_arguments(parser: argparse.ArgumentParser) -> None:
    """--plan FILE: the obstacles (a QGroundControl .plan's fence and rally points); a homing-sitl
    scenario file's ``obstacles`` mapping arrives as the ``obstacles`` default (a --plan wins).
    --origin: the local frame's origin the plan is placed in."""
    parser.add_argument("--plan", default=None, metavar="FILE",
                        help="a QGroundControl .plan file: its fence (keep-out and keep-in zones) is the sea's "
                             "obstacles, judged at every step (collisions, min_clearance_m), and the controller's "
                             "fence (default: open water)")
    parser.add_argument("--origin", type=origin, default=DEFAULT_ORIGIN, metavar="LAT,LON[,ALT]",
                        help="the geodetic origin of the local frame (x north, y east in m), where a .plan's "
                             "zones are placed and, in homing-sitl, the spawned controller's origin "
                             f"(default: {DEFAULT_ORIGIN.lat_deg:g},{DEFAULT_ORIGIN.lon_deg:g})")
    parser.set_defaults(obstacles=None)


def obstacles_from_args(args: argparse.Namespace, origin: Origin) -> Obstacles | None:
    """The obstacles of --plan (else a scenario file's ``obstacles``) in ``origin``'s local frame, or
    None in open water; PlanError / FenceError (ValueErrors, one line naming the file) if unusable."""
    if args.plan is not None:
        plan, source = load_plan(args.plan), str(args.plan)
    elif args.obstacles is not None:
        plan, source = args.obstacles, "the scenario's obstacles"
    else:
        return None
    obstacles = obstacles_of(plan, origin, source)
    fence = obstacles.fence
    items = len(fence.circles) + sum(len(p.vertices) for p in fence.polygons)
    if items > MAX_FENCE_ITEMS:  # counted first: the check below is quadratic in a polygon's vertices
        raise FenceError(f"{source}: {items} fence items (polygon vertices and circles), more than the "
                         f"controller takes ({MAX_FENCE_ITEMS})", "NO_SPACE")
    try:
        validate_fence(obstacles.fence)  # what the plant's judge (firmware_py.fence.FenceIndex) accepts
    except FenceError as error:
        raise FenceError(f"{source}: {error}", error.result) from None
    return obstacles


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario of the command line; VehicleFileError / ValueError (one line) if it is not valid."""
    return Scenario.for_vehicle(load_vehicle(args.vehicle), x0=tuple(args.x0), target=args.target,
                                duration=args.duration, dt=args.dt, current=args.current,
                                current_variation=getattr(args, "current_variation", None),
                                failed_side=args.failed_side, reach_radius=args.reach_radius,
                                integrator=args.integrator)


def law_from_args(args: argparse.Namespace):
    """(law, lambda or None or 'auto'). Raises CoefficientFileError / KeyError / ValueError with one line."""
    if args.law == "reference":
        return ReferenceLaw(failed_side=args.failed_side), None
    table = load_table(args.coeffs or default_table_path())
    if args.lam == "auto":
        return AdaptiveFourierLaw(table, args.failed_side), "auto"
    return table.law(args.lam, failed_side=args.failed_side), table.row(args.lam).lam


__all__ = ["add_scenario_arguments", "add_plant_arguments", "scenario_from_args", "law_from_args", "CoefficientFileError"]


def add_executor_arguments(parser) -> None:
    """--executor, --workers, --scheduler, --backend: where the batch evaluations run (homing-design,
    the predictions, homing-envelope)."""
    from sim_bridge.eval.executors import (
        EXECUTORS,  # numpy's: not for homing-eval and homing-sitl, which need none
    )

    x = parser.add_argument_group("execution")
    x.add_argument("--executor", choices=EXECUTORS, default="local", help="(default local)")
    x.add_argument("--workers", type=positive_int, default=None,
                   help="local: processes (default 1: in-process, numba threads on every core); "
                        "dask: LocalCluster workers")
    x.add_argument("--scheduler", default=None, help="Dask scheduler address (implies --executor dask)")
    x.add_argument("--backend", choices=("auto", "numba", "numpy"), default="auto", help="(default auto)")
