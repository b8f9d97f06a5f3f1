"""What the controller keeps across a restart, and what it says when it cannot (pure: the writes
are injected, OSError when they fail).

- The armed state: written when it changes. A disarm that cannot be saved is CRITICAL and retried
  every second (a restart must not find the vehicle armed); a resume needs the state to be
  writable first (a disarm that could not be saved would come back armed after the next restart).
- The parameters, and the fence and rally points (kept the same way): a change that cannot be saved stays in force (a vehicle whose storage went
  read-only must stay steerable), is said at once (CRITICAL), retried, and while it is unsaved a
  marker in a runtime folder that outlives the process says so; a restart that finds the marker
  does not resume homing into the older parameters it loaded.
"""

from __future__ import annotations

from typing import Callable


def _no_op(*_args) -> None:
    return None


class Persistence:
    """The armed state, the parameters and the restart marker; ``emit(severity, text, audit)``
    tells the operator."""

    def __init__(self, emit: Callable[..., None], persist_params: Callable | None = None,
                 persist_armed: Callable[[bool], None] | None = None, mark_unsaved: Callable[[str], None] | None = None,
                 saved_armed: bool | None = None, persist_plan: Callable | None = None) -> None:
        self.emit = emit
        # None: nothing is kept (a core in a test, or in-process)
        self.persist_params = persist_params or _no_op
        self.persist_armed = persist_armed or _no_op
        self.mark_unsaved = mark_unsaved or _no_op
        self.persist_plan = persist_plan or _no_op
        #: What the persisted armed state says, as far as we know (None: unknown): written only when
        #: it would change.
        self.saved_armed = saved_armed
        self.armed_unsaved = False  # the last save of the armed state failed: retried
        self.params_unsaved = False  # parameters in force that could not be saved: retried, marked
        self.plan_unsaved = None  # the fence and rally points in force if they could not be saved: retried, marked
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

    def retry(self, armed: bool, store) -> None:
        """Try again what the last attempt could not save (the service calls this every second)."""
        if self.armed_unsaved:
            self.save_armed(armed, retry=True)
        if self.plan_unsaved is not None:
            try:
                self.persist_plan(self.plan_unsaved)
            except OSError:
                pass
            else:
                self._plan_saved_now()
        if self.params_unsaved:
            try:
                self.persist_params(store)
            except OSError:
                return
            self._saved_now()

    def _saved_now(self) -> None:
        self.params_unsaved = False
        self.emit("NOTICE", "Parameters saved now", True)
        self._update_marker()

    # -- the restart marker -------------------------------------------------------

    def unsaved(self) -> str:
        """What a restart would find older than what is in force ("" if nothing): "parameters", "the
        fence and rally points", or both; while a refused resume is not yet recorded as a disarm, what
        the last run's marker said."""
        parts = [what for what, unsaved in (("parameters", self.params_unsaved),
                                            ("the fence and rally points", self.plan_unsaved is not None)) if unsaved]
        if not parts and self.resume_blocked and self.saved_armed is not False:
            return self.blocked_by or "parameters"
        return " and ".join(parts)

    def _update_marker(self) -> None:
        """The marker exists while a restart would find parameters (or the fence and rally points) older
        than those in force, or while a refused resume is not yet recorded as a disarm; it says which
        (``mark_unsaved(what)``, "" to remove it)."""
        what = self.unsaved()
        needed = bool(what)
        try:
            self.mark_unsaved(what)
        except OSError as error:
            if needed:
                self.emit("CRITICAL", f"Restart marker not written ({error.strerror or error}): a restart may resume "
                                      f"homing with the older {what.removeprefix('the ')}")

    def unsaved_before_restart(self, was_armed: bool, what: str = "parameters") -> None:
        """The last run's marker survived its end: ``what`` (its words: parameters, the fence and rally
        points) changed then was never saved, and what this start loaded is older (the recovery point,
        the law, the zones). Homing is not resumed into it."""
        self.resume_blocked, self.blocked_by = True, what or "parameters"
        what = self.blocked_by
        if was_armed:
            self.emit("CRITICAL", f"Not resuming homing: {what} changed before the restart were not saved (what "
                                  "was in force then may differ); disarmed")
            self.save_armed(False)
        else:
            self.emit("WARNING", f"{what[0].upper()}{what[1:]} changed before the restart were not saved: the older "
                                 "ones are loaded")
        self._update_marker()
