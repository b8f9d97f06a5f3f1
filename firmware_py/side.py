"""The stern thrusters by side, and what follows from which one failed (pure).

One enum for the failed side, everywhere: the law (mirror), the parameter
FTC_FAIL_SIDE (its values are the enum's), the MAVLink links (the working
thruster's HIL_ACTUATOR_CONTROLS channel and ACTUATOR_OUTPUT_STATUS bit), the
plant and the batch kernels (mirror). Text ("starboard", "port") appears only
where people type or read it: command lines, YAML files, JSON records and
messages, through :meth:`Side.parse` and :attr:`Side.label`.
"""

from __future__ import annotations

from enum import IntEnum


class Side(IntEnum):
    """A stern thruster. As FTC_FAIL_SIDE: the one that failed."""

    STARBOARD = 1
    PORT = 2

    @property
    def label(self) -> str:
        """"starboard" or "port"."""
        return self.name.lower()

    def __str__(self) -> str:
        return self.label

    def __format__(self, spec: str) -> str:
        return format(self.label, spec)

    @property
    def other(self) -> "Side":
        """The thruster on the other side: with this one failed, the one that works."""
        return Side.PORT if self is Side.STARBOARD else Side.STARBOARD

    @property
    def working_channel(self) -> int:
        """With this side failed: the HIL_ACTUATOR_CONTROLS channel of the working
        thruster (0 port, 1 starboard)."""
        return 0 if self is Side.STARBOARD else 1

    @property
    def mirror(self) -> float:
        """With this side failed: the sign on angles and yaw rates. The paper's
        case (starboard failed) is +1; a failed port thruster is its mirror image,
        the law evaluated at -alpha (Section 2.2.1)."""
        return 1.0 if self is Side.STARBOARD else -1.0

    @classmethod
    def parse(cls, value: "Side | int | str") -> "Side":
        """A Side from itself, its FTC_FAIL_SIDE value (1, 2) or its label (any case);
        ValueError naming the value otherwise."""
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            for side in cls:
                if value.strip().lower() == side.label:
                    return side
        elif isinstance(value, int) and not isinstance(value, bool):
            for side in cls:
                if value == side.value:
                    return side
        labels = ", ".join(side.label for side in cls)
        raise ValueError(f"failed side must be one of {labels} (or 1, 2), got {value!r}")


#: The labels, for command-line choices and file validation.
SIDE_LABELS = tuple(side.label for side in Side)
