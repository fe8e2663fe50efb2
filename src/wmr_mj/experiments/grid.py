"""Sweep grids: axes of scenario overrides, their product, and its validation before any run.

An axis is ``--grid KEY=V1,V2,...``: a key path as ``--set`` takes (list items included:
``terrain.patches[0].mu`` changes that one patch's friction, no other) and values parsed as
TOML values (a bare word is a string). The grid's points are the product of its axes, the
first axis varying slowest; a point's overrides apply after the command's ``--set``.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..config.keys import KeyPath, merge, parse_value
from ..config.tomlfile import read_toml
from ..errors import ArgumentError, InputError, WmrError
from ..scenario import Scenario, load_scenario, resolve

_OPEN, _CLOSE = "[{", "]}"


@dataclass(frozen=True)
class Axis:
    """One axis of a grid: a key path (its text) and its values in order."""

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
    try:
        path = KeyPath.parse(key.strip())
    except InputError:
        path = None
    if not sep or path is None:
        raise ArgumentError(
            "grid",
            "expected KEY=V1,V2,... with a dotted KEY like terrain.mu or terrain.patches[0].mu",
            repr(text),
        )
    key = str(path)
    values = []
    for i, item in enumerate(_split_values(raw)):
        if not item:
            raise ArgumentError("grid", f"value {i + 1} is empty; expected V1,V2,...", key)
        try:
            values.append(parse_value(item, key))  # the same TOML value rule as --set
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
            out.append(load_scenario(scenario, merge(base, point)))
        except WmrError as exc:  # a range check's ParamError too
            raise ArgumentError("grid", str(exc), f"point {describe(point)}") from None
    return out
