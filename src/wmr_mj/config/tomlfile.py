"""Reading a TOML file: the one place every scenario, suites, overlay and grid file is read.

A file that cannot be read, is not UTF-8 text or is not valid TOML is refused with one
:class:`~wmr_mj.errors.InputError` line naming it, whoever asked for it.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from ..errors import InputError


def read_toml(path: str | os.PathLike[str], label: str | None = None) -> dict[str, Any]:
    """The TOML tree of the file ``path``, for a file named ``label`` (default: the path).

    Args:
        path: the file.
        label: how an error names the file (``--params best.toml``, a bundled scenario's
            name); default: the path.

    Raises:
        InputError: one line naming the file, when it cannot be read (missing, a folder,
            unreadable), is not UTF-8 text (binary data) or is not valid TOML.
    """
    label = str(path) if label is None else label
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{label}: cannot read: expected UTF-8 text (a TOML file), got bytes that are not "
            f"(byte {exc.start}: {exc.object[exc.start : exc.start + 1]!r})"
        ) from None
    except OSError as exc:
        raise InputError(f"{label}: cannot read: {exc.strerror or exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{label}: not valid TOML: {exc}") from None
