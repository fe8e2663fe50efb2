"""wmr_mj.ops: a float and the same value inside an array of any length give the same bits.

This is what makes a member's numbers independent of its batch: the laws run on floats for a
batch of one and on (B,) arrays otherwise. numpy's SIMD loops could in principle round
differently in a vector body and its scalar tail, or differ from libm: both are checked on
this machine's numpy, for every function the laws use.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj import ops

RNG = np.random.default_rng(11)
X = np.concatenate(
    [RNG.uniform(-30, 30, 3000), RNG.normal(0, 1e-3, 500), [0.0, -0.0, math.pi, -math.pi]]
)
Y = RNG.uniform(-30, 30, X.size)

UNARY = {
    "cos": ops.cos,
    "sin": ops.sin,
    "sqrt": lambda x: ops.sqrt(ops.absolute(x)),
    "floor": ops.floor,
    "exp": lambda x: ops.exp(x / 10),
    "tanh": ops.tanh,
    "arctan": ops.arctan,
    "tan": lambda x: ops.tan(x / 20),
    "absolute": ops.absolute,
    "wrap_angle": ops.wrap_angle,
    "remainder_2pi": ops.remainder_2pi,
}
BINARY = {
    "arctan2": ops.arctan2,
    "hypot": ops.hypot,
    "angle_step": ops.angle_step,
    "div": ops.div,
    "maximum": ops.maximum,
    "minimum": ops.minimum,
    "maximum of zeros": lambda x, y: ops.maximum(x * 0.0, -(y * 0.0)),
    "minimum of zeros": lambda x, y: ops.minimum(x * 0.0, -(y * 0.0)),
    "copysign": ops.copysign,
    "clip": lambda x, y: ops.clip(x, -abs(y) if isinstance(y, float) else -np.abs(y), 5.0),
    "where": lambda x, y: ops.where(x > y, x, y),
}


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)) and bool(
        np.array_equal(np.signbit(a), np.signbit(b))
    )


@pytest.mark.parametrize("name", list(UNARY))
def test_unary_float_equals_array_at_every_length_and_offset(name: str) -> None:
    f = UNARY[name]
    whole = f(X)
    floats = np.array([f(float(v)) for v in X.tolist()])
    assert _same(whole, floats), f"{name}: float and array forms differ"
    for n in (1, 2, 3, 5, 7, 8, 9, 15, 16, 17, 31, 63, 64, 65):
        for start in range(0, 40, 3):
            part = X[start : start + n]
            assert _same(f(part), whole[start : start + n]), f"{name}: length {n} at {start}"


@pytest.mark.parametrize("name", list(BINARY))
def test_binary_float_equals_array_at_every_length_and_offset(name: str) -> None:
    f = BINARY[name]
    whole = f(X, Y)
    floats = np.array([f(float(a), float(b)) for a, b in zip(X.tolist(), Y.tolist(), strict=True)])
    assert _same(whole, floats), f"{name}: float and array forms differ"
    for n in (1, 3, 8, 9, 17, 64, 65):
        for start in range(0, 40, 7):
            sl = slice(start, start + n)
            assert _same(f(X[sl], Y[sl]), whole[sl]), f"{name}: length {n} at {start}"


def test_wrap_angle_equals_libm_remainder_away_from_ties() -> None:
    expected = np.array([math.remainder(v, 2 * math.pi) for v in X.tolist()])
    expected = np.where(expected <= -math.pi, expected + 2 * math.pi, expected)
    assert _same(ops.wrap_angle(X), expected)


def test_div_by_zero_gives_ieee_values_for_floats() -> None:
    assert ops.div(1.0, 0.0) == math.inf
    assert ops.div(-1.0, 0.0) == -math.inf
    assert ops.div(1.0, -0.0) == -math.inf
    assert math.isnan(ops.div(0.0, 0.0))


def test_clip_and_where_pass_nan_like_the_comparisons_they_stand_for() -> None:
    assert math.isnan(ops.clip(math.nan, -1.0, 1.0))
    assert np.isnan(ops.clip(np.array([math.nan]), -1.0, 1.0))[0]
    assert ops.where(math.nan > 0, 1.0, 2.0) == 2.0


def test_gather_gives_a_float_for_one_member_and_an_array_for_more() -> None:
    assert ops.gather([3]) == 3.0 and isinstance(ops.gather([3]), float)
    assert ops.gather([True]) is True
    np.testing.assert_array_equal(ops.gather([1, 2]), [1.0, 2.0])
    assert ops.gather([True, False]).dtype == bool
    assert ops.gather([False, False]) is False  # a switch off for the whole batch


def test_maximum_and_minimum_pass_nan_and_ties_as_numpy_does() -> None:
    for a, b in ((math.nan, 1.0), (1.0, math.nan), (-0.0, 0.0), (0.0, -0.0), (2.0, 2.0)):
        for f, g in ((ops.maximum, np.maximum), (ops.minimum, np.minimum)):
            assert _same(np.array(f(a, b)), g(np.array([a]), np.array([b]))[0]), (f, a, b)
