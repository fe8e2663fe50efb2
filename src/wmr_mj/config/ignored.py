"""Keys a scenario states that its own settings leave unused: accepted, with a warning.

The other plant's table (``[plant.ideal]`` under ``plant.kind = "mujoco"``), tyre parameters
the chosen tyre does not use, and reference keys of another kind; each table says what it
ignores (``MujocoParams.ignored``, ``ReferenceParams.ignored``).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping
from typing import Any

from ..errors import WmrWarning
from .keys import KeyPath


def ignored_keys(raw: Mapping[str, Any], s: Any) -> dict[str, str]:
    """The dotted keys of the TOML tree ``raw`` that the scenario ``s`` leaves unused, with why."""

    def table(*path: str) -> Mapping[str, Any]:
        node: Any = raw
        for part in path:
            node = node.get(part) if isinstance(node, Mapping) else None
        return node if isinstance(node, Mapping) else {}

    out: dict[str, str] = {}
    for kind, sub in table("plant").items():
        if kind != s.plant.kind and isinstance(sub, Mapping):  # the other plant's table
            out.update({f"plant.{kind}.{k}": f"plant.kind = {s.plant.kind!r}" for k in sub})
    chosen = [("reference", s.reference)]
    if s.plant.kind == "mujoco":
        chosen.append(("plant.mujoco", s.plant.mujoco))
    for path, params in chosen:
        unused = params.ignored()
        out.update({f"{path}.{k}": unused[k] for k in table(*path.split(".")) if k in unused})
    return out


def describe_ignored(ignored: Mapping[str, str]) -> str:
    """One line listing ``ignored`` keys, grouped by the setting that leaves them out."""
    by_why: dict[str, list[str]] = {}
    for key, why in ignored.items():
        by_why.setdefault(why, []).append(key)
    groups = [f"{', '.join(keys)} (unused with {why})" for why, keys in by_why.items()]
    return f"ignored key{'s' if len(ignored) > 1 else ''}: " + "; ".join(groups)


def warn_ignored(
    raw: Mapping[str, Any], s: Any, file: str, only: Iterable[str | KeyPath] | None = None
) -> None:
    """Warn (:class:`~wmr_mj.errors.WmrWarning`, one line naming ``file``) of ignored keys.

    Args:
        raw: the TOML tree ``s`` was built from.
        s: the scenario.
        file: the label the line starts with.
        only: warn only of keys these key paths set (themselves or tables they lie in);
            None: of every ignored key.
    """
    ignored = ignored_keys(raw, s)
    if only is not None:
        touched = {KeyPath.parse(k).parts for k in only}

        def set_by_only(key: str) -> bool:
            parts = KeyPath.parse(key).parts
            return any(parts[:n] in touched for n in range(1, len(parts) + 1))

        ignored = {k: why for k, why in ignored.items() if set_by_only(k)}
    if ignored:
        warnings.warn(f"{file}: {describe_ignored(ignored)}", WmrWarning, stacklevel=3)
