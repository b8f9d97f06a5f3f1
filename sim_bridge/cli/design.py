"""homing-design's command line: the options, the settings from them (or from --resume's
checkpoint), one progress line per generation, and main(): run, write the table, the JSON
report and the figures, print one line per lambda."""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import pickle
import shlex
import sys
from pathlib import Path

import numpy as np

from firmware_py.coefficients import load_table
from firmware_py.law import DEFAULT_RATE_SCALE, DEFAULT_SURGE_SCALE
from firmware_py.params import write_atomic
from sim_bridge.cli.common import (
    OneLineParser,
    add_executor_arguments,
    add_plant_arguments,
)
from sim_bridge.design.checkpoint import load_checkpoint
from sim_bridge.design.loop import LambdaState, ProgressHook, design
from sim_bridge.design.optimisers import OPTIMISERS
from sim_bridge.design.plots import plot_figures
from sim_bridge.design.problem import Costs
from sim_bridge.design.report import (
    REPORT_FORMAT,
    add_predictions,
    augment_report,
    table_document,
)
from sim_bridge.design.settings import BUDGET_FIELDS, STARTS, DesignSettings
from sim_bridge.eval.executors import make_executor, resolve_backend
from sim_bridge.table_writer import write_table
from sim_bridge.values import finite, non_negative, positive, positive_int

PAPER_SWEEP = tuple(round(0.05 * k, 2) for k in range(1, 20))  # 0.05 ... 0.95


def progress_printer(stream=None) -> ProgressHook:
    """One line per generation: best and median worst-case cost, evaluations/s, time left."""
    def show(state: LambdaState, costs: Costs, settings: DesignSettings) -> None:
        rate = state.evaluations / state.wall_s if state.wall_s > 0 else float("nan")
        lefts = []
        if settings.time_budget is not None:
            lefts.append(settings.time_budget - state.wall_s)
        if settings.max_evals is not None and rate > 0:
            lefts.append((settings.max_evals - state.evaluations) / rate)
        if settings.max_generations is not None and state.generations:
            lefts.append((settings.max_generations - state.generations) * state.wall_s / state.generations)
        left = f"{max(0.0, min(lefts)):.0f} s" if lefts else "?"
        flag = "" if state.best_feasible else " (infeasible)"
        if settings.validation:
            flag += f" on {costs.j_tot.shape[1]} starts"
        print(f"lambda {state.lam:.2f} gen {state.generations:4d} evals {state.evaluations:6d}  "
              f"best {state.best_penalised:.5f}{flag}  gen best {costs.penalised.min():.5f} "
              f"median {np.median(costs.penalised):.5f}  {rate:.1f} evals/s  left {left}",
              file=stream or sys.stderr, flush=True)
    return show


def require_cma() -> None:
    """ImportError (one line naming the extra) if the default optimiser's package is missing."""
    try:
        import cma  # noqa: F401
    except ImportError:
        raise ImportError("the cmaes optimiser needs the package cma: pip install 'auv-ftc-homing[design]' "
                          "(or use --optimiser ga)") from None


def lambda_list(text: str) -> list[float]:
    """'sweep' (0.05..0.95 step 0.05) or comma-separated lambdas."""
    if text.strip().lower() == "sweep":
        return list(PAPER_SWEEP)
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'sweep' or comma-separated numbers, got {text!r}") from None
    if not all(0.0 < v < 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"every lambda must be in (0, 1), got {text!r}")
    return values


def build_parser() -> OneLineParser:
    package_doc = sys.modules[__package__].__doc__  # sim_bridge.design's: the tool's description
    parser = OneLineParser(prog="homing-design", description=package_doc.split("\n\n")[0],
                           epilog="Example: homing-design --lambda 0.5 --max-evals 12000 --time-budget 600 "
                                  "--output coeffs/designed.yaml --report design.json")
    p = parser.add_argument_group("problem")
    p.add_argument("--lambda", dest="lambdas", type=lambda_list, default=None,
                   help="weighting factor(s): L, L1,L2,... or 'sweep' (0.05..0.95 step 0.05) (default: 0.5)")
    p.add_argument("--samples", type=positive_int, default=100, help="Monte Carlo initial conditions (default 100)")
    p.add_argument("--seed", type=int, default=1, help="seed of the sample and of the optimiser (default 1)")
    p.add_argument("--initial-radius", type=positive, default=100.0, help="R0 in m (default 100)")
    p.add_argument("--order", type=positive_int, default=5, help="series order N (default 5)")
    x = parser.add_argument_group("the extended law (firmware_py.law.LawShape; any of these writes schema "
                             "homing-coefficients/3): a = sat(h(alpha, theta) + (r / r_s) h(alpha, phi) + "
                             "(u / u_s) h(alpha, psi)), evaluated every --hold seconds")
    x.add_argument("--rate-order", type=int, default=0, metavar="M", help="yaw-rate series order (default 0: none)")
    x.add_argument("--rate-scale", type=positive, default=DEFAULT_RATE_SCALE, metavar="RAD_S",
                   help=f"r_s, rad/s (default {DEFAULT_RATE_SCALE:g})")
    x.add_argument("--surge-order", type=int, default=0, metavar="K", help="surge series order (default 0: none)")
    x.add_argument("--surge-scale", type=positive, default=DEFAULT_SURGE_SCALE, metavar="M_S",
                   help=f"u_s, m/s (default {DEFAULT_SURGE_SCALE:g})")
    x.add_argument("--hold", type=float, default=0.0, metavar="S",
                   help="evaluate the law every S seconds and hold it (default 0: every control period)")
    p.add_argument("--sat-min", type=finite, default=-60.0, help="a_pmin of (17) (default -60)")
    p.add_argument("--sat-max", type=finite, default=60.0, help="a_pmax of (17) (default 60)")
    p.add_argument("--arrival-radius", type=positive, default=3.0,
                   help="R_f in m: every sampled start must come this close before T_f (default 3)")
    p.add_argument("--latest-arrival", type=positive, default=None, metavar="S",
                   help="tighter: arrive by t = S s (default: any time before T_f)")
    p.add_argument("--final-radius", type=positive, default=None, metavar="M",
                   help="tighter: also be within M m of the point at T_f (default: not required)")
    p.add_argument("--max-coefficient", type=positive, default=None, metavar="B",
                   help="box bound |theta_k| <= B (default: unbounded; Table B.8 has |theta_k| <= 101.3)")
    p.add_argument("--penalty", type=non_negative, default=1.0,
                   help="added to an infeasible theta's cost, plus the same times the failing fraction (default 1)")
    add_plant_arguments(p, reach_radius=False)
    o = parser.add_argument_group("optimiser")
    o.add_argument("--optimiser", choices=OPTIMISERS, default="cmaes", help="(default cmaes)")
    o.add_argument("--popsize", type=positive_int, default=None,
                   help="population (default: cma's 4 + 3 ln n, 11 for N = 5; GA 200)")
    o.add_argument("--sigma0", type=positive, default=None, help="initial step (default 10 cold, 2 warm)")
    o.add_argument("--start", choices=STARTS, default="reference",
                   help="cold start: the reference law's Fourier projection, or zeros (default reference)")
    o.add_argument("--warm-start", metavar="TABLE", default=None,
                   help="start from the row of TABLE with the same (else nearest) lambda")
    o.add_argument("--no-chain", dest="chain", action="store_false",
                   help="in a sweep, start every lambda cold instead of from the previous result")
    b = parser.add_argument_group("budget (per lambda) and stopping")
    b.add_argument("--max-evals", type=positive_int, default=None,
                   help="cost evaluations (each over the whole sample); deterministic")
    b.add_argument("--max-generations", type=positive_int, default=None, help="deterministic")
    b.add_argument("--time-budget", type=positive, default=None, metavar="S",
                   help="wall time in s (makes the result depend on the machine's speed)")
    b.add_argument("--tol", type=non_negative, default=None,
                   help="stop when the best improved less than this over --stall-generations (default 1e-4; 0: off)")
    b.add_argument("--stall-generations", type=positive_int, default=None, help="(default 50)")
    b.add_argument("--restarts", type=int, default=None,
                   help="CMA-ES: up to this many restarts (from the best, twice the population) when cma's own "
                        "termination criteria fire before the budget is spent (default 0)")
    v = parser.add_argument_group("validation (scenario generation)")
    v.add_argument("--validation", type=int, default=0, metavar="N",
                   help="check the incumbent on N fresh starts every --validate-every generations and before a "
                        "lambda ends; starts where the sample understates it join the design sample (default 0: off)")
    v.add_argument("--validation-seed", type=int, default=None, help="(default: seed + 2)")
    v.add_argument("--augment", type=positive_int, default=5, help="starts added per validation, at most (default 5)")
    v.add_argument("--validate-every", type=positive_int, default=20, help="generations (default 20)")
    b.add_argument("--checkpoint", default=None, help="write the state here after every generation")
    b.add_argument("--resume", metavar="CHECKPOINT", default=None,
                   help="continue a run (problem settings from the checkpoint; budget options may be given)")
    add_executor_arguments(parser)
    w = parser.add_argument_group("output")
    w.add_argument("--output", default=None, help="coefficient YAML to write")
    w.add_argument("--name", default=None, help="table name (default: designed-<optimiser>-n<N>)")
    w.add_argument("--report", default=None, help="JSON report to write")
    w.add_argument("--plots", metavar="DIR", default=None, help="write pareto.png and actions.png here")
    w.add_argument("--predictions", action="store_true",
                   help="add the battery policy's prediction block to each row (sim_bridge.eval.predictions)")
    w.add_argument("--heldout", type=int, default=0, metavar="N",
                   help="also evaluate the result on N other starts (default 0)")
    w.add_argument("--heldout-seed", type=int, default=None, help="(default: seed + 1)")
    w.add_argument("--compare", metavar="TABLE", default=None,
                   help="evaluate TABLE's rows for the same lambdas too (e.g. coeffs/table_b8.yaml)")
    w.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def settings_from_args(args: argparse.Namespace) -> DesignSettings:
    return DesignSettings(
        lambdas=args.lambdas or [0.5], samples=args.samples, seed=args.seed, initial_radius=args.initial_radius,
        order=args.order, rate_order=args.rate_order, rate_scale=args.rate_scale, surge_order=args.surge_order,
        surge_scale=args.surge_scale, hold_s=args.hold, lower=args.sat_min, upper=args.sat_max, duration=args.duration, dt=args.dt,
        current=tuple(args.current), failed_side=args.failed_side.label, integrator=args.integrator,
        vehicle=args.vehicle,
        target=tuple(args.target), arrival_radius=args.arrival_radius, latest_arrival=args.latest_arrival,
        final_radius=args.final_radius, max_coefficient=args.max_coefficient, penalty=args.penalty,
        optimiser=args.optimiser, popsize=args.popsize, sigma0=args.sigma0, start=args.start,
        warm_start=args.warm_start, chain=args.chain, max_evals=args.max_evals,
        max_generations=args.max_generations, time_budget=args.time_budget,
        tol=1e-4 if args.tol is None else args.tol, stall_generations=args.stall_generations or 50,
        restarts=args.restarts or 0, validation=args.validation, validation_seed=args.validation_seed,
        augment=args.augment, validate_every=args.validate_every,
        backend=args.backend)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else argv
    resume = None
    try:
        if args.resume:
            resume = load_checkpoint(args.resume)
            settings = DesignSettings(**resume["settings"])
            for name in BUDGET_FIELDS:  # the budget may be changed on resume
                if getattr(args, name) is not None:
                    setattr(settings, name, getattr(args, name))
            checkpoint = args.checkpoint or args.resume
        else:
            settings = settings_from_args(args)
            checkpoint = args.checkpoint
        settings.current = tuple(settings.current)
        settings.target = tuple(settings.target)
        settings.validate()
        if settings.warm_start:
            load_table(settings.warm_start)
        heldout_seed = settings.seed + 1 if args.heldout_seed is None else args.heldout_seed
        if args.heldout and settings.validation and heldout_seed == settings.validation_seed_value():
            raise ValueError(f"--heldout-seed {heldout_seed} is the validation seed: those starts are not held out")
        if args.compare:
            load_table(args.compare)
        if args.predictions and settings.law_shape().extended:
            raise ValueError("--predictions: the battery policy flies the paper's law only, not an extended law")
        resolve_backend(settings.backend)
        if settings.optimiser == "cmaes":
            require_cma()
    except OSError as error:  # e.g. --resume of a file that is not there: its name and why, not an errno
        parser.error(f"{error.filename}: {error.strerror}" if error.filename and error.strerror else str(error))
    except (ValueError, KeyError, pickle.UnpicklingError, ImportError) as error:
        parser.error(str(error).splitlines()[0] if str(error) else repr(error))
    try:
        executor = make_executor(args.executor, args.workers, args.scheduler, settings.backend)
    except (ImportError, ValueError, OSError) as error:
        parser.error(str(error))
    command = "homing-design " + shlex.join(argv)
    if resume is not None and resume.get("meta", {}).get("command"):
        command = f"{resume['meta']['command']} (resumed: {command})"
    with executor:
        if not args.quiet:
            print(f"homing-design: {len(settings.lambdas)} lambda(s), {settings.samples} starts, "
                  f"{settings.optimiser}, {executor.describe()}", file=sys.stderr)
        try:
            results = design(settings, executor, checkpoint, resume, None if args.quiet else progress_printer(),
                             meta={"command": command})
        except KeyboardInterrupt:
            where = f"; resume with --resume {checkpoint}" if checkpoint else ""
            print(f"homing-design: interrupted{where}", file=sys.stderr)
            return 130
        extra = augment_report(results, settings, executor, args.heldout, args.heldout_seed, args.compare)
        workers, executor_name = executor.workers, executor.describe()
    infeasible = [r["lambda"] for r in results if not r["feasible"]]
    name = args.name or f"designed-{settings.optimiser}-n{settings.order}"
    report = {"format": REPORT_FORMAT, "command": command, "settings": dataclasses.asdict(settings),
              "executor": executor_name, "workers": workers,
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              **extra, "results": results}
    if args.report:
        write_atomic(args.report, json.dumps(report, indent=1))
        print(f"homing-design: wrote the report {args.report}", file=sys.stderr)
    if infeasible:
        print(f"homing-design: no feasible theta found for lambda {', '.join(f'{x:g}' for x in infeasible)} "
              f"({settings.constraint_text()}); no table written",
              file=sys.stderr)
        return 1
    document = table_document(results, settings, name, command)
    if args.predictions:
        for message in add_predictions(document, settings.arrival_radius):
            print(f"homing-design: no prediction: {message}", file=sys.stderr)
    if args.output:
        rate = f", extended: {settings.law_shape()}" if settings.law_shape().extended else ""
        header = (f"# Fourier-series coefficients of the homing law (23)-(26), N = {settings.order}{rate}, designed by\n"
                  f"# {command}\n# theta = [b0, b1, c1, ..., bN, cN]; see each row's provenance.\n")
        write_table(args.output, document, header)
        print(f"homing-design: wrote the coefficient table {args.output}", file=sys.stderr)
    elif not args.quiet:
        print("homing-design: no --output: the table was not written (the rows are in the lines below)",
              file=sys.stderr)
    if args.plots:
        try:
            for path in plot_figures(results, settings, args.plots):
                if not args.quiet:
                    print(f"homing-design: wrote {path}", file=sys.stderr)
        except ImportError:
            print("homing-design: --plots needs matplotlib (extra 'plot')", file=sys.stderr)
    for r in results:
        line = (f"lambda {r['lambda']:.2f}: worst J_Tot(std) {r['worst_j_tot_std']:.5f}, mean "
                f"{r['mean_j_tot_std']:.5f} over {r['design_samples']} starts; {r['evaluations']} evaluations, "
                f"{r['wall_s']:.0f} s, stop: {r['stop']}")
        if "compare" in r:
            line += f"; {Path(r['compare']['table']).name}: worst {r['compare']['sample']['worst_j_tot_std']:.5f}"
        print(line)
    return 0
