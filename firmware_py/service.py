"""The onboard homing-controller service: wires config, parameters, the pure
controller core and the MAVLink adapter; runs the real-time or lockstep loop.

    homing-controller [--plant URL] [--gcs URL] [--config FILE] [--lockstep]
                      [--sysid N] [--signing-key FILE] [--param-file FILE]

Exit codes: 0 after SIGTERM/SIGINT (a last zero command is sent first), 2 for
an invalid config, coefficient, parameter or key file, 1 for other start-up
failures (e.g. a port in use). Nothing is ever sent before everything has
validated. This module does not import numpy (nor pymavlink's mavutil).
"""

from __future__ import annotations

import argparse
import gc
import logging
import os
import select
import signal
import socket
import sys
import time
from pathlib import Path

import yaml

from firmware_py import __version__
from firmware_py import params as params_mod
from firmware_py.coefficients import CoefficientFileError, default_table_path, load_table
from firmware_py.config import ConfigError, build, state_file
from firmware_py.control import param_fixups
from firmware_py.controller import COUNTER_NAMES, Controller
from firmware_py.params import ParamError, ParamStore
from firmware_py.timing import FixedRate

log = logging.getLogger("homing-controller")

#: Wall-clock period of HEARTBEAT on both links (s) and of the statistics log line.
HEARTBEAT_PERIOD = 1.0
STATS_LOG_PERIOD = 60.0
#: Log level of each STATUSTEXT severity.
LOG_LEVEL_OF = {"EMERGENCY": logging.CRITICAL, "ALERT": logging.CRITICAL, "CRITICAL": logging.CRITICAL,
                "ERROR": logging.ERROR, "WARNING": logging.WARNING, "NOTICE": logging.INFO,
                "INFO": logging.INFO, "DEBUG": logging.DEBUG}


class StartupError(Exception):
    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class LoopStats:
    """What the ground station sees of the loop timing."""

    def __init__(self) -> None:
        self.schedule: FixedRate | None = None
        self.load = 0.0

    @property
    def jitter_p99(self) -> float:
        return self.schedule.jitter.percentile(99.0) if self.schedule else 0.0

    @property
    def jitter_max(self) -> float:
        return self.schedule.jitter.max if self.schedule else 0.0

    @property
    def overruns(self) -> int:
        return self.schedule.overruns if self.schedule else 0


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


def read_armed_state(path: Path) -> bool:
    """The persisted armed flag; a missing or unreadable file means disarmed."""
    try:
        with open(path, encoding="utf-8") as stream:
            document = yaml.safe_load(stream)
    except FileNotFoundError:
        return False
    except (OSError, yaml.YAMLError) as error:
        log.warning("%s: unreadable armed state (%s): starting disarmed", path, error)
        return False
    if not isinstance(document, dict) or not isinstance(document.get("armed"), bool):
        log.warning("%s: bad armed state: starting disarmed", path)
        return False
    return document["armed"]


def prepare(args: argparse.Namespace):
    """Validate everything (config, coefficients, parameters, key); no socket is opened."""
    try:
        config = build(args.config, {"plant": args.plant, "gcs": args.gcs, "lockstep": args.lockstep,
                                     "sysid": args.sysid, "signing_key": args.signing_key,
                                     "param_file": args.param_file})
    except ConfigError as error:
        raise StartupError(str(error), 2) from None
    try:
        table = load_table(config.coefficients or default_table_path())
    except CoefficientFileError as error:
        raise StartupError(str(error), 2) from None
    try:
        store = ParamStore(params_mod.registry(), param_fixups(table), config.param_defaults)
    except ParamError as error:
        raise StartupError(f"{args.config or 'config'}: param_defaults: {error}", 2) from None
    try:
        params_mod.load_into(store, config.param_file)
    except ParamError as error:
        raise StartupError(str(error), 2) from None
    key = None
    if config.signing_key is not None:
        from firmware_py.mavlink_adapter import load_signing_key
        try:
            key = load_signing_key(str(config.signing_key))
        except ValueError as error:
            raise StartupError(str(error), 2) from None
    armed_path = state_file(config.param_file)

    def persist_armed(armed: bool) -> None:
        params_mod.write_atomic(armed_path, f"armed: {'true' if armed else 'false'}\n")

    def persist_armed_logged(armed: bool) -> None:
        try:
            persist_armed(armed)
        except OSError as error:
            log.error("%s: armed state not saved: %s", armed_path, error.strerror or error)

    try:
        core = Controller(store, table, config.default_lambda, config.origin,
                          persist_params=lambda s: params_mod.save(s, config.param_file),
                          persist_armed=persist_armed_logged)
    except ValueError as error:
        raise StartupError(f"{args.config or 'config'}: default_lambda: {error}", 2) from None
    resume = bool(store["FTC_RESUME"]) and read_armed_state(armed_path)
    return config, core, key, resume


class Service:
    def __init__(self, config, core: Controller, key: bytes | None) -> None:
        from firmware_py import mavlink_adapter as adapter

        self.adapter = adapter
        self.config = config
        self.core = core
        self.stats = LoopStats()
        self.stop: str | None = None
        gcs_link = plant_link = None
        try:
            what = f"gcs link {config.gcs}"
            gcs_link = adapter.UdpLink(config.gcs, config.sysid, "gcs")
            what = f"plant link {config.plant}"
            plant_link = adapter.UdpLink(config.plant, config.sysid, "plant")
        except OSError as error:
            if gcs_link is not None:
                gcs_link.close()
            raise StartupError(f"{what}: {error.strerror or error}", 1) from None
        for link in (gcs_link, plant_link):
            link.on_drop = core.drop
        if key is not None:
            gcs_link.enable_signing(key, adapter.allow_unsigned)
        self.plant_link, self.gcs_link = plant_link, gcs_link
        self.plant = adapter.Plant(plant_link, core, config.sysid)
        self.gcs = adapter.GroundStation(gcs_link, core, config.sysid, config.gcs_sysids, config.origin, self.stats)
        self.wake_r, self.wake_w = socket.socketpair()
        for s in (self.wake_r, self.wake_w):
            s.setblocking(False)
        self.fds = [plant_link.sock, gcs_link.sock, self.wake_r]
        self.t0 = time.monotonic()
        self.next_heartbeat = 0.0
        self.next_stats_log = STATS_LOG_PERIOD

    # -- plumbing ----------------------------------------------------------------

    def _on_signal(self, signum, _frame) -> None:
        self.stop = signal.Signals(signum).name

    def install_signals(self) -> None:
        signal.set_wakeup_fd(self.wake_w.fileno(), warn_on_full_buffer=False)
        signal.signal(signal.SIGTERM, self._on_signal)
        signal.signal(signal.SIGINT, self._on_signal)

    def wall(self) -> float:
        return time.monotonic() - self.t0

    def flush_events(self) -> None:
        if self.core.events:
            for event in self.core.take_events():
                log.log(LOG_LEVEL_OF.get(event.severity, logging.INFO), "%s", event.text)
                self.gcs.statustext(event.severity, event.text)

    def wall_tasks(self, wall: float) -> float:
        """Heartbeats and the statistics log line on the wall clock; returns the next due time."""
        if wall >= self.next_heartbeat:
            mode, armed, status = self.core.modes.mode, self.core.modes.armed, self.core.system_status
            self.adapter.heartbeat(self.gcs_link, mode, armed, status)
            self.adapter.heartbeat(self.plant_link, mode, armed, status)
            self.next_heartbeat = max(self.next_heartbeat + HEARTBEAT_PERIOD, wall)
        if wall >= self.next_stats_log:
            self.log_stats()
            self.next_stats_log += STATS_LOG_PERIOD
        return min(self.next_heartbeat, self.next_stats_log)

    def log_stats(self) -> None:
        core = self.core
        drops = " ".join(f"{COUNTER_NAMES[k]}={v}" for k, v in core.drops.items())
        timing = ""
        if self.stats.schedule is not None:
            timing = (f" ticks={self.stats.schedule.ticks} jitter_p99={self.stats.jitter_p99 * 1e3:.2f}ms"
                      f" jitter_max={self.stats.jitter_max * 1e3:.2f}ms overruns={self.stats.overruns}")
        log.info("stats: mode=%s armed=%s %s%s", core.modes.mode.name, core.modes.armed, drops, timing)

    def drain_gcs(self, now: float) -> None:
        on_message = self.gcs.on_message
        for msg, addr in self.gcs_link.receive():
            on_message(msg, addr, now)
        self.flush_events()

    def drain_wake(self) -> None:
        try:
            while self.wake_r.recv(512):
                pass
        except OSError:
            pass

    # -- loops -------------------------------------------------------------------

    def run_lockstep(self) -> None:
        core, plant, gcs, params = self.core, self.plant, self.gcs, self.core.params
        plant_sock, gcs_sock = self.plant_link.sock, self.gcs_link.sock
        receive = self.plant_link.receive
        next_wall = 0.0
        while self.stop is None:
            timeout = max(0.0, next_wall - self.wall())
            ready, _, _ = select.select(self.fds, [], [], timeout)
            if plant_sock in ready:
                for msg, addr in receive():
                    odometry = plant.on_message(msg, addr, core.clock or 0.0)
                    if odometry is not None:
                        odo, time_usec = odometry
                        out = core.lockstep(odo)
                        plant.send_controls(out, core.modes.armed, time_usec, True, params)
                        gcs.telemetry(out.t)
                        self.flush_events()
            if gcs_sock in ready:
                self.drain_gcs(core.clock or 0.0)
            if self.wake_r in ready:
                self.drain_wake()
            next_wall = self.wall_tasks(self.wall())

    def run_realtime(self) -> None:
        core, plant, gcs, params = self.core, self.plant, self.gcs, self.core.params
        plant_sock, gcs_sock = self.plant_link.sock, self.gcs_link.sock
        clock = self.wall
        schedule = FixedRate(1.0 / params["FTC_RATE_HZ"], clock())
        self.stats.schedule = schedule

        def drain_plant(now: float) -> None:
            for msg, addr in self.plant_link.receive():
                odometry = plant.on_message(msg, addr, now)
                if odometry is not None:
                    core.on_odometry(odometry[0], now)

        next_wall = 0.0
        while self.stop is None:
            now = clock()
            wait = schedule.wait_time(now)
            if wait > 0.0:
                ready, _, _ = select.select(self.fds, [], [], min(wait, max(0.0, next_wall - now)))
                now = clock()
                if plant_sock in ready:
                    drain_plant(now)
                if gcs_sock in ready:
                    self.drain_gcs(now)
                if self.wake_r in ready:
                    self.drain_wake()
                if now >= next_wall:
                    next_wall = self.wall_tasks(now)
                continue
            schedule.start(now)
            drain_plant(now)
            self.drain_gcs(now)
            out = core.step(now)
            plant.send_controls(out, core.modes.armed, int(now * 1e6), False, params)
            gcs.telemetry(now)
            self.flush_events()
            end = clock()
            schedule.finish(end)
            self.stats.load = schedule.busy / schedule.period
            schedule.set_period(1.0 / params["FTC_RATE_HZ"], end)

    def run(self, resume: bool) -> int:
        self.install_signals()
        config, core = self.config, self.core
        mode = "lockstep" if config.lockstep else f"real-time {self.core.params['FTC_RATE_HZ']:g} Hz"
        log.info("homing-controller %s: sysid %d, plant %s, gcs %s, %s, params %s", __version__, config.sysid,
                 config.plant, config.gcs, mode, config.param_file)
        core.emit("INFO", f"homing-controller {__version__} up ({mode})")
        if resume:
            core.arm(0.0, resume=True)
        self.flush_events()
        # Everything loaded so far lives as long as the process: keep it out of the
        # cyclic GC, whose full passes over it (~5 ms) would show up as loop jitter.
        gc.freeze()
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
        clock = self.core.clock if self.config.lockstep else self.wall()
        self.plant.send_zero(int((clock or 0.0) * 1e6))
        text = f"homing-controller stopping ({reason}): thrusters 0"
        self.gcs.statustext("NOTICE", text)
        log.info("%s", text)
        self.log_stats()
        for link in (self.plant_link, self.gcs_link):
            link.close()


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    # Under systemd (INVOCATION_ID set) the journal adds the time stamps.
    fmt = "%(levelname)s %(message)s" if os.environ.get("INVOCATION_ID") else "%(asctime)s %(levelname)s %(message)s"
    logging.basicConfig(stream=sys.stdout, level=logging.INFO, format=fmt)
    try:
        config, core, key, resume = prepare(args)
    except StartupError as error:
        print(f"homing-controller: {error}", file=sys.stderr)
        return error.code
    logging.getLogger().setLevel(getattr(logging, config.log_level))
    try:
        service = Service(config, core, key)
    except StartupError as error:
        print(f"homing-controller: {error}", file=sys.stderr)
        return error.code
    return service.run(resume)


if __name__ == "__main__":
    sys.exit(main())
