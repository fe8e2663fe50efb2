"""Why and when the members of a batch stop: the loop's divergence tests and their messages.

A member stops when its commanded torque is not finite or its position error exceeds
``scenario.divergence_error`` (tested on the sample just recorded, before the torques are
applied), when its plant reports a problem after the period's physics, when its run is over,
or when an observer of it asks to end. Only the first three are divergences. Values are floats
for a batch of one and (B,) arrays for more (:mod:`wmr_mj.ops`), with the same tests.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import ops


def non_finite_torque(t: float) -> str:
    """The reason of a member whose torque is NaN or infinite at ``t`` (s)."""
    return f"non-finite torque at t={t:.3f} s"


def position_error(err: float, limit: float, t: float) -> str:
    """The reason of a member ``err`` (m) from its reference, beyond ``limit`` (m), at ``t``."""
    return f"position error {err:.4g} m beyond the limit of {limit:g} m at t={t:.3f} s"


def plant_problem(issue: str, t: float) -> str:
    """The reason of a member whose plant reported ``issue`` at ``t`` (s)."""
    return f"{issue} at t={t:.3f} s"


def _at(value: Any, i: int) -> float:
    return float(value[i]) if isinstance(value, np.ndarray) else float(value)


class Stops:
    """Which members still run, why the others stopped, and how many periods each ran.

    Args:
        limits: each member's ``divergence_error``, m.
        lengths: each member's periods.

    Attributes:
        active: a bool for a batch of one, else a (B,) bool array.
        reasons: each member's divergence reason, or None.
        used: periods each member ran (its trace's length).
    """

    def __init__(self, limits: Sequence[float], lengths: Sequence[int]) -> None:
        self.size = len(limits)
        one = self.size == 1
        self._limit = ops.gather([float(v) for v in limits])
        self._limits = [float(v) for v in limits]
        self._lengths = ops.gather([float(n) for n in lengths])
        self._ends = frozenset(int(n) for n in lengths)
        self.active: Any = True if one else np.ones(self.size, dtype=bool)
        self.reasons: list[str | None] = [None] * self.size
        self.used = [int(n) for n in lengths]

    def any_active(self) -> bool:
        """Whether any member still runs."""
        return ops.any_true(self.active)

    def _stop(self, members: Any) -> None:
        if self.size == 1:
            self.active = False
        else:
            self.active = self.active & ~members

    def _members(self, hit: Any) -> list[int]:
        if self.size == 1:
            return [0] if hit else []
        return np.flatnonzero(hit).tolist()

    def control(self, k: int, t: float, tau_L: Any, tau_R: Any, err: Any) -> bool:
        """Stop members whose period-``k`` torques or position error ``err`` (m) fail.

        Returns:
            Whether any member still runs.
        """
        if type(err) is float and err <= self._limit and ops.isfinite(tau_L + tau_R):
            return True  # a lone run's every period: a sum of finite torques is finite
        bad = (ops.isfinite(tau_L) & ops.isfinite(tau_R)) ^ True  # not, on bools or arrays
        hit = bad | (err > self._limit)
        if ops.any_true(hit):
            hit = hit & self.active
            for i in self._members(hit):
                if _at(bad, i):
                    self.reasons[i] = non_finite_torque(t)
                else:
                    self.reasons[i] = position_error(_at(err, i), self._limits[i], t)
                self.used[i] = k + 1
            self._stop(hit)
            return self.any_active()
        return True

    def position(self, k: int, t: float, err: Any) -> bool:
        """Stop members whose period-``k`` position error ``err`` (m) exceeds their limit.

        The test :meth:`control` makes, made by a caller that looks at a period's state
        before choosing its torques (a learning environment ends an episode there).

        Returns:
            Whether any member still runs.
        """
        return self.control(k, t, 0.0, 0.0, err)

    def plant(self, k: int, t: float, problems: Mapping[int, str]) -> None:
        """Stop members whose plant reported a problem after period ``k``, at time ``t``."""
        for i, issue in problems.items():
            if self._running(i):
                self.reasons[i] = plant_problem(issue, t)
                self.used[i] = k + 1
                self._stop_one(i)

    def period_done(self, k: int) -> bool:
        """End the members whose run is ``k + 1`` periods; whether any member still runs."""
        if k + 1 in self._ends:
            self.active = self.active & (k + 1 < self._lengths)
            return self.any_active()
        return True

    def end(self, member: int, k: int) -> None:
        """Stop ``member`` after ``k`` periods without a divergence (an observer's wish)."""
        self.used[member] = min(self.used[member], k)
        self._stop_one(member)

    def _running(self, i: int) -> bool:
        return bool(self.active if self.size == 1 else self.active[i])

    def _stop_one(self, i: int) -> None:
        if self.size == 1:
            self.active = False
        else:
            self.active[i] = False
