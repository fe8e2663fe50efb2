"""Search spaces of ``wmr-mj tune``: ``KEY=SPEC`` items parsed, expanded and checked.

A SPEC is ``LOW:HIGH`` (uniform), ``log:LOW:HIGH`` (log-uniform), ``int:LOW:HIGH`` (integers,
both ends included) or ``A,B,C`` (choices, each a TOML value; a bare word is a string, as
with ``--set``). KEY is any key path ``--set`` takes (list items included:
``terrain.patches[0].mu``); a lone name is a parameter of the controller being tuned (``k1``
is ``controller.paper.k1`` when tuning ``paper``).
Without ``--space`` a controller's own declared space is used: the ``TUNABLE`` mapping beside
its parameter dataclass (:attr:`wmr_mj.control.ControllerSpec.tunable`).

Every bound is loaded into every training scenario before anything runs
(:func:`check_space`), so a bound the scenario checks refuse is bad input, not a failed trial.
The parameters as loaded, when they are one point of the space (:func:`loaded_point`), are a
study's trial 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..config.keys import KeyPath, parse_value
from ..errors import InputError

if TYPE_CHECKING:
    from ..scenario import Scenario

KINDS = ("float", "log", "int", "choice")
"""What a dimension can be."""


@dataclass(frozen=True)
class Dimension:
    """One tuned key and the values it may take.

    Attributes:
        key: the full dotted key (``controller.paper.k1``).
        spec: the SPEC text as given (or as declared), for the study JSON.
        kind: one of :data:`KINDS`.
        low, high: the bounds (float and log: floats; int: integers); None for choices.
        choices: the allowed values of a choice dimension (else empty).
    """

    key: str
    spec: str
    kind: str
    low: float | int | None = None
    high: float | int | None = None
    choices: tuple[Any, ...] = ()

    def values_to_check(self) -> list[Any]:
        """The values that must load: both bounds, or every choice."""
        return list(self.choices) if self.kind == "choice" else [self.low, self.high]

    def distribution(self) -> Any:
        """The Optuna distribution of this dimension."""
        from optuna.distributions import (
            CategoricalDistribution,
            FloatDistribution,
            IntDistribution,
        )

        if self.kind == "choice":
            return CategoricalDistribution(self.choices)
        if self.kind == "int":
            return IntDistribution(int(self.low), int(self.high))  # type: ignore[arg-type]
        return FloatDistribution(float(self.low), float(self.high), log=self.kind == "log")  # type: ignore[arg-type]


def _number(text: str, where: str, integer: bool = False) -> float | int:
    value = parse_value(text, where)
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if ok and integer:
        ok = isinstance(value, int)
    if not ok or not math.isfinite(value):
        what = "an integer" if integer else "a finite number"
        raise InputError(f"{where}: expected {what}, got {text.strip()!r}")
    return value


def parse_spec(key: str, spec: str, where: str = "--space") -> Dimension:
    """One dimension from its key and SPEC (see the module docstring).

    Raises:
        InputError: the SPEC is malformed (one line naming ``where``, the key and the SPEC).
    """
    at = f"{where} {key}={spec}"
    parts = spec.split(":")
    if "," in spec and len(parts) == 1:
        choices = tuple(parse_value(p, at) for p in spec.split(","))
        for c in choices:
            if isinstance(c, float) and not math.isfinite(c):
                raise InputError(f"{at}: expected finite choices, got {c!r}")
            if not isinstance(c, bool | int | float | str):
                raise InputError(f"{at}: expected choices that are numbers, true/false or strings")
        if len(set(map(repr, choices))) != len(choices):
            raise InputError(f"{at}: expected distinct choices")
        return Dimension(key, spec, "choice", choices=choices)
    kind = "float"
    if len(parts) == 3 and parts[0] in ("log", "int"):
        kind, parts = parts[0], parts[1:]
    if len(parts) != 2:
        raise InputError(f"{at}: expected LOW:HIGH, log:LOW:HIGH, int:LOW:HIGH or choices A,B,C")
    low = _number(parts[0], at, kind == "int")
    high = _number(parts[1], at, kind == "int")
    if not low < high:
        raise InputError(f"{at}: expected LOW < HIGH, got {low!r} and {high!r}")
    if kind == "log" and low <= 0:
        raise InputError(f"{at}: a log range expected LOW > 0, got {low!r}")
    if kind == "float":
        low, high = float(low), float(high)
    return Dimension(key, spec, kind, low, high)


def full_key(key: str, controller: str, fields: Sequence[str], where: str = "--space") -> str:
    """The dotted key a ``--space`` KEY means (a bare name is the controller's parameter).

    Raises:
        InputError: a bare name that is not a parameter of ``controller``, or a key in another
            controller's table (it would not change the controller being tuned).
    """
    path = KeyPath.parse(key, where)
    parts = path.parts
    if len(parts) == 1:
        if key not in fields:
            raise InputError(
                f"{where} {key}: not a parameter of {controller}; expected one of: "
                f"{', '.join(fields)} (or a dotted key like terrain.mu)"
            )
        return f"controller.{controller}.{key}"
    if parts[0] == "controller" and parts[1] not in (controller, "kind"):
        raise InputError(
            f"{where} {key}: a parameter of {parts[1]}, not of the controller tuned "
            f"({controller}); expected controller.{controller}.KEY"
        )
    if parts[:2] == ("controller", "kind"):
        raise InputError(f"{where} {key}: the controller is --controller, not a tuned key")
    return str(path)


def parse_space(
    items: Sequence[str] | Mapping[str, str] | None, controller: str
) -> list[Dimension]:
    """The search space from ``--space KEY=SPEC`` items, or the controller's declared one.

    Args:
        items: ``["k1=log:1:50", ...]`` or ``{"k1": "log:1:50"}``; None or empty: the
            controller's ``tunable`` mapping.
        controller: the registered controller being tuned.

    Raises:
        InputError: a malformed item or SPEC, a key given twice, an unknown parameter, or a
            controller that declares no tunable parameters and no ``--space``.
    """
    import dataclasses

    from ..control import registry

    spec = registry.get(controller)
    fields = [f.name for f in dataclasses.fields(spec.params_cls)]
    where = "--space"
    if not items:
        items = dict(spec.tunable)
        where = f"{controller}'s declared space"
        if not items:
            raise InputError(
                f"--space: {controller} declares no tunable parameters; expected --space KEY=SPEC"
            )
    pairs: list[tuple[str, str]] = []
    if isinstance(items, Mapping):
        pairs = [(str(k), str(v)) for k, v in items.items()]
    else:
        for item in items:
            key, sep, text = item.partition("=")
            if not sep or not key.strip() or not text.strip():
                raise InputError(f"--space {item!r}: expected KEY=SPEC like k1=log:1:50")
            pairs.append((key.strip(), text.strip()))
    dims: list[Dimension] = []
    for key, text in pairs:
        dotted = full_key(key, controller, fields, where)
        if any(d.key == dotted for d in dims):
            raise InputError(f"{where} {key}: given twice")
        dims.append(parse_spec(dotted, text, where))
    return dims


def check_space(
    dims: Sequence[Dimension], refs: Sequence[str], overrides: Mapping[str, Any]
) -> None:
    """Load every bound (or choice) of every dimension into every training scenario.

    Args:
        dims: the space.
        refs: the training scenarios (paths or bundled names).
        overrides: the command's other overrides (``--params``, ``--set``), applied first.

    Raises:
        InputError: a value the scenario checks refuse, naming the dimension and the bound.
    """
    from ..scenario import load_scenario

    for d in dims:
        for value in d.values_to_check():
            for ref in refs:
                try:
                    load_scenario(ref, {**overrides, d.key: value})
                except InputError as exc:
                    raise InputError(
                        f"--space {d.key}={d.spec}: {value!r} refused: {exc}"
                    ) from None


def _loaded(scenario: Scenario, key: str) -> Any:
    """The value a key has in a loaded scenario (None if it cannot be read back)."""
    try:
        return KeyPath.parse(key).get(scenario.tables())
    except InputError:
        return None


def loaded_point(scenarios: Sequence[Scenario], dims: Sequence[Dimension]) -> dict[str, Any]:
    """The parameters as loaded, if they are one point of the space in every scenario.

    Returns:
        ``{key: value}``; empty when a value differs between the scenarios, cannot be read
        back, or lies outside its dimension.
    """
    point: dict[str, Any] = {}
    for d in dims:
        values = {repr(_loaded(s, d.key)) for s in scenarios}
        value = _loaded(scenarios[0], d.key)
        if len(values) != 1 or value is None:
            return {}
        if d.kind == "choice":
            if value not in d.choices:
                return {}
        elif (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not d.low <= value <= d.high  # type: ignore[operator]
            or (d.kind == "int" and value != int(value))
        ):
            return {}
        point[d.key] = int(value) if d.kind == "int" else value
    return point
