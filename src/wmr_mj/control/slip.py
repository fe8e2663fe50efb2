"""Slip-degree estimators: the printed eq. (11) and its robust heading-projected form.

Both estimate ``s = 1 - v' / v_wheel`` of eq. (9) from the pose-rate sensor
(``xdot``, ``ydot``), the gyro (``yaw_rate``) and the encoders (``v_L = r psi_L``,
``v_R = r psi_R``).

- ``"printed"``, eq. (11) as printed:
  ``s_L = 1 - (xdot - b thetadot cos(theta)) / (v_L cos(theta))`` (``+ b`` for ``s_R``).
  With ``xdot = v cos(theta) - u sin(theta)`` it equals ``1 - (v'_L - u tan(theta)) / v_L``:
  a lateral skid ``u`` enters as ``-u tan(theta)``, and any error in ``xdot`` is divided by
  ``cos(theta)``, which vanishes twice a lap on a circle.
- ``"robust"``: ``v_fwd = xdot cos(theta) + ydot sin(theta)`` (the skid is perpendicular and
  drops out), ``v'_L = v_fwd - b thetadot``, ``v'_R = v_fwd + b thetadot``,
  ``s = 1 - v' / v_wheel``. Equal to (11) when ``u = 0`` and ``cos(theta) != 0``.

Safeguards, applied the same way to both: a wheel whose denominator (``v_wheel``, or
``v_wheel cos(theta)`` for the printed form) is below ``min_speed`` in magnitude keeps its
previous estimate (the ratio is meaningless there); each raw value is clipped to
``[-bound, bound]`` with ``bound < 1`` so ``A(s)`` stays invertible; then an optional
first-order low-pass (time constant ``filter_tau``, exact discretisation
``a = 1 - exp(-dt / filter_tau)``) and an optional rate limit (``rate_limit`` per second).

Every function takes floats (one robot) or (B,) arrays (a batch; parameters may differ
between members), see :mod:`wmr_mj.ops`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import ops
from ..ops import Value

SLIP_ESTIMATORS = ("robust", "printed")


def slip_printed(
    xdot: Value, theta: Value, yaw_rate: Value, v_L: Value, v_R: Value, *, b: Value
) -> tuple[Value, Value]:
    """Eq. (11) exactly as printed (no guard: divides by ``v cos(theta)``).

    Args:
        xdot: world-frame x velocity of the axle centre, m/s.
        theta: heading, rad.
        yaw_rate: heading rate, rad/s.
        v_L: wheel surface speeds ``r psi``, m/s.
        v_R: wheel surface speeds ``r psi``, m/s.
        b: half the wheel separation, m.

    Returns:
        ``(s_L, s_R)``; inf or nan where a denominator is zero.

    """
    c = ops.cos(theta)
    bw = b * yaw_rate * c
    return 1.0 - ops.div(xdot - bw, v_L * c), 1.0 - ops.div(xdot + bw, v_R * c)


def slip_robust(
    xdot: Value,
    ydot: Value,
    theta: Value,
    yaw_rate: Value,
    v_L: Value,
    v_R: Value,
    *,
    b: Value,
) -> tuple[Value, Value]:
    """Heading-projected slip degrees (no guard: divides by ``v_L``, ``v_R``).

    Args:
        xdot: world-frame velocity of the axle centre, m/s.
        ydot: world-frame velocity of the axle centre, m/s.
        theta: heading, rad.
        yaw_rate: heading rate, rad/s.
        v_L: wheel surface speeds ``r psi``, m/s.
        v_R: wheel surface speeds ``r psi``, m/s.
        b: half the wheel separation, m.

    Returns:
        ``(s_L, s_R)``; inf or nan where a denominator is zero.

    """
    v_fwd = xdot * ops.cos(theta) + ydot * ops.sin(theta)
    bw = b * yaw_rate
    return 1.0 - ops.div(v_fwd - bw, v_L), 1.0 - ops.div(v_fwd + bw, v_R)


def guarded_step(
    prev: Value,
    raw: Value,
    den: Value,
    *,
    min_speed: Value,
    bound: Value,
    alpha: Value,
    max_step: Value,
) -> Value:
    """One safeguarded update of a slip estimate (see the module docstring).

    Args:
        prev: the previous estimate.
        raw: the new unguarded slip degree (:func:`slip_robust` or :func:`slip_printed`).
        den: the denominator ``raw`` was divided by, m/s.
        min_speed: keep ``prev`` while ``|den|`` is below this (or NaN), m/s.
        bound: clip ``raw`` to ``[-bound, bound]``.
        alpha: low-pass weight in (0, 1] (1: no filter).
        max_step: largest change a period (inf: no limit).

    Returns:
        The new estimate; ``prev`` where ``raw`` is meaningless or not finite.

    """
    ok = (ops.absolute(den) >= min_speed) & ops.isfinite(raw)  # false for a nan den too
    raw = ops.clip(raw, -bound, bound)
    step = ops.clip(alpha * (raw - prev), -max_step, max_step)
    return ops.where(ok, prev + step, prev)


class SlipEstimator:
    """Guarded, bounded, optionally filtered and rate-limited slip-degree estimate.

    Every argument but ``dt`` is a float (one robot) or a (B,) array (one value a member).

    Args:
        method: ``"robust"`` or ``"printed"``; a sequence gives one method a member.
        r: wheel radius, m.
        b: half the wheel separation, m.
        dt: update period, s.
        min_speed: hold the previous estimate while ``|denominator|`` is below this, m/s.
        bound: clip estimates to ``[-bound, bound]``, ``0 <= bound < 1``.
        filter_tau: low-pass time constant, s (0: no filter).
        rate_limit: maximum change per second, 1/s (0: no limit).

    Attributes:
        s_L, s_R: the estimates (float or (B,) array).

    """

    def __init__(
        self,
        method: str | Sequence[str],
        *,
        r: Value,
        b: Value,
        dt: float,
        min_speed: Value,
        bound: Value,
        filter_tau: Value,
        rate_limit: Value,
    ) -> None:
        methods = [method] if isinstance(method, str) else list(method)
        for m in methods:
            if m not in SLIP_ESTIMATORS:
                raise ValueError(f"slip estimator must be one of {SLIP_ESTIMATORS}, got {m!r}")
        self._robust = any(m == "robust" for m in methods)
        self._printed_all = all(m == "printed" for m in methods)
        # member-wise choice where the batch mixes both forms
        printed = [m == "printed" for m in methods]
        each = np.array(printed)
        self._printed: Value = each if len(methods) > 1 else printed[0]
        self._mixed = len(methods) > 1 and bool(each.any())
        self._r = r
        self._b = b
        self._min_speed = min_speed
        self._bound = bound
        if ops.is_array(filter_tau):
            with np.errstate(divide="ignore"):
                self._alpha: Value = np.where(filter_tau > 0.0, 1.0 - np.exp(-dt / filter_tau), 1.0)
            self._max_step: Value = np.where(rate_limit > 0.0, rate_limit * dt, math.inf)
        else:
            self._alpha = 1.0 - ops.exp(-dt / filter_tau) if filter_tau > 0.0 else 1.0
            self._max_step = rate_limit * dt if rate_limit > 0.0 else math.inf
        self.s_L: Value = 0.0
        self.s_R: Value = 0.0

    def reset(self, s_L: Value = 0.0, s_R: Value = 0.0) -> None:
        """Set the estimates (dimensionless)."""
        self.s_L = s_L
        self.s_R = s_R

    def update(self, meas: Any) -> tuple[Value, Value]:
        """Update from one measurement (scalar or batch) and return ``(s_L, s_R)``."""
        r, b = self._r, self._b
        v_L = r * meas.psi_L
        v_R = r * meas.psi_R
        if self._printed_all:
            raw_L, raw_R = slip_printed(meas.xdot, meas.theta, meas.yaw_rate, v_L, v_R, b=b)
            c = ops.cos(meas.theta)
            den_L, den_R = v_L * c, v_R * c
        else:
            raw_L, raw_R = slip_robust(
                meas.xdot, meas.ydot, meas.theta, meas.yaw_rate, v_L, v_R, b=b
            )
            den_L, den_R = v_L, v_R
            if self._mixed:
                p_L, p_R = slip_printed(meas.xdot, meas.theta, meas.yaw_rate, v_L, v_R, b=b)
                c = ops.cos(meas.theta)
                pick = self._printed
                raw_L, raw_R = np.where(pick, p_L, raw_L), np.where(pick, p_R, raw_R)
                den_L, den_R = np.where(pick, v_L * c, den_L), np.where(pick, v_R * c, den_R)
        lo, bound, alpha, top = self._min_speed, self._bound, self._alpha, self._max_step
        self.s_L = s_L = guarded_step(
            self.s_L, raw_L, den_L, min_speed=lo, bound=bound, alpha=alpha, max_step=top
        )
        self.s_R = s_R = guarded_step(
            self.s_R, raw_R, den_R, min_speed=lo, bound=bound, alpha=alpha, max_step=top
        )
        return s_L, s_R
