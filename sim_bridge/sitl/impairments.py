"""What the SITL does to the links between the plant and the controller: the
navigation sensors (sim_bridge.world.sensors: fix rate, noise, latency, outliers, heading
and velocity errors), navigation dropouts, a navigation clock that jumps ahead and
back, packet loss each way and a fixed delay each way, all on simulated time and
deterministic per seed."""

from __future__ import annotations

import collections
import random
from typing import Callable

from sim_bridge.world.sensors import NavigationSensors, SensorSpec


class Loss:
    """Bernoulli packet loss with probability p, deterministic per seed and direction."""

    def __init__(self, p: float, seed: int, direction: str):
        self.p = p
        self.rng = random.Random(f"{seed}:{direction}")
        self.lost = 0

    def drop(self) -> bool:
        if self.p > 0.0 and self.rng.random() < self.p:
            self.lost += 1
            return True
        return False


class DelayLine:
    """A fixed delay of ``steps`` control periods (FIFO)."""

    def __init__(self, steps: int):
        self.steps = steps
        self.queue: collections.deque = collections.deque()

    def push(self, step: int, item) -> None:
        self.queue.append((step + self.steps, item))

    def due(self, step: int) -> list:
        out = []
        queue = self.queue
        while queue and queue[0][0] <= step:
            out.append(queue.popleft()[1])
        return out


Command = tuple[float, float]  # (a_port, a_stbd), thruster references


class LinkImpairments:
    """Both directions of the plant link as the SITL degrades them. Steps are the
    plant's control periods i; the delay is a whole number of them."""

    def __init__(self, sensors: SensorSpec = SensorSpec(), dt: float = 0.1,
                 nav_dropout: tuple[float, float] | None = None, loss_up: float = 0.0, loss_down: float = 0.0,
                 delay_steps: int = 0, seed: int = 0, clock_jump: tuple[float, float, float] | None = None):
        self.sensors = NavigationSensors(sensors, dt, seed)
        self.dropout = nav_dropout  # (start, duration) s: no navigation message at all
        #: (at, ahead, duration) s: the navigation's time_usec is ``ahead`` s ahead from ``at`` for ``duration``
        self.clock_jump = clock_jump
        self.loss_up, self.loss_down = Loss(loss_up, seed, "up"), Loss(loss_down, seed, "down")
        self.delay_steps = delay_steps
        self.uplink, self.downlink = DelayLine(delay_steps), DelayLine(delay_steps)
        #: Nothing to degrade: the navigation goes out as it is (the lockstep's hot path).
        self.transparent = not (nav_dropout or loss_up or loss_down or delay_steps or clock_jump) and sensors.ideal

    def navigation(self, step: int, t_us: int, t_s: float, state) -> tuple[int, tuple] | None:
        """(time_usec, measured state) of the navigation message that reaches the
        controller at this step (x, y NaN without a new fix); None when none does
        (a dropout, a lost packet)."""
        if self.transparent:
            return t_us, state
        dropout = self.dropout
        if dropout is not None and dropout[0] <= t_s < dropout[0] + dropout[1]:
            sample = None
        else:
            sample = (t_us, self.sensors.measure(step, state))
        if self.delay_steps:
            self.uplink.push(step, sample)
            due = self.uplink.due(step)
            sample = due[0] if due else None
        if sample is None or self.loss_up.drop():
            return None
        jump = self.clock_jump
        if jump is not None and jump[0] <= t_s < jump[0] + jump[2]:
            sample = (sample[0] + int(round(jump[1] * 1e6)), sample[1])
        return sample

    def clock_jumped_back(self, t_s: float, dt: float) -> bool:
        """Whether this step is the first after the navigation clock's jump ahead (it is back)."""
        jump = self.clock_jump
        return jump is not None and jump[0] + jump[2] <= t_s < jump[0] + jump[2] + dt

    def command_lost(self) -> bool:
        """Whether the command the controller just sent is lost on the way."""
        return self.loss_down.drop()

    def deliver(self, step: int, command: Command, to_driver: Callable[[float, float], None]) -> None:
        """A command that was not lost: to the thruster driver now, or after the delay."""
        if self.delay_steps:
            self.downlink.push(step, command)
        else:
            to_driver(*command)

    def deliver_due(self, step: int, to_driver: Callable[[float, float], None]) -> None:
        """Delayed commands whose time has come, to the thruster driver."""
        if self.delay_steps:
            for command in self.downlink.due(step):
                to_driver(*command)

    @property
    def lost(self) -> tuple[int, int]:
        """(plant -> controller, controller -> plant) packets lost so far."""
        return self.loss_up.lost, self.loss_down.lost
