"""Test-side helpers for the service's files: a real tmpfs (remountable read-only, fillable;
root only, skipped elsewhere), a billion-laughs YAML, whether a service reports itself armed."""

from __future__ import annotations

import os
import subprocess

import pytest
from helpers_mavlink import mavlink

ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED

#: A YAML alias bomb ("billion laughs"): 9^9 list items if the aliases were expanded.
LAUGHS = ("gcs_sysids: [&a [1,1,1,1,1,1,1,1,1], &b [*a,*a,*a,*a,*a,*a,*a,*a,*a], "
          "&c [*b,*b,*b,*b,*b,*b,*b,*b,*b], &d [*c,*c,*c,*c,*c,*c,*c,*c,*c], "
          "&e [*d,*d,*d,*d,*d,*d,*d,*d,*d], &f [*e,*e,*e,*e,*e,*e,*e,*e,*e], "
          "&g [*f,*f,*f,*f,*f,*f,*f,*f,*f], &h [*g,*g,*g,*g,*g,*g,*g,*g,*g], "
          "&i [*h,*h,*h,*h,*h,*h,*h,*h,*h]]\n")


class Tmpfs:
    """A small tmpfs mounted for one test, remountable read-only."""

    def __init__(self, path, size: str = "256k") -> None:
        self.path = path
        path.mkdir()
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "homing-test", str(path)],
                              capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here (needs root): {done.stderr.strip()}")

    def remount(self, option: str) -> None:
        subprocess.run(["mount", "-o", f"remount,{option}", str(self.path)], check=True)

    def fill(self) -> None:
        fd = os.open(self.path / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            while os.write(fd, bytes(4096)):
                pass
        except OSError:  # ENOSPC: full
            pass
        finally:
            os.close(fd)

    def close(self) -> None:
        subprocess.run(["umount", "-l", str(self.path)], capture_output=True)


def armed_on(s) -> bool:
    return bool(s.gcs.wait("HEARTBEAT", timeout=3.0).base_mode & ARMED_FLAG)
