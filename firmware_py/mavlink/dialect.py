"""pymavlink's generated MAVLink 2 dialect, imported once for the package: ``development``
(``common`` plus the standard modes protocol: AVAILABLE_MODES, CURRENT_MODE), and
PROTOCOL_VERSION (#300), which no dialect of pymavlink 2.4.50 defines, beside it (only sent,
so pymavlink's own tables are left as they are).

MAVLINK20 is set before pymavlink is imported, so every frame, the first one too, is
MAVLink 2. ``mavutil`` is not imported: it pulls in numpy through mavextra, and the
links need select() control of their sockets (``firmware_py.mavlink.link``).
"""

from __future__ import annotations

import os
import struct

os.environ["MAVLINK20"] = "1"  # before pymavlink is imported: MAVLink 2 from the first frame
from pymavlink.dialects.v20 import development as mavlink  # noqa: E402

MAVLINK_MSG_ID_PROTOCOL_VERSION = 300


class MAVLink_protocol_version_message(mavlink.MAVLink_message):
    """PROTOCOL_VERSION (#300, common.xml): the MAVLink versions a node speaks (version x100)
    and the hashes of its definitions (zeros: not reported)."""

    id = MAVLINK_MSG_ID_PROTOCOL_VERSION
    msgname = "PROTOCOL_VERSION"
    fieldnames = ["version", "min_version", "max_version", "spec_version_hash", "library_version_hash"]
    ordered_fieldnames = fieldnames
    fieldtypes = ["uint16_t", "uint16_t", "uint16_t", "uint8_t", "uint8_t"]
    fielddisplays_by_name: dict = {}
    fieldenums_by_name: dict = {}
    fieldunits_by_name: dict = {}
    native_format = bytearray(b"<HHHBB")
    orders = [0, 1, 2, 3, 4]
    lengths = [1, 1, 1, 8, 8]
    array_lengths = [0, 0, 0, 8, 8]
    crc_extra = 217  # x25 over the definition, as mavgen computes it
    unpacker = struct.Struct("<HHH8B8B")
    instance_field = None
    instance_offset = -1

    def __init__(self, version: int, min_version: int, max_version: int, spec_version_hash,
                 library_version_hash) -> None:
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self._instance_field = self.instance_field
        self._instance_offset = self.instance_offset
        self.version, self.min_version, self.max_version = version, min_version, max_version
        self.spec_version_hash = list(spec_version_hash)
        self.library_version_hash = list(library_version_hash)

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.version, self.min_version, self.max_version, *self.spec_version_hash,
            *self.library_version_hash), force_mavlink1=force_mavlink1)


__all__ = ["mavlink", "MAVLINK_MSG_ID_PROTOCOL_VERSION", "MAVLink_protocol_version_message"]
