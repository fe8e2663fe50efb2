"""B MuJoCo robots of one model structure, stepped together: :class:`wmr_mj.types.Plant`.

The robots are :class:`~.robots.MujocoRobots` on arrays; this module gives them the batch's
interface ((B,) arrays in and out, members left out of a period by ``active``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .robots import MujocoRobots
from .worlds import Member


class BatchMujocoPlant(MujocoRobots):
    """B robots in MuJoCo, each on its own friction field (see :class:`~.robots.MujocoRobots`).

    Args:
        members: the robots to build.
        physics_dt: physics step, s, in (0, 0.001].
        textures: keep the models' textures (False for a batch nobody renders).
    """

    def __init__(self, members: Sequence[Member], physics_dt: float, textures: bool = True) -> None:
        super().__init__(members, physics_dt, textures)

    @property
    def physics_steps(self) -> np.ndarray:
        """Physics steps each member has taken (settling excluded), (B,) int64."""
        return np.array(self.steps, dtype=np.int64)

    @property
    def torques(self) -> np.ndarray:
        """``(tau_L, tau_R)`` each member's motors apply this control period, (B, 2) N m."""
        return self.worlds.torques()

    apply = MujocoRobots.command

    def advance(self, dt: float, active: np.ndarray) -> None:
        """Integrate ``dt`` s for the ``active`` (B,) members; the motor limit at the start."""
        n = self.substeps(dt)
        ids = np.flatnonzero(np.asarray(active, dtype=bool)).tolist()
        if ids:
            self.step_period(n, ids)
