"""The homing-controller's entry point (the console script and ``python -m firmware_py``): the
stop signals are taken before anything else is imported, so that from here on SIGTERM or SIGINT
means exit 0 with one line, also while the service is still starting (loading, validating,
forking its helper). Before this runs, in the interpreter's own start-up (a few tens of
milliseconds), the default behaviour applies (SIGINT: KeyboardInterrupt; SIGTERM: killed).
A fatal signal (SIGABRT, which systemd's watchdog sends a stalled service; SIGSEGV, ...) writes
every thread's Python stack to stderr (the journal) before the process dies of it.
"""

from __future__ import annotations

import faulthandler
import signal
import sys

# SIGTERM last: the interpreter itself catches SIGINT, so a caught SIGTERM (SigCgt in /proc) is the
# outside sign that both are ours.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class EarlyStop:
    """The first stop signal that came (its name), until the service installs its own handlers."""

    def __init__(self) -> None:
        self.signal: str | None = None

    def __call__(self, signum, _frame) -> None:
        if self.signal is None:
            self.signal = signal.Signals(signum).name

    def install(self) -> None:
        for signum in STOP_SIGNALS:
            signal.signal(signum, self)


def main(argv: list[str] | None = None) -> int:
    early = EarlyStop()
    early.install()
    # Where a stalled loop was when the watchdog killed it: written by a C-level handler, so even a
    # loop stuck inside a system call says it; the signal then does what it would have done.
    faulthandler.enable()
    from firmware_py.service.run import (
        main as service_main,  # the modules load with the handlers in place
    )

    return service_main(argv, early)


if __name__ == "__main__":
    sys.exit(main())
