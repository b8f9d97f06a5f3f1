"""One homing-sitl run: the MEDUSA plant as a MAVLink endpoint for the real
homing-controller, from set-up to the run folder.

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

The plant is firmware_py.model.plant.Plant, the same model as homing-eval's; the loop
here only moves data between it, the link impairments (impairments.py), the
fault schedule (faults.py) and the plant link (transport.py). With
--spawn-controller the bridge starts homing-controller (controller_process.py),
sets its parameters and arms it over MAVLink as a ground station would
(gcs_client.py), and stops it at the end. With obstacles (sim_bridge.world.obstacles)
the ground-station client uploads them to be the controller's fence (and rally points)
before arming, and the plant judges every sample against them (collisions,
min_clearance_m). Every run writes a run folder (runlog.py: mavlink.tlog, states.csv,
summary.json, trajectory.png).
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from firmware_py.geo import DEFAULT_ORIGIN, Origin
from firmware_py.mavlink.mission import FENCE, RALLY, items_of
from firmware_py.model.battery import DEFAULT_USABLE_ENERGY_J
from firmware_py.model.costs import standardised
from firmware_py.model.plant import Plant, Scenario
from sim_bridge.eval.records import result_record
from sim_bridge.sitl import runlog
from sim_bridge.sitl.controller_process import ControllerProcess
from sim_bridge.sitl.faults import FaultSchedule
from sim_bridge.sitl.gcs_client import GcsClient, SetupError
from sim_bridge.sitl.impairments import LinkImpairments
from sim_bridge.sitl.mavlink_io import (
    ARMED_FLAG,
    GCS_COMPONENT,
    GCS_SYSID,
    HIL_ACTUATOR_CONTROLS_ID,
    LOCKSTEP_FLAG,
    PLANT_COMPONENT,
    NullTlog,
    OdometryEncoder,
    TlogWriter,
    UdpLink,
    battery_status,
    free_udp_port,
    from_control,
    heartbeat,
    new_mavlink,
    parse_url,
)
from sim_bridge.sitl.report import progress_line
from sim_bridge.sitl.safety_monitor import SafetyMonitor
from sim_bridge.sitl.transport import CommandReceiver
from sim_bridge.world.obstacles import Obstacles
from sim_bridge.world.sensors import SensorSpec

DEFAULT_PLANT_URL = "udpout:127.0.0.1:4560"
#: Where a real-time run relays the controller's GCS link by default: QGroundControl, MAVProxy
#: (--master=udpin:127.0.0.1:14550) and MAVSDK (udpin://0.0.0.0:14550) listen there.
DEFAULT_GCS_FORWARD = "udpout:127.0.0.1:14550"
DEFAULT_REPLY_TIMEOUT_S = 0.25  # wall
#: s of wall time a lockstep step waits, past the reply timeout, for a spawned controller that is alive: a
#: busy machine may hold up a live controller's reply (its rollouts' helper niced behind other jobs), and
#: lockstep must not step on without it; a dead controller still costs only the reply timeout.
LIVE_REPLY_TIMEOUT_S = 10.0
DEFAULT_COMMAND_TIMEOUT_S = 0.5  # simulated
DEFAULT_STARTUP_TIMEOUT_S = 30.0  # wall
PROGRESS_PERIOD_S = 0.5  # wall
GCS_POLL_PERIOD_S = 0.05  # wall
MAX_CONTROLLER_RATE_HZ = 50  # FTC_RATE_HZ's upper limit
#: default_lambda of the spawned controller's config with --lambda auto (FTC_LAMBDA = -1).
DEFAULT_AUTO_START_LAMBDA = 0.5


#: The controller's streams that the SITL's own ground-station client does not read (stopped in lockstep).
UNREAD_STREAMS = (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mavlink.MAVLINK_MSG_ID_ATTITUDE,
                  mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT,
                  mavlink.MAVLINK_MSG_ID_SYS_STATUS, mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
                  mavlink.MAVLINK_MSG_ID_HOME_POSITION, mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN)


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
    sensors: SensorSpec = SensorSpec()  # the navigation sensors (sim_bridge.world.sensors); ideal: the truth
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
    controller_params: tuple[tuple[str, float], ...] = ()  # more parameters to set (--param NAME=VALUE)
    controller_vehicle: str = "paper"  # the spawned controller's config vehicle (its rollouts' model)
    disarm_at_end: bool = True
    kill_at_s: float | None = None  # SIGKILL the spawned controller at this simulated time ...
    kill_down_s: float = 2.0  # ... and start it again this much simulated time later
    gcs_loss_s: float | None = None  # the ground station goes away at this simulated time
    param_changes: tuple[tuple[float, str, float], ...] = ()  # (t, NAME, value): PARAM_SET at simulated t
    clock_jump: tuple[float, float, float] | None = None  # (at, ahead, duration) s of the navigation clock
    origin: Origin = DEFAULT_ORIGIN  # the local frame's origin, given to a spawned controller
    obstacles: Obstacles | None = None  # the zones: judged at every sample, uploaded to be the controller's fence


class SitlRun:
    """One mission: set-up, the lockstep or real-time loop, outputs.

    ``t_s`` (simulated time) and ``rows`` can be watched from another thread.
    """

    def __init__(self, scenario: Scenario, lam: float | str, options: Options, coeffs: str | None = None,
                 name: str = "custom", law=None, out=sys.stderr):
        opt = options
        self.scenario = dataclasses.replace(scenario, battery_energy_j=opt.battery_energy_j)
        self.lam = lam
        self.opt = opt
        self.coeffs = coeffs
        self.name = name
        self.law = law
        self.out = out
        self.plant = Plant(self.scenario, command_timeout_s=opt.command_timeout_s)
        self.links = LinkImpairments(opt.sensors, self.scenario.dt, opt.nav_dropout, opt.loss_up, opt.loss_down,
                                     int(round(opt.delay_s / self.scenario.dt)), opt.seed, opt.clock_jump)
        self.monitor = SafetyMonitor(scenario.failed_side, getattr(law, "lower", -60.0), getattr(law, "upper", 60.0))
        self.collisions = None if opt.obstacles is None else opt.obstacles.judge()
        self.fence_uploaded = False
        self.t_s = 0.0
        self.rows: list[runlog.Row] = []
        self.replies_missed = 0
        self.replies_slow = 0  # lockstep replies that came after the reply timeout, from a live controller
        self.replies = 0
        self.started = False
        self.finished = False
        self.interrupted = False
        self.wall_s = 0.0
        self.controller: ControllerProcess | None = None
        self.gcs: GcsClient | None = None
        self.faults = FaultSchedule(None, None)
        self.notes: list[str] = []
        self.run_dir: Path | None = None
        self.tlog_path: Path | None = None
        self.tlog = NullTlog()
        self.plant_link: UdpLink | None = None
        self.gcs_link: UdpLink | None = None
        self.record: dict | None = None
        self.armed_by_us = False
        self.settings_sent: dict[str, float] = {}
        # The step being flown, for the command callback.
        self._step = 0
        self._expected_us: int | None = None
        self._replied = 0
        self._last_cmd_us = -1
        self._last_nav_s = 0.0
        self._nav_grace_s = math.inf
        self._t0: float | None = None
        self._next_heartbeat = self._next_gcs = self._next_progress = 0.0  # wall clock
        self._heartbeat = b""  # the plant's HEARTBEAT frame, packed once the link is open

    # -- output helpers ------------------------------------------------------

    def say(self, text: str) -> None:
        if self.opt.progress and self.out is not None:
            print(f"homing-sitl: {text}", file=self.out, flush=True)

    # -- set-up --------------------------------------------------------------

    def _open(self) -> None:
        opt = self.opt
        self.run_dir = runlog.make_run_dir(opt.run_dir, self.name)
        if opt.tlog:
            self.tlog_path = self.run_dir / runlog.TLOG_NAME
            self.tlog = TlogWriter(self.tlog_path)
        plant_url, gcs_url = opt.plant_url, opt.gcs_url
        if opt.spawn:
            if gcs_url is None:
                gcs_url = f"udpin:127.0.0.1:{free_udp_port()}"
            plant_url = f"udpout:127.0.0.1:{free_udp_port()}"
        self.plant_link = UdpLink(plant_url, new_mavlink(opt.sysid, opt.plant_compid), self.tlog)
        self._heartbeat = heartbeat(self.plant_link.mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER)
        if gcs_url is not None:
            url = parse_url(gcs_url)
            if url.mode != "in":
                raise SetupError(f"--gcs must be a udpin: URL the controller's GCS link sends to, got {gcs_url}")
            self.gcs_link = UdpLink(url, new_mavlink(GCS_SYSID, GCS_COMPONENT), self.tlog)
            forward = UdpLink(opt.gcs_forward, new_mavlink(GCS_SYSID, GCS_COMPONENT)) if opt.gcs_forward else None
            echo = (lambda text: self.say(f"controller: {text}")) if opt.progress else None
            self.gcs = GcsClient(self.gcs_link, opt.sysid, forward, echo)
            if forward is not None:
                self.say(f"the controller's ground-station link is relayed to {opt.gcs_forward} "
                         "(QGroundControl, MAVProxy and MAVSDK listen on UDP 14550)")
            self.gcs.clock = lambda: self.t_s
        if opt.spawn:
            rate = None
            if opt.realtime:
                rate = max(1, min(MAX_CONTROLLER_RATE_HZ, round(opt.speed / self.scenario.dt)))
            self.controller = ControllerProcess(
                self.run_dir, self.plant_link.url.port, f"udpout:127.0.0.1:{self.gcs_link.url.port}",
                lockstep=not opt.realtime, sysid=opt.sysid, coeffs=self.coeffs,
                lam=DEFAULT_AUTO_START_LAMBDA if self.lam == "auto" else self.lam,
                rate_hz=rate, command=opt.controller_command, vehicle=opt.controller_vehicle, origin=opt.origin)
            if rate is not None and opt.speed / rate > opt.command_timeout_s:
                self.notes.append(
                    f"at --speed {opt.speed:g} the controller's loop ({rate} Hz wall at most) commands every "
                    f"{opt.speed / rate:.2f} s of simulated time, more than --command-timeout "
                    f"{opt.command_timeout_s:g} s: the watchdog cuts the thrust between commands "
                    f"(use --speed <= {MAX_CONTROLLER_RATE_HZ * opt.command_timeout_s:g})")
                self.say(f"warning: {self.notes[-1]}")
            self.say(f"starting the controller: {' '.join(self.controller.argv())}")
            self.controller.start()
        self.faults = FaultSchedule(self.controller, self.gcs, opt.kill_at_s, opt.kill_down_s, opt.gcs_loss_s,
                                    self.say, opt.param_changes,
                                    None if opt.realtime else opt.startup_timeout_s)
        if opt.param_changes and self.gcs is None:
            raise SetupError("--param-at needs a ground-station link (--gcs or --spawn-controller)")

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
        settings += [(name, value, real) for name, value in self.opt.controller_params]
        for name, value, kind in settings:
            self.settings_sent[name] = gs.set_param(name, value, kind)  # the value the controller holds
        if self.opt.obstacles is not None:  # after FTC_HOME_X/Y: the controller checks the point against the zones
            self._upload_obstacles(self.opt.obstacles)
        if not self.opt.realtime and gs.forward is None:
            # Lockstep runs the controller's clock ~100x faster than the wall, and its streams with it; the SITL,
            # the only ground station here, reads none of these (the lambda, the current estimate, texts, acks and
            # heartbeats it does read). A relayed ground station keeps them all.
            gs.stop_streams(UNREAD_STREAMS)
        self._prime(state, armed=False)  # navigation first, as on the vehicle
        self.say("parameters set: " + ", ".join(f"{n}={v:g}" for n, v, _ in settings)
                 + (" (FTC_LAMBDA -1: the controller's battery policy chooses)" if self.lam == "auto" else ""))
        gs.arm(True)
        self.armed_by_us = True
        self.say("controller armed (COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM)")

    def _upload_obstacles(self, obstacles: Obstacles) -> None:
        """The obstacles uploaded to be the controller's fence (and its rally points), by the mission protocol."""
        plan = obstacles.plan
        for mission_type in (FENCE, RALLY):
            items = items_of(mission_type, plan)
            if items:
                self.gcs.upload(mission_type, items)
        self.fence_uploaded = True
        fence = plan.fence
        self.say(f"fence uploaded ({obstacles.source}): {len(fence.polygons)} polygon(s), {len(fence.circles)} "
                 f"circle(s), {len(plan.rally)} rally point(s)")

    def _controller_alive(self) -> bool:
        """A spawned controller that runs and is not being killed by a fault (an external one: unknown)."""
        controller = self.controller
        return controller is not None and controller.alive()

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
        odo = OdometryEncoder(self.plant_link.mav)
        hb = heartbeat(self.plant_link.mav, mavlink.MAV_TYPE_ONBOARD_CONTROLLER)
        deadline = time.perf_counter() + self.opt.startup_timeout_s
        next_send = next_hb = 0.0
        told = False
        while True:
            now = time.perf_counter()
            if now >= deadline:
                hint = "" if self.gcs is not None else \
                    " (arm it from your ground station, or use --gcs or --spawn-controller)"
                raise SetupError(self._no_controller(
                    f"no {'armed ' if armed else ''}HIL_ACTUATOR_CONTROLS on the plant link {self.plant_link.url} within "
                    f"{self.opt.startup_timeout_s:g} s{hint}"))
            if self.controller is not None and not self.controller.alive():
                raise SetupError(self._no_controller("controller gone"))
            if now >= next_hb:
                self.plant_link.send(hb)
                next_hb = now + 1.0
            if now >= next_send:
                self.plant_link.send(odo.pack(0, *state))
                next_send = now + 0.1
            if self.gcs is not None:
                self.gcs.heartbeat(now)
                self.gcs.poll(0)
            if armed and not told and self.gcs is None:
                self.say(f"waiting for an armed controller on the plant link {self.plant_link.url} "
                         f"(at most {self.opt.startup_timeout_s:g} s) ...")
                told = True
            for msg in self.plant_link.recv(0.02):
                if (msg.get_msgId() == HIL_ACTUATOR_CONTROLS_ID and msg.get_srcSystem() == self.opt.sysid
                        and (msg.mode & ARMED_FLAG or not armed)):
                    time.sleep(0.02)
                    self.plant_link.drain(self.plant_link.parse)  # replies to the priming messages
                    return

    # -- the mission ---------------------------------------------------------

    def run(self) -> dict:
        try:
            self._open()
            state = self.plant.state
            if self.gcs is not None:
                self._configure(state)
            self._prime(state, armed=True)
            self.started = True
            mode = f"real time x{self.opt.speed:g}" if self.opt.realtime else "lockstep"
            self.say(f"homing from {self.name} ({mode}), plant link {self.plant_link.url}, "
                     f"run folder {self.run_dir}")
            try:
                self._mission()
            except KeyboardInterrupt:
                self.interrupted = True
                self.say("interrupted: stopping")
        finally:
            self._close()
        return self._finish()

    def _mission(self) -> None:
        opt, plant, links, faults = self.opt, self.plant, self.links, self.faults
        link = self.plant_link
        receiver = CommandReceiver(link, opt.sysid)
        odometry = OdometryEncoder(link.mav).pack
        lockstep, perf, on_command = not opt.realtime, time.perf_counter, self._on_command
        judge = self.collisions
        period = self.scenario.dt / opt.speed
        # real time: a command is judged "without navigation" this long (simulated) after the last
        # ODOMETRY delivered: the controller's FTC_NAV_TOUT (1 s wall by default) plus 3 of its periods
        rate = self.controller.rate_hz if self.controller is not None and self.controller.rate_hz else 10
        self._nav_grace_s = (1.0 + 3.0 / rate) * opt.speed + opt.delay_s
        next_battery_us = 0
        self._t0 = t0 = perf()
        while not plant.done:
            i, t_s, t_us = plant.index, plant.t_s, plant.t_us
            self.t_s, self._step, self._replied = t_s, i, 0
            faults.before_step(t_s)
            if not lockstep:  # wait for this step's wall time, taking commands meanwhile
                receiver.receive_until(t0 + i * period, on_command)
            if t_us >= next_battery_us:  # the battery monitor, 1 Hz of simulated time
                link.send(battery_status(link.mav, plant.battery.status()))
                next_battery_us += 1_000_000
            sent = links.navigation(i, t_us, t_s, plant.state)
            if opt.clock_jump is not None and links.clock_jumped_back(t_s, self.scenario.dt):
                self._last_cmd_us = -1  # the replies' stamps go back with the navigation clock
            if sent is not None:
                link.send(odometry(sent[0], *sent[1]))
                self._last_nav_s = t_s
            self._wall_tasks(t_s)
            if lockstep and sent is not None:
                self._expected_us = sent[0]
                if faults.down:  # killed by the schedule: no one to wait for
                    self.replies_missed += 1
                elif not receiver.await_reply(sent[0], opt.reply_timeout_s, on_command):
                    if self._controller_alive() and receiver.await_reply(sent[0], LIVE_REPLY_TIMEOUT_S, on_command):
                        self.replies_slow += 1
                    else:
                        self.replies_missed += 1
            links.deliver_due(i, plant.command)
            self.replies += self._replied
            sample = plant.step()
            if judge is not None:  # the true position at t_i against the zones
                judge.observe(t_s, sample.x_m, sample.y_m)
            self.rows.append(runlog.Row(*sample, self._replied))
        self.wall_s = perf() - t0
        self.t_s = self.scenario.steps * self.scenario.dt
        self._progress(final=True)
        if not lockstep:  # no replies to wait for: count the steps without a live command
            self.replies_missed = plant.watchdog.expired_steps
        self.finished = True

    def _on_command(self, stamp: int, controls, mode: int, flags: int) -> None:
        """A HIL_ACTUATOR_CONTROLS from the controller: judged, maybe lost, then to the driver."""
        opt, t_s = self.opt, self.t_s
        stale = opt.realtime and t_s - self._last_nav_s > self._nav_grace_s
        self.monitor.check(t_s, controls, mode, stale)
        if self.links.command_lost():
            return
        if not opt.realtime:
            # never go back to an older command; a non-lockstep one (e.g. the
            # controller's last zero when it stops) is always taken
            if not (stamp > self._last_cmd_us or not flags & LOCKSTEP_FLAG):
                return
            self._last_cmd_us = max(stamp, self._last_cmd_us)
            if stamp == self._expected_us:
                self._replied = 1
        else:
            self._replied = 1
        self.links.deliver(self._step, (from_control(controls[0]), from_control(controls[1])), self.plant.command)

    def _wall_tasks(self, t_s: float) -> None:
        """On the wall clock: the plant's HEARTBEAT, the ground station, progress, a dead controller."""
        now = time.perf_counter()
        if now >= self._next_heartbeat:
            self.plant_link.send(self._heartbeat)
            self._next_heartbeat = now + 1.0
        gcs = self.faults.gcs
        if gcs is not None and now >= self._next_gcs:
            gcs.heartbeat(now)
            gcs.poll(0)
            self._next_gcs = now + GCS_POLL_PERIOD_S
        if now >= self._next_progress:
            self._progress()
            self._next_progress = now + PROGRESS_PERIOD_S
            self.faults.restart_if_dead(t_s)

    def _progress(self, final: bool = False) -> None:
        if not self.opt.progress or self.out is None:
            return
        lam = self.lam
        if self.gcs is not None and "FTC_LAMBDA" in self.gcs.named:
            lam = self.gcs.named["FTC_LAMBDA"]
        plant = self.plant
        wall = (time.perf_counter() - self._t0) if self._t0 is not None else 0.0
        line = progress_line(self.t_s, self.scenario.duration, plant.distance, lam,
                             100.0 * plant.battery.remaining_fraction, wall, self.replies_missed)
        if hasattr(self.out, "isatty") and self.out.isatty():
            print("\r" + line, end="\n" if final else "", file=self.out, flush=True)
        else:
            print(line, file=self.out, flush=True)

    # -- the end -------------------------------------------------------------

    def _fault_record(self) -> dict:
        """What the safety monitor and the fault options saw (homing-sitl --json)."""
        monitor, faults = self.monitor, self.faults
        survived = None  # after a restart: does the controller hold every parameter the bridge set?
        after = faults.params_after_restart
        if after is not None and self.settings_sent:
            survived = all(name in after and after[name] == value for name, value in self.settings_sent.items())
        return {
            "commands_checked": monitor.commands,
            "unsafe_commands": monitor.unsafe,
            "unsafe_reasons": dict(monitor.reasons),
            "first_unsafe": monitor.first,
            "disarmed_at_s": list(monitor.disarmed_at),
            "controller_restarts": faults.restarts,
            "controller_crashes": faults.crashes,
            "controller_killed_at_s": faults.killed_at_s,
            "gcs_lost_at_s": faults.gcs_lost_at_s,
            "params_set": [list(change) for change in faults.params_set],
            "params_after_restart_match": survived,
            "resumed_after_restart": None if faults.killed_at_s is None or self.gcs is None else
            any("Resum" in text for text in self.gcs.texts),
            "energy_to_reach_j": self.plant.costs.energy_to_reach_j,
        }

    def _close(self) -> None:
        if self.faults.gcs_lost_at_s is not None:
            self.notes.append(f"the ground station went away at t = {self.faults.gcs_lost_at_s:.1f} s: not disarmed")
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
        for link in (self.plant_link, self.gcs_link):
            if link is not None:
                link.close()
        if self.gcs is not None and self.gcs.forward is not None:
            self.gcs.forward.close()
        self.tlog.close()

    def _finish(self) -> dict:
        sc, plant = self.scenario, self.plant
        if not self.finished and self._t0 is not None:  # interrupted: costs over what was flown
            self.wall_s = time.perf_counter() - self._t0
        outcome = plant.outcome()
        costs = {k: outcome[k] for k in ("j_ise", "j_e", "t_reach_s", "final_distance_m")}
        costs.update(standardised(costs["j_ise"], costs["j_e"], None if self.lam == "auto" else self.lam))
        costs["battery_exhausted_s"] = outcome["battery_exhausted_s"]
        costs["energy_left_j"] = outcome["energy_left_j"]
        record = result_record(costs, sc, "fourier", self.lam)
        record["scenario"]["hold_release_m"] = self.opt.hold_release_m
        steps = len(self.rows)
        lost_up, lost_down = self.links.lost
        battery = plant.battery
        record.update({
            "wall_s": self.wall_s, "steps": steps, "replies_missed": self.replies_missed,
            "replies_slow": self.replies_slow,
            "real_time_factor": (steps * sc.dt / self.wall_s) if self.wall_s > 0 else None,
            "mode": "realtime" if self.opt.realtime else "lockstep",
            "speed": self.opt.speed if self.opt.realtime else None,
            "replies": self.replies, "lost_up": lost_up, "lost_down": lost_down,
            "watchdog_steps": plant.watchdog.expired_steps,
            **self._fault_record(),
            "battery_remaining_pct": 100.0 * battery.remaining_fraction,
            "completed": self.finished,
            "controller": "spawned" if self.opt.spawn else "external",
            "lambda_final": None if self.gcs is None else self.gcs.named.get("FTC_LAMBDA"),
            "lambda_changes": [] if self.gcs is None else [list(c) for c in self.gcs.lambda_changes],
            "current_estimates": [] if self.gcs is None else [list(c) for c in self.gcs.current_estimates],
            "scenario_name": self.name,
            "run_dir": str(self.run_dir),
            "tlog": None if self.tlog_path is None else str(self.tlog_path),
        })
        if self.collisions is not None:
            record.update(self.collisions.record())
            record["fence_uploaded"] = self.fence_uploaded
            record["fence_breaches_reported"] = None if self.gcs is None else \
                sum("FENCE BREACH" in text for text in self.gcs.texts)
            if not self.fence_uploaded:
                self.notes.append("the obstacles were not uploaded to the controller (no ground-station link, "
                                  "or --no-configure): it flew without a fence")
        csv_path = self.run_dir / runlog.CSV_NAME
        runlog.write_csv(csv_path, self.rows)
        record["csv"] = str(csv_path)
        plot = None
        if self.opt.plot and self.rows:
            lam = self.lam if self.lam == "auto" else format(self.lam, "g")
            title = f"homing-sitl {self.name}: lambda = {lam}, {sc.failed_side} thruster failed, {record['mode']}"
            plot = runlog.plot_run(self.run_dir / runlog.PLOT_NAME, self.rows, sc.target, sc.reach_radius, title,
                                   None if self.opt.obstacles is None else self.opt.obstacles.fence)
            if plot is None:
                self.notes.append("no plot: matplotlib is not installed (pip install 'auv-ftc-homing[plot]')")
        record["plot"] = plot
        if self.monitor.disarmed_at:
            times = ", ".join(f"{t:.1f}" for t in self.monitor.disarmed_at)
            self.notes.append(f"the controller was disarmed during the run at t = {times} s (not by homing-sitl): "
                              "thrust 0 from then on until it was armed again")
        record["notes"] = list(self.notes) + self.faults.notes
        runlog.write_summary(self.run_dir / runlog.SUMMARY_NAME, record)
        self.record = record
        return record
