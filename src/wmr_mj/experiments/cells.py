"""One table cell's text, for every report: compare, sweep, tune and the run summary.

A number has a fixed count of significant digits (3 in tables of statistics, whose
intervals rarely justify more; 4 for a single run's metrics and tuned parameters), an
integer is written whole, a flag is ``yes``/``no``, and a missing or non-finite value is
``-``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

DIGITS = 3
"""Significant digits of a cell in a table of statistics."""
VALUE_DIGITS = 4
"""Significant digits of a single value: a run's metrics, a tuned parameter, an objective."""


def cell(value: Any, digits: int = DIGITS) -> str:
    """A value as a table cell.

    Args:
        value: a number, a flag, None, or anything else (written with ``str``).
        digits: significant digits of a float.
    """
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def interval(ci: Sequence[Any], digits: int = DIGITS) -> str:
    """``[lo, hi]``, each bound a :func:`cell`."""
    return f"[{cell(ci[0], digits)}, {cell(ci[1], digits)}]"


def estimate(value: Any, ci: Sequence[Any], digits: int = DIGITS) -> str:
    """``value [lo, hi]``; the value alone when a bound is missing or not finite."""
    if all(isinstance(b, int | float) and math.isfinite(b) for b in ci):
        return f"{cell(value, digits)} {interval(ci, digits)}"
    return cell(value, digits)
