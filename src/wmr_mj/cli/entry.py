"""The console script's entry point: signals are handled from its first instant.

Only the ``wmr-mj`` script imports this module, so setting signal handlers at import is
safe here (a library import must not). Until the command's own handlers take over (in
:func:`wmr_mj.cli.guard.run_guarded`) nothing has been written, so a signal just ends the
process with 130 or 143 and one line, instead of a traceback from inside an import.
"""

from __future__ import annotations

# The C module under ``signal``: ``signal`` itself imports ``enum`` first, 10 to 20 ms of
# Python in which a Ctrl-C would still be a KeyboardInterrupt traceback.
import _signal
import os


def _early(signum: int, frame: object) -> None:
    word = b"interrupted" if signum == _signal.SIGINT else b"terminated"
    os.write(2, b"wmr-mj: " + word + b"\n")
    os._exit(128 + signum)


for _sig in (_signal.SIGINT, _signal.SIGTERM):
    # A signal the parent ignores stays ignored (a background job of a script, nohup).
    if _signal.getsignal(_sig) != _signal.SIG_IGN:
        _signal.signal(_sig, _early)


def main() -> int:
    """Run ``wmr-mj`` with the process's arguments; returns the exit code."""
    from .main import main as run

    return run()
