"""Constant wheel torques, for identification experiments and physics tests."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .. import ops
from ..errors import require
from ..ops import Value, gather
from ..types import RobotParams


@dataclass(frozen=True)
class OpenLoopParams:
    """Parameters of ``open_loop``.

    Attributes:
        torque_L, torque_R: constant wheel torques, N m (saturated at the robot's limit).
    """

    torque_L: float = 0.0
    torque_R: float = 0.0

    def __post_init__(self) -> None:
        for key in ("torque_L", "torque_R"):
            value = getattr(self, key)
            require(math.isfinite(value), key, "a finite number (N m)", value)


class OpenLoop:
    """Applies each member's ``(torque_L, torque_R)`` whatever it measures."""

    def __init__(
        self, params: Sequence[OpenLoopParams], robots: Sequence[RobotParams], control_dt: float
    ) -> None:
        lim = gather([rb.torque_limit for rb in robots])
        self._tau = (
            ops.clip(gather([p.torque_L for p in params]), -lim, lim),
            ops.clip(gather([p.torque_R for p in params]), -lim, lim),
        )
        self.internals: dict[str, Value] = {}

    def reset(self, meas: Any, ref: Any) -> None:
        """Nothing to reset: the controller has no state."""

    def step(self, meas: Any, ref: Any) -> tuple[Value, Value]:
        """Return the constant torques ``(tau_L, tau_R)``, N m."""
        return self._tau
