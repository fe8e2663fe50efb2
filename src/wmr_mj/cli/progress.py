"""A command's progress bar on stderr: late enough that short work logs nothing."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

TTY_DELAY, LOG_DELAY = 2.0, 60.0
"""Seconds of work before a progress bar shows on a terminal, and elsewhere (a CI log)."""
TTY_REFRESH = 0.5
"""Seconds between a terminal bar's redraws (elsewhere: LOG_DELAY)."""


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
