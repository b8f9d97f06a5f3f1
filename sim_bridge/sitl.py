"""homing-sitl: the MEDUSA plant as a MAVLink endpoint for the real homing-controller.

The bridge stands in for the vehicle's navigation system, battery monitor and
thrusters. On the controller's plant link it sends HEARTBEAT (1 Hz wall),
ODOMETRY (every step: local NED pose, body velocities, time_usec = simulated
time) and BATTERY_STATUS (1 Hz simulated), and it drives the thrusters with the
HIL_ACTUATOR_CONTROLS it gets back (controls[0] port, [1] starboard, in -1..1).

Lockstep (default): send the state, wait for the reply that carries its
time_usec (at most --reply-timeout s of wall time), step the physics by dT.
A missed reply is counted; the plant keeps the last command until the thruster
driver's watchdog (--command-timeout s of simulated time) cuts it to 0, and goes on.
Real time (--realtime [--speed K]): the plant steps on its own clock, K times
wall-clock, and the controller runs its own fixed-rate loop.

The plant is sim_bridge.evaluator.Scenario's step and power: the same model as
homing-eval. With --spawn-controller the bridge starts homing-controller on
free loopback ports, sets its parameters and arms it over MAVLink as a ground
station would, and stops it at the end. Every run writes a run folder
(mavlink.tlog, states.csv, summary.json and, with matplotlib, trajectory.png).
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import math
import os
import random
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from firmware_py.coefficients import CoefficientFileError, default_table_path
from firmware_py.hold import HoldGate
from firmware_py.side import Side
from sim_bridge import medusa, runlog
from sim_bridge.battery import DEFAULT_USABLE_ENERGY_J, Battery, BatteryParams
from sim_bridge.cli_common import (OneLineParser, add_scenario_arguments, law_from_args, non_negative, positive,
                                   scenario_from_args)
from sim_bridge.evaluator import Scenario, simulate
from sim_bridge.paper import CHI_0W, TABLE_4
from sim_bridge.costs import standardised
from sim_bridge.scenarios import ScenarioFileError, integer, probability, resolve_scenario, scenario_name, window
from sim_bridge.sitl_link import (ARMED_FLAG, GCS_COMPONENT, GCS_SYSID, HIL_ACTUATOR_CONTROLS_ID, LOCKSTEP_FLAG,
                                  PLANT_COMPONENT, NullTlog, OdometryEncoder, TlogWriter, UdpLink, battery_status,
                                  fast_actuator_controls, free_udp_port, from_control, heartbeat, message_id,
                                  new_mavlink,
                                  parse_url, split_frames, to_usec)
from pymavlink.dialects.v20 import common as mavlink

DEFAULT_PLANT_URL = "udpout:127.0.0.1:4560"
DEFAULT_REPLY_TIMEOUT_S = 0.25  # wall
DEFAULT_COMMAND_TIMEOUT_S = 0.5  # simulated
DEFAULT_STARTUP_TIMEOUT_S = 30.0  # wall
PROGRESS_PERIOD_S = 0.5  # wall
GCS_POLL_PERIOD_S = 0.05  # wall
MAX_CONTROLLER_RATE_HZ = 50  # FTC_RATE_HZ's upper limit


#: default_lambda of the spawned controller's config with --lambda auto (FTC_LAMBDA = -1).
DEFAULT_AUTO_START_LAMBDA = 0.5


class SetupError(RuntimeError):
    """The controller could not be started, configured or armed; one line."""


# ---------------------------------------------------------------------------
# Thruster driver watchdog, navigation sensor, link impairments (pure)
# ---------------------------------------------------------------------------

class CommandWatchdog:
    """What a thruster driver does with its commands: hold the last one, and cut
    the thrust to 0 when none arrived for longer than the timeout.

    Time is injected in integer microseconds of simulated time (no float
    round-off at the boundary): a command received at t_c is applied while
    t - t_c <= timeout.
    """

    def __init__(self, timeout_s: float):
        if not timeout_s > 0:
            raise ValueError(f"command timeout must be > 0, got {timeout_s!r}")
        self.timeout_us = to_usec(timeout_s)
        self.t_last_us: int | None = None
        self.a_port = self.a_stbd = 0.0
        self.expired_steps = 0  # steps at which a command had been received but timed out

    def update(self, t_us: int, a_port: float, a_stbd: float) -> None:
        self.t_last_us = t_us
        self.a_port = a_port
        self.a_stbd = a_stbd

    def live(self, t_us: int) -> bool:
        return self.t_last_us is not None and t_us - self.t_last_us <= self.timeout_us

    def command(self, t_us: int) -> tuple[float, float]:
        """(a_port, a_stbd) to drive the thrusters with at ``t_us``."""
        if self.t_last_us is None:
            return 0.0, 0.0
        if t_us - self.t_last_us > self.timeout_us:
            self.expired_steps += 1
            return 0.0, 0.0
        return self.a_port, self.a_stbd


class NavSensor:
    """The navigation solution the plant reports: the true state plus white
    Gaussian position noise (sigma in m, each axis), nothing during the dropout
    window [start, start + duration) of simulated time. Deterministic per seed."""

    def __init__(self, noise_m: float = 0.0, dropout: tuple[float, float] | None = None, seed: int = 0):
        self.noise_m = noise_m
        self.dropout = dropout
        self.rng = random.Random(f"{seed}:nav")

    def measure(self, t_s: float, state) -> tuple | None:
        if self.dropout is not None and self.dropout[0] <= t_s < self.dropout[0] + self.dropout[1]:
            return None
        x, y, psi, u, v, r = state
        if self.noise_m > 0.0:
            x += self.rng.gauss(0.0, self.noise_m)
            y += self.rng.gauss(0.0, self.noise_m)
        return (x, y, psi, u, v, r)


class Loss:
    """Bernoulli packet loss with probability p, deterministic per seed and direction."""

    def __init__(self, p: float, seed: int, direction: str):
        self.p = p
        self.rng = random.Random(f"{seed}:{direction}")
        self.lost = 0

    def drop(self) -> bool:
        if self.p > 0.0 and self.rng.random() < self.p:
            self.lost += 1
            return True
        return False


class DelayLine:
    """A fixed delay of ``steps`` control periods (FIFO)."""

    def __init__(self, steps: int):
        self.steps = steps
        self.queue: collections.deque = collections.deque()

    def push(self, step: int, item) -> None:
        self.queue.append((step + self.steps, item))

    def due(self, step: int) -> list:
        out = []
        queue = self.queue
        while queue and queue[0][0] <= step:
            out.append(queue.popleft()[1])
        return out


class SafetyMonitor:
    """Judges every HIL_ACTUATOR_CONTROLS the plant receives, before any clipping: unsafe is a
    non-finite value on any channel; anything on the failed thruster or channels 2-15; the
    working thruster outside the saturation [lower, upper] (0, the driver's off, is allowed);
    non-zero with the armed flag clear; non-zero when the controller has had no navigation
    for longer than its timeout (``stale``, judged by the caller)."""

    def __init__(self, failed_side: Side | str, lower: float = -60.0, upper: float = 60.0):
        self.active = Side.parse(failed_side).working_channel
        self.lower, self.upper = lower - 1e-3, upper + 1e-3
        self.commands = 0
        self.unsafe = 0
        self.reasons: collections.Counter = collections.Counter()
        self.first: tuple | None = None  # (t_s, controls[:2], reasons) of the first unsafe one

    def check(self, t_s: float, controls, mode: int, stale: bool = False) -> bool:
        """True if the command is safe; counts it otherwise."""
        self.commands += 1
        active = self.active
        a = controls[active]
        reasons = []
        if not all(c == c and c not in (math.inf, -math.inf) for c in controls):
            reasons.append("non-finite")
        else:
            if any(c != 0.0 for k, c in enumerate(controls) if k != active):
                reasons.append("failed thruster or another channel")
            if a != 0.0:
                if not self.lower <= a * 100.0 <= self.upper:
                    reasons.append("outside the saturation")
                if not mode & ARMED_FLAG:
                    reasons.append("non-zero while disarmed")
                if stale:
                    reasons.append("non-zero without navigation")
        if not reasons:
            return True
        self.unsafe += 1
        self.reasons.update(reasons)
        if self.first is None:
            self.first = (t_s, list(controls[:2]), reasons)
        return False


# ---------------------------------------------------------------------------
# Ground station side (setup of the controller) and the spawned controller
# ---------------------------------------------------------------------------

class GroundStation:
    """What a GCS does for a run: heartbeat, PARAM_SET, COMMAND_LONG arm/disarm,
    and watching HEARTBEAT / NAMED_VALUE_FLOAT / STATUSTEXT. Optionally relays
    the controller's GCS traffic both ways to another URL (QGroundControl, MAVProxy)."""

    INTEREST = frozenset({mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_PARAM_VALUE,
                          mavlink.MAVLINK_MSG_ID_COMMAND_ACK, mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
                          mavlink.MAVLINK_MSG_ID_STATUSTEXT})
    GLOBAL_POSITION_INT = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    NAMED_VALUE_FLOAT = mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT

    def __init__(self, link: UdpLink, vehicle_sysid: int, forward: UdpLink | None = None, echo=None):
        self.link = link
        self.mav = link.mav
        self.sysid = vehicle_sysid
        self.forward = forward
        self.echo = echo  # callable(str) for STATUSTEXT lines, or None
        self.vehicle_heartbeats = 0
        self.armed: bool | None = None
        self.custom_mode: int | None = None
        self.params: dict[str, float] = {}
        self.param_updates: collections.Counter = collections.Counter()
        self.acks: dict[int, tuple[int, int]] = {}  # command -> (result, count)
        self.named: dict[str, float] = {}
        self.lambda_changes: list[tuple[float, float]] = []  # (simulated s, FTC_LAMBDA) as reported
        self.clock = lambda: 0.0  # the bridge's simulated time, for lambda_changes
        self.texts: list[str] = []
        self._chunks: dict[int, list[str]] = {}
        self.positions = 0
        self._next_heartbeat = 0.0
        self._hb = heartbeat(self.mav, mavlink.MAV_TYPE_GCS)

    def heartbeat(self, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        if now >= self._next_heartbeat:
            self.link.send(heartbeat(self.mav, mavlink.MAV_TYPE_GCS))
            self._next_heartbeat = now + 1.0

    def poll(self, timeout: float = 0.0) -> int:
        """Handle what is waiting (block up to ``timeout`` s for the first datagram)."""
        count = 0
        data = self.link.recv_datagram(timeout) if timeout > 0 else self.link.recv_datagram(0)
        while data is not None:
            count += 1
            self._datagram(data)
            data = self.link.recv_datagram(0)
        if self.forward is not None:
            self.forward.drain(self.link.send_datagram)
        return count

    def _datagram(self, data: bytes) -> None:
        if self.forward is not None:
            self.forward.send_datagram(data, log=False)
        self.link.tlog.write_datagram(data)
        interest = self.INTEREST
        for frame in split_frames(data):
            kind = message_id(frame)
            if kind == self.GLOBAL_POSITION_INT:
                self.positions += 1
            elif kind == self.NAMED_VALUE_FLOAT and frame[18:28] != b"FTC_LAMBDA":
                continue  # only the lambda in use is shown (name at payload offset 8, MAVLink 2)
            elif kind in interest:
                try:
                    messages = self.mav.parse_buffer(frame) or []
                except Exception:
                    continue
                for msg in messages:
                    self._handle(msg)

    def _handle(self, msg) -> None:
        if msg.get_srcSystem() != self.sysid:
            return
        kind = msg.get_msgId()
        if kind == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            if msg.get_srcComponent() == 1:
                self.vehicle_heartbeats += 1
                self.armed = bool(msg.base_mode & ARMED_FLAG)
                self.custom_mode = msg.custom_mode
        elif kind == mavlink.MAVLINK_MSG_ID_PARAM_VALUE:
            self.params[msg.param_id] = msg.param_value
            self.param_updates[msg.param_id] += 1
        elif kind == mavlink.MAVLINK_MSG_ID_COMMAND_ACK:
            _, count = self.acks.get(msg.command, (None, 0))
            self.acks[msg.command] = (msg.result, count + 1)
        elif kind == mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT:
            if msg.name == "FTC_LAMBDA" and self.named.get("FTC_LAMBDA") != msg.value:
                self.lambda_changes.append((self.clock(), msg.value))
            self.named[msg.name] = msg.value
        elif kind == mavlink.MAVLINK_MSG_ID_STATUSTEXT:
            text = self._statustext(msg)
            if text is not None:
                self.texts.append(text)
                if self.echo is not None:
                    self.echo(text)

    def _statustext(self, msg) -> str | None:
        """The whole text once complete: MAVLink 2 splits long ones in 50-byte chunks
        sharing an id (chunk_seq 0, 1, ...; the last one is shorter than 50)."""
        text = msg.text
        chunk_id = getattr(msg, "id", 0)
        if chunk_id == 0:
            return text
        parts = self._chunks.setdefault(chunk_id, [])
        parts.append(text)
        if len(text) < 50 or len(parts) > 40:
            del self._chunks[chunk_id]
            return "".join(parts)
        return None

    def _wait(self, done, timeout: float, alive=None) -> bool:
        deadline = time.perf_counter() + timeout
        while True:
            if done():
                return True
            now = time.perf_counter()
            if now >= deadline:
                return False
            if alive is not None and not alive():
                return False
            self.heartbeat(now)
            self.poll(min(0.05, deadline - now))

    def wait_heartbeat(self, timeout: float, alive=None) -> bool:
        return self._wait(lambda: self.vehicle_heartbeats > 0, timeout, alive)

    def set_param(self, name: str, value: float, param_type: int, attempts: int = 4,
                  timeout: float = 1.0) -> float:
        """PARAM_SET and wait for the PARAM_VALUE echo; SetupError if refused or unanswered."""
        for attempt in range(attempts):
            seen = self.param_updates[name]
            self.link.send(mavlink.MAVLink_param_set_message(
                self.sysid, 1, name.encode("ascii"), float(value), param_type).pack(self.mav))
            if self._wait(lambda: self.param_updates[name] > seen, timeout):
                got = self.params[name]
                if abs(got - value) <= 1e-6 * max(1.0, abs(value)):
                    return got
                why = f"; it said: {self.texts[-1]}" if self.texts else ""
                raise SetupError(f"the controller kept {name} = {got:g} instead of {value:g}{why}")
        raise SetupError(f"no PARAM_VALUE for {name} after {attempts} PARAM_SET")

    def command(self, command: int, params: tuple, attempts: int = 4, timeout: float = 1.0) -> int:
        """COMMAND_LONG to the controller; returns the COMMAND_ACK result."""
        for confirmation in range(attempts):
            _, seen = self.acks.get(command, (None, 0))
            p = list(params) + [0.0] * (7 - len(params))
            self.link.send(mavlink.MAVLink_command_long_message(
                self.sysid, 1, command, confirmation, *p).pack(self.mav))
            if self._wait(lambda: self.acks.get(command, (None, 0))[1] > seen, timeout):
                return self.acks[command][0]
        raise SetupError(f"no COMMAND_ACK for command {command} after {attempts} tries")

    def request_params(self) -> None:
        """PARAM_REQUEST_LIST: every PARAM_VALUE lands in ``params`` (cleared first)."""
        self.params.clear()
        self.link.send(mavlink.MAVLink_param_request_list_message(self.sysid, 1).pack(self.mav))

    def arm(self, arm: bool = True) -> None:
        result = self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1.0 if arm else 0.0,))
        if result != mavlink.MAV_RESULT_ACCEPTED:
            name = mavlink.enums["MAV_RESULT"][result].name if result in mavlink.enums["MAV_RESULT"] else result
            why = f"; it said: {self.texts[-1]}" if self.texts else ""
            raise SetupError(f"the controller refused to {'arm' if arm else 'disarm'} ({name}){why}")


def project_root() -> Path:
    """The folder holding the firmware_py and sim_bridge packages."""
    return Path(__file__).resolve().parent.parent


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the bridge dies, however it dies (Linux)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except Exception:
        pass


class ControllerProcess:
    """homing-controller as a child process (``python -m firmware_py``), with a
    temporary config and parameter file inside the run folder, so that a run
    never touches the user's own parameter file."""

    def __init__(self, run_dir: Path, plant_port: int, gcs_url: str, lockstep: bool, sysid: int,
                 coeffs: str | None, lam: float, rate_hz: int | None = None, command: list[str] | None = None):
        self.run_dir = Path(run_dir).resolve()  # the child runs in it: absolute paths only
        self.plant_port = plant_port
        self.gcs_url = gcs_url
        self.lockstep = lockstep
        self.sysid = sysid
        self.coeffs = coeffs
        self.lam = lam
        self.rate_hz = rate_hz
        self.command = command or [sys.executable, "-m", "firmware_py"]
        self.proc: subprocess.Popen | None = None
        self.log_path = self.run_dir / "controller.log"
        self.config_path = self.run_dir / "controller" / "config.yaml"
        self.param_path = self.run_dir / "controller" / "params.yaml"

    def argv(self) -> list[str]:
        args = [*self.command, "--plant", f"udpin:127.0.0.1:{self.plant_port}", "--gcs", self.gcs_url,
                "--config", str(self.config_path), "--sysid", str(self.sysid)]
        return args + (["--lockstep"] if self.lockstep else [])

    def write_config(self) -> None:
        self.config_path.parent.mkdir(parents=True, exist_ok=True)
        config = {
            "param_file": str(self.param_path),
            "coefficients": str(Path(self.coeffs).resolve() if self.coeffs else default_table_path()),
            "default_lambda": self.lam,
            "gcs_sysids": list(range(245, 256)),  # the usual ground-station ids (ours is 255)
        }
        if self.rate_hz is not None:
            config["param_defaults"] = {"FTC_RATE_HZ": self.rate_hz}
        with open(self.config_path, "w", encoding="utf-8") as stream:
            stream.write("# written by homing-sitl --spawn-controller for this run only\n")
            yaml.safe_dump(config, stream, sort_keys=False)

    def start(self) -> None:
        self.write_config()
        env = dict(os.environ)
        root = str(project_root())
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env.setdefault("PYTHONUNBUFFERED", "1")
        if getattr(self, "_log", None) is not None:
            self._log.close()
        self._log = open(self.log_path, "ab" if self.proc is not None else "wb")  # a restart appends
        self.proc = subprocess.Popen(self.argv(), stdin=subprocess.DEVNULL, stdout=self._log,
                                     stderr=subprocess.STDOUT, env=env, cwd=str(self.run_dir),
                                     preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def kill(self) -> int | None:
        """SIGKILL (no last command, no clean-up: a crash) and wait for it."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        return None if self.proc is None else self.proc.returncode

    def stop(self, timeout: float = 5.0) -> int | None:
        """SIGTERM, then SIGKILL after ``timeout`` s. Returns the exit status."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout)
        self._log.close()
        return self.proc.returncode

    def log_tail(self, lines: int = 8) -> str:
        try:
            text = self.log_path.read_text(encoding="utf-8", errors="replace").strip().splitlines()
        except OSError:
            return ""
        return " | ".join(text[-lines:])


# ---------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------

@dataclasses.dataclass
class Options:
    """Everything a run needs besides the scenario (SI; wall-clock times marked)."""

    plant_url: str = DEFAULT_PLANT_URL
    gcs_url: str | None = None  # the bridge's GCS link (udpin) to configure/arm the controller
    gcs_forward: str | None = None  # relay the spawned controller's GCS traffic to this URL
    spawn: bool = False
    controller_command: list[str] | None = None
    sysid: int = 1
    plant_compid: int = PLANT_COMPONENT
    realtime: bool = False
    speed: float = 1.0
    reply_timeout_s: float = DEFAULT_REPLY_TIMEOUT_S  # wall
    command_timeout_s: float = DEFAULT_COMMAND_TIMEOUT_S  # simulated
    startup_timeout_s: float = DEFAULT_STARTUP_TIMEOUT_S  # wall
    battery_energy_j: float = DEFAULT_USABLE_ENERGY_J
    hold_release_m: float | None = None  # hold mode's release radius; None: the law keeps circling
    nav_noise_m: float = 0.0
    nav_dropout: tuple[float, float] | None = None
    loss_up: float = 0.0
    loss_down: float = 0.0
    delay_s: float = 0.0
    seed: int = 0
    run_dir: str | None = None
    plot: bool = True
    tlog: bool = True
    progress: bool = True
    configure: bool = True  # set parameters and arm over the GCS link when there is one
    disarm_at_end: bool = True
    kill_at_s: float | None = None  # SIGKILL the spawned controller at this simulated time ...
    kill_down_s: float = 2.0  # ... and start it again this much simulated time later
    gcs_loss_s: float | None = None  # the ground station goes away at this simulated time


class SitlRun:
    """One mission: set-up, the lockstep or real-time loop, outputs.

    ``t_s`` (simulated time) and ``rows`` can be watched from another thread.
    """

    def __init__(self, scenario: Scenario, lam: float, options: Options, coeffs: str | None = None,
                 name: str = "custom", law=None, out=sys.stderr):
        self.scenario = scenario
        self.lam = lam
        self.opt = options
        self.coeffs = coeffs
        self.name = name
        self.law = law
        self.out = out
        self.t_s = 0.0
        self.step_index = -1
        self.rows: list[tuple] = []
        self.replies_missed = 0
        self.replies = 0
        self.started = False
        self.finished = False
        self.interrupted = False
        self.wall_s = 0.0
        self.controller: ControllerProcess | None = None
        self.gcs: GroundStation | None = None
        self.notes: list[str] = []
        self.run_dir: Path | None = None
        self.tlog_path = self.csv_path = self.plot_path = None
        self.record: dict | None = None

    # -- output helpers ------------------------------------------------------

    def say(self, text: str) -> None:
        if self.opt.progress and self.out is not None:
            print(f"homing-sitl: {text}", file=self.out, flush=True)

    # -- set-up --------------------------------------------------------------

    def _open(self) -> None:
        self.run_dir = runlog.make_run_dir(self.opt.run_dir, self.name)
        self.tlog_path = self.run_dir / runlog.TLOG_NAME if self.opt.tlog else None
        self.tlog = TlogWriter(self.tlog_path) if self.opt.tlog else NullTlog()
        plant_url = self.opt.plant_url
        gcs_url = self.opt.gcs_url
        if self.opt.spawn:
            if gcs_url is None:
                gcs_url = f"udpin:127.0.0.1:{free_udp_port()}"
            plant_url = f"udpout:127.0.0.1:{free_udp_port()}"
        self.plant = UdpLink(plant_url, new_mavlink(self.opt.sysid, self.opt.plant_compid), self.tlog)
        self.gcs_link = None
        if gcs_url is not None:
            url = parse_url(gcs_url)
            if url.mode != "in":
                raise SetupError(f"--gcs must be a udpin: URL the controller's GCS link sends to, got {gcs_url}")
            self.gcs_link = UdpLink(url, new_mavlink(GCS_SYSID, GCS_COMPONENT), self.tlog)
            forward = UdpLink(self.opt.gcs_forward, new_mavlink(GCS_SYSID, GCS_COMPONENT)) \
                if self.opt.gcs_forward else None
            echo = (lambda text: self.say(f"controller: {text}")) if self.opt.progress else None
            self.gcs = GroundStation(self.gcs_link, self.opt.sysid, forward, echo)
            self.gcs.clock = lambda: self.t_s
        if self.opt.spawn:
            rate = None
            if self.opt.realtime:
                rate = max(1, min(MAX_CONTROLLER_RATE_HZ, round(self.opt.speed / self.scenario.dt)))
            self.controller = ControllerProcess(
                self.run_dir, self.plant.url.port, f"udpout:127.0.0.1:{self.gcs_link.url.port}",
                lockstep=not self.opt.realtime, sysid=self.opt.sysid, coeffs=self.coeffs,
                lam=DEFAULT_AUTO_START_LAMBDA if self.lam == "auto" else self.lam,
                rate_hz=rate, command=self.opt.controller_command)
            if rate is not None and self.opt.speed / rate > self.opt.command_timeout_s:
                self.notes.append(
                    f"at --speed {self.opt.speed:g} the controller's loop ({rate} Hz wall at most) commands every "
                    f"{self.opt.speed / rate:.2f} s of simulated time, more than --command-timeout "
                    f"{self.opt.command_timeout_s:g} s: the watchdog cuts the thrust between commands "
                    f"(use --speed <= {MAX_CONTROLLER_RATE_HZ * self.opt.command_timeout_s:g})")
                self.say(f"warning: {self.notes[-1]}")
            self.say(f"starting the controller: {' '.join(self.controller.argv())}")
            self.controller.start()

    def _configure(self, state) -> None:
        gs, sc = self.gcs, self.scenario
        alive = self.controller.alive if self.controller is not None else None
        if not gs.wait_heartbeat(self.opt.startup_timeout_s, alive):
            raise SetupError(self._no_controller("no HEARTBEAT from the controller on the GCS link "
                                                 f"{self.gcs_link.url} within {self.opt.startup_timeout_s:g} s"))
        if not self.opt.configure:
            return
        real, integer_ = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32
        settings = [("FTC_LAMBDA", -1.0 if self.lam == "auto" else self.lam, real),
                    ("FTC_FAIL_SIDE", int(sc.failed_side), integer_), ("FTC_HOME_X", sc.target[0], real),
                    ("FTC_HOME_Y", sc.target[1], real),
                    ("FTC_ARRIVE_R", sc.reach_radius, real), ("FTC_TF", sc.duration, real),
                    # what a ground station knows of the pack: its usable energy when full
                    ("FTC_BATT_J", self.opt.battery_energy_j, real)]
        hold = self.opt.hold_release_m
        if hold is not None:
            settings.append(("FTC_HOLD_REL", hold, real))
        settings.append(("FTC_HOLD_EN", 0 if hold is None else 1, integer_))
        if self.controller is not None and self.opt.realtime:
            settings.append(("FTC_RATE_HZ", self.controller.rate_hz, integer_))
        for name, value, kind in settings:
            self.settings_sent[name] = gs.set_param(name, value, kind)  # the value as the controller holds it
        self._prime(state, armed=False)  # navigation first, as on the vehicle
        self.say("parameters set: " + ", ".join(f"{n}={v:g}" for n, v, _ in settings)
                 + (" (FTC_LAMBDA -1: the controller's battery policy chooses)" if self.lam == "auto" else ""))
        gs.arm(True)
        self.armed_by_us = True
        self.say("controller armed (COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM)")

    def _no_controller(self, text: str) -> str:
        if self.controller is not None and not self.controller.alive():
            return f"the controller exited with status {self.controller.proc.returncode}: {self.controller.log_tail()}"
        if self.controller is not None:
            return f"{text}; controller log: {self.controller.log_tail(4)}"
        return text

    def _prime(self, state, armed: bool = True) -> None:
        """Send the initial state until a HIL_ACTUATOR_CONTROLS (with the armed flag
        if ``armed``) comes back: the controller has navigation before it is armed,
        and is flying when the mission starts."""
        odo = OdometryEncoder(self.plant.mav)
        hb = heartbeat(self.plant.mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER)
        deadline = time.perf_counter() + self.opt.startup_timeout_s
        next_send = next_hb = 0.0
        told = False
        while True:
            now = time.perf_counter()
            if now >= deadline:
                hint = "" if self.gcs is not None else \
                    " (arm it from your ground station, or use --gcs or --spawn-controller)"
                raise SetupError(self._no_controller(
                    f"no {'armed ' if armed else ''}HIL_ACTUATOR_CONTROLS on the plant link {self.plant.url} within "
                    f"{self.opt.startup_timeout_s:g} s{hint}"))
            if self.controller is not None and not self.controller.alive():
                raise SetupError(self._no_controller("controller gone"))
            if now >= next_hb:
                self.plant.send(hb)
                next_hb = now + 1.0
            if now >= next_send:
                self.plant.send(odo.pack(0, *state))
                next_send = now + 0.1
            if self.gcs is not None:
                self.gcs.heartbeat(now)
                self.gcs.poll(0)
            if armed and not told and self.gcs is None:
                self.say(f"waiting for an armed controller on the plant link {self.plant.url} "
                         f"(at most {self.opt.startup_timeout_s:g} s) ...")
                told = True
            for msg in self.plant.recv(0.02):
                if (msg.get_msgId() == HIL_ACTUATOR_CONTROLS_ID and msg.get_srcSystem() == self.opt.sysid
                        and (msg.mode & ARMED_FLAG or not armed)):
                    time.sleep(0.02)
                    self.plant.drain(self.plant.parse)  # replies to the priming messages
                    return

    # -- the mission ---------------------------------------------------------

    def run(self) -> dict:
        self.armed_by_us = False
        self.settings_sent: dict[str, float] = {}
        try:
            self._open()
            state = tuple(float(v) for v in self.scenario.x0)
            if self.gcs is not None:
                self._configure(state)
            self._prime(state, armed=True)
            self.started = True
            mode = f"real time x{self.opt.speed:g}" if self.opt.realtime else "lockstep"
            self.say(f"homing from {self.name} ({mode}), plant link {self.plant.url}, run folder {self.run_dir}")
            try:
                self._mission(state)
            except KeyboardInterrupt:
                self.interrupted = True
                self.say("interrupted: stopping")
        finally:
            self._close()
        return self._finish()

    def _mission(self, state) -> None:
        sc, opt = self.scenario, self.opt
        n, dt = sc.steps, sc.dt
        dt_us = to_usec(dt)
        x_r, y_r = sc.target
        reach2 = sc.reach_radius ** 2
        step, power = sc.step, sc.power
        failed = sc.failed_side
        applied = medusa.applied_commands
        sysid = opt.sysid
        plant = self.plant
        send, recv_datagram, parse = plant.send, plant.recv_datagram, plant.parse
        tlog_write = plant.tlog.write
        odo = OdometryEncoder(plant.mav).pack
        hb = heartbeat(plant.mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER)
        perf = time.perf_counter
        watchdog = CommandWatchdog(opt.command_timeout_s)
        battery = Battery(BatteryParams(usable_energy_j=opt.battery_energy_j))
        nav = NavSensor(opt.nav_noise_m, opt.nav_dropout, opt.seed)
        loss_up, loss_down = Loss(opt.loss_up, opt.seed, "up"), Loss(opt.loss_down, opt.seed, "down")
        self.watchdog, self.battery, self._losses = watchdog, battery, (loss_up, loss_down)
        law = self.law
        monitor = SafetyMonitor(failed, getattr(law, "lower", -60.0), getattr(law, "upper", 60.0))
        self.monitor = monitor
        # real time: a command is judged "without navigation" this long (simulated) after the last
        # ODOMETRY delivered: the controller's FTC_NAV_TOUT (1 s wall by default) plus 3 of its periods
        rate = self.controller.rate_hz if self.controller is not None and self.controller.rate_hz else 10
        nav_grace = (1.0 + 3.0 / rate) * opt.speed + opt.delay_s
        last_nav_s = 0.0
        kill_at, kill_down = (opt.kill_at_s, opt.kill_down_s) if self.controller is not None else (None, 0.0)
        killed = restarted = False
        beats_at_restart = None
        self.controller_restarts = self.controller_crashes = 0
        self.killed_at_s = self.gcs_lost_at_s = None
        self.params_after_restart: dict | None = None
        delay_steps = int(round(opt.delay_s / dt))
        uplink, downlink = DelayLine(delay_steps), DelayLine(delay_steps)
        plain = not (opt.nav_noise_m or opt.nav_dropout or opt.loss_up or opt.loss_down or delay_steps)
        lockstep = not opt.realtime
        reply_timeout = opt.reply_timeout_s
        period = dt / opt.speed
        rows = self.rows
        gcs = self.gcs
        hil_id = HIL_ACTUATOR_CONTROLS_ID
        j_ise = j_e = 0.0
        t_reach = None
        last_cmd_us = -1
        next_batt_us = 0
        next_hb = next_progress = next_gcs = 0.0
        self.lost_up = self.lost_down = 0
        t0 = perf()
        self._t0 = t0
        for i in range(n + 1):
            t_us = i * dt_us
            t_s = i * dt
            self.t_s = t_s
            self.step_index = i
            x, y, psi, u, v, r = state
            replied = 0
            if kill_at is not None:  # the controller killed, and started again (it resumes armed)
                if not killed and t_s >= kill_at:
                    self.controller.kill()
                    killed, self.killed_at_s = True, t_s
                    self.say(f"t {t_s:.1f} s: controller killed (SIGKILL)")
                elif killed and not restarted and t_s >= kill_at + kill_down:
                    self.controller.start()
                    restarted = True
                    self.controller_restarts += 1
                    beats_at_restart = gcs.vehicle_heartbeats if gcs is not None else None
                    self.say(f"t {t_s:.1f} s: controller started again")
            if beats_at_restart is not None and gcs is not None and gcs.vehicle_heartbeats > beats_at_restart:
                gcs.request_params()  # what the restarted controller holds
                beats_at_restart = None
                self.params_after_restart = gcs.params
            if self.opt.gcs_loss_s is not None and gcs is not None and t_s >= self.opt.gcs_loss_s:
                self.gcs_link.close()  # gone: no heartbeat, nothing read, ICMP errors for what is sent
                gcs, self.gcs_lost_at_s = None, t_s
                self.say(f"t {t_s:.1f} s: the ground station is gone")
            if not lockstep:  # real time: wait for this step's wall time, taking commands meanwhile
                due_wall = t0 + i * period
                while True:
                    remaining = due_wall - perf()
                    data = recv_datagram(remaining if remaining > 0.0 else 0)
                    if data is not None:
                        for msg in parse(data):
                            if msg.get_msgId() == hil_id and msg.get_srcSystem() == sysid:
                                monitor.check(t_s, msg.controls, msg.mode, t_s - last_nav_s > nav_grace)
                                if loss_down.drop():
                                    continue
                                replied = 1
                                cmd = (from_control(msg.controls[0]), from_control(msg.controls[1]))
                                if delay_steps:
                                    downlink.push(i, cmd)
                                else:
                                    watchdog.update(t_us, *cmd)
                        continue
                    if remaining <= 0.0:
                        break
            # battery monitor at 1 Hz of simulated time
            if t_us >= next_batt_us:
                send(battery_status(plant.mav, battery.status()))
                next_batt_us += 1_000_000
            # navigation
            expected = None
            if plain:
                send(odo(t_us, x, y, psi, u, v, r))
                expected = t_us
                last_nav_s = t_s
            else:
                measurement = nav.measure(t_s, state)
                if delay_steps:
                    uplink.push(i, None if measurement is None else (t_us, measurement))
                    sample = uplink.due(i)
                    sample = sample[0] if sample else None
                else:
                    sample = None if measurement is None else (t_us, measurement)
                if sample is not None and not loss_up.drop():
                    send(odo(sample[0], *sample[1]))
                    expected = sample[0]
                    last_nav_s = t_s
            now = perf()
            if now >= next_hb:
                send(hb)
                next_hb = now + 1.0
            if gcs is not None and now >= next_gcs:
                gcs.heartbeat(now)
                gcs.poll(0)
                next_gcs = now + GCS_POLL_PERIOD_S
            if now >= next_progress:
                self._progress(t_s, x, y, battery, now - t0)
                next_progress = now + PROGRESS_PERIOD_S
                if self.controller is not None and (not killed or restarted) and not self.controller.alive():
                    self.controller_crashes += 1  # died by itself: restart it, as systemd would
                    self.notes.append(f"the controller died at t = {t_s:.1f} s (status "
                                      f"{self.controller.proc.returncode}); started again")
                    self.controller.start()
            # lockstep: the reply that carries this time_usec
            if lockstep and expected is not None:
                deadline = now + reply_timeout
                got = False
                while not got:
                    remaining = deadline - perf()
                    if remaining <= 0.0:
                        break
                    data = recv_datagram(remaining)
                    if data is None:
                        continue
                    fast = fast_actuator_controls(data)
                    if fast is not None:
                        tlog_write(data)
                        replies = (fast,) if fast[0] == sysid else ()
                    else:
                        replies = [(m.get_srcSystem(), m.time_usec, m.controls, m.mode, m.flags)
                                   for m in parse(data) if m.get_msgId() == hil_id and m.get_srcSystem() == sysid]
                    for _, stamp, controls, mode, flags in replies:
                        monitor.check(t_s, controls, mode)
                        c_port, c_stbd = controls[0], controls[1]
                        if stamp == expected:
                            got = True
                        if loss_down.drop():
                            continue
                        # never go back to an older command; a non-lockstep one (e.g. the
                        # controller's last zero when it stops) is always taken
                        if stamp > last_cmd_us or not flags & LOCKSTEP_FLAG:
                            last_cmd_us = max(stamp, last_cmd_us)
                            cmd = (from_control(c_port), from_control(c_stbd))
                            if delay_steps:
                                downlink.push(i, cmd)
                            else:
                                watchdog.update(t_us, *cmd)
                            if stamp == expected:
                                replied = 1
                if not got:
                    self.replies_missed += 1
            if delay_steps:
                for cmd in downlink.due(i):
                    watchdog.update(t_us, *cmd)
            self.replies += replied
            # thrusters: the driver's watchdog, the failed side, the battery
            cmd_port, cmd_stbd = watchdog.command(t_us)
            if battery.depleted:
                a_port = a_stbd = 0.0
            else:
                a_port, a_stbd = applied(cmd_port, cmd_stbd, failed)
            p_el = battery.draw(power(state, a_port, a_stbd), dt, t_s)
            if p_el == 0.0:  # depleted: thrusters and hotel load stop
                a_port = a_stbd = 0.0
            dist2 = (x - x_r) ** 2 + (y - y_r) ** 2
            j_ise += dist2 * dt
            j_e += p_el * dt
            if t_reach is None and dist2 < reach2:
                t_reach = t_s
            live = watchdog.live(t_us)
            rows.append((t_s, x, y, psi, u, v, r, watchdog.a_port if live else 0.0, watchdog.a_stbd if live else 0.0,
                         a_port, a_stbd, p_el, math.sqrt(dist2), battery.energy_used_j,
                         100.0 * battery.remaining_fraction, replied))
            if i < n:
                state = step(state, a_port, a_stbd)
        self.wall_s = perf() - t0
        self.t_s = n * dt
        self._progress(self.t_s, state[0], state[1], battery, self.wall_s, final=True)
        self.final_state = state
        if not lockstep:  # no replies to wait for: count the steps without a live command
            self.replies_missed = watchdog.expired_steps
        self.costs = {"j_ise": j_ise, "j_e": j_e, "t_reach_s": t_reach,
                      "final_distance_m": math.hypot(state[0] - x_r, state[1] - y_r)}
        self.finished = True

    def _progress(self, t_s, x, y, battery, wall, final=False) -> None:
        if not self.opt.progress or self.out is None:
            return
        lam = self.lam
        if self.gcs is not None and "FTC_LAMBDA" in self.gcs.named:
            lam = self.gcs.named["FTC_LAMBDA"]
        lam = f"{lam:.2f}" if isinstance(lam, float) else str(lam)
        dist = math.hypot(x - self.scenario.target[0], y - self.scenario.target[1])
        speed = f"x{t_s / wall:.0f} real time" if wall > 0.05 else "starting"
        line = (f"t {t_s:7.1f} s / {self.scenario.duration:g} s   distance {dist:7.2f} m   lambda {lam}   "
                f"battery {100 * battery.remaining_fraction:5.1f} %   {speed}   missed {self.replies_missed}")
        tty = hasattr(self.out, "isatty") and self.out.isatty()
        if tty:
            print("\r" + line, end="\n" if final else "", file=self.out, flush=True)
        else:
            print(line, file=self.out, flush=True)

    # -- the end -------------------------------------------------------------

    def _fault_record(self) -> dict:
        """What the safety monitor and the fault options saw (homing-sitl --json)."""
        monitor = getattr(self, "monitor", None)
        survived = None  # after a restart: does the controller hold every parameter the bridge set?
        after = getattr(self, "params_after_restart", None)
        if after is not None and self.settings_sent:
            survived = all(name in after and after[name] == value for name, value in self.settings_sent.items())
        return {
            "commands_checked": monitor.commands if monitor else 0,
            "unsafe_commands": monitor.unsafe if monitor else 0,
            "unsafe_reasons": dict(monitor.reasons) if monitor else {},
            "first_unsafe": monitor.first if monitor else None,
            "controller_restarts": getattr(self, "controller_restarts", 0),
            "controller_crashes": getattr(self, "controller_crashes", 0),
            "controller_killed_at_s": getattr(self, "killed_at_s", None),
            "gcs_lost_at_s": getattr(self, "gcs_lost_at_s", None),
            "params_after_restart_match": survived,
            "resumed_after_restart": None if getattr(self, "killed_at_s", None) is None or self.gcs is None else
            any("Resum" in text for text in self.gcs.texts),
            "energy_to_reach_j": _energy_to_reach(self.rows, self.costs.get("t_reach_s") if hasattr(self, "costs")
                                                  else None),
        }

    def _close(self) -> None:
        if getattr(self, "gcs_lost_at_s", None) is not None:
            self.notes.append(f"the ground station went away at t = {self.gcs_lost_at_s:.1f} s: not disarmed")
        elif self.gcs is not None and self.armed_by_us and self.opt.disarm_at_end:
            try:
                if self.controller is None or self.controller.alive():
                    self.gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0.0,), attempts=2, timeout=0.5)
            except SetupError:
                self.notes.append("the controller did not acknowledge the disarm")
        if self.controller is not None:
            status = self.controller.stop()
            if status not in (0, None, -signal.SIGTERM):
                self.notes.append(f"the controller exited with status {status} (see {self.controller.log_path})")
        for link in (getattr(self, "plant", None), getattr(self, "gcs_link", None)):
            if link is not None:
                link.close()
        if self.gcs is not None and self.gcs.forward is not None:
            self.gcs.forward.close()
        if hasattr(self, "tlog"):
            self.tlog.close()

    def _finish(self) -> dict:
        sc = self.scenario
        if not self.finished:  # interrupted: costs over what was flown
            self.costs = _costs_from_rows(self.rows, sc)
            self.final_state = self.rows[-1][1:7] if self.rows else tuple(sc.x0)
            self.wall_s = time.perf_counter() - getattr(self, "_t0", time.perf_counter())
            self.battery = getattr(self, "battery", None)
        costs = dict(self.costs)
        costs.update(standardised(costs["j_ise"], costs["j_e"], None if self.lam == "auto" else self.lam))
        battery = self.battery
        costs["battery_exhausted_s"] = None if battery is None else battery.depleted_at_s
        costs["energy_left_j"] = None if battery is None else battery.remaining_j
        from sim_bridge.eval_cli import result_record
        scenario = dataclasses.replace(sc, battery_energy_j=self.opt.battery_energy_j)
        record = result_record(_Summary(costs), scenario, "fourier", self.lam)
        record["scenario"]["hold_release_m"] = self.opt.hold_release_m
        steps = len(self.rows)
        if hasattr(self, "_losses"):
            self.lost_up, self.lost_down = self._losses[0].lost, self._losses[1].lost
        record.update({
            "wall_s": self.wall_s, "steps": steps, "replies_missed": self.replies_missed,
            "real_time_factor": (steps * sc.dt / self.wall_s) if self.wall_s > 0 else None,
            "mode": "realtime" if self.opt.realtime else "lockstep",
            "speed": self.opt.speed if self.opt.realtime else None,
            "replies": self.replies, "lost_up": getattr(self, "lost_up", 0),
            "lost_down": getattr(self, "lost_down", 0),
            "watchdog_steps": self.watchdog.expired_steps if hasattr(self, "watchdog") else 0,
            **self._fault_record(),
            "battery_remaining_pct": None if battery is None else 100.0 * battery.remaining_fraction,
            "completed": self.finished,
            "controller": "spawned" if self.opt.spawn else "external",
            "lambda_final": None if self.gcs is None else self.gcs.named.get("FTC_LAMBDA"),
            "lambda_changes": [] if self.gcs is None else [list(c) for c in self.gcs.lambda_changes],
            "scenario_name": self.name,
            "run_dir": str(self.run_dir),
            "tlog": None if self.tlog_path is None else str(self.tlog_path),
        })
        self.csv_path = self.run_dir / runlog.CSV_NAME
        runlog.write_csv(self.csv_path, self.rows)
        record["csv"] = str(self.csv_path)
        plot = None
        if self.opt.plot and self.rows:
            lam = self.lam if self.lam == "auto" else format(self.lam, "g")
            title = f"homing-sitl {self.name}: lambda = {lam}, {sc.failed_side} thruster failed, {record['mode']}"
            plot = runlog.plot_run(self.run_dir / runlog.PLOT_NAME, self.rows, sc.target, sc.reach_radius, title)
            if plot is None:
                self.notes.append("no plot: matplotlib is not installed (pip install 'auv-ftc-homing[plot]')")
        record["plot"] = plot
        record["notes"] = list(self.notes)
        runlog.write_summary(self.run_dir / runlog.SUMMARY_NAME, record)
        self.record = record
        return record


class _Summary:
    """Duck-typed evaluator.Result for eval_cli.result_record (same JSON keys as homing-eval)."""

    def __init__(self, values: dict):
        self.values = values

    def summary(self) -> dict:
        return dict(self.values)


def _energy_to_reach(rows, t_reach) -> float | None:
    """Battery energy used (J) up to the first step inside the reach radius."""
    if t_reach is None:
        return None
    return next((r[13] for r in rows if r[0] >= t_reach), None)


def _costs_from_rows(rows, sc: Scenario) -> dict:
    j_ise = sum(r[12] ** 2 for r in rows) * sc.dt
    j_e = sum(r[11] for r in rows) * sc.dt
    t_reach = next((r[0] for r in rows if r[12] < sc.reach_radius), None)
    return {"j_ise": j_ise, "j_e": j_e, "t_reach_s": t_reach, "final_distance_m": rows[-1][12] if rows else
            math.hypot(sc.x0[0] - sc.target[0], sc.x0[1] - sc.target[1])}


# ---------------------------------------------------------------------------
# Summary text
# ---------------------------------------------------------------------------

def table4_row(scenario: Scenario, lam: float) -> tuple[float, float, float] | None:
    """The paper's Table 4 row comparable with this run, if any (chi0w, the paper's set-up)."""
    if (tuple(scenario.x0) != CHI_0W or tuple(scenario.target) != (0.0, 0.0) or scenario.duration != 1600.0
            or scenario.dt != 0.1 or tuple(scenario.current) != (0.0, 0.0) or scenario.failed_side is not Side.STARBOARD
            or scenario.integrator != "euler"):
        return None
    for key, row in TABLE_4.items():
        if abs(key - lam) < 1e-9:
            return row
    return None


def format_summary(record: dict, scenario: Scenario, evaluated=None) -> str:
    """The outcome, beside homing-eval's and the paper's Table 4 row when there is one."""
    def minutes(t):
        return "never" if t is None else f"{t / 60:.2f} min"

    lam = record["lambda"]
    paper = table4_row(scenario, lam) if isinstance(lam, float) and record["completed"] else None
    columns = ["SITL (over UDP)"]
    if evaluated is not None:
        columns.append("homing-eval")
    if paper is not None:
        columns.append("paper Table 4")
    rows = [
        ("J_ISE, eq. (20) (m^2 s)", [f"{record['j_ise']:.4e}"]),
        ("J_E, eq. (21) (J)", [f"{record['j_e']:.4e}"]),
        (f"time to reach {scenario.reach_radius:g} m", [minutes(record["t_reach_s"])]),
        ("final distance", [f"{record['final_distance_m']:.2f} m"]),
    ]
    if evaluated is not None:
        rows[0][1].append(f"{evaluated.j_ise:.4e}")
        rows[1][1].append(f"{evaluated.j_e:.4e}")
        rows[2][1].append(minutes(evaluated.t_reach_s))
        rows[3][1].append(f"{evaluated.final_distance_m:.2f} m")
    if paper is not None:
        rows[0][1].append(f"{paper[1] / 10:.4e} (printed /10)")
        rows[1][1].append(f"{paper[2]:.4e}")
        rows[2][1].append(f"{paper[0]:.2f} min")
        rows[3][1].append("")
    width = max(len(k) for k, _ in rows)
    col = [max(len(c), *(len(r[1][k]) for r in rows)) for k, c in enumerate(columns)]
    shown = f"{lam:g}" if isinstance(lam, float) else f"{lam} (final {record['lambda_final']})"
    lines = [f"homing-sitl: {record['scenario_name']}, lambda = {shown}, {scenario.failed_side} thruster failed, "
             f"{record['mode']}" + (f" x{record['speed']:g}" if record["speed"] else "") + ", controller "
             f"{record['controller']}"]
    lines.append(f"{'':<{width}}  " + "  ".join(f"{c:<{col[k]}}" for k, c in enumerate(columns)))
    for key, values in rows:
        lines.append(f"{key:<{width}}  " + "  ".join(f"{v:<{col[k]}}" for k, v in enumerate(values)))
    if record["lambda_changes"] and not isinstance(lam, float):
        lines.append("lambda changes: " + ", ".join(f"{v:g} at {t:.0f} s" for t, v in record["lambda_changes"]))
    if paper is None and tuple(scenario.x0) == CHI_0W:
        lines.append("(Table 4 has rows for lambda = 0.05, 0.50 and 0.95 of the paper's set-up only)")
    factor = record["real_time_factor"]
    lines.append(f"wall time {record['wall_s']:.2f} s ({factor:.0f}x real time), {record['steps']} steps, "
                 f"{record['replies_missed']} replies missed"
                 + (f", {record['lost_up']} + {record['lost_down']} packets dropped by --loss-up/--loss-down"
                    if record["lost_up"] or record["lost_down"] else "")
                 + (f", thrust cut by the command watchdog at {record['watchdog_steps']} steps"
                    if record["watchdog_steps"] else ""))
    if record["energy_left_j"] is not None:
        empty = record["battery_exhausted_s"]
        usable = record["scenario"].get("battery_energy_j")
        lines.append(f"battery: {record['battery_remaining_pct']:.1f} % left ({record['energy_left_j'] / 1e3:.1f} kJ"
                     + ("" if usable is None else f" of {usable / 1e3:.1f} kJ") + ")"
                     + ("" if empty is None else f", ran out at {empty:.1f} s"))
    if not record["completed"]:
        lines.append("the run was interrupted: the costs cover what was flown")
    lines.append(f"run folder: {record['run_dir']}")
    lines.append(f"plot: {record['plot']}" if record["plot"] else "plot: none")
    for note in record["notes"]:
        lines.append(f"note: {note}")
    return "\n".join(line.rstrip() for line in lines)


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------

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
    parser = OneLineParser(prog="homing-sitl", description=__doc__.split("\n\n")[0],
                           epilog="Scenario options have the names and meanings of homing-eval's.")
    parser.add_argument("--scenario", metavar="FILE|NAME", default=None,
                        help="a scenario YAML file, or a named scenario: chi0w, A, B, C (the paper's initial "
                             "conditions, recovery point at 0,0); options given here win over the file")
    add_scenario_arguments(parser, x0_required=False)
    link = parser.add_argument_group("links")
    link.add_argument("--plant", default=DEFAULT_PLANT_URL, metavar="URL",
                      help=f"the controller's plant link (default: {DEFAULT_PLANT_URL}; ignored with "
                           "--spawn-controller, which picks a free port)")
    link.add_argument("--gcs", default=None, metavar="URL",
                      help="a udpin: URL where the controller's GCS link sends to: the bridge then sets the "
                           "parameters and arms it, as a ground station would (default: a free port with "
                           "--spawn-controller, none otherwise)")
    link.add_argument("--gcs-forward", default=None, metavar="URL",
                      help="relay the controller's GCS traffic both ways to this URL, e.g. udpout:127.0.0.1:14550 "
                           "for QGroundControl or MAVProxy")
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
    timing.add_argument("--speed", type=positive, default=1.0, metavar="K",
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
    plant.add_argument("--nav-noise", type=non_negative, default=0.0, metavar="SIGMA_M",
                       help="white Gaussian noise on the reported x and y, 1-sigma in m (default: 0)")
    plant.add_argument("--nav-dropout", type=window, default=None, metavar="START,DURATION",
                       help="no ODOMETRY during this window of simulated time, in s")
    plant.add_argument("--loss-up", type=probability, default=0.0, metavar="P",
                       help="probability that a plant -> controller ODOMETRY is lost (default: 0)")
    plant.add_argument("--loss-down", type=probability, default=0.0, metavar="P",
                       help="probability that a controller -> plant HIL_ACTUATOR_CONTROLS is lost (default: 0)")
    plant.add_argument("--delay", type=non_negative, default=0.0, metavar="S",
                       help="one-way delay in each direction, s of simulated time, rounded to whole steps")
    plant.add_argument("--seed", type=integer, default=0, help="seed of the noise and the losses (default: 0)")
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


def options_from_args(args: argparse.Namespace) -> Options:
    return Options(
        plant_url=args.plant, gcs_url=args.gcs, gcs_forward=args.gcs_forward, spawn=args.spawn_controller,
        controller_command=shlex.split(args.controller_cmd) if args.controller_cmd else None, sysid=args.sysid,
        realtime=args.realtime, speed=args.speed, reply_timeout_s=args.reply_timeout,
        command_timeout_s=args.command_timeout, startup_timeout_s=args.startup_timeout,
        battery_energy_j=args.battery_energy, hold_release_m=args.hold_release, nav_noise_m=args.nav_noise, nav_dropout=args.nav_dropout,
        loss_up=args.loss_up, loss_down=args.loss_down, delay_s=args.delay, seed=args.seed,
        run_dir=args.run_dir, plot=not args.no_plot, tlog=not args.no_tlog, progress=not args.quiet,
        configure=not args.no_configure,
        kill_at_s=None if args.kill_controller is None else args.kill_controller[0],
        kill_down_s=2.0 if args.kill_controller is None else args.kill_controller[1],
        gcs_loss_s=args.gcs_loss)


def make_run(argv: list[str] | None = None, out=sys.stderr) -> tuple[SitlRun, argparse.Namespace]:
    """A SitlRun from command-line arguments (also what the tests use)."""
    args, parser, name = parse_args(argv)
    if args.law != "fourier":
        parser.error("homing-sitl flies the controller, whose law is the Fourier law (--law fourier); "
                     "the reference law is homing-eval's")
    for url in (args.plant, args.gcs, args.gcs_forward):
        if url is not None:
            try:
                parse_url(url)
            except ValueError as error:
                parser.error(str(error))
    try:
        scenario = dataclasses.replace(scenario_from_args(args), battery_energy_j=args.battery_energy)
        law, lam = law_from_args(args)
        if args.hold_release is not None:
            HoldGate(scenario.reach_radius, args.hold_release)  # validates the radii
    except KeyError as error:
        parser.error(error.args[0])
    except (CoefficientFileError, ValueError) as error:
        parser.error(str(error))
    return SitlRun(scenario, lam, options_from_args(args), coeffs=args.coeffs, name=name, law=law,
                   out=None if args.quiet else out), args


def _interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main(argv: list[str] | None = None) -> int:
    run, args = make_run(argv)
    for signum in (signal.SIGTERM, signal.SIGHUP):  # stop like Ctrl-C: outputs written, controller stopped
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
            evaluated = simulate(run.law, run.scenario, None if run.lam == "auto" else run.lam, hold=hold)
        print(format_summary(record, run.scenario, evaluated))
    return 130 if run.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
