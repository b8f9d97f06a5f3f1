"""The service's input path in-process, for fuzzing.

A real ``firmware_py.service.run.Service`` (its sockets bound, nobody talking to them)
whose links' output is captured instead of sent; datagrams go through the same
``UdpLink.decode`` -> ``Service.on_plant_*`` / ``on_gcs_message`` -> core path as on
the wire, and real-time steps through ``Service.tick``. Every frame the service
emits is decoded again and checked: each HIL_ACTUATOR_CONTROLS must be safe.

Shared by tests/test_fuzz.py (bounded, in CI) and experiments/fuzz_service.py (long).
"""

from __future__ import annotations

import collections
import gc
import logging
import math
import os
import statistics
import struct
import time
from pathlib import Path

os.environ["MAVLINK20"] = "1"
from helpers_mavlink import free_udp_port
from helpers_reliability import unsafe_reasons
from pymavlink.dialects.v20 import common as mavlink

from firmware_py.modes import DRIVING_MODES
from firmware_py.service import run as service_mod

PLANT_ADDR, GCS_ADDR = ("127.0.0.1", 40001), ("127.0.0.1", 40002)


class Unsafe(AssertionError):
    pass


class Harness:
    def __init__(self, workdir: Path, lockstep: bool, key: bytes | None = None) -> None:
        workdir.mkdir(parents=True, exist_ok=True)
        argv = ["--plant", f"udpin:127.0.0.1:{free_udp_port()}", "--gcs", f"udpin:127.0.0.1:{free_udp_port()}",
                "--param-file", str(workdir / "params.yaml")]
        if lockstep:
            argv.append("--lockstep")
        if key is not None:
            path = workdir / "signing.key"
            path.write_bytes(key)
            path.chmod(0o600)
            argv += ["--signing-key", str(path)]
        self.logger = logging.getLogger("homing-controller")
        self.logger.disabled = True  # events by the thousand; the checks look at what is sent
        config, core, key, _ = service_mod.prepare(service_mod.parse_args(argv))
        core.persistence.persist_params = core.persistence.persist_armed = lambda *_: None  # no disk I/O per example
        self.service = service_mod.Service(config, core, key)
        self.service.signing_dirty = False
        self.service.save_signing_state = lambda: None
        self.lockstep = lockstep
        self.plant_out: list[bytes] = []
        self.gcs_out: list[bytes] = []
        self.service.plant_link.write = self.plant_out.append
        self.service.gcs_link.write = self.gcs_out.append
        self.reader = mavlink.MAVLink(None, 0, 0)
        self.gcs_sent: collections.deque = collections.deque(maxlen=5000)  # the last GCS messages, decoded
        self.now = 0.0
        self.commands = 0
        self.datagrams = 0
        self.worst_cpu = 0.0
        self.input = self.worst_input = None  # the input being handled, and the one that cost the most CPU
        self.cpu: list[float] = []  # CPU time (s) of each input

    def reset_cpu(self) -> None:
        self.cpu.clear()
        self.worst_cpu, self.worst_input = 0.0, None

    def replayed_worst_cpu(self, replays: int = 5) -> float:
        """The median CPU time of the costliest input fed again ``replays`` times. A virtual
        machine's stolen time is counted as the thread's CPU time, so one slow measurement can be
        the host's; an input that is slow to handle is slow again (the checks run on the replays too)."""
        where, data = self.worst_input
        feed = {"plant": self.plant, "gcs": self.gcs, "tick": self.tick}[where]
        times = []
        for _ in range(replays):
            before = len(self.cpu)
            feed(data)
            times.append(self.cpu[before])
        return statistics.median(times)

    def cpu_percentile(self, q: float) -> float:
        ordered = sorted(self.cpu)
        return ordered[min(len(ordered) - 1, max(0, math.ceil(q / 100.0 * len(ordered)) - 1))] if ordered else 0.0

    def close(self) -> None:
        self.logger.disabled = False
        s = self.service
        for sock in (s.plant_link.sock, s.gcs_link.sock, s.wake_r, s.wake_w):
            sock.close()

    # -- input -------------------------------------------------------------------

    # The CPU time of each input is measured with the cyclic GC held off (it runs between
    # inputs): the fuzzer's own heap grows to 100s of MB, and a full pass over it is not the
    # service's cost (the service freezes its start-up heap, see Service.run).

    def plant(self, data: bytes) -> None:
        s = self.service
        self.input = ("plant", data)

        def feed() -> None:
            for msg in s.plant_link.decode(data):
                if self.lockstep:
                    s.on_plant_lockstep(msg, PLANT_ADDR)
                else:
                    s.on_plant_realtime(msg, PLANT_ADDR, self.now)
                self.check()  # each reply against the state it was sent in

        self._measured(feed)

    def gcs(self, data: bytes) -> None:
        s = self.service
        self.input = ("gcs", data)

        def feed() -> None:
            for msg in s.gcs_link.decode(data):
                s.on_gcs_message(msg, GCS_ADDR, s.core.clock or self.now)
                self.check()
            s.flush_events()

        self._measured(feed)

    def all_streams_due(self) -> None:
        """Make every telemetry stream due at the next step (they normally come every 0.2-10 s)."""
        for every in self.service.gcs.streams.values():
            every.reset()

    def tick(self, dt: float = 0.1) -> None:
        """Real time: one step of the loop (lockstep: nothing, steps come with ODOMETRY)."""
        if self.lockstep:
            return
        self.now += dt
        self.input = ("tick", dt)
        self._measured(lambda: self.service.tick(self.now))

    def _measured(self, feed) -> None:
        gc.disable()
        try:
            t0 = time.thread_time()
            feed()
            cpu = time.thread_time() - t0
            self.cpu.append(cpu)
            if cpu > self.worst_cpu:
                self.worst_cpu, self.worst_input = cpu, self.input
        finally:
            gc.enable()
        self.datagrams += 1
        self.check()

    # -- output --------------------------------------------------------------------

    def check(self) -> None:
        """Every frame sent since the last check decodes; every thruster command is safe."""
        core = self.service.core
        params = core.params
        failed_channel = 1 if params["FTC_FAIL_SIDE"] == 1 else 0
        plant_out, gcs_out = list(self.plant_out), list(self.gcs_out)
        self.plant_out.clear()
        self.gcs_out.clear()
        for buf in plant_out:
            msg = self.reader.decode(bytearray(buf))
            if msg.get_msgId() != mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS:
                continue
            self.commands += 1
            armed = bool(msg.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            reasons = unsafe_reasons(msg.controls, armed, core.modes.mode in DRIVING_MODES, failed_channel,
                                     params["FTC_SAT_MIN"], params["FTC_SAT_MAX"])
            if reasons:
                raise Unsafe(f"unsafe command {list(msg.controls[:2])} ({', '.join(reasons)}), mode "
                             f"{core.modes.mode.name}, armed {core.modes.armed}")
            if not all(math.isfinite(c) and abs(c) <= 1.0 for c in msg.controls):
                raise Unsafe(f"command out of [-1, 1]: {msg.controls}")
        for buf in gcs_out:
            self.gcs_sent.append(self.reader.decode(bytearray(buf)))  # raises on a frame we never should have built
        if self.service.handler_errors:
            raise AssertionError(f"{self.service.handler_errors} exception(s) caught while handling input")


# --- messages with extreme fields ------------------------------------------------------

F32_SPECIAL = (0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 3.4028234e38, -3.4028234e38, 1.4e-45,
               1e6, -1e6, 1e6 + 1, 2 * math.pi + 1e-3, 7.0)


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


# Field kinds of the messages the service acts on (name, kind, array length or 0).
FIELDS = {
    "odometry": [("time_usec", "u64", 0), ("frame_id", "u8", 0), ("child_frame_id", "u8", 0), ("x", "f32", 0),
                 ("y", "f32", 0), ("z", "f32", 0), ("q", "f32", 4), ("vx", "f32", 0), ("vy", "f32", 0),
                 ("vz", "f32", 0), ("rollspeed", "f32", 0), ("pitchspeed", "f32", 0), ("yawspeed", "f32", 0),
                 ("pose_covariance", "f32", 21), ("velocity_covariance", "f32", 21), ("reset_counter", "u8", 0),
                 ("estimator_type", "u8", 0), ("quality", "i8", 0)],
    "local_position_ned": [("time_boot_ms", "u32", 0)] + [(f, "f32", 0) for f in ("x", "y", "z", "vx", "vy", "vz")],
    "attitude": [("time_boot_ms", "u32", 0)] + [(f, "f32", 0) for f in ("roll", "pitch", "yaw", "rollspeed",
                                                                        "pitchspeed", "yawspeed")],
    "battery_status": [("id", "u8", 0), ("battery_function", "u8", 0), ("type", "u8", 0), ("temperature", "i16", 0),
                       ("voltages", "u16", 10), ("current_battery", "i16", 0), ("current_consumed", "i32", 0),
                       ("energy_consumed", "i32", 0), ("battery_remaining", "i8", 0), ("time_remaining", "i32", 0),
                       ("charge_state", "u8", 0), ("voltages_ext", "u16", 4), ("mode", "u8", 0),
                       ("fault_bitmask", "u32", 0)],
    "command_long": [("target_system", "u8", 0), ("target_component", "u8", 0), ("command", "u16", 0),
                     ("confirmation", "u8", 0)] + [(f"param{i}", "f32", 0) for i in range(1, 8)],
    "command_int": [("target_system", "u8", 0), ("target_component", "u8", 0), ("frame", "u8", 0),
                    ("command", "u16", 0), ("current", "u8", 0), ("autocontinue", "u8", 0)]
                   + [(f"param{i}", "f32", 0) for i in range(1, 5)] + [("x", "i32", 0), ("y", "i32", 0), ("z", "f32", 0)],
    "param_set": [("target_system", "u8", 0), ("target_component", "u8", 0), ("param_value", "f32", 0),
                  ("param_type", "u8", 0)],
    "param_request_read": [("target_system", "u8", 0), ("target_component", "u8", 0), ("param_index", "i16", 0)],
    "set_position_target_local_ned": [("time_boot_ms", "u32", 0), ("target_system", "u8", 0),
                                      ("target_component", "u8", 0), ("coordinate_frame", "u8", 0),
                                      ("type_mask", "u16", 0)]
                                     + [(f, "f32", 0) for f in ("x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz",
                                                                "yaw", "yaw_rate")],
    "mission_count": [("target_system", "u8", 0), ("target_component", "u8", 0), ("count", "u16", 0),
                      ("mission_type", "u8", 0)],
    "heartbeat": [("type", "u8", 0), ("autopilot", "u8", 0), ("base_mode", "u8", 0), ("custom_mode", "u32", 0),
                  ("system_status", "u8", 0)],
}
PLANT_KINDS = ("odometry", "local_position_ned", "attitude", "battery_status", "heartbeat")
GCS_KINDS = ("command_long", "command_int", "param_set", "param_request_read", "set_position_target_local_ned",
             "mission_count", "heartbeat")
SPECIAL = {
    "f32": F32_SPECIAL,
    "u8": (0, 1, 2, 12, 255), "i8": (-128, -1, 0, 100, 127), "u16": (0, 65535), "i16": (-32768, -1, 0, 32767),
    "u32": (0, 1, 2**31, 2**32 - 1), "i32": (-2**31, -1, 0, 2**31 - 1), "u64": (0, 1, 2**63, 2**64 - 1),
}
NAN21 = [math.nan] + [0.0] * 20


def valid(kind: str, t: float = 1.0, x: float = 40.0, y: float = -30.0, psi: float = 2.0, **extra) -> dict:
    """Keyword arguments of a well-formed, effectful message of ``kind`` (then overridden)."""
    base = {
        "odometry": dict(time_usec=int(t * 1e6), frame_id=mavlink.MAV_FRAME_LOCAL_NED,
                         child_frame_id=mavlink.MAV_FRAME_BODY_FRD, x=x, y=y, z=0.5,
                         q=[math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)], vx=0.3, vy=0.0, vz=0.0, rollspeed=0.0,
                         pitchspeed=0.0, yawspeed=0.01, pose_covariance=list(NAN21),
                         velocity_covariance=list(NAN21), reset_counter=0, estimator_type=0, quality=100),
        "local_position_ned": dict(time_boot_ms=int(t * 1e3), x=x, y=y, z=0.5, vx=0.3, vy=0.0, vz=0.0),
        "attitude": dict(time_boot_ms=int(t * 1e3), roll=0.0, pitch=0.0, yaw=psi, rollspeed=0.0, pitchspeed=0.0,
                         yawspeed=0.01),
        "battery_status": dict(id=0, battery_function=0, type=0, temperature=2000, voltages=[15200] + [65535] * 9,
                               current_battery=250, current_consumed=1000, energy_consumed=1200,
                               battery_remaining=80, time_remaining=3000, charge_state=1, voltages_ext=[0] * 4,
                               mode=0, fault_bitmask=0),
        "command_long": dict(target_system=1, target_component=1, command=mavlink.MAV_CMD_REQUEST_MESSAGE,
                             confirmation=0, param1=float(mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT), param2=0.0,
                             param3=0.0, param4=0.0, param5=0.0, param6=0.0, param7=0.0),
        "command_int": dict(target_system=1, target_component=1, frame=mavlink.MAV_FRAME_GLOBAL_INT,
                            command=mavlink.MAV_CMD_DO_SET_HOME, current=0, autocontinue=0, param1=0.0, param2=0.0,
                            param3=0.0, param4=0.0, x=386936000, y=-92208000, z=0.0),
        "param_set": dict(target_system=1, target_component=1, param_id=b"FTC_HOME_X", param_value=5.0,
                          param_type=mavlink.MAV_PARAM_TYPE_REAL32),
        "param_request_read": dict(target_system=1, target_component=1, param_id=b"FTC_HOME_X", param_index=-1),
        "set_position_target_local_ned": dict(time_boot_ms=0, target_system=1, target_component=1,
                                              coordinate_frame=mavlink.MAV_FRAME_LOCAL_NED, type_mask=0b110111111000,
                                              x=10.0, y=-10.0, z=0.0, vx=0.0, vy=0.0, vz=0.0, afx=0.0, afy=0.0,
                                              afz=0.0, yaw=0.0, yaw_rate=0.0),
        "mission_count": dict(target_system=1, target_component=1, count=0, mission_type=0),
        "heartbeat": dict(type=mavlink.MAV_TYPE_GCS, autopilot=mavlink.MAV_AUTOPILOT_INVALID, base_mode=0,
                          custom_mode=0, system_status=0),
    }[kind]
    base.update(extra)
    return base


def build(kind: str, fields: dict):
    cls = getattr(mavlink, f"MAVLink_{kind}_message")
    if kind == "heartbeat":
        fields = dict(fields, mavlink_version=3)
    return cls(**fields)


def field_overrides(kind: str, base: dict):
    """``base`` with each special value of each field in turn (for an array: in every element,
    and in the first only): (field, value, fields)."""
    for name, ftype, length in FIELDS[kind]:
        for value in SPECIAL[ftype]:
            if length:
                yield name, value, dict(base, **{name: [value] * length})
                yield name, value, dict(base, **{name: [value] + list(base[name][1:])})
            else:
                yield name, value, dict(base, **{name: value})
