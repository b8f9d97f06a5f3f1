"""Onboard fault-tolerant homing controller (pure Python; no numpy)."""

__version__ = "0.1.0"
