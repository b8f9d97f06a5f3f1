"""homing-design's checkpoint file: the whole run's state pickled atomically after every
generation, and loaded again for --resume (also one written before sim_bridge.design was a
package: its classes' old module paths are mapped to where they live now)."""

from __future__ import annotations

import io
import os
import pickle

from firmware_py.params import write_atomic_bytes

CHECKPOINT_FORMAT = "homing-design-checkpoint/1"
#: (module, name) a checkpoint written by sim_bridge/design.py (one module) pickled -> where it is now.
MOVED_CLASSES = {
    ("sim_bridge.design", "LambdaState"): ("sim_bridge.design.loop", "LambdaState"),
    ("sim_bridge.design", "CMAES"): ("sim_bridge.design.optimisers", "CMAES"),
    ("sim_bridge.design", "ElitistGA"): ("sim_bridge.design.optimisers", "ElitistGA"),
    ("sim_bridge.design", "_Normal"): ("sim_bridge.design.optimisers", "_Normal"),
}


class _CheckpointUnpickler(pickle.Unpickler):
    """pickle.load, with MOVED_CLASSES looked up where they are now."""

    def find_class(self, module: str, name: str):
        return super().find_class(*MOVED_CLASSES.get((module, name), (module, name)))


def save_checkpoint(path: str | os.PathLike, payload: dict) -> None:
    """Atomically (firmware_py.params.write_atomic_bytes): a failure leaves the previous checkpoint."""
    buffer = io.BytesIO()
    pickle.dump(payload, buffer, protocol=pickle.HIGHEST_PROTOCOL)
    write_atomic_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | os.PathLike) -> dict:
    with open(path, "rb") as stream:
        payload = _CheckpointUnpickler(stream).load()
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not a {CHECKPOINT_FORMAT} checkpoint")
    return payload
