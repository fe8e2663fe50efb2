"""Exit codes and the wrapper that maps what a command raises onto them.

Exit codes: 0 success; 1 a run diverged or a gate failed; 2 bad input (one line naming the
file or argument, the key and what was expected) or an output that cannot be written;
3 an internal error (a bug: one line saying so and where its traceback went); 130
interrupted (SIGINT); 143 terminated (SIGTERM). On a signal, temporary files are removed.
The output-path checks every subcommand calls before it runs are in :mod:`.outputs`.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import functools
import os
import signal
import sys
import tempfile
import threading
import traceback
import warnings
from collections.abc import Callable
from typing import Any, NoReturn, TextIO

from ..errors import ArgumentError, InputError, WmrError, WmrWarning
from .signals import (
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    Signals,
    Terminated,
    signal_code,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_BUG = 0, 1, 2, 3
TRACEBACK_ENV = "WMR_MJ_TRACEBACK"
"""Set to 1 to print an internal error's traceback on stderr instead of into a file."""

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BUG",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "Parser",
    "Terminated",
    "run_guarded",
]


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Raise the usage error as :class:`InputError`."""
        raise InputError(f"{self.prog}: {message} (see --help)")


class _Stdout:
    """stdout that swallows write errors (a closed pipe, a full disk) and remembers the first.

    The command then finishes its other outputs; the wrapper reports the error at the end.
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.error: OSError | None = None

    def write(self, text: str) -> int:
        if self.error is None:
            try:
                self.stream.write(text)
            except OSError as exc:
                self.error = exc
        return len(text)

    def flush(self) -> None:
        if self.error is None:
            try:
                self.stream.flush()
            except OSError as exc:
                self.error = exc

    def isatty(self) -> bool:
        return self.stream.isatty()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def _silence_stdout(stream: TextIO) -> None:
    # The interpreter flushes stdout once more at exit and would print the same error.
    if stream is sys.__stdout__:
        with contextlib.suppress(OSError, ValueError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stream.fileno())
            os.close(devnull)


def _report_bug(exc: BaseException) -> None:
    """One line on stderr saying it is a bug, and where the traceback is."""
    text = "".join(traceback.format_exception(exc))
    head = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}".rstrip(": ")
    if os.environ.get(TRACEBACK_ENV) == "1":
        sys.stderr.write(text)
        where = "traceback above"
    else:
        try:
            fd, name = tempfile.mkstemp(prefix="wmr-mj-traceback-", suffix=".txt")
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            where = f"traceback in {name}; {TRACEBACK_ENV}=1 prints it"
        except OSError:
            where = f"{TRACEBACK_ENV}=1 prints the traceback"
    print(f"wmr-mj: internal error (a bug, please report it): {head} ({where})", file=sys.stderr)


def _show_warning(default: Callable[..., None], message: Any, category: type, *rest: Any) -> None:
    """A :class:`~wmr_mj.errors.WmrWarning` as one line on stderr; others as Python shows them."""
    if issubclass(category, WmrWarning):
        print(f"wmr-mj: warning: {message}", file=sys.stderr)
    else:
        default(message, category, *rest)


def run_guarded(body: Callable[[], int]) -> int:
    """Run ``body`` (a parsed command) and map what it raises onto the exit codes.

    SIGTERM is turned into :class:`Terminated` while ``body`` runs; on either signal every
    temporary output file is removed before returning 130 or 143. stdout errors do not stop
    the command: a closed pipe is silent, any other write error (``/dev/full``) is one line
    and exit 2.
    """
    from ..atomic import remove_temporaries

    signals = Signals()
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        # A signal the parent ignores stays ignored (a background job of a script, nohup).
        old_term, old_int = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
        if old_term is not signal.SIG_IGN:
            signal.signal(signal.SIGTERM, signals.handle)
        if old_int is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, signals.handle)
    stream = sys.stdout
    guard = _Stdout(stream)
    sys.stdout = guard  # type: ignore[assignment]
    signals.install()  # until what the except clauses free is freed
    try:
        try:
            with warnings.catch_warnings():
                warnings.showwarning = functools.partial(_show_warning, warnings.showwarning)
                code = body()
            guard.flush()
        finally:
            sys.stdout = stream
    except WmrError as exc:
        text = exc.flag() if isinstance(exc, ArgumentError) else str(exc)  # workers: --workers
        print(f"wmr-mj: error: {text}", file=sys.stderr)
        code = exc.exit_code
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    except Terminated:
        code = EXIT_TERMINATED
    except SystemExit as exc:  # argparse's --help
        code = exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except Exception as exc:
        by_signal = signal_code(exc)
        if by_signal is None:
            _report_bug(exc)
        code = EXIT_BUG if by_signal is None else by_signal
    finally:
        if main_thread:
            # A second signal during the cleanup must not cut it short.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        signals.remove()
        remove_temporaries()
        if main_thread:
            signal.signal(signal.SIGINT, old_int or signal.SIG_DFL)  # None: set outside Python
            signal.signal(signal.SIGTERM, old_term or signal.SIG_DFL)
    if signals.swallowed is not None and code not in (EXIT_INTERRUPTED, EXIT_TERMINATED):
        code = signals.swallowed  # the command ended before the signal, sent again, came
    if code in (EXIT_INTERRUPTED, EXIT_TERMINATED):
        word = "interrupted" if code == EXIT_INTERRUPTED else "terminated"
        print(f"wmr-mj: {word}", file=sys.stderr)
    if guard.error is not None:
        _silence_stdout(stream)
        if guard.error.errno != errno.EPIPE and code == EXIT_OK:
            why = guard.error.strerror
            print(f"wmr-mj: error: cannot write to stdout ({why})", file=sys.stderr)
            code = EXIT_BAD_INPUT
    return code
