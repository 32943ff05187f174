"""SIGTERM handled as Ctrl-C is, and the exit codes of an interrupt (:mod:`ltlabs.cli` installs
the handler around a command; ``run`` logs :func:`exit_code` in its ``run.log``)."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from types import FrameType

__all__ = [
    "EXIT_SIGINT",
    "EXIT_SIGTERM",
    "SigtermState",
    "Terminated",
    "exit_code",
    "sigterm_handled",
]

#: Exit codes of an interrupt: SIGINT (Ctrl-C) and SIGTERM, 128 + the signal number.
EXIT_SIGINT = 130
EXIT_SIGTERM = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the signal arrives; a KeyboardInterrupt, so every place that saves
    work on Ctrl-C (the run's partial trace, the sweep's finished runs) does so for it too."""


class SigtermState:
    received = False


#: Set while a command runs, when SIGTERM arrived (:func:`exit_code`).
_current = SigtermState()


def exit_code(rc: int) -> int:
    """The process's exit code for a command's ``rc``: an interrupt (130) by SIGTERM is 143 (for
    ``run.log``, which logs the code before the CLI returns it)."""
    return EXIT_SIGTERM if rc == EXIT_SIGINT and _current.received else rc


@contextlib.contextmanager
def sigterm_handled() -> Iterator[SigtermState]:
    """SIGTERM raises :class:`Terminated` while the command runs (main thread only; the previous
    handler is restored after)."""
    global _current
    state = _current = SigtermState()

    def handler(signum: int, frame: FrameType | None) -> None:
        if state.received:  # a second SIGTERM while the first one's work is saved: let it finish
            return
        state.received = True
        raise Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave the signal alone
        yield state
        return
    try:
        yield state
    finally:
        signal.signal(signal.SIGTERM, previous)
