"""How many physics steps a span of time takes: a control period must be a whole number."""

from __future__ import annotations

import math

from ..errors import require

WHOLE = 1e-9
"""Largest relative gap between a span and its nearest whole number of physics steps."""


def whole_steps(dt: float, physics_dt: float) -> int:
    """Physics steps of ``physics_dt`` s in ``dt`` s.

    Raises:
        ParamError: ``dt`` is not a positive whole multiple of ``physics_dt`` (within
            :data:`WHOLE` of one, relative).
    """
    ratio = dt / physics_dt
    n = round(ratio) if math.isfinite(ratio) else 0
    require(
        n >= 1 and abs(ratio - n) <= WHOLE * max(1.0, ratio),
        "dt",
        f"a whole multiple (>= 1) of physics_dt = {physics_dt} s",
        dt,
    )
    return n
