"""Elementwise maths on a float or on a (B,) array, with the same bits either way.

The control laws, sensors and reference are written once over values that are either a
Python float (a batch of one: numpy on size-1 arrays costs a microsecond an operation, the
laws' plain arithmetic on floats a few tens of nanoseconds) or a float64 array with a
leading batch axis. ``+ - * /`` are IEEE-exact in both. The functions here pick ``math`` for
floats and numpy for arrays only where the two agree bit for bit: always for ``sqrt``,
``floor``, ``fmod`` and float ``%`` (exact or correctly rounded); for ``sin``, ``cos``, ``tan``
and ``atan`` where this machine's numpy agrees with its libm, which :func:`libm_agrees` probes
at import (numpy picks its implementation by the CPU: with AVX-512 its ``tan`` and
``arctan`` differ from libm's in the last bit). Elsewhere (``exp``, ``tanh``, ``arctan2``,
``hypot``, and a probe that disagrees) floats go through numpy too. ``tests/test_ops.py``
checks the float and array forms against each other.
Selections are written as the comparisons they stand for, so NaN passes the same way.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, TypeAlias

import numpy as np

Value: TypeAlias = Any
"""A float (one member) or a float64 (B,) array (B members); annotated loosely for mypy."""

TWO_PI = 2.0 * math.pi


def is_array(x: object) -> bool:
    """Whether ``x`` is a numpy array (a batch) rather than a scalar."""
    return isinstance(x, np.ndarray)


_ND = np.ndarray


def libm_agrees(libm: Callable[[float], float], ufunc: np.ufunc) -> bool:
    """Whether ``libm`` on floats and numpy's ``ufunc`` on arrays give the same bits here.

    Probed on 4,504 arguments spread over the laws' range (uniform in [-30, 30] and in
    [-1.6, 1.6], small ones near 0, signed zeros and +-pi), about 2 ms.
    """
    rng = np.random.default_rng(0)
    x = np.concatenate([
        rng.uniform(-30, 30, 3000), rng.uniform(-1.6, 1.6, 1000), rng.normal(0, 1e-3, 500),
        [0.0, -0.0, math.pi, -math.pi],
    ])  # fmt: skip
    with np.errstate(all="ignore"):
        a = ufunc(x)
    b = np.array([libm(v) for v in x.tolist()])
    return bool(
        np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b))
    )


LIBM = {
    "sin": libm_agrees(math.sin, np.sin),
    "cos": libm_agrees(math.cos, np.cos),
    "tan": libm_agrees(math.tan, np.tan),
    "atan": libm_agrees(math.atan, np.arctan),
}
"""Which of libm's functions floats take (where they agree with numpy on this machine)."""
_SIN, _COS, _TAN, _ATAN = LIBM["sin"], LIBM["cos"], LIBM["tan"], LIBM["atan"]
# The functions a lone run calls most first ask ``type(x) is float`` (25 ns) and only then
# ``isinstance(x, np.ndarray)`` (70-110 ns here): some 120 such calls a control period.


def cos(x: Value) -> Value:
    """``cos(x)``, x in rad."""
    if type(x) is float or not isinstance(x, _ND):
        return math.cos(x) if _COS else float(np.cos(x))
    return np.cos(x)


def sin(x: Value) -> Value:
    """``sin(x)``, x in rad."""
    if type(x) is float or not isinstance(x, _ND):
        return math.sin(x) if _SIN else float(np.sin(x))
    return np.sin(x)


def sqrt(x: Value) -> Value:
    """``sqrt(x)`` (correctly rounded in both)."""
    if type(x) is float or not isinstance(x, _ND):
        return math.sqrt(x)
    return np.sqrt(x)


def floor(x: Value) -> Value:
    """``floor(x)`` as a float (``floor(-0.0)`` is ``-0.0``, as numpy has it)."""
    if isinstance(x, _ND):
        return np.floor(x)
    r = float(math.floor(x))
    return math.copysign(r, x) if r == 0.0 else r


def exp(x: Value) -> Value:
    """``exp(x)``: numpy's for both (libm's differs in the last bit for some x)."""
    return np.exp(x) if isinstance(x, _ND) else float(np.exp(x))


def tanh(x: Value) -> Value:
    """``tanh(x)``: numpy's for both (libm's differs in the last bit for some x)."""
    return np.tanh(x) if isinstance(x, _ND) else float(np.tanh(x))


def absolute(x: Value) -> Value:
    """``|x|``."""
    if type(x) is float or not isinstance(x, _ND):
        return abs(x)
    return np.abs(x)


def isfinite(x: Value) -> Value:
    """Whether ``x`` is finite (bool or bool array)."""
    if type(x) is float or not isinstance(x, _ND):
        return math.isfinite(x)
    return np.isfinite(x)


def where(cond: Value, a: Value, b: Value) -> Value:
    """``a`` where ``cond`` holds, else ``b`` (both evaluated; for a scalar ``cond``, a pick)."""
    if type(cond) is bool or not isinstance(cond, _ND):
        return a if cond else b
    return np.where(cond, a, b)


def clip(x: Value, lo: Value, hi: Value) -> Value:
    """``hi if x > hi else (lo if x < lo else x)``: NaN passes through."""
    if type(x) is float and type(lo) is float and type(hi) is float:
        return hi if x > hi else (lo if x < lo else x)
    if isinstance(x, _ND) or isinstance(lo, _ND) or isinstance(hi, _ND):
        return np.where(x > hi, hi, np.where(x < lo, lo, x))
    return hi if x > hi else (lo if x < lo else x)


def div(a: Value, b: Value) -> Value:
    """``a / b`` with IEEE results (inf, NaN) for ``b == 0`` instead of an exception."""
    if (type(a) is not float or type(b) is not float) and (
        isinstance(a, _ND) or isinstance(b, _ND)
    ):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.divide(a, b)
    if b == 0.0:
        if a == 0.0 or math.isnan(a):
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


def remainder_2pi(x: Value) -> Value:
    """IEEE remainder of ``x`` by 2 pi, in [-pi, pi] (exact; ties may take either sign).

    For arrays from ``fmod`` (exact) shifted by 2 pi where it lies beyond pi (exact by
    Sterbenz's lemma), which equals ``math.remainder`` except at an exact tie.
    """
    if not isinstance(x, _ND):
        return math.remainder(x, TWO_PI)
    r = np.fmod(x, TWO_PI)
    return np.where(r > math.pi, r - TWO_PI, np.where(r < -math.pi, r + TWO_PI, r))


def wrap_angle(angle: Value) -> Value:
    """Wrap an angle (rad) to (-pi, pi]; ``-pi`` maps to ``pi``."""
    wrapped = remainder_2pi(angle)
    if isinstance(wrapped, _ND):
        return np.where(wrapped <= -math.pi, wrapped + TWO_PI, wrapped)
    if wrapped <= -math.pi:
        wrapped += TWO_PI
    return wrapped


def angle_step(new: Value, old: Value) -> Value:
    """The turn from heading ``old`` to ``new`` (rad), wrapped into [-pi, pi).

    Python's float ``%`` and ``np.mod`` are the same algorithm (``fmod``, then one exact
    correction toward the divisor's sign), so floats take the fast one.
    """
    if (type(new) is not float or type(old) is not float) and (
        isinstance(new, _ND) or isinstance(old, _ND)
    ):
        return np.mod(new - old + math.pi, TWO_PI) - math.pi
    return (new - old + math.pi) % TWO_PI - math.pi


def arctan2(y: Value, x: Value) -> Value:
    """``atan2(y, x)``, rad: numpy's for both."""
    if isinstance(y, _ND) or isinstance(x, _ND):
        return np.arctan2(y, x)
    return float(np.arctan2(y, x))


def arctan(x: Value) -> Value:
    """``atan(x)``, rad (libm's for floats where it agrees with numpy's: :data:`LIBM`)."""
    if type(x) is float or not isinstance(x, _ND):
        return math.atan(x) if _ATAN else float(np.arctan(x))
    return np.arctan(x)


def tan(x: Value) -> Value:
    """``tan(x)`` (libm's for floats where it agrees with numpy's: :data:`LIBM`)."""
    if type(x) is float or not isinstance(x, _ND):
        return math.tan(x) if _TAN else float(np.tan(x))
    return np.tan(x)


def maximum(a: Value, b: Value) -> Value:
    """The larger of ``a`` and ``b``, as ``np.maximum`` picks (``b`` on a tie, NaN wins)."""
    if type(a) is float and type(b) is float:
        return a if (a > b or a != a) else b
    return np.maximum(a, b)


def minimum(a: Value, b: Value) -> Value:
    """The smaller of ``a`` and ``b``, as ``np.minimum`` picks (``b`` on a tie, NaN wins)."""
    if type(a) is float and type(b) is float:
        return a if (a < b or a != a) else b
    return np.minimum(a, b)


def copysign(a: Value, b: Value) -> Value:
    """``|a|`` with the sign of ``b``."""
    if type(a) is float and type(b) is float:
        return math.copysign(a, b)
    return np.copysign(a, b)


def all_floats(*values: object) -> bool:
    """Whether every value is a Python float (a law then computes on floats)."""
    for v in values:  # noqa: SIM110 (a loop: all() of a generator costs twice as much)
        if type(v) is not float:
            return False
    return True


def denominator(den: Value, ok: Value) -> Value:
    """``den`` where ``ok``, 1 elsewhere: a divisor whose unused lanes cannot warn."""
    return where(ok, den, 1.0)


def scalar(x: Value) -> Value:
    """A 0-d array as its scalar (what numpy's laws return for scalar input); else ``x``."""
    return x[()] if isinstance(x, _ND) else x


def hypot(x: Value, y: Value) -> Value:
    """``sqrt(x^2 + y^2)`` without overflow: numpy's for both (libm's differs in the last bit)."""
    if isinstance(x, _ND) or isinstance(y, _ND):
        return np.hypot(x, y)
    return float(np.hypot(x, y))


def any_true(x: Value) -> bool:
    """Whether any member's ``x`` holds (lets a law skip a correction no member needs)."""
    if type(x) is bool:
        return x
    return bool(x.any()) if isinstance(x, _ND) else bool(x)


def logical_not(x: Value) -> Value:
    """``not x`` for a bool or a bool array."""
    if type(x) is bool:
        return not x
    return np.logical_not(x) if isinstance(x, _ND) else not x


def gather(values: Sequence[Any]) -> Value:
    """One value a member: a float for a batch of one, else a (B,) array.

    Args:
        values: a number (or bool) per member.

    Returns:
        ``values[0]`` as a Python float when there is one member, else a float64 array.
        Bools stay a Python bool when every member has the same one (a switch that is on or
        off for the whole batch costs nothing), else a bool array.
    """
    if all(isinstance(v, bool | np.bool_) for v in values):
        if all(v == values[0] for v in values):
            return bool(values[0])
        return np.array(values, dtype=bool)
    if len(values) == 1:
        return float(values[0])
    return np.array(values, dtype=np.float64)
