"""homing-controller as a child process of the bridge (--spawn-controller): its
own config and parameter file inside the run folder, start, kill, stop, log."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import yaml

from firmware_py.coefficients import default_table_path
from firmware_py.geo import DEFAULT_ORIGIN, Origin


def project_root() -> Path:
    """The folder holding the firmware_py and sim_bridge packages."""
    return Path(__file__).resolve().parents[2]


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
                 coeffs: str | None, lam: float, rate_hz: int | None = None, command: list[str] | None = None,
                 vehicle: str = "paper", origin: Origin = DEFAULT_ORIGIN):
        self.run_dir = Path(run_dir).resolve()  # the child runs in it: absolute paths only
        self.plant_port = plant_port
        self.gcs_url = gcs_url
        self.lockstep = lockstep
        self.sysid = sysid
        self.coeffs = coeffs
        self.lam = lam
        self.rate_hz = rate_hz
        self.origin = origin  # the local frame's origin: the plant's, so both sides mean the same x, y
        # the vehicle model of the controller's rollouts: the simulated one (a file by absolute path)
        self.vehicle = str(Path(vehicle).resolve()) if "/" in vehicle or vehicle.endswith((".yaml", ".yml")) else vehicle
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
            "vehicle": self.vehicle,
            "origin": {"lat_deg": self.origin.lat_deg, "lon_deg": self.origin.lon_deg, "alt_m": self.origin.alt_m},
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
