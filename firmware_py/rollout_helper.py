"""The battery policy's rounds of rollouts off the control loop: a helper process runs them.

A round is every coefficient set (and coasting) flown to T_f in the vehicle model, about a
second of pure-Python CPU every FTC_ROLL_PER. Run inside the control loop (a slice per step,
firmware_py.planner.RolloutPlanner) it adds a few milliseconds to every step while a round
runs. Here the loop only hands the round to a helper process and picks up its Outlook, so a
control step costs what it costs without rollouts; the helper runs at a lower priority (its
scheduling reset from SCHED_FIFO to SCHED_OTHER, niced) on whatever core is free.

What the vehicle flies does not change: the helper runs the very RolloutPlanner, with the same
lead-in, and ``HelperPlanner`` delivers its Outlook at the control step where the in-process
planner would have finished (the lead-in's step count), so lockstep, in-process and real-time
runs decide alike. In lockstep (``paced``) each step waits until the helper has done the model
steps the in-process planner would have done by then, so no single step waits long; in real
time nothing ever waits: a round the helper has not finished by its step is taken when it
arrives (counted in ``late_rounds``). A helper that dies or stalls abandons its round with an
error the battery policy reports (it flies on its predictions) and is restarted for the next.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import stat
import time
from typing import Mapping, Sequence

from firmware_py.planner import LeadIn, Outlook, PlannerSettings, RolloutModel, RolloutPlanner, Standing

#: s: a paced step gives up on a helper that makes no progress for this long, and a real-time round
#: on one that has not answered this long after the round began (about 10 times a round's CPU).
STALL_S = 10.0
#: s: startup waits this long for the helper to be ready.
READY_S = 30.0
#: nice increment of the helper (its rounds yield to the control loop and the plant).
HELPER_NICE = 10
#: the helper's name in ps and top (at most 15 characters)
PROCESS_NAME = "homing-rollouts"
#: s between two looks at the helper's progress while a paced step waits.
POLL_S = 0.0002


class HelperError(RuntimeError):
    """The helper process cannot be started."""


def _background_priority() -> None:
    """The helper inherits the service's real-time scheduling: give it back, and nice it."""
    try:
        if os.sched_getscheduler(0) != os.SCHED_OTHER:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError):
        pass
    try:
        os.nice(HELPER_NICE)
    except OSError:
        pass


def _close_inherited_sockets(keep: int) -> None:
    """Close the service's sockets in a helper forked while they are open (a restart), so they
    are not kept bound; ``keep`` is the helper's own pipe (a socket pair). Pipes are left alone:
    multiprocessing's sentinels are pipes, and closing them would make the child look dead."""
    try:
        descriptors = [int(name) for name in os.listdir("/proc/self/fd")]
    except OSError:
        return
    for fd in descriptors:
        if fd <= 2 or fd == keep:
            continue
        try:
            if stat.S_ISSOCK(os.fstat(fd).st_mode):
                os.close(fd)
        except OSError:
            pass


def _own_signals() -> None:
    """Not the service's handlers (a restarted helper inherits them, and their wake-up descriptor):
    SIGTERM ends the helper; SIGINT, which a terminal sends the whole group, is the service's to act on."""
    signal.set_wakeup_fd(-1)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _serve(conn, progress_round, progress_steps, wanted_round) -> None:
    """The helper's loop: a request is (round id, model, thetas, settings, standing, lead); the
    answer (round id, Outlook or None, error text or None, model steps done). A round that is no
    longer ``wanted_round`` (cancelled, or a newer one asked for) is dropped between slices,
    unanswered. None or the pipe's end stops it."""
    _own_signals()
    _close_inherited_sockets(conn.fileno())
    _background_priority()
    try:  # what ps and top show for it (a forked child keeps the service's command line)
        with open("/proc/self/comm", "w", encoding="ascii") as comm:
            comm.write(PROCESS_NAME)
    except OSError:
        pass
    conn.send("ready")
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        round_id, model, thetas, settings, standing, lead = request
        progress_round.value = -1  # (round, steps) are read round, steps, round: never a stale pair
        progress_steps.value = 0
        progress_round.value = round_id
        planner = RolloutPlanner(model, thetas, settings)
        try:
            planner.start(standing, lead)
            outlook = planner.advance()
            while outlook is None and wanted_round.value == round_id:
                progress_steps.value = planner.round_progress
                outlook = planner.advance()
            if outlook is None:
                continue  # dropped
            progress_steps.value = outlook.steps
            answer = (round_id, outlook, None, outlook.steps)
        except (ValueError, OverflowError, ZeroDivisionError) as error:  # as the in-process planner's
            answer = (round_id, None, str(error) or type(error).__name__, planner.round_progress)
        try:
            conn.send(answer)
        except (BrokenPipeError, OSError):
            return


class RolloutHelper:
    """The helper process and its pipe; (re)started on demand, stopped by ``close``."""

    def __init__(self):
        # fork: the service's modules are loaded already (no second interpreter's imports, no
        # resource-tracker process); the service is single-threaded, and the child closes the
        # sockets it inherits but its own pipe (_serve).
        self._context = multiprocessing.get_context("fork")
        self.process = None
        self.conn = None
        self.progress_round = self._context.RawValue("q", -1)
        self.progress_steps = self._context.RawValue("q", 0)
        self.wanted_round = self._context.RawValue("q", -1)  # the round the helper should be computing
        self.starts = 0
        self._last_round = 0

    def next_round(self) -> int:
        """A round id no other planner of this helper has used (their answers share the pipe)."""
        self._last_round += 1
        return self._last_round

    @property
    def alive(self) -> bool:
        return self.process is not None and self.process.is_alive()

    def start(self, wait_s: float | None = READY_S) -> None:
        """Start the helper (stopping a previous one); with ``wait_s``, wait until it is ready.
        HelperError (one line) if it cannot start."""
        self.close()
        parent, child = self._context.Pipe()
        process = self._context.Process(target=_serve, args=(child, self.progress_round, self.progress_steps,
                                                             self.wanted_round),
                                        name=PROCESS_NAME, daemon=True)
        try:
            process.start()
        except OSError as error:
            raise HelperError(f"rollout helper not started: {error}") from None
        child.close()
        self.process, self.conn, self._ready = process, parent, False
        self.starts += 1
        if wait_s is not None:
            self.wait_ready(wait_s)

    def wait_ready(self, wait_s: float) -> None:
        if self._ready:
            return
        try:
            if not self.conn.poll(wait_s):
                raise HelperError(f"rollout helper not ready after {wait_s:g} s")
            if self.conn.recv() != "ready":
                raise HelperError("rollout helper did not say ready")
        except (EOFError, OSError):
            raise HelperError(f"rollout helper exited at start (code {self.process.exitcode})") from None
        self._ready = True

    def submit(self, request: tuple) -> None:
        if not self.alive:
            self.start(wait_s=None)
        self.wanted_round.value = request[0]  # a round still running is dropped at its next slice
        try:
            self.conn.send(request)
        except (BrokenPipeError, OSError) as error:
            raise ValueError(f"rollout helper unreachable: {error}") from None

    def answer(self, timeout_s: float = 0.0):
        """The next answer (or "ready") within ``timeout_s``, None if there is none yet; ValueError
        if the helper has exited."""
        try:
            if not self.conn.poll(timeout_s):
                return None
            return self.conn.recv()
        except (EOFError, OSError):
            self.process.join(1.0)
            raise ValueError(f"rollout helper exited (code {self.process.exitcode})") from None

    def progress(self, round_id: int) -> int:
        """Model steps the helper has done of round ``round_id`` (0 if it is on another one)."""
        if self.progress_round.value != round_id:
            return 0
        steps = self.progress_steps.value
        return steps if self.progress_round.value == round_id else 0

    def drop(self) -> None:
        """The round running is no longer wanted: the helper drops it at its next slice."""
        self.wanted_round.value = -1

    def close(self, force: bool = False) -> None:
        """Stop the helper now (it holds no state): SIGTERM, then SIGKILL if it has not gone in 1 s
        (``force``: SIGKILL at once, for a stuck one, so a control step never waits that second)."""
        process = self.process
        if process is None:
            return
        if process.is_alive():
            process.kill() if force else process.terminate()
            process.join(1.0)
            if process.is_alive():
                process.kill()
                process.join(1.0)
        self.conn.close()
        self.process = self.conn = None


class HelperPlanner:
    """RolloutPlanner's interface (due, begin, advance, cancel, rounds), the rounds run by a
    RolloutHelper. ``paced``: lockstep (set by the controller each step)."""

    def __init__(self, model: RolloutModel, thetas: Mapping[float, Sequence[float]],
                 settings: PlannerSettings, helper: RolloutHelper, stall_s: float = STALL_S):
        self.schedule = RolloutPlanner(model, thetas, settings)  # the schedule and the lead-in, not the steps
        self.helper = helper
        self.stall_s = stall_s  # s without an answer (real time: since the round began) before giving up
        self.paced = False
        self.rounds = 0
        self.late_rounds = 0  # real time: rounds taken after their step
        self._round: tuple[int, LeadIn, int] | None = None  # (id, lead, total model steps)
        self._ticks = 0
        self._late = False
        self._answer = None  # this round's answer, once the helper has given it

    @property
    def settings(self) -> PlannerSettings:
        return self.schedule.settings

    @property
    def enabled(self) -> bool:
        return self.schedule.enabled

    @property
    def running(self) -> bool:
        return self._round is not None

    def due(self, now_s: float) -> bool:
        return self._round is None and self.schedule.due(now_s)

    def begin(self, standing: Standing, in_force: Sequence[float] | None = None, blend_s: float = 0.0) -> None:
        schedule = self.schedule
        lead = schedule.lead_in(standing, in_force, blend_s)
        round_id = self.helper.next_round()
        self.helper.submit((round_id, schedule.model, schedule.thetas, schedule.settings, standing, lead))
        self._round = (round_id, lead, schedule.round_steps(standing))
        self._ticks, self._late, self._answer = 0, False, None
        self._began = time.monotonic()

    def cancel(self) -> None:
        if self._round is not None:
            self.helper.drop()  # it stops computing at its next slice; a late answer is dropped by its id
        self._round = self._answer = None

    def advance(self) -> Outlook | None:
        """One control step of the round: its Outlook at the step the in-process planner gives it
        (an error as soon as the helper reports it)."""
        if self._round is None:
            return None
        round_id, lead, total = self._round
        self._ticks += 1
        if self._answer is None and self.paced:
            self._wait(round_id, min(self._ticks * self.settings.steps_per_tick, total))
        if self._answer is None:
            self._answer = self._take(round_id)
        answer = self._answer
        # an error at model step k comes at the step whose slice the in-process planner hit it in
        if answer is not None and answer[2] is not None and self._ticks > answer[3] // self.settings.steps_per_tick:
            self._round = self._answer = None
            raise ValueError(answer[2])
        if self._ticks < lead.steps:
            return None
        if answer is None and self.paced:
            self._wait(round_id, None)
            answer = self._answer
        if answer is None:
            self._late = True
            if time.monotonic() - self._began > self.stall_s:
                self._stalled()
            return None
        if answer[2] is not None:  # its step is due by now
            self._round = self._answer = None
            raise ValueError(answer[2])
        self._round = self._answer = None
        self.rounds += 1
        self.late_rounds += self._late
        return answer[1]

    @property
    def computing(self) -> bool:
        """A round is running and the helper has not answered it yet (polls the pipe)."""
        if self._round is None:
            return False
        if self._answer is None:
            self._answer = self._take(self._round[0])
        return self._answer is None

    def _take(self, round_id: int, timeout_s: float = 0.0):
        """This round's answer if it has come (older rounds' are dropped), else None."""
        deadline = time.monotonic() + timeout_s
        while True:
            answer = self.helper.answer(max(deadline - time.monotonic(), 0.0))
            if answer is None or (isinstance(answer, tuple) and answer[0] == round_id):
                return answer

    def _wait(self, round_id: int, steps: int | None) -> None:
        """Paced: until the helper has done ``steps`` model steps of the round (None: all, its
        answer) or has answered; ValueError if it exits or stalls."""
        helper = self.helper
        deadline = time.monotonic() + self.stall_s
        while steps is None or helper.progress(round_id) < steps:
            try:
                self._answer = self._take(round_id, POLL_S)
            except ValueError:
                self._round = None
                raise
            if self._answer is not None:
                return
            if time.monotonic() > deadline:
                self._stalled()

    def _stalled(self) -> None:
        self._round = self._answer = None
        self.helper.close(force=True)  # a stuck helper is killed; the next round starts another
        raise ValueError(f"rollout helper stalled for {self.stall_s:g} s")


class HelperPlanners:
    """LawSelector's planner factory for the service: every law's planner shares one helper."""

    def __init__(self, helper: RolloutHelper):
        self.helper = helper

    def __call__(self, model: RolloutModel, thetas: Mapping[float, Sequence[float]],
                 settings: PlannerSettings) -> HelperPlanner:
        return HelperPlanner(model, thetas, settings, self.helper)

    def close(self) -> None:
        self.helper.close()
