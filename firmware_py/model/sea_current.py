"""The sea's current as the model steps it: a constant (Section 4.4.2), the same at every control
period. A varying current (the simulator's Gauss-Markov one, sim_bridge.world.sea_current) is a
scenario's ``current_variation``: it brings its own process (``process(mean, dt)``), so the model
steps it without knowing it."""

from __future__ import annotations


class SteadyCurrent:
    """The current (m/s, north, east), the same at each control step."""

    __slots__ = ("mean",)

    def __init__(self, mean: tuple[float, float]):
        self.mean = (float(mean[0]), float(mean[1]))

    def next(self) -> tuple[float, float]:
        """The current for the next control period."""
        return self.mean
