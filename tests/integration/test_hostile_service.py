"""The third round of hostile testing, reproduced against the real service process: a rollout
helper that cannot be forked again, a service killed while its helper computes, changes that
could not be saved, a source clock that only creeps, a PARAM_SET that rebuilds the battery
policy, a clock that jumps ahead and back, battery reports that flap, and signals during
start-up. Each test fails on the service as it was before the fix (README, Reliability).

Tests that need root (an unprivileged user for the service, a process limit) skip without it."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from repo import ROOT

from sim_bridge.cli.sitl import make_run

NOBODY = 65534


def children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as stream:
            return [int(p) for p in stream.read().split()]
    except FileNotFoundError:
        return []


def gone(pid: int) -> bool:
    """Exited: no such process, or a zombie nobody has reaped yet."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except (FileNotFoundError, ProcessLookupError):
        return True


def descriptors(pid: int) -> int:
    return len(os.listdir(f"/proc/{pid}/fd"))


def sitl_args(run_dir: Path, *extra: str) -> list[str]:
    return ["--spawn-controller", "--x0", "chi0w", "--lambda", "auto", "--battery-energy", "40000",
            "--reach-radius", "3", "--no-plot", "--no-tlog", "--quiet", "--run-dir", str(run_dir), *extra]


class Watcher(threading.Thread):
    """Runs ``action(run)`` once ``when(run)`` holds, beside a SITL run in this process (it only
    reads the run's clock and texts and acts on the controller process from outside)."""

    def __init__(self, run, when, action):
        super().__init__(daemon=True)
        self.run_, self.when, self.action = run, when, action
        self.done = threading.Event()
        self.error: BaseException | None = None
        self.result = None

    def run(self) -> None:
        deadline = time.monotonic() + 300.0
        try:
            while not self.when(self.run_):
                if time.monotonic() > deadline or self.run_.finished:
                    raise AssertionError("the watched moment never came")
                time.sleep(0.002)
            self.result = self.action(self.run_)
        except BaseException as error:
            self.error = error
        finally:
            self.done.set()


def rounds_reported(run) -> int:
    return 0 if run.gcs is None else sum(text.startswith("Rollouts from") for text in list(run.gcs.texts))


def unprivileged() -> list[str]:
    """The command prefix that runs the service as ``nobody`` (skips where that cannot be done)."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None or shutil.which("prlimit") is None:
        pytest.skip("needs root, setpriv and prlimit (the service as an unprivileged user at a process limit)")
    prefix = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]
    probe = subprocess.run([*prefix, sys.executable, "-c", "import firmware_py.service.run"], cwd=ROOT,
                           env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True, timeout=60)
    if probe.returncode != 0:
        pytest.skip(f"the unprivileged user cannot run this checkout: {probe.stderr.strip()[-200:]}")
    return prefix


def test_a_helper_that_cannot_be_forked_again_costs_no_step_and_is_said_once():
    """The service as an unprivileged user; after the first round its process limit is reached
    (prlimit --nproc, as a systemd TasksMax or cgroup pids limit) and its helper is SIGKILLed. Before,
    every later round raised out of the control step: a zero command, DROP_BAD, a traceback, four
    descriptors leaked per attempt, and no word that the rollouts had stopped."""
    prefix = unprivileged()
    run_dir = Path(tempfile.mkdtemp(prefix="homing-nproc-"))
    run_dir.chmod(0o777)
    try:
        command = " ".join([*prefix, sys.executable, "-m", "firmware_py"])
        run, _ = make_run(sitl_args(run_dir, "--duration", "400", "--param", "FTC_ROLL_PER=20",
                                    "--controller-cmd", command))

        def limit_and_kill(run):
            pid = run.controller.proc.pid
            # lowered as the service's own user (root may lack CAP_SYS_RESOURCE in a container)
            subprocess.run([*prefix, "prlimit", f"--pid={pid}", "--nproc=1:1"], check=True)
            helpers = children(pid)
            assert len(helpers) == 1
            os.kill(helpers[0], signal.SIGKILL)
            return pid, descriptors(pid)

        watcher = Watcher(run, lambda r: rounds_reported(r) >= 1, limit_and_kill)
        counted = Watcher(run, lambda r: r.t_s >= 350.0, lambda r: descriptors(r.controller.proc.pid))
        watcher.start()
        counted.start()
        record = run.run()
        watcher.done.wait(10)
        counted.done.wait(10)
        assert watcher.error is None and counted.error is None, (watcher.error, counted.error)
        pid, fds_then = watcher.result
        assert counted.result <= fds_then + 1  # no descriptors left open by the failed forks
        assert record["completed"] and record["replies_missed"] == 0 and record["unsafe_commands"] == 0
        texts = run.gcs.texts
        warnings = [t for t in texts if "run in the control step" in t]
        assert len(warnings) == 1 and "Resource temporarily unavailable" in warnings[0], warnings
        assert rounds_reported(run) >= 12  # every 20 s from 120 s: in the control step once the helper is gone
        homing = [row for row in run.rows if 120.0 <= row.t_s < 400.0]
        assert homing and all(row.cmd_port != 0.0 for row in homing)  # no step answered with a zero command
        log = (run_dir / "controller.log").read_text()
        assert "error while handling" not in log and "handler_errors=0" in log and "DROP_BAD=0" in log
    finally:
        shutil.rmtree(run_dir, ignore_errors=True)


def test_a_service_killed_mid_round_leaves_no_helper_computing(tmp_path):
    """SIGKILL the service while its helper computes a round: the helper goes with it (it used to run
    on, reparented, until its round ended: tens of seconds of CPU beside the restarted service)."""
    run, _ = make_run(sitl_args(tmp_path, "--duration", "140", "--param", "FTC_ROLL_STEPS=100",
                                "--kill-controller", "125,2"))  # a round from 120 s at 100 model steps a
    # step lasts ~3000 steps, far past the kill at 125 s

    def helper_of(run):
        helpers = children(run.controller.proc.pid)
        assert len(helpers) == 1
        return helpers[0]

    found = Watcher(run, lambda r: r.t_s >= 121.0 and r.controller is not None, helper_of)
    found.start()
    checked = Watcher(run, lambda r: r.faults.killed_at_s is not None, lambda r: None)
    checked.start()
    outcome: dict = {}

    def watch_orphan():
        checked.done.wait(120)
        found.done.wait(1)
        helper = found.result
        deadline = time.monotonic() + 3.0
        while helper is not None and not gone(helper) and time.monotonic() < deadline:
            time.sleep(0.01)
        outcome["helper"], outcome["gone"] = helper, helper is not None and gone(helper)

    orphan = threading.Thread(target=watch_orphan, daemon=True)
    orphan.start()
    record = run.run()
    orphan.join(10)
    assert found.error is None and checked.error is None, (found.error, checked.error)
    assert outcome.get("helper") is not None and outcome["gone"], outcome
    assert record["controller_restarts"] == 1 and record["unsafe_commands"] == 0


# --- a source clock that only creeps forward -------------------------------------------------------

def test_a_creeping_source_clock_does_not_defeat_the_fix_timeout(start):
    """Real time: after the fixes stop, each ODOMETRY carries no fix and a time_usec 1 us after the
    last, so each is "newer". The fix's age was judged on the source clock alone, and 26 s later the
    thruster was still driven; now it is also judged on the controller's: NAV_FAILSAFE at
    FTC_FIX_TOUT."""
    from helpers_mavlink import mavlink

    s = start(config="param_defaults: {FTC_FIX_TOUT: 1.0}\n")
    s.connect_gcs()
    t_usec = 0

    def pump(duration: float, fix: bool):
        nonlocal t_usec
        controls, gcs = [], []
        end = time.monotonic() + duration
        while time.monotonic() < end:
            t_usec += 100_000 if fix else 1
            s.send_odometry(60.0, -20.0, 1.0, time_usec=t_usec) if fix else \
                s.send_odometry(float("nan"), float("nan"), 1.0, time_usec=t_usec)
            controls += [(time.monotonic(), m) for m in s.plant.drain(0.1) if m.get_type() == "HIL_ACTUATOR_CONTROLS"]
            gcs += s.gcs.drain()
        return controls, gcs

    pump(0.5, True)
    s.arm()
    controls, _ = pump(1.0, True)
    assert controls and controls[-1][1].controls[0] != 0.0
    fixes_ended = time.monotonic()
    controls, gcs = pump(4.0, False)
    driven = [t - fixes_ended for t, m in controls if m.controls[0] != 0.0]
    assert driven and max(driven) < 1.0 + 0.5  # FTC_FIX_TOUT, and a few periods of scheduling slack
    assert controls[-1][1].controls[0] == 0.0 and controls[-1][1].mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert any(m.get_type() == "STATUSTEXT" and "no position fix for 1 s" in m.text for m in gcs)
    modes = [m.custom_mode for m in gcs if m.get_type() == "HEARTBEAT"]
    from firmware_py.mavlink.identity import CUSTOM_MODE
    from firmware_py.modes import Mode
    assert modes[-1] == CUSTOM_MODE[Mode.NAV_FAILSAFE]
    assert not any(m.get_type() == "GLOBAL_POSITION_INT" for m in gcs[-10:])  # no stale position streamed
    assert s.terminate() == 0


# --- changes that could not be saved ---------------------------------------------------------------

@pytest.fixture
def param_fs(tmp_path):
    from helpers_files import Tmpfs

    fs = Tmpfs(tmp_path / "state")
    yield fs
    fs.close()


def armed_on_fs(start, fs, runtime):
    s = start(param_file=fs.path / "params.yaml", config=f"runtime_dir: {runtime}\n")
    s.connect_gcs()
    s.arm()
    return s


def test_a_change_that_cannot_be_saved_stays_in_force_is_critical_and_saved_once_it_can(start, param_fs, tmp_path):
    """Armed, the parameter folder read-only: DO_SET_HOME and PARAM_SET were acknowledged and only an
    ERROR said "not saved"; nothing was written once the folder was writable again. Now: in force,
    CRITICAL, retried, and "saved now"."""
    from helpers_mavlink import mavlink

    s = armed_on_fs(start, param_fs, tmp_path / "run")
    param_fs.remount("ro")
    ack = s.command(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 38.6940, -9.2200, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    said = s.gcs.wait("STATUSTEXT", lambda m: m.text.startswith("Parameters NOT saved"))
    assert said.severity == mavlink.MAV_SEVERITY_CRITICAL
    assert s.set_param("FTC_HOME_Y", -250.0, mavlink.MAV_PARAM_TYPE_REAL32).param_value == -250.0
    assert list((tmp_path / "run").iterdir())  # the restart marker
    param_fs.remount("rw")
    s.gcs.wait("STATUSTEXT", lambda m: m.text == "Parameters saved now", timeout=5.0)
    assert "FTC_HOME_Y: -250.0" in (param_fs.path / "params.yaml").read_text()
    assert not list((tmp_path / "run").iterdir())
    assert s.terminate() == 0


def test_a_crash_restart_never_resumes_homing_into_parameters_known_to_be_unsaved(start, param_fs, tmp_path):
    """Armed, read-only, FTC_HOME_Y = -250 acknowledged; SIGKILL; writable again; restart: it resumed
    homing, armed, to the old recovery point. Now it stays disarmed and says why."""
    from helpers_files import armed_on
    from helpers_mavlink import mavlink

    runtime = tmp_path / "run"
    s = armed_on_fs(start, param_fs, runtime)
    param_fs.remount("ro")
    assert s.set_param("FTC_HOME_Y", -250.0, mavlink.MAV_PARAM_TYPE_REAL32).param_value == -250.0
    s.proc.send_signal(signal.SIGKILL)
    s.proc.wait(10)
    param_fs.remount("rw")
    s2 = start(param_file=param_fs.path / "params.yaml", config=f"runtime_dir: {runtime}\n")
    s2.connect_gcs()
    assert not armed_on(s2)
    said = s2.gcs.saw("STATUSTEXT", lambda m: m.text.startswith("Not resuming homing: parameters changed"))
    assert said.severity == mavlink.MAV_SEVERITY_CRITICAL
    assert s2.param("FTC_HOME_Y").param_value == 0.0  # the change was lost with the process, and it is said
    assert (param_fs.path / "params.state.yaml").read_text() == "armed: false\n" and not list(runtime.iterdir())
    assert s2.terminate() == 0


# --- a PARAM_SET that rebuilds the battery policy; a clock that jumps ahead and back ---------------

POLICY_RUN = ("--battery-energy", "10000", "--duration", "400", "--param", "FTC_ROLL_PER=20")
PARAM_SET_RUN = ("--battery-energy", "10000", "--duration", "300", "--param", "FTC_ROLL_PER=20")


def test_a_param_set_mid_mission_does_not_throw_the_policys_decision_away(tmp_path):
    """Lockstep over UDP: FTC_POL_HYST 500 -> 501 at 160 s rebuilt the automatic law, which dropped the
    rollouts' choice (lambda 0.3 -> the policy's own at once, no blend) and waited 120 s for a round.
    Now the flight is the one without the PARAM_SET, command for command. (300 s, not POLICY_RUN's 400:
    the rollouts' last choice before the change comes at 144 s, a round after it every 20 s; the last
    100 s cost a third of the CPU.)"""
    reference, _ = make_run(sitl_args(tmp_path / "reference", *PARAM_SET_RUN))
    expected = reference.run()
    changed, _ = make_run(sitl_args(tmp_path / "changed", *PARAM_SET_RUN, "--param-at", "160:FTC_POL_HYST=501"))
    record = changed.run()
    assert record["params_set"] == [[160.0, "FTC_POL_HYST", 501.0]]
    assert [row.cmd_port for row in changed.rows] == [row.cmd_port for row in reference.rows]
    # the times of lambda_changes are when the ground-station link was polled (wall clock): the values
    assert [lam for _, lam in record["lambda_changes"]] == [lam for _, lam in expected["lambda_changes"]]
    assert len(expected["lambda_changes"]) >= 3
    assert record["j_e"] == expected["j_e"]


def test_after_the_navigation_clock_jumped_ahead_and_back_the_policy_goes_on(tmp_path):
    """Lockstep over UDP: time_usec 3 h ahead for 5 s at 200 s, then back. The policy and its rollouts
    stayed on the future clock: no decision and no round for the rest of the mission. Now a round
    comes first_s after the reset, and the command has no step across the jumps."""
    run, _ = make_run(sitl_args(tmp_path, *POLICY_RUN, "--clock-jump", "200,10800,5"))
    record = run.run()
    assert record["completed"] and record["unsafe_commands"] == 0 and record["replies_missed"] == 0
    texts = run.gcs.texts
    back = next(i for i, text in enumerate(texts) if text.startswith("Clock went back"))
    rounds = [float(text.split("t=")[1].split(" ")[0]) for text in texts[back:] if text.startswith("Rollouts from")]
    assert rounds and rounds[0] <= 205.0 + 120.0 + 1.0, texts[back:]
    around = [row.cmd_port for row in run.rows if 195.0 <= row.t_s <= 215.0]
    assert max(abs(b - a) for a, b in zip(around, around[1:])) < 5.0  # percentage points a step


# --- battery reports that flap ---------------------------------------------------------------------

def test_battery_reports_that_flap_are_not_believed_and_the_verdict_does_not_flap(start):
    """Lockstep, battery_remaining alternating 100 % / 0 % every second: each was believed, so 40 s gave
    37 policy log lines, 18 CRITICAL STATUSTEXTs and a system status toggling every second. Now: one
    WARNING that the reports are implausible, a verdict that does not flap (the vehicle held still
    against its 0.2 m/s through the water reads as an adverse current: nothing fits, said once), a
    steady system status."""
    from helpers_mavlink import mavlink

    s = start("--lockstep", config="param_defaults: {FTC_BATT_J: 200000.0, FTC_TF: 600.0}\n")
    s.connect_gcs()
    s.send_odometry(60.0, 50.0, 1.0, time_usec=1)
    s.controls(1, timeout=10.0)
    s.arm()
    gcs = []
    for k in range(1, 451):  # 45 s of simulated time at 10 Hz
        stamp = k * 100_000
        if k % 10 == 0:  # BATTERY_STATUS at 1 Hz: 100 %, 0 %, 100 %, ...
            s.plant.mav.battery_status_send(0, 0, 0, 2000, [15200] + [65535] * 9, 250, -1, -1,
                                            100 if (k // 10) % 2 else 0)
        s.send_odometry(60.0, 50.0, 1.0, time_usec=stamp)
        s.controls(stamp, timeout=5.0)
        gcs += s.gcs.drain()
    gcs += s.gcs.drain(0.5)
    texts = [(m.severity, m.text) for m in gcs if m.get_type() == "STATUSTEXT"]
    assert [t for _, t in texts if "implausible" in t] != [] and sum("implausible" in t for _, t in texts) == 1
    assert len([t for sev, t in texts if sev <= mavlink.MAV_SEVERITY_CRITICAL and "Battery" in t]) <= 1, texts
    # system_status is CRITICAL from the one text to its "fits ... again" (HEARTBEAT is 1 Hz of wall time,
    # so it samples this lockstep run too seldom to count the toggles)
    assert not any("fits the energy left again" in t for _, t in texts)
    counters = {m.name: m.value for m in gcs if m.get_type() == "NAMED_VALUE_INT"}
    assert counters.get("DROP_BAT", 0) >= 20
    assert s.terminate() == 0


# --- signals during start-up --------------------------------------------------------------------

def wait_until_stop_signals_caught(pid: int, timeout_s: float = 60.0) -> None:
    """Wait until process ``pid`` catches SIGTERM (its SigCgt mask in /proc), which the entry module
    installs after SIGINT: the point from which it promises exit 0. Timing it instead (a guess at the
    interpreter's start-up) sent the signal before that point on a busy machine. (SIGINT's own bit
    says nothing: the interpreter catches SIGINT during its start-up.)"""
    bit = 1 << (signal.SIGTERM - 1)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with open(f"/proc/{pid}/status") as status:
            caught = next(int(line.split()[1], 16) for line in status if line.startswith("SigCgt:"))
        if caught & bit:
            return
        time.sleep(0.001)
    raise AssertionError(f"process {pid} never caught SIGTERM within {timeout_s} s")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_during_start_up_exits_0_with_one_line(tmp_path, signum):
    """SIGINT in the first ~0.75 s printed a KeyboardInterrupt traceback and exited -2 (7 of 12 tries),
    SIGTERM in the first ~0.4 s exited -15. The entry module now takes both before anything else loads;
    only the interpreter's own start-up is before that. Each try signals the process once it has the
    handler, then later by steps of 80 ms, well into the service's start-up."""
    from helpers_mavlink import free_udp_port

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for delay in [k * 0.08 for k in range(8)]:
        proc = subprocess.Popen([sys.executable, "-m", "firmware_py", "--plant", f"udpin:127.0.0.1:{free_udp_port()}",
                                 "--gcs", f"udpout:127.0.0.1:{free_udp_port()}", "--param-file",
                                 str(tmp_path / "params.yaml")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=env, cwd=ROOT)
        wait_until_stop_signals_caught(proc.pid)
        time.sleep(delay)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 0 and "Traceback" not in err and "Traceback" not in out, (delay, err, out)
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) <= 1, (delay, err)  # the one line (during start-up), or none (stopped by the loop)
        assert not children(proc.pid)


# --- a live controller held up on a busy machine -------------------------------------------------

def test_a_live_controller_held_up_past_the_reply_timeout_is_waited_for_in_lockstep(tmp_path):
    """Lockstep beside other jobs: a reply can come later than --reply-timeout (the rollouts' niced
    helper behind a CPU-bound job). The plant stepped on without it, so the flight depended on the
    machine's load (a test's two runs differed from the first round on). Now a spawned controller
    that is alive is waited for (counted as slow, not missed), and the flight is the quiet one."""
    args = ["--spawn-controller", "--x0", "chi0w", "--lambda", "0.05", "--duration", "60", "--no-plot",
            "--no-tlog", "--quiet", "--reply-timeout", "0.05"]
    quiet, _ = make_run([*args, "--run-dir", str(tmp_path / "quiet")])
    expected = quiet.run()
    held, _ = make_run([*args, "--run-dir", str(tmp_path / "held")])

    def stop_for_a_while(run):  # SIGSTOP: alive, but no reply for 0.3 s, six reply timeouts
        pid = run.controller.proc.pid
        os.kill(pid, signal.SIGSTOP)
        time.sleep(0.3)
        os.kill(pid, signal.SIGCONT)

    stopper = Watcher(held, lambda r: r.t_s >= 20.0 and r.controller is not None, stop_for_a_while)
    stopper.start()
    record = held.run()
    stopper.done.wait(10)
    assert stopper.error is None, stopper.error
    assert record["replies_missed"] == 0 and record["replies_slow"] >= 1, record
    assert [row.cmd_port for row in held.rows] == [row.cmd_port for row in quiet.rows]
    assert record["j_ise"] == expected["j_ise"] and record["j_e"] == expected["j_e"]
