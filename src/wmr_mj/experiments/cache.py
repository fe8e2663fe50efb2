"""The resume cache of a sweep: one JSON file per finished batch, keyed by what it ran.

A batch's key is a SHA-256 of the package version and the full specification of the runs
(every member scenario, as loaded and perturbed, and the controller), so a changed scenario
file, override, perturbation or controller never reuses an old result. Files are written
atomically (temporary file, rename), so an interrupted sweep leaves only whole entries.
Numbers round-trip exactly: JSON keeps a float's shortest repr, NaN and infinity included.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from ..atomic import write_text


def cache_key(spec: Any) -> str:
    """The key of ``spec`` (any value whose ``repr`` is its full content) and this version."""
    from .. import __version__

    return hashlib.sha256(repr((__version__, spec)).encode("utf-8")).hexdigest()


class Cache:
    """A folder of finished results, ``KEY.json`` each.

    Args:
        folder: where the entries live; created on the first write.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    def _file(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def get(self, key: str) -> Any | None:
        """The stored value of ``key``, or None when there is none (or it cannot be read)."""
        try:
            return json.loads(self._file(key).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

    def put(self, key: str, value: Any) -> None:
        """Store ``value`` (JSON-able; NaN allowed) under ``key``, atomically."""
        write_text(self._file(key), json.dumps(value))

    def __len__(self) -> int:
        return sum(1 for _ in self.folder.glob("*.json")) if self.folder.is_dir() else 0
