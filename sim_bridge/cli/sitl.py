"""homing-sitl's command line: options (with a scenario file's values as
defaults), the run, the summary or JSON, exit codes."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shlex
import faulthandler
import signal
import sys

from firmware_py.coefficients import CoefficientFileError
from firmware_py.fence import FenceError
from firmware_py.hold import HoldGate
from firmware_py.model.battery import DEFAULT_USABLE_ENERGY_J
from firmware_py.model.rollout import automatic_law
from firmware_py.plan_file import PlanError
from sim_bridge.cli.common import (
    OneLineParser,
    add_obstacle_arguments,
    add_scenario_arguments,
    law_from_args,
    obstacles_from_args,
    scenario_from_args,
)
from sim_bridge.eval.evaluator import simulate
from sim_bridge.sitl.gcs_client import SetupError
from sim_bridge.sitl.mavlink_io import parse_url
from sim_bridge.sitl.report import format_summary
from sim_bridge.sitl.run import (
    DEFAULT_COMMAND_TIMEOUT_S,
    DEFAULT_GCS_FORWARD,
    DEFAULT_PLANT_URL,
    DEFAULT_REPLY_TIMEOUT_S,
    DEFAULT_STARTUP_TIMEOUT_S,
    Options,
    SitlRun,
)
from sim_bridge.sitl.scenarios import (
    ScenarioFileError,
    integer,
    probability,
    resolve_scenario,
    scenario_name,
    window,
)
from sim_bridge.values import non_negative, positive
from sim_bridge.world.sensors import SENSOR_PRESETS, sensor_spec


def sensor_preset(text: str):
    """A sensor preset's name (sim_bridge.world.sensors.SENSOR_PRESETS)."""
    try:
        return sensor_spec(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


#: Parameters homing-sitl sets from its own options (--param may not set them).
MANAGED_PARAMS = {"FTC_LAMBDA": "--lambda", "FTC_FAIL_SIDE": "--failed-side", "FTC_HOME_X": "--target",
                  "FTC_HOME_Y": "--target", "FTC_ARRIVE_R": "--reach-radius", "FTC_TF": "--duration",
                  "FTC_BATT_J": "--battery-energy", "FTC_HOLD_REL": "--hold-release", "FTC_HOLD_EN": "--hold-release",
                  "FTC_RATE_HZ": "the controller's config"}


def controller_param(text: str) -> tuple[str, float]:
    """NAME=VALUE for --param: a controller parameter (firmware_py.service.param_registry) and a valid value."""
    from firmware_py.service.param_registry import registry

    name, sep, value_text = text.partition("=")
    defs = {d.name: d for d in registry()}
    if not sep or name not in defs:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE with a controller parameter name, got {text!r}")
    if name in MANAGED_PARAMS:
        raise argparse.ArgumentTypeError(f"{name} is set from {MANAGED_PARAMS[name]}")
    try:
        value = float(value_text)
    except ValueError:
        value = value_text
    problem = defs[name].check(value)
    if problem:
        raise argparse.ArgumentTypeError(f"{name}: {problem}")
    return name, value


def param_at(text: str) -> tuple[float, str, float]:
    """T:NAME=VALUE for --param-at: a controller parameter set at T s of simulated time."""
    when, sep, assignment = text.partition(":")
    try:
        t = float(when)
    except ValueError:
        t = math.nan
    if not sep or not (math.isfinite(t) and t >= 0):
        raise argparse.ArgumentTypeError(f"expected T:NAME=VALUE with T in s (>= 0), got {text!r}")
    name, value = controller_param(assignment)
    return t, name, value


def clock_jump(text: str) -> tuple[float, float, float]:
    """AT,AHEAD,FOR in s for --clock-jump."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) and v >= 0 for v in values) or values[1] <= 0 or values[2] <= 0:
        raise argparse.ArgumentTypeError(f"expected AT,AHEAD,FOR (s; AHEAD and FOR > 0), got {text!r}")
    return values[0], values[1], values[2]


def kill_window(text: str) -> tuple[float, float]:
    """AT[,DOWN] in s (DOWN default 2) for --kill-controller."""
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) not in (1, 2) or not all(math.isfinite(v) and v >= 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected AT[,DOWN] (s, >= 0), got {text!r}")
    return values[0], values[1] if len(values) == 2 else 2.0


def build_parser() -> OneLineParser:
    parser = OneLineParser(prog="homing-sitl",
                           description="homing-sitl: the MEDUSA plant as a MAVLink endpoint for the real "
                                       "homing-controller.",
                           epilog="Scenario options have the names and meanings of homing-eval's.")
    parser.add_argument("--scenario", metavar="FILE|NAME", default=None,
                        help="a scenario YAML file, or a named scenario: chi0w, A, B, C (the paper's initial "
                             "conditions, recovery point at 0,0); options given here win over the file")
    add_scenario_arguments(parser, x0_required=False)
    add_obstacle_arguments(parser)
    link = parser.add_argument_group("links")
    link.add_argument("--plant", default=DEFAULT_PLANT_URL, metavar="URL",
                      help=f"the controller's plant link (default: {DEFAULT_PLANT_URL}; ignored with "
                           "--spawn-controller, which picks a free port)")
    link.add_argument("--gcs", default=None, metavar="URL",
                      help="a udpin: URL where the controller's GCS link sends to: the bridge then sets the "
                           "parameters and arms it, as a ground station would (default: a free port with "
                           "--spawn-controller, none otherwise)")
    link.add_argument("--gcs-forward", default=None, metavar="URL|off",
                      help="relay the controller's GCS traffic both ways to this URL, for QGroundControl, MAVProxy "
                           f"or MAVSDK (default with --realtime: {DEFAULT_GCS_FORWARD}, where they listen; none in "
                           "lockstep; 'off': none)")
    link.add_argument("--spawn-controller", action="store_true",
                      help="start homing-controller as a child process on free loopback ports and stop it at the end")
    link.add_argument("--controller-cmd", default=None, metavar="CMD",
                      help="the command that starts the controller (default: this Python's -m firmware_py)")
    link.add_argument("--sysid", type=integer, default=1, help="the vehicle's MAVLink system id (default: 1)")
    link.add_argument("--no-configure", action="store_true",
                      help="with --gcs: only watch; do not set parameters nor arm")
    timing = parser.add_argument_group("timing")
    timing.add_argument("--realtime", action="store_true",
                        help="run on the plant's own clock instead of lockstep")
    timing.add_argument("--speed", type=positive, default=None, metavar="K",
                        help="with --realtime: K times wall-clock (default: 1)")
    timing.add_argument("--reply-timeout", type=positive, default=DEFAULT_REPLY_TIMEOUT_S, metavar="S",
                        help=f"lockstep: wall-clock wait for a reply (default: {DEFAULT_REPLY_TIMEOUT_S:g} s)")
    timing.add_argument("--command-timeout", type=positive, default=DEFAULT_COMMAND_TIMEOUT_S, metavar="S",
                        help="the thruster driver's watchdog: thrust 0 when no command came for S s of "
                             f"simulated time (default: {DEFAULT_COMMAND_TIMEOUT_S:g})")
    timing.add_argument("--startup-timeout", type=positive, default=DEFAULT_STARTUP_TIMEOUT_S, metavar="S",
                        help=f"wall-clock wait for the controller to be up and armed (default: "
                             f"{DEFAULT_STARTUP_TIMEOUT_S:g} s)")
    plant = parser.add_argument_group("plant and link impairments")
    plant.add_argument("--battery-energy", type=positive, default=DEFAULT_USABLE_ENERGY_J, metavar="J",
                       help=f"usable battery energy at start in J (default: {DEFAULT_USABLE_ENERGY_J:.0f})")
    plant.add_argument("--hold-release", type=positive, default=None, metavar="M",
                       help="hold mode, as homing-eval's: thruster off inside the reach radius, homing again "
                            "beyond M m (sets FTC_HOLD_EN, FTC_HOLD_REL; default: off, the law keeps circling)")
    plant.add_argument("--sensors", type=sensor_preset, default=SENSOR_PRESETS["ideal"], metavar="PRESET",
                       help="the navigation sensors: " + ", ".join(SENSOR_PRESETS) + " (default: ideal, the "
                            "truth at every step; a scenario file can give the settings one by one)")
    plant.add_argument("--nav-noise", type=non_negative, default=0.0, metavar="SIGMA_M",
                       help="white Gaussian noise on each position fix's x and y, 1-sigma in m (default: the "
                            "sensors'; with ideal sensors a fix comes at every step)")
    plant.add_argument("--nav-dropout", type=window, default=None, metavar="START,DURATION",
                       help="no ODOMETRY during this window of simulated time, in s")
    plant.add_argument("--loss-up", type=probability, default=0.0, metavar="P",
                       help="probability that a plant -> controller ODOMETRY is lost (default: 0)")
    plant.add_argument("--loss-down", type=probability, default=0.0, metavar="P",
                       help="probability that a controller -> plant HIL_ACTUATOR_CONTROLS is lost (default: 0)")
    plant.add_argument("--delay", type=non_negative, default=0.0, metavar="S",
                       help="one-way delay in each direction, s of simulated time, rounded to whole steps")
    plant.add_argument("--clock-jump", type=clock_jump, default=None, metavar="AT,AHEAD,FOR",
                       help="the navigation's time_usec jumps AHEAD s ahead at AT s of simulated time for FOR s, "
                            "then back (a source clock glitch)")
    plant.add_argument("--seed", type=integer, default=0, help="seed of the noise and the losses (default: 0)")
    link.add_argument("--param", type=controller_param, action="append", default=[], metavar="NAME=VALUE",
                      help="set this controller parameter over the GCS link before arming (repeatable; e.g. "
                           "FTC_NAV_PROP=0, FTC_FIX_LAT=1)")
    link.add_argument("--param-at", type=param_at, action="append", default=[], metavar="T:NAME=VALUE",
                      help="set this controller parameter over the GCS link at T s of simulated time, as an "
                           "operator would mid-mission (repeatable)")
    faults = parser.add_argument_group("faults (with --spawn-controller)")
    faults.add_argument("--kill-controller", type=kill_window, default=None, metavar="AT[,DOWN]",
                        help="SIGKILL the controller at AT s of simulated time and start it again DOWN s later "
                             "(default 2; it resumes armed from its state file, as under systemd)")
    faults.add_argument("--gcs-loss", type=non_negative, default=None, metavar="AT",
                        help="the ground station goes away at AT s of simulated time (socket closed; no disarm)")
    out = parser.add_argument_group("output")
    out.add_argument("--run-dir", default=None, metavar="DIR",
                     help="the run folder (default: ./runs/<timestamp>-<scenario>)")
    out.add_argument("--no-plot", action="store_true", help="do not draw trajectory.png")
    out.add_argument("--no-tlog", action="store_true", help="do not write mavlink.tlog")
    out.add_argument("--quiet", action="store_true", help="no progress lines")
    out.add_argument("--json", action="store_true",
                     help="print one JSON object: homing-eval --json's keys plus wall_s, steps, replies_missed, ...")
    return parser


def parse_args(argv: list[str] | None = None) -> tuple[argparse.Namespace, OneLineParser, str]:
    """Parse the command line, with a --scenario file's values as defaults. Returns (args, parser, name)."""
    parser = build_parser()
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--scenario", default=None)
    known, _ = pre.parse_known_args(argv)
    spec = None
    if known.scenario is not None:
        try:
            spec = resolve_scenario(known.scenario)
        except ScenarioFileError as error:
            parser.error(str(error))
        parser.set_defaults(**spec.values)
    args = parser.parse_args(argv)
    name = spec.name if spec is not None else scenario_name(args.x0, args.target)
    return args, parser, name


def gcs_forward(args: argparse.Namespace) -> str | None:
    """Where the controller's GCS traffic is relayed: --gcs-forward; by default, in real time
    (which a person can watch), to the port ground stations listen on; 'off': nowhere."""
    if args.gcs_forward == "off":
        return None
    if args.gcs_forward is None and args.realtime and (args.spawn_controller or args.gcs is not None):
        return DEFAULT_GCS_FORWARD
    return args.gcs_forward


def options_from_args(args: argparse.Namespace, obstacles=None) -> Options:
    """The run's Options; ``obstacles``: the zones (sim_bridge.world.obstacles) in the frame of --origin,
    the origin the spawned controller is given."""
    return Options(
        plant_url=args.plant, gcs_url=args.gcs, gcs_forward=gcs_forward(args), spawn=args.spawn_controller,
        controller_command=shlex.split(args.controller_cmd) if args.controller_cmd else None, sysid=args.sysid,
        realtime=args.realtime, speed=1.0 if args.speed is None else args.speed, reply_timeout_s=args.reply_timeout,
        command_timeout_s=args.command_timeout, startup_timeout_s=args.startup_timeout,
        battery_energy_j=args.battery_energy, hold_release_m=args.hold_release,
        sensors=dataclasses.replace(args.sensors, fix_noise_m=args.nav_noise) if args.nav_noise else args.sensors,
        nav_dropout=args.nav_dropout,
        loss_up=args.loss_up, loss_down=args.loss_down, delay_s=args.delay, seed=args.seed,
        run_dir=args.run_dir, plot=not args.no_plot, tlog=not args.no_tlog, progress=not args.quiet,
        configure=not args.no_configure, controller_params=tuple(args.param), controller_vehicle=args.vehicle,
        kill_at_s=None if args.kill_controller is None else args.kill_controller[0],
        kill_down_s=2.0 if args.kill_controller is None else args.kill_controller[1],
        gcs_loss_s=args.gcs_loss, param_changes=tuple(args.param_at), clock_jump=args.clock_jump,
        origin=args.origin, obstacles=obstacles)


def make_run(argv: list[str] | None = None, out=sys.stderr) -> tuple[SitlRun, argparse.Namespace]:
    """A SitlRun from command-line arguments (also what the tests use)."""
    args, parser, name = parse_args(argv)
    if args.law != "fourier":
        parser.error("homing-sitl flies the controller, whose law is the Fourier law (--law fourier); "
                     "the reference law is homing-eval's")
    if args.speed is not None and not args.realtime:
        parser.error("--speed needs --realtime (a lockstep run goes at the pace the controller answers at)")
    for url in (args.plant, args.gcs, args.gcs_forward):
        if url is not None and url != "off":
            try:
                parse_url(url)
            except ValueError as error:
                parser.error(str(error))
    try:
        scenario = dataclasses.replace(scenario_from_args(args), battery_energy_j=args.battery_energy)
        law, lam = law_from_args(args)
        if args.hold_release is not None:
            HoldGate(scenario.reach_radius, args.hold_release)  # validates the radii
        obstacles = obstacles_from_args(args, args.origin)  # the controller judges the recovery point itself
    except KeyError as error:
        parser.error(error.args[0])
    except (CoefficientFileError, PlanError, FenceError, ValueError) as error:
        parser.error(str(error))
    return SitlRun(scenario, lam, options_from_args(args, obstacles), coeffs=args.coeffs, name=name, law=law,
                   out=None if args.quiet else out), args


def _interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main(argv: list[str] | None = None) -> int:
    # SIGUSR1 prints every thread's stack to stderr: how a run that does not stop can be asked where it is
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    run, args = make_run(argv)
    # stop like Ctrl-C: outputs written, controller stopped. SIGINT too, explicitly: started from a
    # background job (a script's `cmd &`, a CI runner) it comes in ignored, and Python then leaves it so
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, _interrupt)
    try:
        record = run.run()
    except SetupError as error:
        print(f"homing-sitl: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("homing-sitl: interrupted before the mission started", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(record))
    else:
        evaluated = None
        if run.law is not None and not run.interrupted:
            hold = None if run.opt.hold_release_m is None else HoldGate(run.scenario.reach_radius,
                                                                         run.opt.hold_release_m)
            law = automatic_law(run.law.table, run.scenario, hold) if run.lam == "auto" else run.law
            evaluated = simulate(law, run.scenario, None if run.lam == "auto" else run.lam, hold=hold)
        print(format_summary(record, run.scenario, evaluated))
    return 130 if run.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
