"""pymavlink's generated MAVLink 2 dialect (``common``), imported once for the package.

MAVLINK20 is set before pymavlink is imported, so every frame, the first one too, is
MAVLink 2. ``mavutil`` is not imported: it pulls in numpy through mavextra, and the
links need select() control of their sockets (``firmware_py.mavlink.link``).
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"  # before pymavlink is imported: MAVLink 2 from the first frame
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

__all__ = ["mavlink"]
