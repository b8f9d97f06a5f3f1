"""A flood on both links of the real homing-controller while it homes in real time
Shared by tests/test_load.py (6 s, in CI) and
experiments/load_service.py (minutes).

* A separate process (fork) sends ``rate`` datagrams a second to the plant port and as
  many to the service's GCS socket: random bytes, truncated, bit-flipped and lying
  frames, trailing garbage, well-formed messages the links do not act on, ODOMETRY
  and commands from systems that are not allowed (DISARM, PARAM_SET: they must have
  no effect).
* Meanwhile the test plant sends a valid ODOMETRY every 4 loop periods, each with a
  state whose law command differs, and checks that the second HIL_ACTUATOR_CONTROLS
  after sending it carries the law for it: used at the first step after its arrival.
* Jitter: the service's own FTC_JIT99 / FTC_JITMX, and per tick from the time_usec of
  its commands (the tick's start on its clock) over the load window only.
* Memory: VmRSS of the service one second into the load and at the end.
"""

from __future__ import annotations

import math
import multiprocessing
import random
import sys
import time
from pathlib import Path

from helpers_mavlink import Service, as_sent, mavlink
from helpers_reliability import (
    GCS_IRRELEVANT,
    PLANT_IRRELEVANT,
    RawSender,
    encoder,
    irrelevant_frames,
    junk_datagrams,
    odometry,
    pack,
    rss_kb,
    unsafe_reasons,
)

from firmware_py.coefficients import default_table_path, load_table
from firmware_py.law import FourierLaw
from firmware_py.mavlink.identity import CUSTOM_MODE
from firmware_py.modes import Mode
from firmware_py.side import Side

TABLE = load_table(default_table_path())
LAMBDA = 0.5


def law(x: float, y: float, psi: float) -> float:
    return FourierLaw(TABLE.row(LAMBDA).theta, -60.0, 60.0, Side.STARBOARD).command(*as_sent(x, y, psi), 0.0, 0.0)


def nav_states(rng: random.Random, n: int) -> list[tuple[float, float, float, float]]:
    """(x, y, psi, command) with unsaturated commands, each at least 2 % from the previous."""
    out = []
    while len(out) < n:
        x, y, psi = rng.uniform(-80, 80), rng.uniform(-80, 80), rng.uniform(-3, 3)
        a = law(x, y, psi)
        if abs(a) < 58.0 and (not out or abs(a - out[-1][3]) > 2.0):
            out.append((x, y, psi, a))
    return out


def hostile_plant(rng: random.Random, n: int) -> list[bytes]:
    good = [pack(encoder(1, 197), odometry(rng.uniform(-50, 50), 10.0, 1.0, rng.randrange(1, 2**40)))
            for _ in range(16)]
    irrelevant = irrelevant_frames(1, 197, PLANT_IRRELEVANT, rng)
    stranger = encoder(9, 197)  # valid ODOMETRY, wrong system: dropped (DROP_SYS)
    irrelevant += [pack(stranger, odometry(0.0, 0.0, 0.0, rng.randrange(1, 2**40))) for _ in range(8)]
    return junk_datagrams(rng, n, good, irrelevant)


def hostile_gcs(rng: random.Random, n: int) -> list[bytes]:
    intruder = encoder(100, 190)  # not an allowed ground station
    commands = [pack(intruder, mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0)) for _ in range(4)]
    commands += [pack(intruder, mavlink.MAVLink_param_set_message(
        1, 1, b"FTC_FAIL_SIDE", 2, mavlink.MAV_PARAM_TYPE_INT32)) for _ in range(4)]
    irrelevant = irrelevant_frames(255, 190, GCS_IRRELEVANT, rng) + commands
    good = [pack(encoder(255, 190), mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)) for _ in range(8)]
    return junk_datagrams(rng, n, good, irrelevant)


def _flood(streams, rate: float, duration: float, counts) -> None:
    """In the child process: ``rate`` datagrams/s to each (address, datagrams) of ``streams``
    for ``duration`` s, cycling through its datagrams."""
    sender = RawSender()
    t0 = time.perf_counter()
    sent = 0
    while True:
        elapsed = time.perf_counter() - t0
        if elapsed >= duration:
            break
        due = int(rate * elapsed)
        burst = min(due - sent, 64)
        for _ in range(burst):
            for addr, datagrams in streams:
                sender.send(datagrams[sent % len(datagrams)], addr)
            sent += 1
        if burst < 64:
            time.sleep(0.0005)
    counts[0], counts[1], counts[2] = sent, sender.errors, time.perf_counter() - t0
    sender.close()


def start_flood(streams, rate: float, duration: float):
    """The flooding child process, started: (process, counts [sent per stream, send errors, seconds])."""
    context = multiprocessing.get_context("fork")
    counts = context.Array("d", 3)
    flooder = context.Process(target=_flood, args=(streams, rate, duration, counts), daemon=True)
    flooder.start()
    return flooder, counts


def per_tick_jitter(stamps_us: list[int], period: float) -> list[float]:
    """Start delays (s) of the ticks from their time_usec (the tick's start on the service's
    clock), against the fixed grid of the schedule. A tick is never early, so its offset from
    the first tick's phase is taken in [-period/4, 3 period/4), relative to the smallest."""
    if len(stamps_us) < 2:
        return []
    t0 = stamps_us[0] * 1e-6
    offsets = [((s * 1e-6 - t0 + 0.25 * period) % period) - 0.25 * period for s in stamps_us]
    base = min(offsets)
    return [o - base for o in offsets]


def gaps(stamps_us: list[int], period: float) -> list[tuple[float, float]]:
    """(time since the first, gap in ms) between consecutive commands more than 1.5 periods apart."""
    return [((b - stamps_us[0]) * 1e-6, (b - a) * 1e-3) for a, b in zip(stamps_us, stamps_us[1:])
            if (b - a) * 1e-6 > 1.5 * period]


def run_load(workdir: Path, duration: float, rate: float, loop_hz: int = 20, seed: int = 0,
             launcher: list[str] | None = None, progress=None) -> dict:
    rng = random.Random(seed)
    config = (f"param_defaults: {{FTC_RATE_HZ: {loop_hz}, FTC_LAMBDA: {LAMBDA}, FTC_HOLD_EN: 0, "
              f"FTC_NAV_TOUT: 2.0}}\n")
    s = Service(workdir, [], config=config, launcher=launcher or [sys.executable, "-m", "firmware_py"])
    try:
        s.connect_gcs()
        (gcs_addr,) = s.gcs.conn.clients
        s.arm()
        period = 1.0 / loop_hz
        nav_every = 4 * period
        states = nav_states(rng, int(duration / nav_every) + 8)
        t_usec = [0]

        def send_nav(state) -> None:
            t_usec[0] += int(nav_every * 1e6)
            s.send_odometry(state[0], state[1], state[2], t_usec[0])

        received: list = []
        beats: list = []

        def pump(until: float) -> None:
            """Everything queued now, then what arrives until ``until``."""
            beats.extend(m for m in s.gcs.drain() if m.get_type() == "HEARTBEAT")
            received.extend(m for m in s.plant.drain(max(0.0, until - time.monotonic()))
                            if m.get_type() == "HIL_ACTUATOR_CONTROLS")

        # warm up: navigation valid, homing
        for state in states[:4]:
            send_nav(state)
            pump(time.monotonic() + nav_every)
        s.gcs.drain()
        beats.clear()
        flood_rng = random.Random(seed)
        streams = [(("127.0.0.1", s.plant_port), hostile_plant(flood_rng, 4096)),
                   (gcs_addr, hostile_gcs(flood_rng, 4096))]
        received.clear()
        t_start = time.monotonic()
        flooder, counts = start_flood(streams, rate, duration)
        rss_start = None
        checks = []  # (index of the first HIL after sending, state)
        next_nav = t_start
        k = 4
        while time.monotonic() < t_start + duration:
            if rss_start is None and time.monotonic() > t_start + 1.0:
                rss_start = rss_kb(s.proc.pid)
            if time.monotonic() >= next_nav and k < len(states):
                pump(time.monotonic())  # everything that arrived before the send is "before"
                checks.append((len(received), states[k]))
                send_nav(states[k])
                k += 1
                next_nav += nav_every
            pump(min(next_nav, t_start + duration))
            if progress:
                progress(time.monotonic() - t_start)
        flooder.join(10)
        pump(time.monotonic() + 2 * period)
        t_end = time.monotonic()
        heartbeats = list(beats)
        rss_end = rss_kb(s.proc.pid)
        alive = s.proc.poll() is None
        gcs_seen = s.gcs.drain(2.5)  # the counter stream comes every 2 s
        floats = {m.name: m.value for m in gcs_seen if m.get_type() == "NAMED_VALUE_FLOAT"}
        ints = {m.name: m.value for m in gcs_seen if m.get_type() == "NAMED_VALUE_INT"}
        exit_code = s.terminate()
        stdout = s.stdout
    finally:
        s.close()
    # navigation used at the first step after it arrived
    late = []
    for index, (x, y, psi, a) in checks:
        window = received[index:index + 2]
        if len(window) < 2 or abs(window[1].controls[0] * 100.0 - a) > 1e-4:
            late.append((index, a, [m.controls[0] * 100.0 for m in window]))
    unsafe = sum(1 for m in received
                 if unsafe_reasons(m.controls, bool(m.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED), True, 1))
    stamps = [m.time_usec for m in received]
    jitter = per_tick_jitter(stamps, period)
    ordered = sorted(jitter)
    p99 = ordered[min(len(ordered) - 1, math.ceil(0.99 * len(ordered)) - 1)] if ordered else math.nan
    sent, send_errors, flood_s = counts[:]
    return {
        "duration_s": t_end - t_start, "loop_hz": loop_hz, "rate_requested": rate,
        "rate_sent_per_link": sent / flood_s if flood_s else 0.0, "sent_per_link": int(sent),
        "send_errors": int(send_errors), "ticks": len(received), "ticks_expected": (t_end - t_start) * loop_hz,
        "nav_checks": len(checks), "nav_late": late, "unsafe": unsafe,
        "jitter_p99_ms_service": floats.get("FTC_JIT99"), "jitter_max_ms_service": floats.get("FTC_JITMX"),
        "jitter_p99_ms_ticks": p99 * 1e3, "jitter_max_ms_ticks": (ordered[-1] * 1e3) if ordered else math.nan,
        "overruns": ints.get("FTC_OVRUN"), "gaps": gaps(stamps, period), "drops": {k: v for k, v in ints.items() if k.startswith("DROP")},
        "rss_start_kb": rss_start, "rss_end_kb": rss_end, "alive": alive, "exit_code": exit_code,
        "heartbeats": len(heartbeats), "armed_homing": bool(heartbeats) and all(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
                                                 and m.custom_mode == CUSTOM_MODE[Mode.HOMING] for m in heartbeats),
        "stdout_tail": stdout.strip().splitlines()[-1] if stdout.strip() else "",
    }


# --- a flood of accepted ground-station traffic -------------------------------

#: What an allowed ground station (system 255, no key) floods with: requests that are all accepted
#: and answered. A no-op PARAM_SET (FTC_HOME_X to the 0 it is) costs a PARAM_VALUE; a
#: REQUEST_MESSAGE(AUTOPILOT_VERSION) costs a COMMAND_ACK and an AUTOPILOT_VERSION.
ACCEPTED_FLOODS = {
    "param_set": lambda: mavlink.MAVLink_param_set_message(1, 1, b"FTC_HOME_X", 0.0, mavlink.MAV_PARAM_TYPE_REAL32),
    "request_message": lambda: mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0),
}


def run_accepted_flood(workdir: Path, kind: str, rate: float, duration: float, loop_hz: int = 10,
                       launcher: list[str] | None = None) -> dict:
    """The real service homing in real time at ``loop_hz`` while an allowed ground station floods
    its GCS socket with ``kind`` (ACCEPTED_FLOODS) at ``rate`` datagrams/s for ``duration`` s.
    Counts the HIL_ACTUATOR_CONTROLS that came during the flood (from 0.2 s after it started) and
    the longest gap between two of them, on the service's own clock (their time_usec)."""
    config = f"param_defaults: {{FTC_RATE_HZ: {loop_hz}, FTC_LAMBDA: {LAMBDA}, FTC_HOLD_EN: 0, FTC_NAV_TOUT: 2.0}}\n"
    s = Service(workdir, [], config=config, launcher=launcher or [sys.executable, "-m", "firmware_py"])
    try:
        s.connect_gcs()
        (gcs_addr,) = s.gcs.conn.clients
        s.arm()
        gcs = encoder(255, 190)
        datagrams = [pack(gcs, ACCEPTED_FLOODS[kind]()) for _ in range(256)]
        arrivals: list[tuple[float, object]] = []
        next_nav = 0.0

        def fly(until: float) -> None:
            """Navigation at 10 Hz (the vehicle homes: non-zero commands), commands stamped on arrival."""
            nonlocal next_nav
            while (now := time.monotonic()) < until:
                if now >= next_nav:
                    s.send_odometry(60.0, -40.0, 1.0)
                    next_nav = now + 0.1
                msg = s.plant.recv(min(0.02, max(0.0, until - now)))
                if msg is not None and msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                    arrivals.append((time.monotonic(), msg))
                s.gcs.conn.recv_match(blocking=False)  # keep the replies from piling up unread

        fly(time.monotonic() + 1.0)  # homing
        t_start = time.monotonic()
        flooder, counts = start_flood([(gcs_addr, datagrams)], rate, duration)
        fly(t_start + duration)
        flooder.join(10)
        t_end = time.monotonic()
        fly(t_end + 0.5)
        alive = s.proc.poll() is None
        exit_code = s.terminate()
    finally:
        s.close()
    window = [m for t, m in arrivals if t_start + 0.2 <= t <= t_end]
    stamps = [m.time_usec for m in window]
    sent, send_errors, flood_s = counts[:]
    longest = max((b - a for a, b in zip(stamps, stamps[1:])), default=None)
    seconds = t_end - (t_start + 0.2)
    return {
        "kind": kind, "rate_requested": rate, "rate_sent": sent / flood_s if flood_s else 0.0, "sent": int(sent),
        "send_errors": int(send_errors), "loop_hz": loop_hz, "window_s": seconds, "commands": len(window),
        "commands_expected": seconds * loop_hz, "commands_per_s": len(window) / seconds,
        "longest_gap_s": None if longest is None else longest * 1e-6,
        "homing": bool(window) and all(m.controls[0] != 0.0 for m in window[-3:]),
        "unsafe": sum(1 for m in window if unsafe_reasons(m.controls, bool(m.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
                                                          True, 1)),
        "alive": alive, "exit_code": exit_code,
    }
