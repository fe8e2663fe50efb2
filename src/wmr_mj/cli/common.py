"""What every subcommand shares: exit codes, the error wrapper, ``--set``, JSON, progress.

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
import json
import math
import os
import signal
import sys
import tempfile
import threading
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, NoReturn, TextIO

from ..errors import ArgumentError, InputError, WmrError, WmrWarning
from .outputs import check_folder, check_outputs
from .signals import (
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    Signals,
    Terminated,
    signal_code,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_BUG = 0, 1, 2, 3
TTY_DELAY, LOG_DELAY = 2.0, 60.0
"""Seconds of work before a progress bar shows on a terminal, and elsewhere (a CI log)."""
TTY_REFRESH = 0.5
"""Seconds between a terminal bar's redraws (elsewhere: LOG_DELAY)."""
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
    "add_override_args",
    "add_params_arg",
    "check_folder",
    "check_outputs",
    "params_overlay",
    "progress",
    "run_guarded",
    "scenario_overrides",
    "set_overrides",
    "to_json",
]


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Raise the usage error as :class:`InputError`."""
        raise InputError(f"{self.prog}: {message} (see --help)")


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _json_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    return value


def to_json(data: Any) -> str:
    """Strict JSON text (non-finite floats become ``null``), indented, with a final newline."""
    return json.dumps(_json_value(data), indent=2, allow_nan=False) + "\n"


def set_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """The ``--set KEY=VALUE`` items as a key-path mapping (later items win)."""
    from ..config.keys import merge, parse_set

    return merge(*(dict([parse_set(item)]) for item in items or ()))


def add_override_args(parser: argparse.ArgumentParser, target: str) -> None:
    """Add ``--set KEY=VALUE`` and ``--params FILE`` (both repeatable), applied to ``target``."""
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help=f"override a key of {target} (terrain.mu, terrain.patches[0].mu), value in TOML "
        "syntax (repeatable)",
    )
    add_params_arg(parser)


def add_params_arg(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE`` (repeatable): TOML overlays applied before ``--set``."""
    parser.add_argument(
        "--params",
        action="append",
        metavar="FILE",
        help="TOML overlay of scenario keys (e.g. from tune --params-out), applied after the "
        "scenario file and before --set (repeatable; later files win)",
    )


def params_overlay(path: str) -> dict[str, Any]:
    """A ``--params`` file as key paths to values (tables flattened, arrays kept whole).

    A quoted key such as ``"terrain.patches[0].mu"`` is a key path.

    Raises:
        InputError: the file cannot be read, is not TOML or holds a key that is no key path
            (naming the file).
    """
    from ..config.keys import flatten
    from ..config.tomlfile import read_toml

    return flatten(read_toml(path, f"--params {path}"), f"--params {path}:")


def scenario_overrides(args: argparse.Namespace, refs: Sequence[str]) -> dict[str, Any]:
    """The overrides of ``--params`` files then ``--set`` items, in that order.

    Each ``--params`` file is checked on top of every scenario in ``refs`` as a scenario file
    is (unknown keys, types, ranges), so an error names the file.

    Raises:
        InputError: a file that cannot be read, is not TOML, or that a scenario refuses.
    """
    from ..config.keys import merge
    from ..scenario import load_scenario

    sources = [params_overlay(p) for p in getattr(args, "params", None) or ()]
    for path, overlay in zip(getattr(args, "params", None) or (), sources, strict=True):
        for ref in refs:
            try:
                load_scenario(ref, overlay)
            except InputError as exc:
                raise InputError(f"--params {path}: {exc}") from None
    return merge(*sources, set_overrides(getattr(args, "set", None)))


@contextlib.contextmanager
def progress(label: str) -> Iterator[Callable[[float], None]]:
    """A progress callback (fraction done, 0..1) drawing a tqdm bar on stderr.

    On a terminal the bar appears after 2 s; elsewhere (CI logs, files) only work that
    lasts over a minute shows it, refreshed once a minute, so short runs log nothing.
    """
    from tqdm import tqdm

    tty = sys.stderr.isatty()
    bar = tqdm(
        total=1000,
        desc=label,
        file=sys.stderr,
        delay=TTY_DELAY if tty else LOG_DELAY,
        mininterval=TTY_REFRESH if tty else LOG_DELAY,
        leave=not tty,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}",
    )
    done = 0

    def report(fraction: float) -> None:
        nonlocal done
        target = min(1000, max(0, round(1000 * fraction)))
        if target > done:
            bar.update(target - done)
            done = target

    try:
        yield report
    finally:
        bar.close()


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
