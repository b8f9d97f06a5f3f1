"""The stock ground-station clients, driven for real against the real processes over
loopback UDP: MAVSDK-Python (its asyncio API and native library) and MAVProxy (through
pexpect, on its console), each watching and commanding a ``homing-sitl --spawn-controller
--realtime`` run: MAVSDK on UDP 14550, where a real-time run is relayed by default, MAVProxy on a
port of its own (the two may run at once).

Both are test-only dependencies (the ``test`` extra pins them); a test is skipped, saying
why, only if its client cannot be imported.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from firmware_py.service.param_registry import registry

pytestmark = pytest.mark.sitl

from helpers_mavlink import MavproxyConsole, free_udp_port
from repo import ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + os.environ["PYTHONPATH"]
                                                if os.environ.get("PYTHONPATH") else "")}
GCS_PORT = 14550  # where homing-sitl --realtime relays the controller's GCS link by default


def start_sitl(tmp_path: Path, duration: float = 2000.0, forward: str | None = None) -> subprocess.Popen:
    """A real-time run at x10 with the spawned controller; without ``forward`` (a --gcs-forward URL) the
    default relay, UDP 14550, is tested. The test ends it (finish_sitl) once its ground-station session is
    over: the duration only bounds it."""
    relay = [] if forward is None else ["--gcs-forward", forward]
    return subprocess.Popen(
        [sys.executable, "-m", "sim_bridge", "--spawn-controller", "--realtime", "--speed", "10", "--x0", "60,40,2.0",
         "--duration", str(duration), "--lambda", "0.05", "--run-dir", str(tmp_path / "run"), "--no-plot", "--json",
         *relay], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)


def finish_sitl(proc: subprocess.Popen, timeout: float = 90.0) -> dict:
    """Interrupt the run (as an operator's Ctrl-C): homing-sitl stops it, says so and exits 130 with its record.
    If it does not, it is asked for its stacks (SIGUSR1) and the failure shows where it was."""
    assert proc.poll() is None, "the run ended before the ground-station session did"
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)
        time.sleep(2.0)
        proc.kill()
        out, err = proc.communicate(timeout=30)
        raise AssertionError(f"homing-sitl did not stop within {timeout} s of SIGINT; its stacks and last "
                             f"lines:\n{err[-6000:]}") from None
    assert proc.returncode == 130, err[-3000:]
    record = json.loads(out)
    assert not record["completed"]
    return record


def stop_sitl(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


# --- MAVSDK ----------------------------------------------------------------------------

def test_mavsdk_watches_and_commands_a_realtime_run(tmp_path):
    pytest.importorskip("mavsdk", reason="MAVSDK-Python (the test extra's mavsdk) is not installed")
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync, ActionError, ActionResult
    from mavsdk.asyncio.plugins.param import ParamAsync, ParamError, ParamResult
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

    async def first(stream, condition=lambda value: True, timeout=15.0):
        async def scan():
            async for value in stream:
                if condition(value):
                    return value
        return await asyncio.wait_for(scan(), timeout)

    async def session(sitl):
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as client:
            await client.add_any_connection(f"udpin://127.0.0.1:{GCS_PORT}")
            system = await client.first_autopilot(timeout_s=30.0)
            assert system is not None, "no autopilot on UDP 14550"
            telemetry, param, action = TelemetryAsync(system), ParamAsync(system), ActionAsync(system)
            # the bridge configures and arms it; then it homes
            await first(telemetry.subscribe_armed(), bool, timeout=30.0)
            assert await first(telemetry.subscribe_flight_mode(),
                               lambda m: m == FlightMode.RETURN_TO_LAUNCH) == FlightMode.RETURN_TO_LAUNCH
            health = await first(telemetry.subscribe_health(), lambda h: h.is_armable and h.is_global_position_ok)
            assert (health.is_gyrometer_calibration_ok, health.is_accelerometer_calibration_ok,
                    health.is_magnetometer_calibration_ok, health.is_local_position_ok,
                    health.is_global_position_ok, health.is_home_position_ok, health.is_armable) == (True,) * 7
            assert await first(telemetry.subscribe_health_all_ok(), bool)
            position = await first(telemetry.subscribe_position())
            assert abs(position.latitude_deg - 38.6936) < 0.01 and abs(position.longitude_deg + 9.2208) < 0.01
            euler = await first(telemetry.subscribe_attitude_euler(), lambda e: math.isfinite(e.yaw_deg))
            assert (euler.roll_deg, euler.pitch_deg) == (0.0, 0.0)
            battery = await first(telemetry.subscribe_battery(), lambda b: math.isfinite(b.current_battery_a))
            assert 10.0 < battery.voltage_v < 60.0 and battery.current_battery_a > 0.0
            assert 0.0 < battery.remaining_percent <= 100.0
            home = await first(telemetry.subscribe_home())
            assert abs(home.latitude_deg - 38.6936) < 1e-3 and abs(home.longitude_deg + 9.2208) < 1e-3
            # parameters: a float and an integer one (REAL32 on the wire: MAVSDK's float API)
            assert await param.get_param_float("FTC_LAMBDA") == pytest.approx(0.05)
            assert await param.get_param_float("FTC_FAIL_SIDE") == 1.0
            with pytest.raises(ParamError) as wrong:
                await param.get_param_int("FTC_FAIL_SIDE")  # a clear WRONG_TYPE, never a wrong number
            assert wrong.value.result == ParamResult.WRONG_TYPE
            await param.set_param_float("FTC_POL_DWELL", 40.0)
            assert await param.get_param_float("FTC_POL_DWELL") == 40.0
            await param.set_param_float("FTC_RESUME", 0.0)
            assert await param.get_param_float("FTC_RESUME") == 0.0
            await param.set_param_float("FTC_RESUME", 1.0)
            started = time.monotonic()
            with pytest.raises(ParamError) as rejected:
                await param.set_param_float("FTC_RATE_HZ", 500.0)
            assert rejected.value.result == ParamResult.VALUE_OUT_OF_RANGE
            assert time.monotonic() - started < 2.0  # PARAM_ERROR: at once, no retries
            # modes by MAVSDK's names: HOLD is entered automatically only; RTL is HOMING
            with pytest.raises(ActionError) as denied:
                await action.hold()
            assert denied.value.result == ActionResult.COMMAND_DENIED
            await action.return_to_launch()
            # disarm and arm
            await action.disarm()
            await first(telemetry.subscribe_armed(), lambda armed: not armed)
            assert await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.READY) == FlightMode.READY
            await action.arm()
            await first(telemetry.subscribe_armed(), bool)
            await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.RETURN_TO_LAUNCH)

    sitl = start_sitl(tmp_path)
    try:
        asyncio.run(asyncio.wait_for(session(sitl), 120.0))
        record = finish_sitl(sitl)
    finally:
        stop_sitl(sitl)
    assert record["mode"] == "realtime"
    assert len(record["disarmed_at_s"]) == 1  # MAVSDK's disarm, in the summary
    assert any("disarmed during the run" in note for note in record["notes"])
    assert record["unsafe_commands"] == 0


# --- MAVProxy ----------------------------------------------------------------------------

def test_mavproxy_watches_and_commands_a_realtime_run(tmp_path):
    pexpect = pytest.importorskip("pexpect", reason="pexpect (the test extra) is not installed")
    pytest.importorskip("MAVProxy", reason="MAVProxy (the test extra) is not installed")
    port = free_udp_port()  # its own: the MAVSDK test may listen on the default port at the same time
    sitl = start_sitl(tmp_path, forward=f"udpout:127.0.0.1:{port}")
    console = MavproxyConsole(pexpect, f"udpin:127.0.0.1:{port}", tmp_path,
                              "param,mode,arm,misc,battery,fence,cmdlong",
                              ("--load-module=sim_bridge.sitl.mavproxy_modes",), env=ENV)
    command = console.command
    try:
        console.expect(r"Detected vehicle 1:1", timeout=40)
        console.expect(r"modes of system 1: STANDBY, HOMING, NAV_FAILSAFE, HOLD, FAULT")
        console.expect(rf"Received {len(registry())} parameters", timeout=30)
        for _ in range(30):  # armed by the bridge: the mode by name, in the prompt
            if console.expect([r"HOMING> ", pexpect.TIMEOUT], timeout=1.0) == 0:
                break
            console.command("")
        else:
            raise AssertionError("no HOMING> prompt")
        command("param show FTC_LAMBDA", r"FTC_LAMBDA\s+0\.05")
        command("param show FTC_FAIL_SIDE", r"FTC_FAIL_SIDE\s+1\.0")
        command("param set FTC_POL_DWELL 45")  # a float ...
        command("param set FTC_RESUME 0")  # ... and an integer parameter (MAVProxy sends REAL32)
        time.sleep(1.5)
        command("param fetch FTC_POL_DWELL", r"FTC_POL_DWELL = 45")
        command("param fetch FTC_RESUME", r"FTC_RESUME = 0")
        command("param set FTC_RESUME 1")
        command("param set FTC_RATE_HZ 500", r"FTC_RATE_HZ=500 rejected", timeout=3.0)  # prompt, by STATUSTEXT
        command("version", r"homing-controller 0\.1\.0, MAVLink 2, sysid 1")
        command("bat", r"Flight battery:\s+\d+%")  # "No battery information" before BATTERY_STATUS came
        command("status BATTERY_STATUS", r"voltages : \[\d{5}, 65535", r"current_battery : [1-9]\d*,")
        command("status GLOBAL_POSITION_INT", r"GLOBAL_POSITION_INT \{time_boot_ms")
        command("mode", r"Available modes:\s+STANDBY, HOMING, NAV_FAILSAFE, HOLD, FAULT")
        command("mode HOLD", r"DO_SET_MODE: DENIED")  # entered automatically only
        command("mode HOMING", r"DO_SET_MODE: ACCEPTED")
        command("disarm", r"DISARMED", r"STANDBY> ")
        command("arm throttle", r"ARMED", r"HOMING> ")
        record = finish_sitl(sitl)
        command("exit")
    finally:
        console.close()
        stop_sitl(sitl)
    log = (tmp_path / "mavproxy.log").read_text(errors="replace")
    assert "fence breach" not in log and "Unknown mode" not in log and "Mode HOMING" in log
    assert "ACRO" not in log and "ALT_HOLD" not in log  # no ArduSub name for any of our modes
    assert len(record["disarmed_at_s"]) == 1
