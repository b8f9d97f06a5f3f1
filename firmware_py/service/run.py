"""The onboard homing-controller service: wires config, parameters, the pure
controller core and the MAVLink links (firmware_py.mavlink), after firmware_py.service.startup has
validated everything; runs the real-time or
lockstep loop.

Under systemd (Type=notify, firmware_py.service.sd_notify) it says READY=1 once its links are
open and homing is resumed or not, WATCHDOG=1 from the loop itself (real time: after a control
step; lockstep: each turn of the loop, which waits on the plant), so a loop that stalls stops the
pings and the watchdog restarts the service; STATUS= with the mode, STOPPING=1 at the end.

    homing-controller [--plant URL] [--gcs URL] [--config FILE] [--lockstep]
                      [--sysid N] [--signing-key FILE] [--param-file FILE]

Exit codes: 0 after SIGTERM/SIGINT (a last zero command is sent first; during start-up,
with one line and nothing sent: firmware_py.service.entry takes the signals first), 2 for
an invalid config, coefficient, parameter or key file, 1 for other start-up
failures (e.g. a port in use); always with one line on stderr. Nothing is ever
sent before everything has validated. This module does not import numpy, nor
pymavlink (only firmware_py.mavlink does).

Hostile input: each message is handled on its own; an exception while handling
one (never expected: see tests/integration/test_fuzz.py) is logged, counted and survived,
and a failed step commands 0. Input is handled in slices of INPUT_SLICE per link,
between ticks only until the next tick is due, with the deadline checked before each
message (its replies included), so a flood of any traffic, accepted requests too,
cannot delay the loop. Rejected input (no valid
signature, unknown system) is reported by STATUSTEXT at most every 10 s, and
STATUSTEXT itself is rate limited. With a signing key, the last timestamps of
the signed streams persist next to the parameter file (params.signing.yaml),
so a recorded command is still a replay after a restart; a save that fails is
retried (firmware_py.persistence), and a restart before it succeeds refuses
every signed frame stamped before that restart.
"""

from __future__ import annotations

import argparse
import gc
import logging
import math
import os
import select
import signal
import socket
import sys
import time

from firmware_py import __version__
from firmware_py.controller import COUNTER_NAMES, Controller
from firmware_py.inputs import MALFORMED, UNEXPECTED_SYSTEM, Odometry
from firmware_py.modes import Mode
from firmware_py.service.config import signing_state_file
from firmware_py.service.sd_notify import Notifier
from firmware_py.service.startup import Restart, StartupError, prepare, rollout_planners
from firmware_py.step import ControlOutput, idle_output
from firmware_py.timing import Every, FixedRate, TokenBucket

log = logging.getLogger("homing-controller")

#: Wall-clock period of HEARTBEAT on both links (s) and of the statistics log line.
HEARTBEAT_PERIOD = 1.0
STATS_LOG_PERIOD = 60.0
#: Rejected input (no valid signature, unknown system) is reported at most this often (s, wall).
SECURITY_REPORT_PERIOD = 10.0
#: Signed plant streams are persisted at most this often (s, wall); signed commands at once.
SIGNING_SAVE_PERIOD = 10.0
#: STATUSTEXT rate limit: a burst of EVENT_BURST, then EVENT_RATE per second (wall). Its log lines
#: have a budget of their own, LOG_BURST then LOG_RATE per second, so the radio's limit never costs
#: the journal a line it has room for. Events that took effect (Event.audit: a mode, the arming, a
#: parameter changed) and CRITICAL or worse always pass both; what is held back is counted and
#: reported (a STATUSTEXT, a log line) as soon as the budget allows, within a second.
EVENT_BURST, EVENT_RATE = 20, 5.0
LOG_BURST, LOG_RATE = 100, 20.0
ALWAYS_SENT = frozenset({"EMERGENCY", "ALERT", "CRITICAL"})
#: Time (s, wall) spent at most on one link's input at one go while the other link or the next
#: step waits: checked before each message, so it bounds the handling too (the replies a flood of
#: accepted requests asks for). Real time: per slice between ticks and in the tick; lockstep: on the
#: GCS link between two plant polls.
INPUT_SLICE = 0.002
#: Log level of each STATUSTEXT severity.
LOG_LEVEL_OF = {"EMERGENCY": logging.CRITICAL, "ALERT": logging.CRITICAL, "CRITICAL": logging.CRITICAL,
                "ERROR": logging.ERROR, "WARNING": logging.WARNING, "NOTICE": logging.INFO,
                "INFO": logging.INFO, "DEBUG": logging.DEBUG}


class LoopStats:
    """What the ground station sees of the loop timing."""

    def __init__(self) -> None:
        self.schedule: FixedRate | None = None
        self.load = 0.0
        self.lockstep_max = 0.0  # s, the longest lockstep step (sample in to command out)

    @property
    def jitter_p99(self) -> float:
        return self.schedule.jitter.percentile(99.0) if self.schedule else 0.0

    @property
    def jitter_max(self) -> float:
        return self.schedule.jitter.max if self.schedule else 0.0

    @property
    def overruns(self) -> int:
        return self.schedule.overruns if self.schedule else 0

    @property
    def step_max(self) -> float:
        """s, the longest step so far (real time: a tick's work; lockstep: a sample to its command). Not
        the jitter, which is how late a tick starts."""
        return self.schedule.busy_max if self.schedule else self.lockstep_max


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="homing-controller",
        description="Fault-tolerant homing controller (MAVLink 2): navigation in, thruster commands out.")
    parser.add_argument("--plant", help="link to the vehicle side (default udpin:127.0.0.1:4560)")
    parser.add_argument("--gcs", help="ground-station link (default udpout:127.0.0.1:14550)")
    parser.add_argument("--config", help="YAML configuration file")
    parser.add_argument("--lockstep", action=argparse.BooleanOptionalAction, default=None,
                        help="one reply per ODOMETRY, clock = its time_usec (simulation)")
    parser.add_argument("--sysid", type=int, help="our MAVLink system id (default 1)")
    parser.add_argument("--signing-key", help="32-byte MAVLink 2 signing key file (mode 0600)")
    parser.add_argument("--param-file", help="persisted parameters (overrides the config)")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return parser.parse_args(argv)


class Service:
    def __init__(self, config, core: Controller, key: bytes | None, early=None,
                 notifier: Notifier | None = None) -> None:
        """``notifier``: the service manager's (None: as the environment says; nothing without NOTIFY_SOCKET)."""
        from firmware_py.mavlink.ground_station import GroundStation
        from firmware_py.mavlink.link import GCS_PEERS, UdpLink
        from firmware_py.mavlink.plant import PLANT_MESSAGES, Plant
        from firmware_py.mavlink.signing import (
            allow_unsigned,
            plant_allow_unsigned,
            read_signing_state,
            signing_now,
            write_signing_state,
        )

        self.config = config
        self.core = core
        self.key = key
        self.stats = LoopStats()
        self.stop: str | None = None  # the signal that asks us to stop
        self.early = early  # the entry module's EarlyStop: a signal may have come during start-up
        gcs_link = plant_link = None
        try:
            what = f"gcs link {config.gcs}"
            gcs_link = UdpLink(config.gcs, config.sysid, "gcs", GroundStation.MESSAGES, peers=GCS_PEERS)
            what = f"plant link {config.plant}"
            plant_link = UdpLink(config.plant, config.sysid, "plant", PLANT_MESSAGES)
        except OSError as error:
            if gcs_link is not None:
                gcs_link.close()
            raise StartupError(f"{what}: {error.strerror or error}", 1) from None
        for link in (gcs_link, plant_link):
            link.on_drop = core.drop
        self.signing_path = signing_state_file(config.param_file)
        self.signing_dirty = False
        self.signing_saves = Every(SIGNING_SAVE_PERIOD, first=SIGNING_SAVE_PERIOD)
        if key is not None:
            persistence = core.persistence
            state = read_signing_state(self.signing_path)
            if state.problem is not None:  # our own file: never a reason not to start, but said
                core.emit("WARNING", f"Signing state {state.problem}: replays are judged by the clock alone",
                          audit=True)
            floor = state.floor
            if persistence.signing_older:  # the last run accepted signed frames newer than those loaded
                floor = max(floor, state.timestamp, signing_now())
                core.emit("WARNING", "Signing state not saved before the restart: signed frames stamped before "
                                     "this start are refused", audit=True)
            gcs_link.enable_signing(key, allow_unsigned, timestamp=state.timestamp, streams=state.links.get("gcs"),
                                    floor=floor)
            params = core.params
            plant_link.enable_signing(key, plant_allow_unsigned(lambda: params["FTC_SIGN_PLANT"] == 1),
                                      sign_outgoing=params["FTC_SIGN_PLANT"] == 1, timestamp=state.timestamp,
                                      streams=state.links.get("plant"), floor=floor)
            links = (gcs_link, plant_link)
            persistence.persist_signing = lambda: write_signing_state(self.signing_path, links)
            if persistence.signing_older:
                persistence.save_signing()  # with its floor, so that the next restart refuses them too
        self.plant_link, self.gcs_link = plant_link, gcs_link
        self.t0 = time.monotonic()  # the wall clock's zero (wall())
        self.plant = Plant(plant_link, core, config.sysid)
        self.gcs = GroundStation(gcs_link, core, config.sysid, config.gcs_sysids, config.origin, self.stats, self.wall)
        self.wake_r, self.wake_w = socket.socketpair()
        for s in (self.wake_r, self.wake_w):
            s.setblocking(False)
        self.fds = [plant_link.sock, gcs_link.sock, self.wake_r]
        # the wall clock's tasks (wall_tasks)
        self.heartbeats = Every(HEARTBEAT_PERIOD)
        self.stats_logs = Every(STATS_LOG_PERIOD, first=STATS_LOG_PERIOD)
        self.security_reports = Every(SECURITY_REPORT_PERIOD, first=SECURITY_REPORT_PERIOD)
        self.next_wall = 0.0  # when wall_tasks is due next (wall clock)
        self.reported = self._security_counts()
        #: Exceptions caught while handling one input message or step (never expected; see the fuzz tests).
        self.handler_errors = 0
        self.text_budget = TokenBucket(EVENT_BURST, EVENT_RATE)
        self.log_budget = TokenBucket(LOG_BURST, LOG_RATE)
        self.notifier = notifier if notifier is not None else Notifier.from_environment()

    # -- plumbing ----------------------------------------------------------------

    def _on_signal(self, signum, _frame) -> None:
        self.stop = signal.Signals(signum).name

    def install_signals(self) -> None:
        signal.set_wakeup_fd(self.wake_w.fileno(), warn_on_full_buffer=False)
        signal.signal(signal.SIGTERM, self._on_signal)
        signal.signal(signal.SIGINT, self._on_signal)
        if self.early is not None and self.early.signal is not None and self.stop is None:
            self.stop = self.early.signal  # it came before our handlers were in place

    def wall(self) -> float:
        return time.monotonic() - self.t0

    def flush_events(self) -> None:
        """Events to the log and as STATUSTEXT, rate limited (a flood of rejected requests
        must not become a flood of text on the link and in the journal); what took effect,
        and CRITICAL or worse, always goes out. Then what was held back, counted."""
        wall = self.wall()
        for event in self.core.take_events():
            always = event.audit or event.severity in ALWAYS_SENT
            if always or self.log_budget.take(wall):
                log.log(LOG_LEVEL_OF.get(event.severity, logging.INFO), "%s", event.text)
            if always or self.text_budget.take(wall):
                self.gcs.statustext(event.severity, event.text)
        held = self.log_budget.take_held(wall)
        if held:
            log.warning("%d log lines about rejected input suppressed (rate limit)", held)
        held = self.text_budget.take_held(wall)
        if held:
            self.gcs.statustext("WARNING", f"{held} status messages suppressed (rate limit)")

    def wall_tasks(self, wall: float) -> float:
        """Heartbeats, the statistics log line, the security report and the signing state on
        the wall clock; returns the next due time."""
        if self.heartbeats.due(wall):
            self.gcs.send_heartbeat()
            self.plant.send_heartbeat()
            self.notifier.status(self.status_text())  # (only when it changed)
            for link in (self.gcs_link, self.plant_link):
                link.tick_signing_clock()
            self.core.retry_saving()  # a disarm or parameters not saved yet (a read-only or full disk)
            self.flush_events()
        if self.stats_logs.due(wall):
            self.log_stats()
        if self.security_reports.due(wall):
            self.security_report()
        mission_due = self.gcs.mission.tick(wall)  # the upload's retries: on the wall clock, also in lockstep
        if self.signing_saves.due(wall):
            if self.key is not None and self.core.params["FTC_SIGN_PLANT"] == 1:
                self.signing_dirty = True  # the plant's stream timestamps move all the time
            self.save_signing_state()
        return min(mission_due, *(every.next for every in (self.heartbeats, self.stats_logs, self.security_reports,
                                                           self.signing_saves)))

    def _security_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for link in (self.gcs_link, self.plant_link):
            for reason, n in link.signature_rejects().items():
                counts[reason] = counts.get(reason, 0) + n
        counts["system"] = self.core.drops[UNEXPECTED_SYSTEM]
        return counts

    def security_report(self) -> None:
        """One STATUSTEXT (and log line) per kind of rejected input seen since the last report."""
        counts = self._security_counts()
        new = {k: counts[k] - self.reported.get(k, 0) for k in counts}
        self.reported = counts
        period = f"{SECURITY_REPORT_PERIOD:g} s"
        signature = {k: n for k, n in new.items() if k != "system" and n}
        if signature:  # e.g. "Sig reject 10 s: 4 unsigned, 5 bad, 1 replayed" (one 50-byte STATUSTEXT)
            parts = ", ".join(f"{n} {k}" for k, n in signature.items())
            self.core.emit("WARNING", f"Sig reject {period}: {parts}")
        if new["system"]:
            self.core.emit("WARNING", f"Ignored {new['system']} msgs from unknown systems in {period}")
        self.flush_events()

    def save_signing_state(self) -> None:
        """Persist the signed streams' timestamps (atomically) if they changed: after a restart,
        a recorded command is still a replay. One that cannot be saved is said and retried with the
        rest (core.retry_saving), and marked for a restart (firmware_py.persistence)."""
        if not self.signing_dirty or self.key is None:
            return
        self.signing_dirty = False
        self.core.persistence.save_signing()

    def status_text(self) -> str:
        """What systemctl status shows of us (STATUS=): the mode, armed or not, and the loop."""
        modes = self.core.modes
        loop = "lockstep" if self.config.lockstep else f"real-time {self.core.params['FTC_RATE_HZ']:g} Hz"
        return f"{modes.mode.name} ({'armed' if modes.armed else 'disarmed'}), {loop}"

    def log_stats(self) -> None:
        core = self.core
        drops = " ".join(f"{COUNTER_NAMES[k]}={v}" for k, v in core.drops.items())
        timing = ""
        if self.stats.schedule is not None:
            timing = (f" ticks={self.stats.schedule.ticks} jitter_p99={self.stats.jitter_p99 * 1e3:.2f}ms"
                      f" jitter_max={self.stats.jitter_max * 1e3:.2f}ms overruns={self.stats.overruns}"
                      f" step_max={self.stats.step_max * 1e3:.2f}ms")
        nav = core.navigation.position
        extra = timing + f" fixes={nav.fixes} fixes_rejected={nav.rejected}"
        estimate = core.current_estimate
        if estimate is not None and math.isfinite(estimate.sigma_mps):
            extra += (f" current_n={estimate.north_mps:.3f} current_e={estimate.east_mps:.3f}"
                      f" current_sd={estimate.sigma_mps:.3f}")
        sig = self._security_counts()
        log.info("stats: mode=%s armed=%s %s sig_unsigned=%d sig_bad=%d sig_replayed=%d sig_future=%d ignored=%d "
                 "handler_errors=%d%s", core.modes.mode.name, core.modes.armed, drops, sig["unsigned"], sig["bad"],
                 sig["replayed"], sig["future"], self.gcs_link.ignored + self.plant_link.ignored, self.handler_errors,
                 extra)

    def _handler_failed(self, what: str, bad_input: bool = True) -> None:
        """A bug met by one input, or by a step of our own (``bad_input`` False: not the input's
        fault, so not counted as malformed input): counted, logged (the first few with a
        traceback), survived."""
        self.handler_errors += 1
        if bad_input:
            self.core.drop(MALFORMED)
        if self.handler_errors <= 5:
            log.exception("error while handling %s (survived; please report)", what)

    # -- input handling (one message at a time; also what the fuzz tests drive) -----------

    def on_gcs_message(self, msg, addr, now: float) -> None:
        try:
            self.gcs.on_message(msg, addr, now)
        except Exception:
            self._handler_failed(f"a {type(msg).__name__} from the ground station")
        if self.gcs_link.signed_command(msg):
            self.signing_dirty = True

    def drain_gcs(self, now: float, deadline: float | None = None) -> None:
        for msg, addr in self.gcs_link.receive(deadline, self.wall):
            self.on_gcs_message(msg, addr, now)
        # an upload's check started (or an item asked for): looked at within CHECK_POLL_S, not at the next round
        self.next_wall = min(self.next_wall, self.gcs.mission.due(self.wall()))
        if self.key is not None:
            self.plant_link.sign_output(self.core.params["FTC_SIGN_PLANT"] == 1)
            self.save_signing_state()  # if a signed command was accepted: at once, so it stays a replay
        self.flush_events()

    def on_plant_lockstep(self, msg, addr) -> None:
        """Lockstep: an ODOMETRY is one step, answered with exactly one command; other plant
        input is taken at the current clock and answered with nothing."""
        core = self.core
        try:
            item = self.plant.on_message(msg, addr)
            if item is not None and not isinstance(item, Odometry):
                core.on_input(item, core.clock or 0.0)
                return
        except Exception:
            self._handler_failed(f"a {type(msg).__name__} from the plant")
            return
        if item is None:
            return
        began = time.perf_counter()
        try:
            out = core.lockstep(item)
        except Exception:
            self._handler_failed("a lockstep step", bad_input=False)
            out = self._zero_output(item.t)
        self.plant.reply(out, core.modes.armed, core.params)
        self.stats.lockstep_max = max(self.stats.lockstep_max, time.perf_counter() - began)
        try:
            self.gcs.telemetry_due(out.t)
        except Exception:
            self._handler_failed("telemetry", bad_input=False)
        self.flush_events()

    def on_plant_realtime(self, msg, addr, now: float) -> None:
        try:
            item = self.plant.on_message(msg, addr)
            if item is not None:
                self.core.on_input(item, now)
        except Exception:
            self._handler_failed(f"a {type(msg).__name__} from the plant")

    def drain_plant(self, now: float, deadline: float | None = None) -> None:
        for msg, addr in self.plant_link.receive(deadline, self.wall):
            self.on_plant_realtime(msg, addr, now)

    def tick(self, now: float) -> None:
        """One real-time step: the latest plant input, the law, one command, telemetry; then
        ground-station input, for a slice (it is served between ticks too, as it comes)."""
        core = self.core
        self.drain_plant(now, self.wall() + INPUT_SLICE)
        try:
            out = core.step(now)
        except Exception:
            self._handler_failed("a control step", bad_input=False)
            out = self._zero_output(now)
        self.plant.send_controls(out, core.modes.armed, now, core.params)
        try:
            self.gcs.telemetry_due(now)
        except Exception:
            self._handler_failed("telemetry", bad_input=False)
        self.drain_gcs(now, self.wall() + INPUT_SLICE)

    def _zero_output(self, now: float) -> ControlOutput:
        """What is commanded when a step failed: 0 (send_controls sends 0 outside HOMING, too)."""
        params = self.core.params
        return idle_output(now, Mode.FAULT, None, params.enum("FTC_FAIL_SIDE"),
                           (params["FTC_SAT_MIN"], params["FTC_SAT_MAX"]))

    def drain_wake(self) -> None:
        try:
            while self.wake_r.recv(512):
                pass
        except OSError:
            pass

    # -- loops -------------------------------------------------------------------

    def run_lockstep(self) -> None:
        core = self.core
        plant_sock, gcs_sock = self.plant_link.sock, self.gcs_link.sock
        receive, on_plant = self.plant_link.receive, self.on_plant_lockstep
        gcs_pending = self.gcs_link.pending
        notifier = self.notifier
        while self.stop is None:
            timeout = 0.0 if gcs_pending else max(0.0, self.next_wall - self.wall())
            # sleeping in select(), never polling: a poller keeps the core that the plant, its peer, needs
            # (docs/performance.md: 3.4x slower beside one other job, and no faster on a quiet machine)
            ready, _, _ = select.select(self.fds, [], [], timeout)
            if plant_sock in ready:
                for msg, addr in receive():
                    on_plant(msg, addr)
            if gcs_sock in ready or gcs_pending:  # a flood on the GCS link must not hold up the plant's replies
                self.drain_gcs(core.clock or 0.0, self.wall() + INPUT_SLICE)
            if self.wake_r in ready:
                self.drain_wake()
            wall = self.wall()
            # A turn of the loop is its sign of life: in lockstep the plant may rightly say nothing for
            # a while (a paused simulation), but a step that hangs keeps the loop from coming round.
            notifier.ping(wall)
            self.next_wall = min(self.wall_tasks(wall), notifier.next_ping)

    def run_realtime(self) -> None:
        params = self.core.params
        plant_sock, gcs_sock = self.plant_link.sock, self.gcs_link.sock
        clock = self.wall
        schedule = FixedRate(1.0 / params["FTC_RATE_HZ"], clock())
        self.stats.schedule = schedule
        plant_pending, gcs_pending = self.plant_link.pending, self.gcs_link.pending
        ping = self.notifier.ping
        while self.stop is None:
            now = clock()
            wait = schedule.wait_time(now)
            if wait > 0.0:
                timeout = 0.0 if plant_pending or gcs_pending else min(wait, max(0.0, self.next_wall - now))
                ready, _, _ = select.select(self.fds, [], [], timeout)
                now = clock()
                # Input between ticks is handled as it comes, a slice of each link in turn and never
                # past the next tick's start: under a flood of either, the loop keeps its rate and the
                # other link its turn (what is left waits).
                if plant_sock in ready or plant_pending:
                    self.drain_plant(now, min(schedule.next, now + INPUT_SLICE))
                if gcs_sock in ready or gcs_pending:
                    self.drain_gcs(now, min(schedule.next, clock() + INPUT_SLICE))
                if self.wake_r in ready:
                    self.drain_wake()
                if now >= self.next_wall:
                    self.next_wall = self.wall_tasks(now)
                continue
            schedule.start(now)
            self.tick(now)
            end = clock()
            schedule.finish(end)
            ping(end)  # only a control step that ends feeds the watchdog
            self.stats.load = schedule.busy / schedule.period
            schedule.set_period(1.0 / params["FTC_RATE_HZ"], end)

    def run(self, restart: Restart) -> int:
        self.install_signals()
        config, core = self.config, self.core
        mode = "lockstep" if config.lockstep else f"real-time {self.core.params['FTC_RATE_HZ']:g} Hz"
        signing = "off" if self.key is None else (
            "GCS commands" + (" and plant input" if core.params["FTC_SIGN_PLANT"] == 1 else ""))
        log.info("homing-controller %s: sysid %d, plant %s, gcs %s, %s, params %s, signing %s", __version__,
                 config.sysid, config.plant, config.gcs, mode, config.param_file, signing)
        core.emit("INFO", f"homing-controller {__version__} up ({mode})", audit=True)
        resumed = restart.resume and core.resume(0.0)
        if restart.by_watchdog:
            core.restarted_by_watchdog(restart.was_armed, resumed)
        core.publish()
        self.flush_events()
        # Everything loaded so far lives as long as the process: keep it out of the
        # cyclic GC, whose full passes over it (~5 ms) would show up as loop jitter.
        gc.freeze()
        # Start-up's checks have passed and both links are open: up, for systemd (and the watchdog's
        # clock starts; a start that never gets here is ended by TimeoutStartSec instead).
        self.notifier.ready(self.status_text())
        try:
            if config.lockstep:
                self.run_lockstep()
            else:
                self.run_realtime()
        finally:
            self.shutdown()
        return 0

    def shutdown(self) -> None:
        reason = self.stop or "error"
        self.notifier.stopping(f"stopping ({reason}): thrusters 0")
        clock = self.core.clock if self.config.lockstep else self.wall()
        self.plant.send_zero(clock or 0.0)
        text = f"homing-controller stopping ({reason}): thrusters 0"
        self.gcs.statustext("NOTICE", text)
        log.info("%s", text)
        self.signing_dirty |= self.core.persistence.signing_unsaved  # a last try
        self.save_signing_state()
        self.log_stats()
        for link in (self.plant_link, self.gcs_link):
            link.close()
        self.notifier.close()


def fail(error: StartupError) -> int:
    """The one line (whatever the error's own text holds, e.g. a YAML parser's newlines) and the code."""
    print(f"homing-controller: {' '.join(str(error).split())}", file=sys.stderr)
    return error.code


def stopped_early(early) -> int | None:
    """0 (after one line) if a stop signal came during start-up (firmware_py.service.entry), else None."""
    if early is None or early.signal is None:
        return None
    print(f"homing-controller: stopped by {early.signal} during start-up: nothing sent", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None, early=None) -> int:
    """The service; ``early``: the entry module's EarlyStop (None: the signals are not taken until the
    loop starts, as when this is called directly)."""
    args = parse_args(argv)
    # Under systemd (INVOCATION_ID set) the journal adds the time stamps.
    fmt = "%(levelname)s %(message)s" if os.environ.get("INVOCATION_ID") else "%(asctime)s %(levelname)s %(message)s"
    logging.basicConfig(stream=sys.stdout, level=logging.INFO, format=fmt)
    try:
        config, core, key, restart = prepare(args)
    except StartupError as error:
        return fail(error)
    except Exception as error:  # a defect no loader names: still one line, and nothing sent
        return fail(StartupError(f"cannot start: {type(error).__name__}: {error}", 2))
    logging.getLogger().setLevel(getattr(logging, config.log_level))
    if (code := stopped_early(early)) is not None:
        return code
    core.use_planners(rollout_planners())
    try:
        if (code := stopped_early(early)) is not None:
            return code
        try:
            service = Service(config, core, key, early)
        except StartupError as error:
            return fail(error)
        return service.run(restart)
    finally:
        core.close()  # the rollout helper


if __name__ == "__main__":
    from firmware_py.service.entry import main as entry_main

    sys.exit(entry_main())
