"""Distributions over one scenario key, as a family file writes them.

A value in a family's ``[vary]`` table (or a field of its patch generator) is one of:

* ``{ uniform = [LO, HI] }``: a float, uniform on ``[LO, HI)``;
* ``{ log_uniform = [LO, HI] }``: a float whose logarithm is uniform (``0 < LO``);
* ``{ int = [LO, HI] }``: an integer, every one of ``LO..HI`` (both ends) equally likely;
* ``{ choice = [A, B, ...] }``: one of the TOML values, each equally likely;
* any other TOML value: that value, always (a constant).

Each key takes exactly one call of a :class:`numpy.random.Generator`, a constant's included
(its draw is discarded), so a family's draws depend on its seed and the order of its keys
alone, and fixing one key leaves every other key's draws as they were.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError

KINDS = ("uniform", "log_uniform", "int", "choice")
"""The distribution kinds a family file may name."""


@dataclass(frozen=True)
class Distribution:
    """One key's distribution.

    Attributes:
        kind: one of :data:`KINDS`, or ``"constant"``.
        args: ``(LO, HI)`` for the ranges, the choices for ``choice``, ``(value,)`` for a
            constant.
    """

    kind: str
    args: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One value (a Python float, int or TOML value; never a numpy scalar)."""
        if self.kind == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.kind == "log_uniform":
            lo, hi = math.log(self.args[0]), math.log(self.args[1])
            return float(math.exp(rng.uniform(lo, hi)))
        if self.kind == "int":
            return int(rng.integers(self.args[0], self.args[1], endpoint=True))
        if self.kind == "choice":
            return self.args[int(rng.integers(0, len(self.args)))]
        rng.random()  # a constant takes its call too: the other keys' draws stay put
        return self.args[0]

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is one this distribution can draw."""
        if self.kind in ("uniform", "log_uniform"):
            return isinstance(value, float) and self.args[0] <= value <= self.args[1]
        if self.kind == "int":
            return isinstance(value, int) and self.args[0] <= value <= self.args[1]
        return any(value == a for a in self.args)

    def describe(self) -> str:
        """Short text for reports: ``uniform 1.2..2.2``, ``one of fiala, mf``, ``0.5``."""
        if self.kind in ("uniform", "log_uniform", "int"):
            return f"{self.kind} {self.args[0]:g}..{self.args[1]:g}"
        if self.kind == "choice":
            return "one of " + ", ".join(_text(a) for a in self.args)
        return _text(self.args[0])

    @property
    def varies(self) -> bool:
        """False for a constant (or a choice of one)."""
        return self.kind != "constant" and not (self.kind == "choice" and len(self.args) == 1)


def _text(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def parse(spec: Any, where: str) -> Distribution:
    """A distribution from its TOML value, checked.

    Args:
        spec: the TOML value (a one-key table naming a kind, or a constant).
        where: ``FILE: KEY`` for messages.

    Raises:
        InputError: an unknown kind, or arguments of the wrong shape, naming ``where``.
    """
    if not (isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in KINDS):
        if isinstance(spec, dict) and any(k in KINDS for k in spec):
            raise InputError(
                f"{where}: expected one distribution ({', '.join(KINDS)}) in the table, got "
                f"{sorted(spec)}"
            )
        return Distribution("constant", (spec,))
    kind, args = next(iter(spec.items()))
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise InputError(f"{where}: choice: expected a non-empty list of values, got {args!r}")
        return Distribution(kind, tuple(args))
    if not (isinstance(args, list) and len(args) == 2 and all(_number(a) for a in args)):
        raise InputError(f"{where}: {kind}: expected [LO, HI] (two numbers), got {args!r}")
    lo, hi = args
    if kind == "int":
        if not all(isinstance(a, int) for a in args) or lo > hi:
            raise InputError(f"{where}: int: expected [LO, HI], integers, LO <= HI, got {args}")
        return Distribution(kind, (lo, hi))
    if not lo < hi:
        raise InputError(f"{where}: {kind}: expected LO < HI, got {args}")
    if kind == "log_uniform" and lo <= 0:
        raise InputError(f"{where}: log_uniform: expected 0 < LO, got {args}")
    return Distribution(kind, (float(lo), float(hi)))


def draw_all(specs: Sequence[tuple[str, Distribution]], rng: np.random.Generator) -> dict[str, Any]:
    """Every key's value, drawn in the order given (one generator call a key)."""
    return {key: d.draw(rng) for key, d in specs}
