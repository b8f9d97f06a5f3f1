"""The battery policy's rounds in a helper process (firmware_py.service.rollout_helper): the same
Outlook at the same control step as the in-process planner (lockstep), the same Outlook late
but never blocking in real time, a helper that dies or a state the model refuses abandons the
round with one line and the next round starts a new helper, its priority below the loop's, and
the service starting and stopping it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.model.plant import Scenario
from firmware_py.model.rollout import RolloutFactory
from firmware_py.planner import COAST, PlannerSettings, RolloutPlanner, Standing
from firmware_py.service.rollout_helper import (
    HELPER_NICE,
    PROCESS_NAME,
    HelperPlanner,
    RolloutHelper,
)

TABLE = load_table(default_table_path())
THETAS = {row.lam: row.theta for row in TABLE.rows}
MODEL = RolloutFactory(Scenario(), TABLE.lower, TABLE.upper, (3.0, 6.0))
SETTINGS = PlannerSettings(period_s=100.0, steps_per_tick=500, first_s=0.0)


#: The stall limit where a stall is not what is tested: a runaway detector for the niced helper behind
#: other jobs on a slow or busy machine (the service's own STALL_S is 10 s).
BUSY_MACHINE_STALL_S = 120.0

def standing(t=0.0, time_left=40.0, state=(40.0, 30.0, 1.0, 0.1, 0.0, 0.0)):
    return Standing(t, state, False, (0.02, -0.01), 20_000.0, time_left)


@pytest.fixture(scope="module")
def helper():
    helper = RolloutHelper()
    helper.start()
    yield helper
    helper.close()


def run(planner, stand, in_force=THETAS[0.5], tick_s=0.0, longest=None, limit_s=120.0):
    """Ticks until the round's Outlook (and the number of ticks it took); ``longest``: a list that
    gets the longest single step (s). A planner that is not paced (real time) is given at least a
    millisecond a tick, as a control loop would; ``limit_s`` only catches a hang."""
    assert planner.due(stand.t_s)
    planner.begin(stand, in_force, 30.0)
    if not getattr(planner, "paced", True):
        tick_s = max(tick_s, 0.001)
    worst, tick, deadline = 0.0, 0, time.monotonic() + limit_s
    while time.monotonic() < deadline:
        tick += 1
        started = time.perf_counter()
        outlook = planner.advance()
        worst = max(worst, time.perf_counter() - started)
        if outlook is not None:
            if longest is not None:
                longest.append(worst)
            return outlook, tick
        time.sleep(tick_s)
    raise AssertionError("no outlook")


def test_paced_rounds_give_the_in_process_outlook_at_the_same_step(helper):
    in_step = RolloutPlanner(MODEL, THETAS, SETTINGS)
    offloaded = HelperPlanner(MODEL, THETAS, SETTINGS, helper, stall_s=BUSY_MACHINE_STALL_S)
    offloaded.paced = True
    expected, expected_ticks = run(in_step, standing())
    longest = []
    started = time.perf_counter()
    outlook, ticks = run(offloaded, standing(), longest=longest)
    whole = time.perf_counter() - started
    # each step waited for its share of the round only (~500 model steps), not for the round: a ratio
    # in this run, not a time (a niced helper beside other jobs is slow, and so is every share)
    assert longest[0] < 0.5 * whole
    assert expected_ticks == -(-401 * (len(THETAS) + 1) // 500) == ticks  # 401 steps x (sets + coasting)
    assert outlook == expected and set(outlook.final_m) == {*THETAS, COAST}
    assert offloaded.rounds == 1 and offloaded.late_rounds == 0 and not offloaded.running
    # the next round is scheduled as in the step, and it is another round's answer
    assert not offloaded.due(50.0) and offloaded.due(100.0)
    again, _ = run(offloaded, standing(t=100.0, time_left=20.0))
    assert again == run(RolloutPlanner(MODEL, THETAS, SETTINGS), standing(t=100.0, time_left=20.0))[0]


def test_real_time_never_waits_and_takes_a_late_round_when_it_comes(helper):
    offloaded = HelperPlanner(MODEL, THETAS, PlannerSettings(period_s=100.0, steps_per_tick=100_000, first_s=0.0),
                              helper, stall_s=BUSY_MACHINE_STALL_S)
    assert offloaded.due(0.0)
    expected = RolloutPlanner(MODEL, THETAS, PlannerSettings(steps_per_tick=100_000))
    expected.begin(standing(time_left=300.0), THETAS[0.5], 30.0)
    started = time.perf_counter()
    in_step = expected.advance()  # the same round in the step: what the loop would have waited for
    round_s = time.perf_counter() - started
    offloaded.begin(standing(time_left=300.0), THETAS[0.5], 30.0)  # one step's worth, ~30k model steps
    started = time.perf_counter()
    assert offloaded.advance() is None  # its step: not done yet, and the loop did not wait for it
    assert time.perf_counter() - started < 0.5 * round_s  # a ratio in this run, not a time
    outlook = None
    while outlook is None and time.perf_counter() - started < 30.0:
        time.sleep(0.01)
        outlook = offloaded.advance()
    assert outlook == in_step
    assert offloaded.late_rounds == 1


def test_a_refused_state_abandons_the_round_with_the_in_process_error(helper):
    bad = standing(state=(float("nan"), 0.0, 0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError) as in_step:
        RolloutPlanner(MODEL, THETAS, SETTINGS).begin(bad)
    offloaded = HelperPlanner(MODEL, THETAS, SETTINGS, helper, stall_s=BUSY_MACHINE_STALL_S)
    offloaded.paced = True
    offloaded.due(0.0)
    offloaded.begin(bad)
    with pytest.raises(ValueError) as error:
        for _ in range(20):
            offloaded.advance()
    assert str(error.value) == str(in_step.value) and not offloaded.running
    assert run(offloaded, standing(t=100.0))[0] is not None  # the helper serves the next round


def test_a_dead_helper_abandons_its_round_and_the_next_round_restarts_it():
    helper = RolloutHelper()
    helper.start()
    try:
        slow = PlannerSettings(period_s=100.0, steps_per_tick=100, first_s=0.0)
        offloaded = HelperPlanner(MODEL, THETAS, slow, helper, stall_s=BUSY_MACHINE_STALL_S)
        offloaded.paced = True
        offloaded.due(0.0)
        offloaded.begin(standing(time_left=300.0))
        offloaded.advance()
        os.kill(helper.process.pid, signal.SIGKILL)
        with pytest.raises(ValueError, match=r"rollout helper exited \(code -9\)"):
            for _ in range(1000):
                offloaded.advance()
        assert not offloaded.running and helper.starts == 1
        outlook, _ = run(offloaded, standing(t=100.0, time_left=10.0))
        assert helper.starts == 2 and outlook == run(RolloutPlanner(MODEL, THETAS, slow),
                                                     standing(t=100.0, time_left=10.0))[0]
    finally:
        helper.close()
    assert helper.process is None


def test_the_helper_runs_below_the_control_loop(helper):
    with open(f"/proc/{helper.process.pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    parent_nice = os.getpriority(os.PRIO_PROCESS, 0)
    assert int(fields[16]) == min(parent_nice + HELPER_NICE, 19)  # field 19 of stat: nice
    assert os.sched_getscheduler(helper.process.pid) == os.SCHED_OTHER


def children(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children") as stream:
        return [int(p) for p in stream.read().split()]


def test_the_service_starts_the_helper_and_stops_it_on_exit(tmp_path):
    from helpers_mavlink import free_udp_port

    service = subprocess.Popen([sys.executable, "-m", "firmware_py", "--plant", f"udpin:127.0.0.1:{free_udp_port()}",
                                "--gcs", f"udpin:127.0.0.1:{free_udp_port()}", "--param-file",
                                str(tmp_path / "params.yaml")], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
    try:
        deadline = time.monotonic() + 30.0
        helpers: list[int] = []
        while not helpers and time.monotonic() < deadline:
            time.sleep(0.1)
            helpers = children(service.pid)
        assert len(helpers) == 1, "no rollout helper"
        name, deadline = "", time.monotonic() + 10.0  # it names itself once forked (a busy machine: later)
        while name != PROCESS_NAME and time.monotonic() < deadline:
            with open(f"/proc/{helpers[0]}/comm") as comm:
                name = comm.read().strip()
            time.sleep(0.02)
        assert name == PROCESS_NAME
        service.send_signal(signal.SIGTERM)
        assert service.wait(10.0) is not None
        deadline = time.monotonic() + 5.0
        while not _is_zombie(helpers[0]) and time.monotonic() < deadline:  # reaped, or soon (reparented)
            time.sleep(0.05)
        assert _is_zombie(helpers[0])
    finally:
        if service.poll() is None:
            service.kill()
            service.wait()


def _is_zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def test_a_cancelled_round_is_dropped_and_the_next_paced_round_does_not_wait_for_it(helper):
    slow = PlannerSettings(period_s=100.0, steps_per_tick=200, first_s=0.0)
    offloaded = HelperPlanner(MODEL, THETAS, slow, helper, stall_s=BUSY_MACHINE_STALL_S)
    offloaded.paced = True
    offloaded.due(0.0)
    offloaded.begin(standing(time_left=1500.0))  # ~300k model steps: about a second of the helper's CPU
    offloaded.advance()
    offloaded.cancel()  # a disarm
    assert not offloaded.running
    longest = []
    outlook, _ = run(offloaded, standing(t=100.0, time_left=20.0), longest=longest)
    assert longest[0] < 0.2, longest  # under the SITL's 0.25 s lockstep reply timeout
    assert outlook == run(RolloutPlanner(MODEL, THETAS, slow), standing(t=100.0, time_left=20.0))[0]


def test_a_stuck_helper_gives_up_the_round_in_real_time_without_blocking_and_is_replaced():
    helper = RolloutHelper()
    helper.start()
    try:
        offloaded = HelperPlanner(MODEL, THETAS, PlannerSettings(period_s=100.0, steps_per_tick=10_000, first_s=0.0),
                                  helper, stall_s=1.0)
        offloaded.due(0.0)
        offloaded.begin(standing(time_left=1500.0))
        os.kill(helper.process.pid, signal.SIGSTOP)
        stuck = helper.process
        started, worst = time.monotonic(), 0.0
        with pytest.raises(ValueError, match="rollout helper stalled for 1 s"):
            while time.monotonic() - started < 10.0:
                step = time.perf_counter()
                try:
                    offloaded.advance()
                finally:
                    worst = max(worst, time.perf_counter() - step)
                time.sleep(0.01)
        assert worst < 0.5 and not stuck.is_alive() and not offloaded.running
        assert offloaded.due(100.0)  # the policy's rounds go on, with a new helper
        offloaded.stall_s = 60.0  # (its start-up beside other jobs can take longer than the 1 s tested above)
        outlook, _ = run(offloaded, standing(t=100.0, time_left=10.0))
        assert outlook is not None and helper.starts == 2
    finally:
        helper.close()


@pytest.mark.parametrize("state", ["busy", "stopped"])
def test_close_stops_a_busy_or_stopped_helper_at_once(state):
    helper = RolloutHelper()
    helper.start()
    offloaded = HelperPlanner(MODEL, THETAS, PlannerSettings(period_s=100.0, steps_per_tick=100, first_s=0.0), helper,
                              stall_s=BUSY_MACHINE_STALL_S)
    offloaded.due(0.0)
    offloaded.begin(standing(time_left=1500.0))
    process = helper.process
    if state == "stopped":
        os.kill(process.pid, signal.SIGSTOP)
    started = time.monotonic()
    helper.close()
    assert time.monotonic() - started < 2.5 and not process.is_alive()
    assert process.exitcode in (-signal.SIGTERM, -signal.SIGKILL)  # a fatal signal ends even a stopped process


def test_a_helper_restarted_after_the_service_took_its_signals_still_ends_on_sigterm():
    """The service installs its SIGTERM handler (and a wake-up descriptor) after the first fork; a
    helper forked later (a restart) must not inherit them, or SIGTERM would not end it."""
    import socket

    reader, writer = socket.socketpair()
    writer.setblocking(False)
    previous = signal.signal(signal.SIGTERM, lambda *_: None)
    old_fd = signal.set_wakeup_fd(writer.fileno())
    helper = RolloutHelper()
    try:
        helper.start()
        process = helper.process
        started = time.monotonic()
        helper.close()
        assert time.monotonic() - started < 0.9 and process.exitcode == -signal.SIGTERM
    finally:
        signal.set_wakeup_fd(old_fd)
        signal.signal(signal.SIGTERM, previous)
        reader.close()
        writer.close()


def open_descriptors() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_a_helper_that_cannot_be_forked_again_runs_the_rounds_in_the_step_and_is_retried(monkeypatch):
    """A process limit (or ENOMEM) after the helper died: the rounds run in the control step, ending at
    the in-process planner's step; one WARNING; no descriptor left open by the failed forks; the
    start retried only as the backoff allows, and a NOTICE once the helper runs again."""
    import errno

    clock = [0.0]
    helper = RolloutHelper(clock=lambda: clock[0])
    helper.start()
    real_fork = os.fork

    def no_fork():
        raise BlockingIOError(errno.EAGAIN, os.strerror(errno.EAGAIN))

    try:
        offloaded = HelperPlanner(MODEL, THETAS, SETTINGS, helper, stall_s=BUSY_MACHINE_STALL_S)
        offloaded.paced = True
        run(offloaded, standing())
        os.kill(helper.process.pid, signal.SIGKILL)
        helper.process.join(5.0)
        monkeypatch.setattr(os, "fork", no_fork)
        expected = run(RolloutPlanner(MODEL, THETAS, SETTINGS), standing(t=100.0))
        assert run(offloaded, standing(t=100.0)) == expected  # in the step: the same outlook at the same step
        severity, text = offloaded.take_notice()
        assert severity == "WARNING" and "Resource temporarily unavailable" in text and "control step" in text
        assert helper.failures == 1 and helper.degraded
        descriptors = open_descriptors()  # the dead helper's pipe closed by the first attempt
        for k in range(2, 8):  # more rounds: in the step, no more warnings, a retry only once the backoff allows
            clock[0] += 0.6
            assert run(offloaded, standing(t=100.0 * k))[0] is not None
            assert offloaded.take_notice() is None
        assert helper.failures == 3  # tried at 0 s, 1.2 s (>= 0 + 1 s) and 3.6 s (>= 1.2 + 2 s), not in between
        assert open_descriptors() == descriptors
        monkeypatch.setattr(os, "fork", real_fork)
        clock[0] += 2.0  # the backoff after the third failure is 4 s
        assert run(offloaded, standing(t=800.0))[0] is not None and not helper.alive  # still in the step
        clock[0] += 2.0
        outlook, _ = run(offloaded, standing(t=900.0))
        assert helper.alive and helper.starts == 2 and not helper.degraded
        assert offloaded.take_notice() == ("NOTICE", "Rollout helper running again: rounds off the control loop")
        assert outlook == run(RolloutPlanner(MODEL, THETAS, SETTINGS), standing(t=900.0))[0]
    finally:
        monkeypatch.setattr(os, "fork", real_fork)
        helper.close()


def test_the_service_core_flies_every_step_while_the_helper_cannot_be_forked(monkeypatch):
    """The controller core with the service's planners: a helper that cannot be started never
    costs a step its command nor raises out of the step; the WARNING comes once, and the rounds
    run in the step."""
    import errno

    from helpers_core import TABLE, odometry

    from firmware_py import inputs as I
    from firmware_py import law_selector as C
    from firmware_py.controller import Controller
    from firmware_py.geo import DEFAULT_ORIGIN
    from firmware_py.model.paper import CHI_0W
    from firmware_py.model.plant import Plant
    from firmware_py.model.rollout import ServiceRollouts
    from firmware_py.model.vehicle import PAPER
    from firmware_py.params import ParamStore
    from firmware_py.service.param_registry import registry
    from firmware_py.service.rollout_helper import HelperPlanners

    def no_fork():
        raise BlockingIOError(errno.EAGAIN, "no fork")

    monkeypatch.setattr(os, "fork", no_fork)
    store = ParamStore(registry(), C.param_fixups(TABLE))
    store.update(dict(FTC_LAMBDA=-1.0, FTC_BATT_J=14_000.0, FTC_TF=300.0, FTC_ROLL_PER=30.0))
    c = Controller(store, TABLE, 0.5, DEFAULT_ORIGIN, rollouts=ServiceRollouts(PAPER))
    helper = RolloutHelper()
    c.use_planners(HelperPlanners(helper))
    plant = Plant(Scenario(x0=CHI_0W, duration=300.0, battery_energy_j=14_000.0))
    c.arm(0.0)
    events, commands = [], []
    while not plant.done:
        t = plant.t_s
        c.on_input(I.Battery(voltage=15.8, current=1.8, remaining=plant.battery.remaining_fraction,
                             energy_consumed=plant.battery.energy_used_j, charge_consumed=None), t)
        out = c.lockstep(odometry(t, plant.state))
        events += c.take_events()
        commands.append((out.mode.name, out.a_port))
        plant.command(out.a_port, out.a_stbd)
        plant.step()
    c.close()
    homing = [a for mode, a in commands if mode == "HOMING"]
    assert len(homing) == len(commands) and all(a != 0.0 for a in homing)  # every step flew the law
    warnings = [e.text for e in events if "control step" in e.text]
    assert len(warnings) == 1 and warnings[0].startswith("rollout helper not started: no fork"), warnings
    assert sum(e.text.startswith("Rollouts from") for e in events) >= 5  # at 120, 150, ... s, in the step
    assert not any("abandoned" in e.text for e in events) and not helper.alive
