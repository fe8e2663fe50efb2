"""Atomic output files: write to a temporary file beside the target, rename into place.

A failed or interrupted write never leaves a truncated file and never destroys an older one.
Temporary names are short (``.wmr-XXXXXXXX.tmp``) whatever the target's name, so any target
name the file system accepts can be written. A target that is a symbolic link is written
through: the file it points to is replaced, the link stays.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import OutputError

TEMP_PREFIX, TEMP_SUFFIX = ".wmr-", ".tmp"
"""Every temporary file this package creates is named ``TEMP_PREFIX + 8 chars + TEMP_SUFFIX``."""

_live: set[Path] = set()
"""Temporary files not yet renamed or removed, for :func:`remove_temporaries` on a signal."""


def _umask() -> int:
    """The process's file-creation mask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def resolved(target: str | Path) -> Path:
    """The file a write to ``target`` replaces: symbolic links followed, made absolute."""
    return Path(os.path.realpath(target))


def remove_temporaries() -> None:
    """Delete every temporary file still open here (called when a signal ends the process)."""
    for tmp in list(_live):
        with contextlib.suppress(OSError):
            tmp.unlink()
        _live.discard(tmp)


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success rename it to ``target``, else delete it.

    The temporary file sits in the folder of the file ``target`` resolves to (so the rename
    is atomic and a symbolic link is written through) and starts empty.

    Raises:
        OutputError: the folder cannot be created or the file cannot be written (a full
            disk, a read-only file system), naming ``target``.
    """
    final = resolved(target)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=TEMP_PREFIX, suffix=TEMP_SUFFIX, dir=final.parent)
    except OSError as exc:
        raise OutputError(f"{target}: cannot write there ({exc.strerror or exc})") from None
    tmp = Path(tmp_name)
    _live.add(tmp)
    try:
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would survive the rename
        yield tmp
        os.replace(tmp, final)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(f"{target}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    finally:
        _live.discard(tmp)


def write_text(target: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
