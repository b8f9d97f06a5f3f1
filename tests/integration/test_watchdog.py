"""The systemd watchdog, with the real homing-controller process and a real NOTIFY_SOCKET (a bound
AF_UNIX datagram socket standing in for the service manager): READY=1 once the links are open,
WATCHDOG=1 from the control loop at half of WATCHDOG_USEC, none while the process is stopped,
STOPPING=1 at the end; and a restart after the watchdog's kill, as the unit's ExecStopPost records
it for the next start.

Every wait is a hang detector sized for a machine 5x slower than the CI's; rates are checked
loosely (at least, and at most, so many pings in a window). The figures are in
docs/configuration.md ("The watchdog").
"""

from __future__ import annotations

import errno
import os
import shlex
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

import pytest
from helpers_mavlink import NO_NUMPY_LAUNCHER, ROOT, mavlink

pytestmark = pytest.mark.sitl

#: The tests' WatchdogSec: pings every 0.5 s.
WATCHDOG_S = 1.0
READY, WATCHDOG, STOPPING = "READY=1", "WATCHDOG=1", "STOPPING=1"
INT32 = mavlink.MAV_PARAM_TYPE_INT32
UNIT = ROOT / "deploy" / "homing-controller.service"
#: The service with core dumps off (SIGABRT, the watchdog's signal, would write one into the tree).
NO_CORE_LAUNCHER = [sys.executable, "-c",
                    "import resource; resource.setrlimit(resource.RLIMIT_CORE, (0, 0)); " + NO_NUMPY_LAUNCHER]


class NotifySocket:
    """The service manager's end: every notification received, as its list of fields."""

    def __init__(self) -> None:
        self.folder = tempfile.TemporaryDirectory(prefix="sdn")  # short: sun_path holds 107 bytes
        self.path = os.path.join(self.folder.name, "notify")
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(self.path)

    def env(self, watchdog_s: float | None = WATCHDOG_S, **more: str) -> dict[str, str]:
        env = {"NOTIFY_SOCKET": self.path, **more}
        if watchdog_s is not None:
            env["WATCHDOG_USEC"] = str(round(watchdog_s * 1e6))
        return env

    def receive(self, timeout: float) -> list[str] | None:
        self.sock.settimeout(max(timeout, 1e-6))
        try:
            return self.sock.recv(4096).decode().split("\n")
        except socket.timeout:
            return None

    def wait(self, field: str, timeout: float) -> list[str]:
        """The next notification holding ``field`` (those before it are dropped)."""
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            fields = self.receive(left)
            if fields is not None and field in fields:
                return fields
        raise AssertionError(f"no {field} within {timeout} s")

    def count(self, field: str, window: float) -> int:
        """How many notifications holding ``field`` arrive in the next ``window`` s."""
        n, deadline = 0, time.monotonic() + window
        while (left := deadline - time.monotonic()) > 0:
            fields = self.receive(left)
            n += fields is not None and field in fields
        return n

    def drain(self) -> int:
        n = 0
        while self.receive(1e-6) is not None:
            n += 1
        return n

    def close(self) -> None:
        self.sock.close()
        self.folder.cleanup()


@pytest.fixture
def notify():
    listener = NotifySocket()
    yield listener
    listener.close()


def stopped(pid: int) -> bool:
    """The process is in the stopped state (T), as SIGSTOP leaves it."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
        return stat.read().rsplit(")", 1)[1].split()[0] == "T"


def wait_until(condition, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"not {what} within {timeout} s")
        time.sleep(0.01)


@pytest.mark.parametrize("loop", ["real-time", "lockstep"])
def test_ready_once_the_links_are_open_then_pings_from_the_loop_that_a_stop_stops(start, notify, loop):
    s = start(*(["--lockstep"] if loop == "lockstep" else []), env=notify.env())
    first = notify.receive(30.0)  # start-up: 1-2 s of CPU here
    assert first is not None and first[0] == READY, first  # nothing is said before READY
    assert any(field.startswith("STATUS=") for field in first), first
    # Up means up: the plant link's port is bound by now, and the ground station hears a HEARTBEAT.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe, pytest.raises(OSError) as taken:
        probe.bind(("127.0.0.1", s.plant_port))
    assert taken.value.errno == errno.EADDRINUSE
    s.connect_gcs(timeout=10.0)

    # WATCHDOG=1 every WATCHDOG_S / 2 (8 in 4 s): not fewer than half, and not one per 10 Hz tick (40).
    pings = notify.count(WATCHDOG, 4.0)
    assert 4 <= pings <= 16, pings

    # A stalled process sends none: SIGSTOP for 2 x WatchdogSec.
    os.kill(s.proc.pid, signal.SIGSTOP)
    try:
        wait_until(lambda: stopped(s.proc.pid), 10.0, "stopped")
        notify.drain()  # sent before it stopped
        assert notify.count(WATCHDOG, 2 * WATCHDOG_S) == 0
    finally:
        os.kill(s.proc.pid, signal.SIGCONT)
    notify.wait(WATCHDOG, 10.0)
    assert notify.count(WATCHDOG, 2.0) >= 2  # 4 at the cadence

    assert s.terminate() == 0
    assert notify.wait(STOPPING, 5.0)[0] == STOPPING


def test_a_loop_stalled_in_a_step_sends_no_pings_though_the_process_runs(tmp_path, notify, monkeypatch):
    """Lockstep, homing-sitl flying the real controller: its rollout helper is SIGSTOPped mid-round, so
    the controller's next paced step waits for it (up to STALL_S, 10 s, before giving it up), inside
    the loop while the process runs on. A pinger beside the loop (a thread, a timer) would keep
    pinging; the loop's own pings stop, and come back once the step gives the helper up."""
    from sim_bridge.cli.sitl import make_run

    for name, value in notify.env().items():  # the spawned controller inherits the environment
        monkeypatch.setenv(name, value)
    run, _ = make_run(["--spawn-controller", "--x0", "chi0w", "--lambda", "auto", "--battery-energy", "40000",
                       "--reach-radius", "3", "--no-plot", "--no-tlog", "--quiet", "--run-dir", str(tmp_path),
                       "--duration", "135", "--param", "FTC_ROLL_STEPS=100"])  # a round from 120 s, ~30 steps
    notes: dict = {}

    def stall_the_helper():
        deadline = time.monotonic() + 300.0  # the run to 121 s: a few seconds here
        while not (run.t_s >= 121.0 and run.controller is not None and run.controller.proc is not None):
            if time.monotonic() > deadline or run.finished:
                notes["error"] = "121 s never came"
                return
            time.sleep(0.002)
        pid = run.controller.proc.pid
        with open(f"/proc/{pid}/task/{pid}/children") as stream:
            helpers = [int(p) for p in stream.read().split()]
        notes["controller"], notes["helpers"] = pid, helpers
        for helper in helpers:
            os.kill(helper, signal.SIGSTOP)
        notes["stopped_at"] = time.monotonic()
        time.sleep(3 * WATCHDOG_S)  # within the stall (10 s): the controller process itself runs on
        notes["state"] = [stopped(pid), stopped(helpers[0])]

    pings: list[float] = []

    def listen():
        while not run.finished:
            fields = notify.receive(0.2)
            if fields is not None and WATCHDOG in fields:
                pings.append(time.monotonic())

    staller = threading.Thread(target=stall_the_helper, daemon=True)
    listener = threading.Thread(target=listen, daemon=True)
    staller.start()
    listener.start()
    record = run.run()
    staller.join(10)
    listener.join(10)
    assert "error" not in notes and len(notes["helpers"]) == 1, notes
    stopped_at = notes["stopped_at"]
    before = [t for t in pings if t <= stopped_at]
    after = [t for t in pings if t > stopped_at]
    assert before and after, (len(before), len(after))
    gap = after[0] - before[-1]
    assert gap >= 2 * WATCHDOG_S, gap  # the watchdog would have fired: 10 s here, the helper's stall timeout
    assert notes["state"] == [False, True], notes  # the loop, not the controller's process, had stopped
    assert record["unsafe_commands"] == 0


def test_a_watchdog_pid_that_is_not_the_service_gets_no_pings_but_ready_comes(start, notify):
    s = start(env=notify.env(WATCHDOG_PID=str(os.getpid())))  # the watchdog is this test's, not the service's
    assert notify.wait(READY, 30.0)[0] == READY
    assert notify.count(WATCHDOG, 2.0) == 0
    assert s.terminate() == 0


def run_exec_stop_post(result: str, runtime_dir) -> None:
    """What systemd does once the unit's process has ended: run its ExecStopPost with $SERVICE_RESULT
    and $RUNTIME_DIRECTORY set. The line holds only "$$" (systemd's escape of a literal "$"), so
    undoing that escape is all of systemd's expansion it needs."""
    lines = [line for line in UNIT.read_text().splitlines() if line.startswith("ExecStopPost=")]
    assert len(lines) == 1, lines
    command = lines[0].removeprefix("ExecStopPost=").removeprefix("-")
    assert "$" not in command.replace("$$", ""), command
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "SERVICE_RESULT": result,
           "RUNTIME_DIRECTORY": str(runtime_dir)}
    subprocess.run(shlex.split(command.replace("$$", "$")), env=env, check=True, timeout=30)


def log_lines(s, text: str) -> list[str]:
    return [line for line in s.stdout.splitlines() if text in line]


@pytest.mark.parametrize("result, ftc_resume", [("watchdog", 1), ("watchdog", 0), ("signal", 1)])
def test_a_restart_by_the_watchdog_while_armed_is_critical_and_resumes_only_under_ftc_resume(
        start, tmp_path, result, ftc_resume):
    runtime = tmp_path / "run"
    runtime.mkdir(mode=0o700)
    env = {"RUNTIME_DIRECTORY": str(runtime)}  # the unit's RuntimeDirectory, kept across its restarts
    s = start(launcher=NO_CORE_LAUNCHER, env=env)
    s.connect_gcs()
    if not ftc_resume:
        assert s.set_param("FTC_RESUME", 0, INT32).param_value == 0
    s.arm()
    if result == "watchdog":  # systemd's kill when no ping came for WatchdogSec: SIGABRT, then SIGCONT
        os.kill(s.proc.pid, signal.SIGABRT)
        assert s.proc.wait(30) == -signal.SIGABRT
        assert "Fatal Python error: Aborted" in s.stderr  # where the loop was is in the journal
    else:  # killed otherwise (an OOM kill, an operator's SIGKILL)
        s.proc.kill()
        s.proc.wait(30)
    run_exec_stop_post(result, runtime)

    s2 = start(param_file=s.param_file, env=env)
    hb = s2.connect_gcs()
    armed = bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    said = log_lines(s2, "Restarted by the watchdog")
    if result == "watchdog":
        assert armed == bool(ftc_resume)
        assert len(said) == 1 and " CRITICAL Restarted" in said[0], s2.stdout
        assert ("homing resumed (FTC_RESUME 1)" if ftc_resume else "not resumed (FTC_RESUME 0)") in said[0]
        s2.gcs.saw("STATUSTEXT", lambda m: m.text.startswith("Restarted by the watchdog")
                   and m.severity == mavlink.MAV_SEVERITY_CRITICAL)
    else:
        assert armed and not said, s2.stdout  # an ordinary restart resumes as before, said as a NOTICE
        assert log_lines(s2, "Resuming homing after a restart")
    assert not (runtime / "service-result").exists()  # said once: the next restart is judged afresh
    assert s2.terminate() == 0
