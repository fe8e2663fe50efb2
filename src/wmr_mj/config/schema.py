"""TOML trees onto frozen dataclasses and back: types checked field by field.

Every number that enters through a ``float`` field must be finite; the few keys where
infinity means something are listed in :data:`INFINITE_ALLOWED`. Errors are
:class:`~wmr_mj.errors.InputError` with one line naming the file, the dotted key and what was
expected.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Mapping
from typing import Any

from ..errors import InputError, ParamError

INFINITE_ALLOWED = frozenset({"eval_window[1]"})
"""Dotted keys whose value may be ``inf`` (the evaluation window's end: the run's end)."""

MAX_MAGNITUDE = 1e12
"""Largest magnitude of a number in a scenario (SI units; the seed excepted). Nothing this
robot does comes near it (a test drives the ideal plant to blow-up with a 1e12 N m limit),
and far beyond it the products the physics takes overflow (a radius of 1e154 m does)."""

UNBOUNDED = frozenset({"seed"})
"""Dotted keys whose integer may exceed :data:`MAX_MAGNITUDE`."""


def plain(value: Any) -> Any:
    """A Python value in the shape TOML would give, copied.

    Tuples become lists, mappings dicts, a parameter dataclass the table
    :func:`to_dataclass` builds it from (its fields that are set: None is no key).
    """
    if isinstance(value, tuple | list):
        return [plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = [f.name for f in dataclasses.fields(value) if f.init]
        return {k: plain(getattr(value, k)) for k in fields if getattr(value, k) is not None}
    return value


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    # Resolving the string annotations costs more than the rest of a load; classes do not
    # change once defined.
    return typing.get_type_hints(cls)


_TYPE_NAMES = {bool: "true or false", str: "a string"}


def check_number(value: float | int, key: str, file: str) -> None:
    """Refuse a non-finite number (unless :data:`INFINITE_ALLOWED`) or one too large."""
    if isinstance(value, float) and not math.isfinite(value):
        if key not in INFINITE_ALLOWED:
            raise InputError(f"{file}: {key}: expected a finite number, got {value!r}")
    elif abs(value) > MAX_MAGNITUDE and key not in UNBOUNDED:
        raise InputError(
            f"{file}: {key}: expected a number of magnitude <= {MAX_MAGNITUDE:g}, got {value!r}"
        )


def convert(value: Any, hint: Any, key: str, file: str) -> Any:
    """Check ``value`` against the type ``hint``; convert lists to tuples, ints to floats.

    Args:
        value: the TOML value.
        hint: the field's type (``float``, ``int``, ``bool``, ``str``, tuples, unions with
            None, a dataclass, ``Any``).
        key: the dotted key, for messages.
        file: the scenario's file, for messages.
    """
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        errors = []
        for option in options:
            try:
                return convert(value, option, key, file)
            except InputError as exc:
                errors.append(exc)
        raise errors[0]
    if hint is Any:
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{file}: {key}: expected a number, got {value!r}")
        check_number(value, key, file)  # an int beyond float range fails here, not below
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{file}: {key}: expected an integer, got {value!r}")
        check_number(value, key, file)
        return value
    if hint in (bool, str):
        if not isinstance(value, hint):
            raise InputError(f"{file}: {key}: expected {_TYPE_NAMES[hint]}, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise InputError(f"{file}: {key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(convert(v, args[0], f"{key}[{i}]", file) for i, v in enumerate(value))
        if len(value) != len(args):
            raise InputError(
                f"{file}: {key}: expected a list of {len(args)} items, got {list(value)!r}"
            )
        return tuple(
            convert(v, a, f"{key}[{i}]", file)
            for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if dataclasses.is_dataclass(hint):
        return to_dataclass(hint, value, key, file)  # type: ignore[arg-type]
    raise TypeError(f"unsupported parameter type {hint!r} at {key}")


def to_dataclass(cls: type, table: Any, where: str, file: str) -> Any:
    """Build the frozen dataclass ``cls`` from a TOML table, validating every key.

    Args:
        cls: a dataclass whose fields all have defaults.
        table: the TOML table (a dict); ``None`` gives the defaults.
        where: the dotted key of the table, for messages (``""`` at the top).
        file: the scenario's file, for messages.
    """
    if table is None:
        table = {}
    prefix = f"{where}." if where else ""
    if not isinstance(table, Mapping):
        raise InputError(f"{file}: {where}: expected a table, got {table!r}")
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in table if k not in fields]
    if unknown:
        raise InputError(
            f"{file}: {prefix}{unknown[0]}: unknown key; expected one of: {', '.join(fields)}"
        )
    kwargs = {k: convert(v, hints[k], prefix + k, file) for k, v in table.items()}
    try:
        return cls(**kwargs)
    except ParamError as exc:
        raise InputError(
            f"{file}: {prefix}{exc.key}: expected {exc.expected}, got {exc.got!r}"
        ) from None
