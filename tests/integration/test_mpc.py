"""The MPC baseline (sim_bridge.mpc.law): its casadi model is the plant's, a short run
reaches and its costs are the evaluator's, a failed solve is never applied, bad settings are
refused in one line. Needs the mpc extra (casadi, in the test extra too)."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("casadi")

from firmware_py.law import ReferenceLaw, thruster_pair
from firmware_py.model import medusa
from firmware_py.model.plant import Plant, Scenario
from firmware_py.model.vehicle import PAPER
from firmware_py.side import Side
from sim_bridge.eval.evaluator import simulate
from sim_bridge.mpc.law import MpcLaw
from sim_bridge.mpc.model import (
    POWER_TOLERANCE_AT_ZERO_W,
    POWER_TOLERANCE_W,
    command_of_tau,
    interval_function,
    power_function,
    tau_of_command,
)
from sim_bridge.mpc.settings import CONFIGURATIONS, MpcSettings, configuration
from sim_bridge.world.sensors import SensorSpec

SCALE = 60.0  # a_s of the default command limits [-60, 60]
LAM = 0.5
#: A short window for the quick tests (the paper's 60 s, 10 s re-solve: the reaching run only).
SHORT = dataclasses.replace(CONFIGURATIONS["paper"], window_s=20.0, period_s=5.0)


class Replay:
    """A law that commands, call after call, what a recorded run's working thruster was driven with."""

    def __init__(self, commands, failed_side=Side.STARBOARD):
        self.commands, self.failed_side, self.i = list(commands), failed_side, 0

    def command(self, x, y, psi, x_r, y_r, r=0.0, u=0.0, t=0.0):
        a = self.commands[self.i]
        self.i += 1
        return a


# -- (a) the casadi model is the plant's ------------------------------------------------------------

@pytest.mark.parametrize("side", [Side.STARBOARD, Side.PORT])
def test_interval_function_is_the_plants_euler_steps_and_costs(side):
    dt, steps, current = 0.1, 10, (0.03, -0.05)
    interval = interval_function(PAPER.params, dt, steps, side, current, SCALE)
    rng = np.random.default_rng(16)
    for _ in range(25):
        state = tuple(float(v) for v in (rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(-4, 4),
                                         rng.uniform(-0.3, 1.2), rng.uniform(-0.3, 0.3), rng.uniform(-0.8, 0.8)))
        target = (float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)))
        tau = tau_of_command(float(rng.uniform(-60, 60)), SCALE)
        a = command_of_tau(tau, SCALE)  # what the plant receives
        plant = Plant(Scenario(x0=state, target=target, duration=steps * dt, dt=dt, current=current,
                               failed_side=side))
        plant.command(*thruster_pair(a, side))
        for _ in range(steps):
            plant.step(False)
        after, cost_ise = interval(state, tau, target, [1.0, 0.0])
        _, cost_e = interval(state, tau, target, [0.0, 1.0])
        assert np.max(np.abs(np.asarray(after).ravel() - np.asarray(plant.state))) < 1e-9
        assert float(cost_ise) == pytest.approx(plant.costs.j_ise, rel=1e-12, abs=1e-9)
        assert abs(float(cost_e) - plant.costs.j_e) <= POWER_TOLERANCE_W * steps * dt  # J: the hotel load included


def test_power_model_matches_the_plant():
    """The smoothed power model against medusa.thruster_power over the docstring's grid: within
    POWER_TOLERANCE_W for a != 0 (the measured worst, 0.0174 W, is at |a| ~ 1), within
    POWER_TOLERANCE_AT_ZERO_W at a = 0 (the plant's disabled driver draws nothing)."""
    p = PAPER.params
    us, rs = np.linspace(-0.3, 1.2, 16), np.linspace(-0.8, 0.8, 17)
    commands = np.concatenate([np.linspace(-60, 60, 241), [-1.1, -1.0, 1.0, 1.1, -1e-3, 1e-3, -1e-6, 1e-6]])
    commands = commands[commands != 0.0]
    u, r, a = (g.ravel() for g in np.meshgrid(us, rs, commands, indexing="ij"))
    tau = np.array([tau_of_command(float(c), SCALE) for c in a])
    exact = np.array([command_of_tau(float(t), SCALE) for t in tau])
    plant = np.array([medusa.thruster_power(float(ui), float(ri), float(ai), p) for ui, ri, ai in zip(u, r, exact)])
    model = np.asarray(power_function(p, SCALE).map(u.size)(u, r, tau)).ravel()
    error = np.abs(model - plant)
    assert error.max() <= POWER_TOLERANCE_W
    assert np.max(error[plant > 1.0] / plant[plant > 1.0]) < 2e-4
    u0, r0 = (g.ravel() for g in np.meshgrid(us, rs, indexing="ij"))
    at_zero = np.asarray(power_function(p, SCALE).map(u0.size)(u0, r0, np.zeros(u0.size))).ravel()
    assert np.all(at_zero >= 0.0) and at_zero.max() <= POWER_TOLERANCE_AT_ZERO_W


# -- (b) a short run reaches, and its costs are the evaluator's -------------------------------------

def test_short_mpc_run_reaches_and_its_costs_are_the_evaluators(monkeypatch):
    """The paper's timing (60 s window, 1 s sampling, 10 s re-solve) from 20 m out."""
    plans, make_plan = [], MpcLaw._plan
    monkeypatch.setattr(MpcLaw, "_plan", lambda self, *args: plans.append(make_plan(self, *args)) or plans[-1])
    scenario = Scenario(x0=(20.0, 0.0, 1.5, 0.0, 0.0, 0.0), duration=250.0)
    law = MpcLaw(CONFIGURATIONS["paper"], LAM)
    result = simulate(law, scenario, LAM, record=True)
    stats = law.stats
    assert result.t_reach_s is not None and result.t_reach_s < 250.0
    assert stats.decisions == 26 and stats.failed_decisions == 0 and stats.steps_base_law == 0
    flown = [s.a_port for s in result.trajectory]
    # the commands the MPC applied are its plans': held over each 1 s sampling interval
    assert all(len(set(flown[k:k + 10])) == 1 for k in range(0, len(flown) - 1, 10))
    # the evaluator's costs of those very commands
    replayed = simulate(Replay(flown), scenario, LAM)
    assert (replayed.j_ise, replayed.j_e, replayed.t_reach_s) == (result.j_ise, result.j_e, result.t_reach_s)
    plant = Plant(scenario)
    for a in flown:
        plant.command(a, 0.0)
        plant.step(False)
    out = plant.outcome()
    assert (out["j_ise"], out["j_e"]) == (result.j_ise, result.j_e)
    # every plan's predicted nodes over its applied period are where the plant went (the model is the plant)
    assert len(plans) == 26
    for plan in plans:
        for k in range(law.settings.nodes_per_period + 1):
            step = plan.start_step + k * law.steps_per_node
            if step < len(result.trajectory):
                assert np.max(np.abs(plan.states[:, k] - np.asarray(result.trajectory[step].state))) < 1e-5


def test_a_failed_port_thruster_is_the_mirror_image():
    runs = []
    for side, y, psi in ((Side.STARBOARD, 5.0, 1.5), (Side.PORT, -5.0, -1.5)):
        scenario = Scenario(x0=(20.0, y, psi, 0.0, 0.0, 0.0), duration=20.0, current=(0.02, 0.0), failed_side=side)
        runs.append(simulate(MpcLaw(SHORT, LAM, side), scenario, LAM))
    starboard, port = runs
    assert port.j_ise == pytest.approx(starboard.j_ise, rel=1e-6)
    assert port.j_e == pytest.approx(starboard.j_e, rel=1e-6)


# -- (c) a failed solve is never applied ------------------------------------------------------------


def test_every_solve_failing_flies_the_base_law():
    """max_iter = 0: IPOPT stops before a solution, every decision fails, no plan is ever applied
    and the vehicle flies the base law (the reference law) exactly as that law alone flies."""
    scenario = Scenario(x0=(20.0, 0.0, 1.5, 0.0, 0.0, 0.0), duration=60.0)
    law = MpcLaw(dataclasses.replace(SHORT, max_iter=0), LAM)
    result = simulate(law, scenario, LAM)
    stats = law.stats
    assert stats.decisions == 13 and stats.failed_decisions == 13 and stats.failed_solves == stats.solves == 13
    assert law.plan is None and stats.steps_planned == stats.steps_last_good_plan == 0
    assert stats.steps_base_law == scenario.steps + 1
    alone = simulate(ReferenceLaw(), scenario, LAM)
    assert (result.j_ise, result.j_e, result.final_distance_m) == (alone.j_ise, alone.j_e, alone.final_distance_m)


def test_a_failed_decision_flies_on_the_last_good_plan_then_the_base_law(monkeypatch):
    """Every solve after the first decision fails: the first plan's 20 s are flown to their end
    (the later decisions' failed plans never), then the reference law."""
    solve = MpcLaw._solve
    calls = []

    def first_only(self, guess, state):
        calls.append(1)
        return solve(self, guess, state) if len(calls) == 1 else None
    monkeypatch.setattr(MpcLaw, "_solve", first_only)
    scenario = Scenario(x0=(20.0, 0.0, 1.5, 0.0, 0.0, 0.0), duration=40.0)
    law = MpcLaw(SHORT, LAM)
    result = simulate(law, scenario, LAM, record=True)
    stats = law.stats
    assert stats.decisions == 9 and stats.failed_decisions == 8
    assert (stats.steps_planned, stats.steps_last_good_plan, stats.steps_base_law) == (50, 150, 201)
    plan = law.plan
    assert plan.start_step == 0
    flown = [s.a_port for s in result.trajectory]
    assert flown[:200] == [plan.commands[i // 10] for i in range(200)]
    reference = ReferenceLaw()
    assert flown[200:] == [reference.command(s.x_m, s.y_m, s.psi_rad, 0.0, 0.0) for s in result.trajectory[200:]]


# -- (d) bad settings: one line naming the field ----------------------------------------------------

@pytest.mark.parametrize("changes, field", [
    ({"window_s": 0.0}, "window"),
    ({"sampling_s": math.nan}, "sampling"),
    ({"period_s": -1.0}, "period"),
    ({"window_s": 25.0, "sampling_s": 10.0}, "window"),
    ({"period_s": 70.0}, "period"),
    ({"base_law": "mpc"}, "base law"),
    ({"seeds": ("reference", "bogus")}, "seeds"),
    ({"seeds": ()}, "seeds"),
    ({"max_iter": -1}, "max_iter"),
    ({"max_iter": 2.5}, "max_iter"),
    ({"tol": 0.0}, "tol"),
    ({"tol": "small"}, "tol"),
])
def test_bad_settings_are_one_line_value_errors(changes, field):
    with pytest.raises(ValueError) as error:
        MpcSettings(**changes)
    message = str(error.value)
    assert field in message and "\n" not in message


def test_bad_configurations_and_scenarios_are_refused():
    with pytest.raises(ValueError, match="configuration"):
        configuration("fastest")
    with pytest.raises(ValueError, match="Fourier"):
        MpcLaw(CONFIGURATIONS["best"], LAM)  # its base law is the table's Fourier law
    law = MpcLaw(CONFIGURATIONS["paper"], LAM)
    with pytest.raises(ValueError, match="sampling"):
        law.check(Scenario(dt=0.3))
    with pytest.raises(ValueError, match="integrator"):
        law.check(Scenario(integrator="rk4"))
    with pytest.raises(ValueError, match="lambda"):
        MpcLaw(CONFIGURATIONS["paper"], 1.0)
    with pytest.raises(ValueError, match="sensors"):  # it reads the plant's state
        simulate(law, Scenario(duration=1.0), LAM, sensors=SensorSpec(fix_noise_m=0.5))


# -- homing-eval --law mpc, and the onboard service without casadi ----------------------------------

def homing_eval(*args):
    return subprocess.run([sys.executable, "-m", "sim_bridge.cli.eval", *args], capture_output=True, text=True,
                          timeout=120)


def test_homing_eval_law_mpc_runs_and_records_the_mpc():
    proc = homing_eval("--law", "mpc", "--mpc-config", "best", "--x0", "20,0,1.5", "--duration", "30",
                       "--mpc-window", "20", "--mpc-period", "5", "--json")
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    assert record["law"] == "mpc" and record["lambda"] == 0.5 and record["j_tot_std"] is not None
    mpc = record["mpc"]
    assert mpc["settings"]["name"] == "best" and mpc["settings"]["window_s"] == 20.0
    assert mpc["decisions"] == 7 and mpc["failed_decisions"] == 0 and mpc["decision_time_median_s"] > 0


@pytest.mark.parametrize("args, fragment", [
    (["--mpc-window", "25", "--mpc-sampling", "10"], "window"),
    (["--lambda", "auto"], "auto"),
    (["--dt", "0.3"], "sampling"),
])
def test_homing_eval_bad_mpc_options_exit_2_with_one_line(args, fragment):
    proc = homing_eval("--law", "mpc", "--x0", "20,0,1.5", "--duration", "10", *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0]


def test_the_onboard_service_and_homing_eval_do_not_import_casadi():
    code = ("import sys, firmware_py.service.run, sim_bridge.cli.eval, sim_bridge.mpc.settings; "
            "assert 'casadi' not in sys.modules, [m for m in sys.modules if 'casadi' in m]")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
