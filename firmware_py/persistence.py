"""What the controller keeps across a restart, and what it says when it cannot (pure: the writes
are injected, OSError when they fail).

- The armed state: written when it changes. A disarm that cannot be saved is CRITICAL and retried
  every second (a restart must not find the vehicle armed); a resume needs the state to be
  writable first (a disarm that could not be saved would come back armed after the next restart).
- The parameters, and the fence and rally points (kept the same way): a change that cannot be saved stays in force (a vehicle whose storage went
  read-only must stay steerable), is said at once (CRITICAL), retried, and while it is unsaved a
  marker in a runtime folder that outlives the process says so; a restart that finds the marker
  does not resume homing into the older parameters it loaded.
- The signing state (the signed streams' last timestamps), the same way: said once (CRITICAL) and
  retried, and marked while unsaved; a restart that finds the marker must not trust the older
  timestamps it loaded (the service then refuses every signed frame stamped before the restart).
"""

from __future__ import annotations

from typing import Callable

#: What the restart marker names as unsaved, in this order, joined by " and " (its second line).
PARAMETERS, PLAN, SIGNING = "parameters", "the fence and rally points", "the signing state"
MARKER_PARTS = (PARAMETERS, PLAN, SIGNING)


def _no_op(*_args) -> None:
    return None


def marker_parts(what: str) -> tuple[str, ...] | None:
    """The MARKER_PARTS that a marker's words ``what`` name; None if they are not words it writes."""
    parts = tuple(part for part in MARKER_PARTS if part in what)
    return parts if parts and " and ".join(parts) == what else None


def _saved(persist: Callable, *args) -> bool:
    """Whether ``persist(*args)`` saved (a retry, which says nothing when it fails again)."""
    try:
        persist(*args)
    except OSError:
        return False
    return True


class Persistence:
    """The armed state, the parameters, the fence, the signing state and the restart marker;
    ``emit(severity, text, audit)`` tells the operator."""

    def __init__(self, emit: Callable[..., None], persist_params: Callable | None = None,
                 persist_armed: Callable[[bool], None] | None = None, mark_unsaved: Callable[[str], None] | None = None,
                 saved_armed: bool | None = None, persist_plan: Callable | None = None) -> None:
        self.emit = emit
        # None: nothing is kept (a core in a test, or in-process)
        self.persist_params = persist_params or _no_op
        self.persist_armed = persist_armed or _no_op
        self.mark_unsaved = mark_unsaved or _no_op
        self.persist_plan = persist_plan or _no_op
        #: Writes the signing state of the moment (set by the service once its links exist).
        self.persist_signing: Callable[[], None] = _no_op
        #: What the persisted armed state says, as far as we know (None: unknown): written only when
        #: it would change.
        self.saved_armed = saved_armed
        self.armed_unsaved = False  # the last save of the armed state failed: retried
        self.params_unsaved = False  # parameters in force that could not be saved: retried, marked
        self.plan_unsaved = None  # the fence and rally points in force if they could not be saved: retried, marked
        self.signing_unsaved = False  # the signing state's last save failed: retried, marked
        #: This start found the marker naming the signing state: the timestamps it loaded are older than
        #: the last ones accepted; the marker keeps saying so until the signing state is saved.
        self.signing_older = False
        #: This start found the marker: the loaded parameters are older than those in force before,
        #: so homing was not resumed; the marker stays until the disarm is saved.
        self.resume_blocked = False
        self.blocked_by = ""  # what the marker said the last run did not save

    # -- the armed state --------------------------------------------------------

    def save_armed(self, armed: bool, retry: bool = False) -> None:
        """Persist the armed state (if it would change it). If it cannot be, the operator is told
        (a disarm that is not saved is CRITICAL) and it is retried (retry) until it is."""
        if not armed and self.saved_armed is False and not retry:
            return
        try:
            self.persist_armed(armed)
        except OSError as error:
            if not retry:
                why = error.strerror or error
                if armed:
                    self.emit("WARNING", f"Armed state not saved ({why}): a restart will not resume", True)
                else:
                    self.emit("CRITICAL", f"Disarm NOT saved ({why}): retrying every second")
            self.saved_armed, self.armed_unsaved = None, True
            return
        self.saved_armed = armed
        if self.armed_unsaved:
            self.armed_unsaved = False
            self.emit("NOTICE", f"Armed state saved now ({'armed' if armed else 'disarmed'})", True)
        if self.resume_blocked and not armed:
            self._update_marker()

    def resume_allowed(self) -> bool:
        """After an unexpected restart whose persisted state is armed: True if that state can still
        be written (it is, first); else CRITICAL, and the disarm is retried."""
        try:
            self.persist_armed(True)
        except OSError as error:
            self.emit("CRITICAL", f"Not resuming homing: the armed state cannot be saved ({error.strerror or error})")
            self.saved_armed, self.armed_unsaved = None, True
            return False
        self.saved_armed = True
        return True

    # -- the parameters ---------------------------------------------------------

    def save_params(self, store) -> None:
        """Persist the parameters in force; said (CRITICAL the first time), marked and retried if not."""
        try:
            self.persist_params(store)
        except OSError as error:
            why = error.strerror or error
            if self.params_unsaved:
                self.emit("WARNING", f"Parameter change not saved either ({why})", True)
            else:
                self.emit("CRITICAL", f"Parameters NOT saved ({why}): in force now, lost by a restart; "
                                      f"retrying every second")
            self.params_unsaved = True
            self._update_marker()
            return
        if self.params_unsaved:  # this save took the earlier changes with it
            self._saved_now()

    def save_plan(self, plan) -> None:
        """Persist the fence and rally points in force; said (CRITICAL), marked and retried if not."""
        try:
            self.persist_plan(plan)
        except OSError as error:
            self.emit("CRITICAL", f"Fence and rally points NOT saved ({error.strerror or error}): in force now, "
                                  f"lost by a restart; retrying every second")
            self.plan_unsaved = plan
            self._update_marker()
            return
        if self.plan_unsaved is not None:
            self._plan_saved_now()

    def _plan_saved_now(self) -> None:
        self.plan_unsaved = None
        self.emit("NOTICE", "Fence and rally points saved now", True)
        self._update_marker()

    # -- the signing state ------------------------------------------------------

    def save_signing(self) -> None:
        """Persist the signing state; said (CRITICAL, once), marked and retried if not: until it is
        saved, a restart would judge replays by older timestamps."""
        try:
            self.persist_signing()
        except OSError as error:
            if not self.signing_unsaved:
                self.signing_unsaved = True
                self.emit("CRITICAL", f"Signing state NOT saved ({error.strerror or error}): a restart refuses "
                                      f"signed frames stamped before it; retrying every second")
                self._update_marker()
            return
        if self.signing_unsaved or self.signing_older:
            self._signing_saved_now()

    def _signing_saved_now(self) -> None:
        if self.signing_unsaved:
            self.emit("NOTICE", "Signing state saved now", True)
        self.signing_unsaved = self.signing_older = False
        self._update_marker()

    def signing_unsaved_before_restart(self) -> None:
        """The last run's marker names the signing state (the service then refuses what was signed before
        this start); the marker keeps naming it until the signing state is saved."""
        self.signing_older = True

    def retry(self, armed: bool, store) -> None:
        """Try again what the last attempt could not save (the service calls this every second)."""
        if self.armed_unsaved:
            self.save_armed(armed, retry=True)
        if self.plan_unsaved is not None and _saved(self.persist_plan, self.plan_unsaved):
            self._plan_saved_now()
        if self.signing_unsaved and _saved(self.persist_signing):
            self._signing_saved_now()
        if self.params_unsaved and _saved(self.persist_params, store):
            self._saved_now()

    def _saved_now(self) -> None:
        self.params_unsaved = False
        self.emit("NOTICE", "Parameters saved now", True)
        self._update_marker()

    # -- the restart marker -------------------------------------------------------

    def unsaved(self) -> str:
        """What a restart would find older than what is in force ("" if nothing): MARKER_PARTS joined by
        " and "; while a refused resume is not yet recorded as a disarm, what the last run's marker said
        (of the parameters and the fence)."""
        resume = [what for what, unsaved in ((PARAMETERS, self.params_unsaved), (PLAN, self.plan_unsaved is not None))
                  if unsaved]
        if not resume and self.resume_blocked and self.saved_armed is not False:
            resume = [self.blocked_by or PARAMETERS]
        return " and ".join(resume + ([SIGNING] if self.signing_unsaved or self.signing_older else []))

    def _update_marker(self) -> None:
        """The marker exists while a restart would find parameters (or the fence and rally points, or the
        signing state) older than those in force, or while a refused resume is not yet recorded as a
        disarm; it says which (``mark_unsaved(what)``, "" to remove it)."""
        what = self.unsaved()
        try:
            self.mark_unsaved(what)
        except OSError as error:
            if what:
                resume = what.removesuffix(SIGNING).removesuffix(" and ")
                risks = ([f"a restart may resume homing with the older {resume.removeprefix('the ')}"] if resume else [])
                risks += ["a restart may obey recorded signed commands"] if what.endswith(SIGNING) else []
                self.emit("CRITICAL", f"Restart marker not written ({error.strerror or error}): {'; '.join(risks)}")

    def unsaved_before_restart(self, was_armed: bool, what: str = "parameters") -> None:
        """The last run's marker survived its end: ``what`` (its words: parameters, the fence and rally
        points) changed then was never saved, and what this start loaded is older (the recovery point,
        the law, the zones). Homing is not resumed into it."""
        self.resume_blocked, self.blocked_by = True, what or PARAMETERS
        what = self.blocked_by
        if was_armed:
            self.emit("CRITICAL", f"Not resuming homing: {what} changed before the restart were not saved (what "
                                  "was in force then may differ); disarmed")
            self.save_armed(False)
        else:
            self.emit("WARNING", f"{what[0].upper()}{what[1:]} changed before the restart were not saved: the older "
                                 "ones are loaded")
        self._update_marker()
