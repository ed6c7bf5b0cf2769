"""Termination signals as exceptions, so that every ``with``/``finally`` cleanup runs.

A batch system or a user's ``kill`` sends SIGTERM (SIGHUP when the terminal goes away); Python's
default is to die at once, leaving a temporary output file behind (a 115 MB ``.vrmesh`` in one
case). :func:`raise_on_termination` turns them into :class:`Terminated`, which unwinds like
Ctrl-C: the atomic writers remove their temporary files and no output is half-written. Only the
command-line entry point installs it; the library never touches signal handlers.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

#: The signals that end a run cleanly.
TERMINATING = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None)


class Terminated(BaseException):
    """The process was asked to stop by ``signum``; a BaseException, like KeyboardInterrupt, so that
    ``except Exception`` does not swallow it."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + its number."""
        return 128 + self.signum


def _raise(signum: int, frame: FrameType | None) -> None:
    raise Terminated(signum)


def raise_on_termination() -> None:
    """Make SIGTERM and SIGHUP raise :class:`Terminated` in the main thread (a no-op elsewhere)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in TERMINATING:
        signal.signal(signum, _raise)
