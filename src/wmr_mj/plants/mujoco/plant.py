"""One MuJoCo robot, a :class:`wmr_mj.types.Plant` of one member on Python floats.

A run alone cannot afford numpy on size-1 arrays (a microsecond an operation, some 300 of
them a control period, and some 100 a physics step under a tyre model), so its robot is a
:class:`~.robots.MujocoRobots` of one on floats (:class:`~.float_lanes.FloatLanes`): built,
settled and stepped by the code that steps a batch, with the bits it gives inside any batch
(``tests/test_physics_batch.py``). Conventions (settling, unwrapped heading, friction below
the hubs, period means of loads and forces) are in ``docs/physics.md``.
"""

from __future__ import annotations

import mujoco

from ...types import Pose, RobotParams
from ..terrain import Terrain
from .params import MAX_PHYSICS_DT, MujocoParams
from .robots import MujocoRobots
from .worlds import Member


class MujocoPlant(MujocoRobots):
    """The robot in MuJoCo on a friction field: a :class:`wmr_mj.types.Plant` of one, on floats.

    After editing :attr:`data` directly, call :meth:`refresh` before :meth:`measure`,
    :meth:`truth` or :meth:`problem` (:meth:`advance` reads it anew).

    Attributes:
        model, data: the compiled MuJoCo model and its data.
        body_ids: ids of the bodies ``chassis``, ``wheel_L``, ``wheel_R``.
        qpos_adr, dof_adr: ``qpos`` and ``qvel`` addresses of the free joint ``root`` (7 and 6
            entries) and of the wheel hinges ``wheel_L``, ``wheel_R``.
        counts: periods taken whole, whole but rolled back, and step by step (since settling).

    Args:
        robot: physical robot parameters.
        terrain: friction field.
        params: simulation settings.
        physics_dt: physics step, s, in (0, 0.001].
        initial: initial pose of the axle centre.
    """

    def __init__(
        self,
        robot: RobotParams,
        terrain: Terrain,
        params: MujocoParams | None = None,
        physics_dt: float = MAX_PHYSICS_DT,
        initial: Pose | None = None,
    ) -> None:
        params = params or MujocoParams()
        super().__init__([Member(robot, terrain, params, initial or Pose())], physics_dt, lone=True)
        self.robot, self.terrain, self.params = robot, terrain, params
        self.model: mujoco.MjModel = self.models[0]
        self.data: mujoco.MjData = self.datas[0]
        for key in self.counts:  # counted from the end of settling
            self.counts[key] = 0
        self._ids = [0]
        self._acts = [self.model.actuator(f"motor_{s}").id for s in "LR"]

    @property
    def batch(self) -> MujocoRobots:
        """The robots this plant is: a batch of one, on floats."""
        return self

    @property
    def time(self) -> float:
        """Simulated time since the end of settling, s."""
        return self.steps * self.physics_dt

    @property
    def physics_steps(self) -> int:
        """Physics steps taken so far (settling excluded)."""
        return int(self.steps)

    @property
    def torques(self) -> tuple[float, float]:
        """``(tau_L, tau_R)`` the motors apply during the current control period, N m."""
        ctrl = self.data.ctrl
        return float(ctrl[self._acts[0]]), float(ctrl[self._acts[1]])

    apply = MujocoRobots.command

    def advance(self, dt: float, active: bool = True) -> None:
        """Integrate ``dt`` seconds, a positive whole number of physics steps (else ParamError).

        Nothing moves unless ``active`` (the robot left out of the period, as in a batch).
        """
        n = self.substeps(dt)
        if active:
            self.step_period(n, self._ids)

    def problem(self) -> str | None:
        """Why the run should stop (bad command, non-finite state, MuJoCo warning), or None."""
        return self.stop_reason(0, self.lanes.finite()[0], self.steps)

    def problems(self) -> dict[int, str]:
        """``{0: why}`` if the run should stop (see :meth:`problem`), else empty."""
        # the robot's one reason at once: the batch's list of suspects costs a lone period more
        why = self.stop_reason(0, self.lanes.finite()[0], self.steps)
        return {} if why is None else {0: why}

    @property
    def patch_deformation(self) -> tuple[list[float], list[float]]:
        """Under a tyre model: the patches' deformation ``([ux_L, ux_R], [uy_L, uy_R])``, m."""
        contact = self.contact
        if contact is None:
            return [0.0, 0.0], [0.0, 0.0]
        return list(contact.ux), list(contact.uy)
