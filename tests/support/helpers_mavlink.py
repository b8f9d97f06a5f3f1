"""Test-side helpers: start the real service process and talk to it with
pymavlink's mavutil over loopback UDP, as the plant and as a ground station.

Every wait is bounded, so a broken service fails a test instead of hanging it.
Also used by benchmarks/bench_controller.py.
"""

from __future__ import annotations

import math
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

mavlink = mavutil.mavlink
ROOT = Path(__file__).resolve().parents[2]

#: Runs the service as ``python -m firmware_py`` does, with numpy and the simulator made unimportable
#: (the flight code stands alone: tests/test_flight_code_stands_alone.py).
NO_NUMPY_LAUNCHER = ("import sys; sys.modules['numpy'] = None; sys.modules['sim_bridge'] = None; import runpy; "
                     "runpy.run_module('firmware_py', run_name='__main__', alter_sys=True)")
#: What systemd hands a Type=notify service (sd_notify(3)); a Service gets them only from its ``env``.
SYSTEMD_NOTIFY_VARIABLES = ("NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID")
PLANT_SYSID, PLANT_COMPID = 1, 200
GCS_SYSID, GCS_COMPID = 255, 190


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def quaternion(psi: float) -> list[float]:
    return [math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)]


def as_sent(x: float, y: float, psi: float) -> tuple[float, float, float]:
    """The (x, y, psi) the service sees for an ODOMETRY sent with ``quaternion(psi)``:
    x, y and q travel as float32; yaw is recomputed from the float32 quaternion."""
    w, _, _, z = (f32(c) for c in quaternion(psi))
    return f32(x), f32(y), math.atan2(2.0 * w * z, w * w - z * z)


class Link:
    """A mavutil connection with bounded waits that keeps what it skipped."""

    def __init__(self, url: str, sysid: int, compid: int) -> None:
        self.conn = mavutil.mavlink_connection(url, source_system=sysid, source_component=compid,
                                               dialect="development")
        self.mav = self.conn.mav
        self.seen: list = []

    def recv(self, timeout: float):
        """A message already queued, else the next within ``timeout`` s, else None. (pymavlink's
        recv_match with a timeout checks the clock before it reads: with 0 it never reads.)"""
        msg = self.conn.recv_match(blocking=False)
        if msg is None and timeout > 0:
            msg = self.conn.recv_match(blocking=True, timeout=timeout)
        return msg

    def wait(self, mtype: str | tuple[str, ...], cond=None, timeout: float = 5.0):
        """The first message of ``mtype`` satisfying ``cond`` (AssertionError after ``timeout``)."""
        types = (mtype,) if isinstance(mtype, str) else mtype
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise AssertionError(f"no {types} within {timeout} s")
            msg = self.recv(min(remaining, 0.2))
            if msg is None:
                continue
            self.seen.append(msg)
            if msg.get_type() in types and (cond is None or cond(msg)):
                return msg

    def saw(self, mtype: str, cond=None, timeout: float = 5.0):
        """Like wait(), but a matching message that has already been seen counts."""
        for msg in self.seen:
            if msg.get_type() == mtype and (cond is None or cond(msg)):
                return msg
        return self.wait(mtype, cond, timeout)

    def drain(self, duration: float = 0.0) -> list:
        """Everything that arrives within ``duration`` s (at least what is queued now)."""
        out = []
        deadline = time.monotonic() + duration
        while True:
            msg = self.recv(min(deadline - time.monotonic(), 0.05))
            if msg is not None:
                out.append(msg)
            elif time.monotonic() >= deadline:
                return out

    def close(self) -> None:
        self.conn.close()


class Service:
    """The homing-controller as a child process, with a plant and a GCS link to it."""

    def __init__(self, workdir: Path, args: list[str] = (), config: str | None = None,
                 launcher: list[str] | None = None, param_file: Path | None = None,
                 env: dict[str, str] | None = None) -> None:
        """``env``: variables for the service on top of the tests' own environment, less systemd's
        notification variables (a test runner that is itself a systemd service must not lend them)."""
        self.workdir = Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.plant_port, self.gcs_port = free_udp_port(), free_udp_port()
        self.param_file = param_file or self.workdir / "params.yaml"
        cmd = list(launcher or [sys.executable, "-c", NO_NUMPY_LAUNCHER])
        cmd += ["--plant", f"udpin:127.0.0.1:{self.plant_port}", "--gcs", f"udpout:127.0.0.1:{self.gcs_port}",
                "--param-file", str(self.param_file), *args]
        if config is not None:
            path = self.workdir / "config.yaml"
            path.write_text(config)
            cmd += ["--config", str(path)]
        # The GCS side listens before the service starts, so no early frame is lost.
        self.gcs = Link(f"udpin:127.0.0.1:{self.gcs_port}", GCS_SYSID, GCS_COMPID)
        self.plant = Link(f"udpout:127.0.0.1:{self.plant_port}", PLANT_SYSID, PLANT_COMPID)
        self.stdout_path = self.workdir / f"stdout-{self.plant_port}.log"
        self.stderr_path = self.workdir / f"stderr-{self.plant_port}.log"
        inherited = {k: v for k, v in os.environ.items() if k not in SYSTEMD_NOTIFY_VARIABLES}
        environment = {**inherited, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
                       "PYTHONUNBUFFERED": "1", **(env or {})}
        with open(self.stdout_path, "wb") as out, open(self.stderr_path, "wb") as err:
            self.proc = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=str(ROOT), env=environment)
        self.t_usec = 0

    @property
    def stdout(self) -> str:
        return self.stdout_path.read_text()

    @property
    def stderr(self) -> str:
        return self.stderr_path.read_text()

    # -- ground-station side ---------------------------------------------------

    def connect_gcs(self, timeout: float = 30.0):  # start-up: imports and tables, ~1-2 s of CPU, slower when busy
        """Wait for the first HEARTBEAT on the GCS link (so replies have an address)."""
        return self.gcs.wait("HEARTBEAT", timeout=timeout)

    def command(self, command: int, *params: float, timeout: float = 3.0, use_int: bool = False,
                frame: int = 0):
        p = list(params) + [0.0] * (7 - len(params))
        if use_int:
            self.gcs.mav.command_int_send(1, 1, frame, command, 0, 0, p[0], p[1], p[2], p[3],
                                          int(p[4]), int(p[5]), p[6])
        else:
            self.gcs.mav.command_long_send(1, 1, command, 0, *p)
        return self.gcs.wait("COMMAND_ACK", lambda m: m.command == command, timeout)

    def param(self, name: str, timeout: float = 3.0):
        self.gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
        return self.gcs.wait("PARAM_VALUE", lambda m: m.param_id == name, timeout)

    def set_param(self, name: str, value: float, ptype: int, timeout: float = 3.0):
        self.gcs.mav.param_set_send(1, 1, name.encode(), value, ptype)
        return self.gcs.wait("PARAM_VALUE", lambda m: m.param_id == name, timeout)

    def arm(self):
        ack = self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        return ack

    # -- plant side --------------------------------------------------------------

    def send_odometry(self, x: float, y: float, psi: float, time_usec: int | None = None,
                      frame: int = mavlink.MAV_FRAME_LOCAL_NED, q: list[float] | None = None) -> int:
        if time_usec is None:
            self.t_usec += 100_000
            time_usec = self.t_usec
        nan21 = [math.nan] + [0.0] * 20
        self.plant.mav.odometry_send(time_usec, frame, mavlink.MAV_FRAME_BODY_FRD, x, y, 0.0,
                                     q if q is not None else quaternion(psi), 0.2, 0.0, 0.0, 0.0, 0.0, 0.01,
                                     nan21, nan21, 0, 0, 100)
        return time_usec

    def controls(self, time_usec: int | None = None, timeout: float = 3.0):
        cond = None if time_usec is None else (lambda m: m.time_usec == time_usec)
        return self.plant.wait("HIL_ACTUATOR_CONTROLS", cond, timeout)

    # -- lifetime ----------------------------------------------------------------

    def terminate(self, sig: int = signal.SIGTERM, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
            raise AssertionError(f"service did not exit within {timeout} s of signal {sig}")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)
        self.gcs.close()
        self.plant.close()


class MavproxyConsole:
    """MAVProxy on ``master`` (a URL), driven on its console through pexpect (the module, passed in: a
    test imports it with importorskip), logging what it prints to ``workdir``/mavproxy.log."""

    def __init__(self, pexpect, master: str, workdir: Path, modules: str, extra: tuple[str, ...] = (),
                 env: dict | None = None) -> None:
        self.console = pexpect.spawn(
            sys.executable, ["-m", "MAVProxy.mavproxy", f"--master={master}", "--source-system=250",
                             f"--default-modules={modules}", *extra, f"--state-basedir={workdir / 'mavproxy'}",
                             "--nowait"],
            cwd=str(workdir), env=env, encoding="utf-8", timeout=30, codec_errors="replace")
        self.log_path = workdir / "mavproxy.log"
        self.console.logfile_read = open(self.log_path, "w")

    def expect(self, pattern, timeout: float = 30.0):
        return self.console.expect(pattern, timeout=timeout)

    def command(self, text: str, *expected: str, timeout: float = 30.0) -> None:
        """Type ``text``, then wait for each of ``expected`` (regular expressions) in turn. The timeout is a
        hang detector: a fresh-clone CI run beside another worker once took MAVProxy over 10 s to answer."""
        self.console.sendline(text)
        for pattern in expected:
            self.console.expect(pattern, timeout=timeout)

    def close(self) -> None:
        self.console.terminate(force=True)
        self.console.logfile_read.close()

    @property
    def log(self) -> str:
        return self.log_path.read_text(errors="replace")
