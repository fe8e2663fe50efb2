"""Sweep grids: axes of scenario overrides, their product, and its validation before any run.

An axis is ``--grid KEY=V1,V2,...``: a dotted scenario key (as ``--set`` takes) and values
parsed as TOML values (a bare word is a string). A key may index a list of tables, as in
``terrain.patches[0].mu``: the point then overrides the whole list (``terrain.patches``) with
a copy of the scenario's own in which that one field differs, so no other patch changes.
The grid's points are the product of its axes, the first axis varying slowest.
"""

from __future__ import annotations

import copy
import itertools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..config.tomlfile import read_toml
from ..errors import ArgumentError, InputError, WmrError
from ..scenario import Scenario, apply_overrides, load_scenario, parse_set, resolve

_SEGMENT = r"[A-Za-z_][A-Za-z0-9_]*(?:\[[0-9]+\])?"
_KEY = re.compile(rf"^{_SEGMENT}(?:\.{_SEGMENT})*$")
_OPEN, _CLOSE = "[{", "]}"


@dataclass(frozen=True)
class Axis:
    """One axis of a grid: a key (dotted, optionally indexed) and its values in order."""

    key: str
    values: tuple[Any, ...]


def _split_values(text: str) -> list[str]:
    """Split at the commas outside brackets, braces and quoted strings."""
    parts, depth, quote, start = [], 0, "", 0
    i = 0
    while i < len(text):
        ch = text[i]
        if quote:
            if ch == "\\" and quote == '"':
                i += 1
            elif ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in _OPEN:
            depth += 1
        elif ch in _CLOSE:
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
        i += 1
    parts.append(text[start:])
    return [p.strip() for p in parts]


def parse_axis(text: str) -> Axis:
    """Parse one ``--grid KEY=V1,V2,...``.

    Raises:
        InputError: a malformed key, an empty or unparsable value, or a repeated value.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not _KEY.match(key):
        raise ArgumentError(
            "grid",
            "expected KEY=V1,V2,... with a dotted KEY like terrain.mu or terrain.patches[0].mu",
            repr(text),
        )
    values = []
    for i, item in enumerate(_split_values(raw)):
        if not item:
            raise ArgumentError("grid", f"value {i + 1} is empty; expected V1,V2,...", key)
        try:
            values.append(parse_set(f"v={item}")[1])  # the same TOML value rule as --set
        except InputError:
            raise ArgumentError(
                "grid",
                f'value {i + 1}: expected a TOML value (number, true/false, "string", [list], '
                f"{{table}}), got {item!r}",
                key,
            ) from None
    for i, v in enumerate(values):
        if any(_same(v, w) for w in values[:i]):
            raise ArgumentError("grid", f"the value {v!r} is repeated; give each value once", key)
    return Axis(key, tuple(values))


def _same(a: Any, b: Any) -> bool:
    return type(a) is type(b) and a == b


def parse_grid(texts: Sequence[str]) -> tuple[Axis, ...]:
    """Parse every ``--grid``; at least one, each key once."""
    if not texts:
        raise ArgumentError("grid", "expected at least one KEY=V1,V2,...")
    axes = tuple(parse_axis(t) for t in texts)
    keys = [a.key for a in axes]
    for i, k in enumerate(keys):
        if k in keys[:i]:
            raise ArgumentError("grid", "given twice; give each key one grid axis", k)
    return axes


def points(axes: Sequence[Axis]) -> list[dict[str, Any]]:
    """The grid's points, ``{key: value}`` each, the first axis varying slowest."""
    keys = [a.key for a in axes]
    return [
        dict(zip(keys, combo, strict=True))
        for combo in itertools.product(*(a.values for a in axes))
    ]


def describe(point: Mapping[str, Any]) -> str:
    """A point as ``key=value, key=value`` for messages and tables."""
    return ", ".join(f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}" for k, v in point.items())


def _path(key: str) -> list[str | int]:
    out: list[str | int] = []
    for seg in key.split("."):
        name, _, index = seg.partition("[")
        out.append(name)
        if index:
            out.append(int(index[:-1]))
    return out


def _set_indexed(tree: dict[str, Any], key: str, value: Any, file: str) -> str:
    """Set ``key`` (with an index) in the raw ``tree``; return the dotted key of its list."""
    path = _path(key)
    first = next(i for i, p in enumerate(path) if isinstance(p, int))
    node: Any = tree
    for depth, part in enumerate(path[:-1]):
        if isinstance(part, int):
            if not isinstance(node, list):
                raise InputError(f"{file}: {key}: {_dotted(path[:depth])} is not a list")
            if part >= len(node):
                raise InputError(
                    f"{file}: {key}: {_dotted(path[:depth])} has {len(node)} "
                    f"element(s); expected an index below {len(node)}"
                )
            node = node[part]
        else:
            if not isinstance(node, dict) or part not in node:
                raise InputError(
                    f"{file}: {key}: {_dotted(path[: depth + 1])} is not in the "
                    "scenario; an index needs the list to exist"
                )
            node = node[part]
    last = path[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise InputError(f"{file}: {key}: no element {last} to set")
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise InputError(f"{file}: {key}: {_dotted(path[:-1])} is not a table")
    return _dotted(path[:first])


def _dotted(path: Sequence[str | int]) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def point_overrides(
    scenario: str, base: Mapping[str, Any], point: Mapping[str, Any]
) -> dict[str, Any]:
    """The ``load_scenario`` overrides of one point: ``base`` (``--set``), then the point's.

    Indexed keys become an override of their whole list, copied from the scenario's file
    with ``base`` applied, so ``load_scenario`` sees only plain dotted keys.
    """
    out = dict(base)
    if not any("[" in k for k in point):
        out.update(point)
        return out
    path, label = resolve(scenario)
    tree = read_toml(path, label)
    apply_overrides(tree, base, label)
    lists: list[str] = []
    for key, value in point.items():
        if "[" in key:
            lists.append(_set_indexed(tree, key, copy.deepcopy(value), label))
        else:
            apply_overrides(tree, {key: value}, label)
            out[key] = value
    for key in lists:
        node: Any = tree
        for part in key.split("."):
            node = node[part]
        out[key] = copy.deepcopy(node)
    return out


def validate(
    scenario: str, base: Mapping[str, Any], grid: Sequence[Mapping[str, Any]]
) -> list[Scenario]:
    """Load every point of ``grid``: the loaded scenarios, or one error naming the point.

    Raises:
        InputError: ``grid point KEY=V, ...: <the loader's message>`` for the first bad point.
    """
    read_toml(*resolve(scenario))  # a file that is not TOML is no point's fault
    out = []
    for point in grid:
        try:
            out.append(load_scenario(scenario, point_overrides(scenario, base, point)))
        except WmrError as exc:  # a range check's ParamError too
            raise ArgumentError("grid", str(exc), f"point {describe(point)}") from None
    return out
