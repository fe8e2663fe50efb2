"""SIGINT and SIGTERM as exceptions, and the ones a finaliser swallows.

While a command runs, SIGTERM raises :class:`Terminated` as SIGINT raises
``KeyboardInterrupt``, so cleanups run the same way for both. Python raises either between
two bytecodes, inside a ``__del__`` too (Rerun's recording streams flush there), where it
cannot propagate: Python prints "Exception ignored in ..." with a traceback and the signal
is lost. :class:`Signals` is also the ``sys.unraisablehook`` of a command: it sends such a
signal again, once the finaliser is left, and keeps quiet what a signal leaves behind (a
stream the signal stopped half made fails in its ``__del__``).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from typing import Any, NoReturn

EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143

RESEND_DELAY = 0.05
"""Seconds before a swallowed signal is sent again: time to leave the finaliser it hit."""


class Terminated(BaseException):
    """Raised in the main thread when SIGTERM arrives, so cleanups run as on Ctrl-C."""


def signal_code(exc: BaseException) -> int | None:
    """130 or 143 if a signal caused ``exc``, else None.

    A signal that lands in the initialisation of a C extension (MuJoCo's, during its
    import) comes back as ``ImportError: initialization failed`` raised from it.
    """
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        seen.add(id(cause))
        if isinstance(cause, KeyboardInterrupt):
            return EXIT_INTERRUPTED
        if isinstance(cause, Terminated):
            return EXIT_TERMINATED
        cause = cause.__cause__ or cause.__context__
    return None


class Signals:
    """SIGINT and SIGTERM while a command runs: the handler, and ``sys.unraisablehook``.

    :meth:`install` puts the hook in place, :meth:`remove` takes it away (the caller
    installs :meth:`handle` for the signals it does not inherit ignored).

    Attributes:
        raised: whether :meth:`handle` has raised; from then on nothing unraisable is shown
            but the signal's own exception (the rest is what the signal left half done).
        swallowed: the exit code of the last signal a finaliser swallowed (None: none), for
            a command that ends before the signal, sent again, arrives.
    """

    def __init__(self) -> None:
        self.raised = False
        self.swallowed: int | None = None
        self._timers: list[threading.Timer] = []
        self._before: Any = None

    def handle(self, signum: int, frame: Any) -> NoReturn:
        """The handler of both signals: raise ``KeyboardInterrupt`` or :class:`Terminated`."""
        self.raised = True
        raise KeyboardInterrupt if signum == signal.SIGINT else Terminated

    def install(self) -> None:
        """Make this the ``sys.unraisablehook``."""
        self._before = sys.unraisablehook
        sys.unraisablehook = self

    def remove(self) -> None:
        """Put the hook before :meth:`install` back; a signal not yet sent again is not sent."""
        sys.unraisablehook = self._before
        for timer in self._timers:
            timer.cancel()

    def __call__(self, unraisable: Any) -> None:
        """Send a swallowed signal again; show other errors unless a signal was raised."""
        code = None if unraisable.exc_value is None else signal_code(unraisable.exc_value)
        if code is not None:
            self.swallowed = code
            sig = signal.SIGINT if code == EXIT_INTERRUPTED else signal.SIGTERM
            # Sent from here, the signal would land in this hook and be lost again.
            timer = threading.Timer(RESEND_DELAY, os.kill, (os.getpid(), sig))
            timer.daemon = True
            self._timers.append(timer)
            timer.start()
        elif not self.raised:
            self._before(unraisable)
