"""The console script's entry point: signals are handled from its first instant.

Only the ``wmr-mj`` script imports this module, so setting signal handlers at import is
safe here (a library import must not). Until the command's own handlers take over (in
:func:`wmr_mj.cli.common.run_guarded`) nothing has been written, so a signal just ends the
process with 130 or 143 and one line, instead of a traceback from inside an import.
"""

from __future__ import annotations

import os
import signal


def _early(signum: int, frame: object) -> None:
    word = b"interrupted" if signum == signal.SIGINT else b"terminated"
    os.write(2, b"wmr-mj: " + word + b"\n")
    os._exit(128 + signum)


for _sig in (signal.SIGINT, signal.SIGTERM):
    # A signal the parent ignores stays ignored (a background job of a script, nohup).
    if signal.getsignal(_sig) is not signal.SIG_IGN:
        signal.signal(_sig, _early)


def main() -> int:
    """Run ``wmr-mj`` with the process's arguments; returns the exit code."""
    from .main import main as run

    return run()
