"""Key paths: the one syntax naming a value in a scenario's tables, and overrides by it.

A key path is table names joined by dots, any of them followed by list indices:
``terrain.mu``, ``controller.paper.k1``, ``terrain.patches[0].mu``, ``eval_window[1]``.
``--set``, ``--params``, ``--grid``, ``--space``, ensembles, families and
``load_scenario(overrides=...)`` all parse, read and write keys through :class:`KeyPath`, so
a key that works in one works in all. An index names an item of a list that exists (in the
file, or as the default when the file has none); setting it changes that item alone.
"""

from __future__ import annotations

import copy
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from .schema import plain

Part = str | int
"""One step of a key path: a table's key (``str``) or a list index (``int``)."""

Overrides = Mapping[str, Any] | Mapping["KeyPath", Any] | Mapping["str | KeyPath", Any]
"""Key paths (their text or parsed) to values."""

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[(?:0|[1-9][0-9]*)\])*)")
_INDEX = re.compile(r"\[([0-9]+)\]")
_BARE = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")
EXAMPLE = "a dotted key like terrain.mu or terrain.patches[0].mu"
"""What a key looks like, for messages."""


def _at(where: str, key: object) -> str:
    return f"{where}: {key}" if where else str(key)


@dataclass(frozen=True)
class KeyPath:
    """A parsed dotted key: names of tables and indices of lists, from the top down.

    Attributes:
        parts: the steps, a name first (``("terrain", "patches", 0, "mu")``).
    """

    parts: tuple[Part, ...]

    def __post_init__(self) -> None:
        ok = bool(self.parts) and isinstance(self.parts[0], str)
        for p in self.parts:
            if isinstance(p, bool) or not isinstance(p, str | int):
                ok = False
            elif isinstance(p, str):
                ok = ok and _NAME.fullmatch(p) is not None
            else:
                ok = ok and p >= 0
        if not ok:
            raise ValueError(
                f"KeyPath: expected a name, then names and indices, got {self.parts!r}"
            )

    @classmethod
    def parse(cls, text: str | KeyPath, where: str = "") -> KeyPath:
        """The key path a text names (a :class:`KeyPath` is returned as it is).

        Args:
            text: ``name(.name)*`` where each name may carry indices ``[N]``, N >= 0 without
                leading zeros.
            where: what gave the key (a file, ``--set``), for the message.

        Raises:
            InputError: ``WHERE: 'TEXT': expected a dotted key like ...``.
        """
        if isinstance(text, KeyPath):
            return text
        parts: list[Part] = []
        for segment in text.split(".") if isinstance(text, str) else [None]:
            m = _SEGMENT.fullmatch(segment) if segment is not None else None
            if m is None:
                given = f"{where} {text!r}" if where else repr(text)
                raise InputError(f"{given}: expected {EXAMPLE}")
            parts.append(m.group(1))
            parts.extend(int(i) for i in _INDEX.findall(m.group(2)))
        return cls(tuple(parts))

    def __str__(self) -> str:
        return _text(self.parts)

    def __len__(self) -> int:
        return len(self.parts)

    @property
    def indexed(self) -> bool:
        """Whether the key names an item of a list somewhere along it."""
        return any(isinstance(p, int) for p in self.parts)

    def startswith(self, other: KeyPath) -> bool:
        """Whether ``other`` is this key or a table or list this key lies in."""
        return self.parts[: len(other.parts)] == other.parts

    def get(self, tree: Any, where: str = "") -> Any:
        """The value the key names in a TOML tree (nested dicts and lists).

        Raises:
            InputError: a step that is missing, out of range or of the wrong kind, naming
                ``where``, the key and what was expected.
        """
        node = tree
        for depth in range(len(self.parts)):
            child = self._child(node, depth, where)
            if child is None:
                raise InputError(
                    f"{_at(where, self)}: {_text(self.parts[: depth + 1])} is not set; expected "
                    f"one of: {', '.join(node) or '(none)'}"
                )
            node = child
        return node

    def set(
        self,
        tree: dict[str, Any],
        value: Any,
        where: str = "",
        defaults: Callable[[], Any] | None = None,
    ) -> None:
        """Set the key in a TOML tree, in place, creating the tables it needs.

        Args:
            tree: the tree (nested dicts and lists), changed in place.
            value: the new value (stored as given: pass it through :func:`plain` first).
            where: what the tree came from, for messages.
            defaults: gives a tree of default values; a list the key indexes into that
                ``tree`` lacks is copied from it (None: such a key is an error).

        Raises:
            InputError: a list index out of range or into something that is not a list, a
                name into a value, or an index into a list that is not there.
        """
        node: Any = tree
        for depth in range(len(self.parts) - 1):
            child = self._child(node, depth, where)
            if child is None:  # a missing table is made; a missing list is a default's
                if isinstance(self.parts[depth + 1], int):
                    child = self._default_list(depth, where, defaults)
                else:
                    child = {}
                node[self.parts[depth]] = child
            node = child
        self._child(node, len(self.parts) - 1, where)  # checks the last step's kind
        node[self.parts[-1]] = value

    def _child(self, node: Any, depth: int, where: str) -> Any:
        """The step ``depth`` from ``node`` (None: a name not set there), checked."""
        part = self.parts[depth]
        above = _text(self.parts[:depth])
        if isinstance(part, str):
            if not isinstance(node, dict):
                if isinstance(node, list):
                    raise InputError(
                        f"{_at(where, self)}: {above} is a list, not a table; expected "
                        f"{above}[N].{part}"
                    )
                raise InputError(f"{_at(where, self)}: {above} is a value, not a table")
            return node.get(part)
        if not isinstance(node, list):
            kind = "a table" if isinstance(node, dict) else "a value"
            raise InputError(
                f"{_at(where, self)}: {above} is not a list ({kind}); [N] indexes a list"
            )
        if not node:
            raise InputError(f"{_at(where, self)}: {above} is empty; [{part}] indexes no element")
        if part >= len(node):
            raise InputError(
                f"{_at(where, self)}: {above} has {len(node)} element(s); expected an index "
                f"below {len(node)}"
            )
        return node[part]

    def _default_list(
        self, depth: int, where: str, defaults: Callable[[], Any] | None
    ) -> list[Any]:
        head = KeyPath(self.parts[: depth + 1])
        value = None
        if defaults is not None:
            try:
                value = head.get(defaults())
            except InputError:
                value = None
        if not isinstance(value, list):
            raise InputError(
                f"{_at(where, self)}: {head} is not set and has no default list; an index "
                "needs the list to exist"
            )
        return copy.deepcopy(value)


def _text(parts: Iterable[Part]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def parse_value(text: str, where: str) -> Any:
    """A TOML value (``0.3``, ``true``, ``"line"``, ``[0, 2]``, ``{mu = 0.1}``) from text.

    A bare word of letters, digits, ``_`` and ``-`` is a string.

    Raises:
        InputError: ``WHERE: expected a TOML value (...), got 'TEXT'``.
    """
    text = text.strip()
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if _BARE.fullmatch(text):
            return text
        raise InputError(
            f'{where}: expected a TOML value (number, true/false, "string", [list], '
            f"{{table}}), got {text!r}"
        ) from None


def parse_set(text: str, where: str = "--set") -> tuple[str, Any]:
    """One ``KEY=VALUE``: the key path's text and the TOML value (see :func:`parse_value`).

    Raises:
        InputError: no ``=``, a malformed key or value, naming ``where`` and the item.
    """
    key, sep, raw = text.partition("=")
    if not sep:
        raise InputError(f"{where} {text!r}: expected KEY=VALUE with {EXAMPLE}")
    path = KeyPath.parse(key.strip(), where)
    return str(path), parse_value(raw, f"{where} {path}")


def apply_overrides(
    tree: dict[str, Any],
    overrides: Overrides,
    file: str,
    defaults: Callable[[], Any] | None = None,
) -> None:
    """Set each key of ``overrides``, in order, in the TOML tree ``tree`` (in place).

    Args:
        tree: the raw tree of a scenario file (or a scenario's tables).
        overrides: key paths (text or :class:`KeyPath`) to Python values (tuples and
            dataclasses are taken as TOML would give them, see :func:`plain`).
        file: the tree's file, for messages.
        defaults: the default tree an index into a missing list reads from (see
            :meth:`KeyPath.set`).

    Raises:
        InputError: a malformed key, or one the tree cannot take (see :meth:`KeyPath.set`).
    """
    for key, value in overrides.items():
        if not isinstance(key, str | KeyPath):
            raise InputError(f"{file}: override {key!r}: expected {EXAMPLE}")
        KeyPath.parse(key, f"{file}: override").set(tree, plain(value), file, defaults)


def merge(*sources: Mapping[str, Any]) -> dict[str, Any]:
    """Overrides of several sources as one mapping; later sources win and apply later.

    A key given again moves to the end, after the keys it must follow.
    """
    out: dict[str, Any] = {}
    for source in sources:
        for key, value in source.items():
            out.pop(key, None)
            out[key] = value
    return out


def flatten(table: Mapping[str, Any], where: str) -> dict[str, Any]:
    """A TOML overlay as key paths to values: tables flattened, arrays kept whole.

    A quoted TOML key is read as a key path, so ``"terrain.patches[0].mu" = 0.1`` names an
    item of a list.

    Raises:
        InputError: a key that is no key path, naming ``where``.
    """
    out: dict[str, Any] = {}

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for key, value in node.items():
            dotted = f"{prefix}{key}"
            if isinstance(value, Mapping) and value:
                walk(value, f"{dotted}.")
            else:
                out[str(KeyPath.parse(dotted, where))] = value

    walk(table, "")
    return out


def toml_key(key: str | KeyPath) -> str:
    """The key as a TOML key: dotted as it is, or quoted whole when it has indices."""
    path = KeyPath.parse(key)
    return f'"{path}"' if path.indexed else str(path)
