"""The project's exceptions: one base class; every error raised on purpose derives from it.

Each is picklable with its attributes, so an error raised in a worker process reaches the
parent intact (``concurrent.futures`` pickles exceptions).
"""

from __future__ import annotations

TYPE_CHECKING = False  # typing is not imported before the command's signal handlers
if TYPE_CHECKING:
    from typing import Any


class WmrError(Exception):
    """Base class of every error this package raises on purpose.

    The CLI prints its message as one line and exits with :attr:`exit_code`.
    """

    exit_code = 2


class InputError(WmrError):
    """Bad user input: a scenario file, a ``--set`` override, a name, an output path.

    The message is one line naming the file or argument, the key and what was expected; the
    CLI prints it and exits with code 2.
    """


class ArgumentError(InputError):
    """A bad argument of a library function, named by its parameter (``workers``, ``chunk``).

    The CLI names its option instead (``--workers``: the parameter's name with ``--`` before
    it and ``-`` for ``_``).

    Args:
        param: the parameter's name.
        detail: what was wrong, e.g. ``"expected an integer >= 1, got 0"``.
        given: the value, where the message names it before ``detail``
            (``scheduler tcp://x:1: cannot reach ...``).
    """

    def __init__(self, param: str, detail: str, given: str | None = None) -> None:
        self.param = param
        self.detail = detail
        self.given = given
        super().__init__(f"{param}{'' if given is None else ' ' + given}: {detail}")

    def flag(self) -> str:
        """The message with the command's option for the parameter: ``--workers: ...``."""
        given = "" if self.given is None else f" {self.given}"
        return f"--{self.param.replace('_', '-')}{given}: {self.detail}"

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.param, self.detail, self.given))


class WmrWarning(UserWarning):
    """Input this package accepts but thinks a mistake (a key the chosen settings ignore).

    The CLI prints it as one line ``wmr-mj: warning: ...``.
    """


class OutputError(WmrError):
    """An output that cannot be written (a full disk, a read-only folder); exit code 2."""


class ParamError(WmrError, ValueError):
    """A parameter value outside its valid range, raised by a parameter dataclass.

    The scenario loader catches it and prefixes the file and the table the key lives in.

    Args:
        key: the parameter's name inside its table, e.g. ``"k1"``.
        expected: what a valid value looks like, e.g. ``"a number > 0"``.
        got: the value that was given.
    """

    def __init__(self, key: str, expected: str, got: object) -> None:
        self.key = key
        self.expected = expected
        self.got = got
        super().__init__(f"{key}: expected {expected}, got {got!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        # The default rebuilds from self.args (the one message), which this __init__ refuses.
        return (type(self), (self.key, self.expected, self.got))


def require(ok: bool, key: str, expected: str, got: object) -> None:
    """Raise :class:`ParamError` unless ``ok``; for ``__post_init__`` range checks."""
    if not ok:
        raise ParamError(key, expected, got)
