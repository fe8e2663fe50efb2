"""Output paths, checked before anything runs: every one a subcommand will write, defaults too.

Refused, each with one line naming the argument: an empty path, a NUL byte, a trailing
separator, a component longer than the file system allows, a folder or a special file (a
device, a pipe) where a file is expected, a path through a file, a folder that cannot be
written, an output that is an input file (the scenario, the suites file), and two outputs
that are one file. A symbolic link is written through (see :mod:`wmr_mj.atomic`), so it is
checked as the file it points to.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..atomic import TEMP_PREFIX, TEMP_SUFFIX, resolved
from ..errors import InputError

Output = tuple[str, "str | Path | None"]
"""``(label, path)``: the flag for messages (``"--rrd"``, ``"--rrd (default)"``) and the path;
a None path is an output not written."""


def _nearest_existing(path: Path) -> Path:
    """``path`` itself or its closest ancestor that exists."""
    while not os.path.lexists(path) and path != path.parent:
        path = path.parent
    return path


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _check_text(label: str, text: str) -> None:
    """Checks of the text alone, before any file-system call could fail on it."""
    if not text:
        raise InputError(f"{label}: empty path; expected a file path")
    if "\0" in text:
        raise InputError(f"{label} {text!r}: contains a NUL byte; expected a file path")
    limit = _name_max(_nearest_existing(Path(os.path.abspath(text))))
    for part in Path(text).parts:
        size = len(os.fsencode(part))
        if size > limit:
            raise InputError(
                f"{label} {text[:40]}...: a name of {size} bytes; expected at most {limit}"
            )
    if len(os.fsencode(text)) > 3000:
        raise InputError(f"{label} {text[:40]}...: path too long; expected under 3000 bytes")


def _check_writable_folder(label: str, text: str, folder: Path) -> None:
    """``folder`` (absolute, resolved) is or can become a folder this process can write."""
    base = _nearest_existing(folder)
    if not base.is_dir():
        raise InputError(f"{label} {text}: cannot write there ({base} is not a folder)")
    try:  # the only true test of writability (permissions, read-only mounts, quotas)
        fd, probe = tempfile.mkstemp(prefix=TEMP_PREFIX, suffix=TEMP_SUFFIX, dir=base)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{label} {text}: cannot write there ({exc.strerror})") from None


def check_folder(label: str, path: str | Path) -> Path:
    """Check an output folder (``--out``): a folder, or a path where one can be created.

    Returns:
        The folder as given (not resolved).
    """
    text = os.fspath(path)
    _check_text(label, text)
    real = resolved(text)
    if os.path.exists(real) and not real.is_dir():
        raise InputError(f"{label} {text}: is a file; expected a folder")
    _check_writable_folder(label, text, real)
    return Path(text)


def check_bag(label: str, path: str | Path | None, others: Sequence[Output] = ()) -> Output:
    """Check a ROS bag target (``--bag``): ``PATH.mcap``, or a rosbag2 folder ``PATH``.

    A folder is the bag's alone (it is replaced as a whole): none of ``others``, the
    command's other outputs, may lie inside it.

    Returns:
        The ``(label, path)`` for :func:`check_outputs` of a ``.mcap`` file (checked there with
        the other outputs); ``(label, None)`` for a folder (checked here) or no bag.

    Raises:
        InputError: another suffix, the ros extra missing, or a folder that cannot be a bag.
    """
    if path is None:
        return (label, None)
    from ..sim.bag import bag_kind, check_bag_folder, require_ros

    kind = bag_kind(label, path)
    require_ros(label)
    if kind == "mcap":
        return (label, path)
    check_folder(label, path)
    check_bag_folder(label, path)
    folder = resolved(path)
    for other_label, other in others:
        if other is not None and folder in resolved(other).parents:
            raise InputError(
                f"{label} {os.fspath(path)}: would hold the file of {other_label}; "
                "expected a folder of the bag alone"
            )
    return (label, None)


def _check_file(label: str, text: str) -> Path:
    _check_text(label, text)
    if text.endswith(("/", os.sep)) or (os.altsep and text.endswith(os.altsep)):
        raise InputError(f"{label} {text}: ends with a separator; expected a file path")
    real = resolved(text)
    if real.is_dir():
        raise InputError(f"{label} {text}: is a folder; expected a file path")
    if os.path.exists(real) and not stat.S_ISREG(os.stat(real).st_mode):
        raise InputError(f"{label} {text}: is not a regular file; expected a file path")
    _check_writable_folder(label, text, real.parent)
    return real


def _same(a: Path, b: Path) -> bool:
    """One file: the same resolved path, or the same inode (a hard link)."""
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(
    outputs: Sequence[Output], inputs: Iterable[str | Path] = ()
) -> list[Path | None]:
    """Check every output file a command will write, before it runs.

    Args:
        outputs: ``(label, path)`` of each output, defaults included; None paths are skipped.
        inputs: the files the command reads (scenario files, a suites file).

    Returns:
        The paths as given (``Path``), None where none was given, in order.

    Raises:
        InputError: one line naming the label, the path and what is wrong.
    """
    sources = [resolved(p) for p in inputs]
    seen: list[tuple[str, Path]] = []
    out: list[Path | None] = []
    for label, path in outputs:
        if path is None:
            out.append(None)
            continue
        text = os.fspath(path)
        real = _check_file(label, text)
        for src in sources:
            if _same(real, src):
                raise InputError(
                    f"{label} {text}: is the input file {src}; expected a path of its own"
                )
        for other_label, other in seen:
            if _same(real, other):
                raise InputError(
                    f"{label} {text}: is also the file of {other_label}; expected a path of its own"
                )
        seen.append((label, real))
        out.append(Path(text))
    return out
