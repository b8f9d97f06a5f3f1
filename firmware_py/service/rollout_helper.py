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
A helper that cannot be started (no fork: a process limit, ENOMEM) does not cost a round: the
round runs in the control step, a slice per step as the in-process planner does (so it ends
at the same step), one WARNING says so, and the start is retried with a backoff (RETRY_S up
to RETRY_MAX_S) until a NOTICE says the helper is running again. The helper dies with the
service (PR_SET_PDEATHSIG, and a look at its parent between slices): a service killed with
SIGKILL leaves no orphan computing beside its restarted self.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import stat
import time
from typing import Mapping, Sequence

from firmware_py.planner import (
    LeadIn,
    Outlook,
    PlannerSettings,
    RolloutModel,
    RolloutPlanner,
    Standing,
)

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
#: s before the first retry of a helper that could not be started; doubled at each failure, up to RETRY_MAX_S.
RETRY_S = 1.0
RETRY_MAX_S = 60.0
#: prctl(2)'s PR_SET_PDEATHSIG: the signal the kernel sends the helper when its parent dies.
PR_SET_PDEATHSIG = 1


class HelperError(RuntimeError):
    """The helper process cannot be started."""


def _die_with_parent(parent: int) -> None:
    """SIGKILL from the kernel when the service dies (Linux), and gone at once if it already has
    (it died between the fork and the prctl)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass  # not Linux: the parent is looked at between slices (_serve)
    if os.getppid() != parent:
        os._exit(0)


class HelperProcess:
    """A forked child by its pid, with the parts of multiprocessing.Process's interface the helper
    needs (is_alive, exitcode, join, terminate, kill). Forked by hand, not by multiprocessing: its
    Process.start leaks four pipe descriptors when the fork fails (EAGAIN at a process limit), and
    its sentinel pipe is one more descriptor for the child to keep open."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.exitcode: int | None = None

    def _reap(self, flags: int) -> None:
        if self.exitcode is not None:
            return
        try:
            pid, status = os.waitpid(self.pid, flags)
        except ChildProcessError:  # reaped elsewhere: gone all the same
            self.exitcode = -signal.SIGKILL
            return
        if pid:
            self.exitcode = os.waitstatus_to_exitcode(status)

    def is_alive(self) -> bool:
        self._reap(os.WNOHANG)
        return self.exitcode is None

    def join(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while self.is_alive() and time.monotonic() < deadline:
            time.sleep(0.005)

    def _signal(self, signum: int) -> None:
        if self.is_alive():
            try:
                os.kill(self.pid, signum)
            except ProcessLookupError:
                pass

    def terminate(self) -> None:
        self._signal(signal.SIGTERM)

    def kill(self) -> None:
        self._signal(signal.SIGKILL)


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


def _serve(conn, progress_round, progress_steps, wanted_round, parent: int) -> None:
    """The helper's loop: a request is (round id, model, thetas, settings, standing, lead); the
    answer (round id, Outlook or None, error text or None, model steps done). A round that is no
    longer ``wanted_round`` (cancelled, or a newer one asked for) is dropped between slices,
    unanswered. None, the pipe's end or the service's death (``parent`` no longer its parent)
    stops it."""
    _die_with_parent(parent)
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
                if os.getppid() != parent:  # orphaned (where PR_SET_PDEATHSIG is not had)
                    return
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
    """The helper process and its pipe; (re)started on demand, stopped by ``close``. After a start
    that failed, the next is tried no sooner than the backoff allows (``submit`` says False)."""

    def __init__(self, clock=time.monotonic):
        # fork: the service's modules are loaded already (no second interpreter's imports, no
        # resource-tracker process); the service is single-threaded, and the child closes the
        # sockets it inherits but its own pipe (_serve).
        self._context = multiprocessing.get_context("fork")
        self.clock = clock
        self.process: HelperProcess | None = None
        self.conn = None
        self.progress_round = self._context.RawValue("q", -1)
        self.progress_steps = self._context.RawValue("q", 0)
        self.wanted_round = self._context.RawValue("q", -1)  # the round the helper should be computing
        self.starts = 0
        self.failures = 0  # starts that failed
        self.degraded = False  # the last start failed: rounds run in the control step
        self._retry_s = RETRY_S
        self._retry_at = -float("inf")
        self._notice: tuple[str, str] | None = None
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
        HelperError (one line) if it cannot start; nothing is left open then."""
        self.close()
        parent_conn, child_conn = self._context.Pipe()
        parent = os.getpid()
        try:
            pid = os.fork()
        except OSError as error:
            parent_conn.close()
            child_conn.close()
            raise HelperError(f"rollout helper not started: {error.strerror or error}") from None
        if pid == 0:  # the helper: it never returns into the service's code
            code = 1
            try:
                _serve(child_conn, self.progress_round, self.progress_steps, self.wanted_round, parent)
                code = 0
            finally:
                os._exit(code)
        child_conn.close()
        self.process, self.conn, self._ready = HelperProcess(pid), parent_conn, False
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
            self.process.join(1.0)
            raise HelperError(f"rollout helper exited at start (code {self.process.exitcode})") from None
        self._ready = True

    def submit(self, request: tuple) -> bool:
        """Hand a round to the helper, starting it if it is not running; False if it cannot be
        (it does not start, or not yet: the backoff after a failed start), the caller then runs
        the round itself."""
        if not self.alive:
            if self.clock() < self._retry_at:
                return False
            try:
                self.start(wait_s=None)
            except HelperError as error:
                self.start_failed(str(error))
                return False
        self.wanted_round.value = request[0]  # a round still running is dropped at its next slice
        try:
            self.conn.send(request)
        except (BrokenPipeError, OSError) as error:
            self.close(force=True)
            self.start_failed(f"rollout helper unreachable: {error}")
            return False
        if self.degraded:
            self.degraded, self._retry_s = False, RETRY_S
            self._notice = ("NOTICE", "Rollout helper running again: rounds off the control loop")
        return True

    def start_failed(self, why: str) -> None:
        """A start (or hand-over) failed: rounds run without the helper, and it is retried after the
        backoff; said once (take_notice) until it works again."""
        self.failures += 1
        self._retry_at = self.clock() + self._retry_s
        if not self.degraded:
            self.degraded = True
            self._notice = ("WARNING", f"{why}: the battery policy's rounds run in the control step; "
                                       f"retrying from {self._retry_s:g} s to every {RETRY_MAX_S:g} s")
        self._retry_s = min(2.0 * self._retry_s, RETRY_MAX_S)

    def take_notice(self) -> tuple[str, str] | None:
        """(severity, text) of a change the operator should hear about (once), else None."""
        notice, self._notice = self._notice, None
        return notice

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
    """RolloutPlanner's interface (due, begin, advance, cancel, rounds, take_notice), the rounds run
    by a RolloutHelper, or in the control step while it cannot be started. ``paced``: lockstep
    (set by the controller each step)."""

    def __init__(self, model: RolloutModel, thetas: Mapping[float, Sequence[float]],
                 settings: PlannerSettings, helper: RolloutHelper, stall_s: float = STALL_S):
        self.schedule = RolloutPlanner(model, thetas, settings)  # the schedule and the lead-in, not the steps
        self.helper = helper
        self.stall_s = stall_s  # s without an answer (real time: since the round began) before giving up
        self.paced = False
        self.rounds = 0
        self.late_rounds = 0  # real time: rounds taken after their step
        self._round: tuple[int, LeadIn, int] | None = None  # (id, lead, total model steps)
        self._local = False  # the round running is stepped here (the helper could not take it)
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
        self._local = not self.helper.submit((round_id, schedule.model, schedule.thetas, schedule.settings,
                                              standing.portable(), lead))
        if self._local:  # no helper now: the round runs in the control step, as the in-process planner's
            schedule.start(standing, lead)
        self._round = (round_id, lead, schedule.round_steps(standing))
        self._ticks, self._late, self._answer = 0, False, None
        self._began = time.monotonic()

    def cancel(self) -> None:
        if self._round is not None:
            if self._local:
                self.schedule.cancel()
            else:
                self.helper.drop()  # it stops computing at its next slice; a late answer is dropped by its id
        self._round = self._answer = None

    def take_notice(self) -> tuple[str, str] | None:
        """What the operator should hear about the helper (it stopped being available, or is back)."""
        return self.helper.take_notice()

    def take_over(self, old) -> None:
        """As RolloutPlanner.take_over (``old``: either kind of planner; a round in progress in the
        helper is dropped)."""
        was_running = old.running
        old.cancel()
        self.schedule.take_over(old)
        self.rounds, self.late_rounds = old.rounds, getattr(old, "late_rounds", 0)
        if was_running:  # dropped: a new round at once
            self.schedule.next_s = -float("inf")

    def restart(self) -> None:
        """As RolloutPlanner.restart."""
        self.cancel()
        self.schedule.restart()

    def advance(self) -> Outlook | None:
        """One control step of the round: its Outlook at the step the in-process planner gives it
        (an error as soon as the helper reports it)."""
        if self._round is None:
            return None
        if self._local:
            try:
                outlook = self.schedule.advance()
            except Exception:
                self._round = None
                raise
            if outlook is not None:
                self._round = None
                self.rounds += 1
            return outlook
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
        """A round is running and the helper has not answered it yet (polls the pipe); False for a
        round that runs in the control step."""
        if self._round is None or self._local:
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
