"""The avoidance study: does any trajectory enter a zone? Each case is one closed-loop flight
(firmware_py.model.closed_loop, the controller's own avoidance: firmware_py.avoidance) in one of the
scenes (sim_bridge.world.scenes), judged at every sample by the plant's collision judge
(sim_bridge.world.obstacles). Every start is flown four ways: with the planner and its measured margin
(``route``), with the same planner and no margin (``no-margin``), along the straight line as without
avoidance (``straight``), and in open water (``open``: the time and energy the others are compared
with, and the judge of "cannot make way": a start that does not arrive even in open water).

Outcomes, counted apart: ``collision`` (the judge saw the vehicle in a zone; ``collision, cannot make
way`` where the same start does not arrive in open water either: the current wins), ``no route`` (the
avoidance found none and held), ``cannot make way`` (not arrived, and not in open water either),
``arrived`` (within T_f), ``not arrived``.
"""

from __future__ import annotations

import math
import random
import statistics
from dataclasses import dataclass

from firmware_py.adaptive import AdaptiveFourierLaw
from firmware_py.coefficients import load_table
from firmware_py.fence import FenceIndex
from firmware_py.hold import HoldGate
from firmware_py.law import FourierLaw
from firmware_py.model.closed_loop import RouteSetup
from firmware_py.model.plant import Scenario
from firmware_py.model.vehicle import load_vehicle
from firmware_py.policy import PolicySettings
from sim_bridge.eval.evaluator import closed_loop
from sim_bridge.world.obstacles import CollisionJudge
from sim_bridge.world.scenes import SCENES, scene
from sim_bridge.world.sensors import sensor_spec

PLANNERS = ("route", "no-margin", "straight", "open")
V_F = 0.0662  # m/s, the paper's v_f (sim_bridge.eval.predictions.V_F)
#: Currents as fractions of v_f and their directions (deg, towards): still water, 0.5 v_f from 8, 0.9 v_f from 4.
CURRENTS = ((0.0, 0.0),) + tuple((0.5, d) for d in range(0, 360, 45)) + tuple((0.9, d) for d in range(0, 360, 90))
HORIZON_S = 4000.0  # T_f: the longest detour of a 120 m start at v_f, with room
LAMBDA = 0.5  # the row flown (the service's and homing-sitl's default)
ARRIVE_R, HOLD_REL = 3.0, 6.0  # the service's FTC_ARRIVE_R and FTC_HOLD_REL


@dataclass(frozen=True)
class Case:
    scene: str
    vehicle: str
    sensors: str  # "ideal" or a sensor preset
    current: tuple[float, float]  # (fraction of v_f, direction deg)
    start: int  # the start's number: with the seed it fixes the start, the scene and the noise
    seed: int
    coeffs: str
    lam: float = LAMBDA  # the row flown


def start_of(case: Case) -> tuple[tuple[float, ...], random.Random]:
    """The start (x, y, psi, 0, 0, 0), 60-120 m from the point at a random bearing and heading, and
    the generator the scene is built with (both from the case's seed and start number)."""
    rng = random.Random(f"{case.seed}/{case.scene}/{case.start}")
    d, bearing, heading = rng.uniform(60.0, 120.0), rng.uniform(0.0, 2 * math.pi), rng.uniform(-math.pi, math.pi)
    return (d * math.cos(bearing), d * math.sin(bearing), heading, 0.0, 0.0, 0.0), rng


#: FTC_OA_NAV for each navigation: the allowance benchmarks/route_margin.py measured for it (docs/avoidance.md).
NAV_ALLOWANCE_M = {"ideal": 0.0, "acoustic": 6.0}
#: The battery of the ``policy`` planner's flights (the route with the battery policy choosing the set):
#: where the choice matters. Waiting out T_f draws about 105 kJ; from 60-200 m, lambda 0.05's whole need
#: is 107-120 kJ and lambda 0.95's 105-112 kJ (Table B.8's predictions, 0.5 v_f), with 2 kJ kept in reserve.
POLICY_BATTERY_J = 112_000.0


def fly(case: Case, planner: str, margin: tuple[tuple[str, float], ...] = (), trace: list | None = None,
        battery_j: float = POLICY_BATTERY_J) -> dict:
    """One flight of ``case`` with ``planner``; its record. ``margin``: the avoidance parameters of
    ``route`` (the controller's defaults and the navigation's FTC_OA_NAV where not given; FTC_POL_XCUR_K
    among them goes to the battery policy); ``no-margin``
    flies them all 0; ``policy`` is ``route`` with the battery policy choosing the set (FTC_LAMBDA = -1,
    its predictions, no rollouts) on ``battery_j``. ``trace``: a list that gets the zones, the true
    track [(x, y)] and the last route."""
    policy_k = dict(margin).get("FTC_POL_XCUR_K", PolicySettings().cross_current_k)
    margin = tuple((name, value) for name, value in margin if name != "FTC_POL_XCUR_K")
    x0, rng = start_of(case)
    fence = scene(case.scene, (x0[0], x0[1]), rng)
    table = load_table(case.coeffs)
    row = table.row(case.lam)
    fraction, direction = case.current
    current = (fraction * V_F * math.cos(math.radians(direction)), fraction * V_F * math.sin(math.radians(direction)))
    vehicle = load_vehicle(case.vehicle)
    policy = planner == "policy"
    scenario = Scenario.for_vehicle(vehicle, x0=x0, duration=HORIZON_S, current=current, reach_radius=ARRIVE_R,
                                    battery_energy_j=battery_j if policy else None)
    index = FenceIndex(fence)
    route = None
    if planner in ("route", "policy"):
        route = RouteSetup(fence, index, (), (("FTC_OA_NAV", NAV_ALLOWANCE_M[case.sensors]), *margin))
    elif planner == "no-margin":
        route = RouteSetup(fence, index, (), (("FTC_OA_MARGIN", 0.0), ("FTC_OA_CUR_K", 0.0), ("FTC_OA_NAV", 0.0)))
    sensors = None if case.sensors == "ideal" else sensor_spec(case.sensors)
    law = (AdaptiveFourierLaw(table, scenario.failed_side, PolicySettings(cross_current_k=policy_k),
                              initial_lambda=case.lam) if policy
           else FourierLaw(row.theta, table.lower, table.upper))
    loop = closed_loop(law, scenario, trace is not None, HoldGate(ARRIVE_R, HOLD_REL), sensors, None, case.start,
                       route)
    judge = CollisionJudge(fence)
    plant = loop.plant
    while not loop.done:
        if planner != "open":
            judge.observe(plant.t_s, plant.state[0], plant.state[1])
        loop.advance(1)
    result = loop.result(case.lam)
    avoidance = loop.avoidance
    if trace is not None:
        trace.extend((fence, [(sample.x_m, sample.y_m) for sample in result.trajectory],
                      None if avoidance is None or avoidance.route is None else avoidance.route.points))
    return {"scene": case.scene, "vehicle": case.vehicle, "sensors": case.sensors, "current": list(case.current),
            "start": case.start, "lambda": case.lam, "planner": planner,
            "margin_m": None if avoidance is None or avoidance.route is None else avoidance.route.margin_m,
            "t_reach_s": result.t_reach_s, "j_e": result.j_e,
            "final_distance_m": result.final_distance_m, "collisions": judge.collisions if planner != "open" else 0,
            "min_clearance_m": judge.min_clearance_m if planner != "open" else None,
            "first_collision_s": judge.first_collision_s if planner != "open" else None,
            "no_route": any("No route" in text for _, _, text in loop.said),
            "battery_exhausted_s": result.battery_exhausted_s,
            "lambda_changes": len(law.changes) if policy else 0,
            "replans": 0 if avoidance is None else avoidance.replans,
            "work": 0 if avoidance is None else avoidance.work}


def fly_policy(args: tuple[Case, tuple, float]) -> list[dict]:
    """The route with the battery policy on a battery of ``battery_j``, and the same start in open water
    (top level, for the executors)."""
    case, margin, battery_j = args
    return [fly(case, "policy", margin, battery_j=battery_j), fly(case, "open", margin)]


def fly_route(args: tuple[Case, tuple]) -> dict:
    """The planner with ``margin`` (avoidance parameters) on one case (top level, for the executors)."""
    case, margin = args
    return fly(case, "route", margin)


def run_case(args: tuple[Case, tuple]) -> list[dict]:
    """Every planner on one case (a top-level function, for the executors)."""
    case, margin = args
    return [fly(case, planner, margin) for planner in PLANNERS]


def cases(starts: int, coeffs: str, scenes=SCENES, vehicles=("paper", "dsor"), sensors=("ideal", "acoustic"),
          currents=CURRENTS, seed: int = 1) -> list[Case]:
    return [Case(s, v, n, c, k, seed, coeffs) for s in scenes for v in vehicles for n in sensors for c in currents
            for k in range(starts)]


def outcome(record: dict, open_water: dict) -> str:
    if record["collisions"]:  # said as it is; apart where the battery was empty or even open water does not arrive
        dry = record.get("battery_exhausted_s")
        if dry is not None and record.get("first_collision_s") is not None and record["first_collision_s"] >= dry:
            return "collision, battery empty"
        return "collision" if open_water["t_reach_s"] is not None else "collision, cannot make way"
    if record["no_route"] and record["t_reach_s"] is None:
        return "no route"
    if record["t_reach_s"] is not None:
        return "arrived"
    return "cannot make way" if open_water["t_reach_s"] is None else "not arrived"


OUTCOMES = ("collision", "collision, battery empty", "collision, cannot make way", "no route", "cannot make way",
            "arrived", "not arrived")


def summary(records: list[dict], planners: tuple[str, ...] = PLANNERS[:-1]) -> list[dict]:
    """One row per scene, vehicle and planner (open water aside): the outcomes, the minimum clearance's
    distribution, and the time and energy against the same start in open water (arrived pairs)."""
    open_water = {(r["scene"], r["vehicle"], r["sensors"], tuple(r["current"]), r["start"]): r
                  for r in records if r["planner"] == "open"}
    rows = []
    for scene_name in dict.fromkeys(r["scene"] for r in records):
        for vehicle in dict.fromkeys(r["vehicle"] for r in records):
            for planner in planners:
                group = [r for r in records if r["scene"] == scene_name and r["vehicle"] == vehicle
                         and r["planner"] == planner]
                if not group:
                    continue
                counts = dict.fromkeys(OUTCOMES, 0)
                time_ratio, energy_ratio, clearances = [], [], []
                for r in group:
                    base = open_water[(r["scene"], r["vehicle"], r["sensors"], tuple(r["current"]), r["start"])]
                    counts[outcome(r, base)] += 1
                    clearances.append(r["min_clearance_m"])
                    if r["t_reach_s"] is not None and base["t_reach_s"] is not None and not r["collisions"]:
                        time_ratio.append(r["t_reach_s"] / base["t_reach_s"])
                        energy_ratio.append(r["j_e"] / base["j_e"])
                clearances.sort()
                work = [r["work"] / r["replans"] for r in group if r["replans"]]
                rows.append({"scene": scene_name, "vehicle": vehicle, "planner": planner, "runs": len(group),
                             "battery_exhausted": sum(r.get("battery_exhausted_s") is not None for r in group),
                             **counts, "clearance_min_m": clearances[0],
                             "clearance_p5_m": clearances[int(0.05 * (len(clearances) - 1))],
                             "clearance_median_m": statistics.median(clearances),
                             "time_ratio_median": statistics.median(time_ratio) if time_ratio else None,
                             "energy_ratio_median": statistics.median(energy_ratio) if energy_ratio else None,
                             "work_per_replan_median": statistics.median(work) if work else None,
                             "work_per_replan_max": max(work) if work else None})
    return rows

