"""One MuJoCo robot on the scalar Plant protocol: the robots' code on Python floats.

A run alone cannot afford numpy on size-1 arrays (a microsecond an operation, some 300 of
them a control period, and some 100 a physics step under a tyre model), so its member is a
:class:`~.robots.MujocoRobots` on floats (:class:`~.lanes.FloatLanes`): built, settled and
stepped by the code that steps a batch, with the bits it gives inside any batch
(``tests/test_physics_batch.py``). Conventions (settling, unwrapped heading, friction below
the hubs, period means of loads and forces) are in ``docs/physics.md``.
"""

from __future__ import annotations

import mujoco

from ...types import Measurement, Pose, RobotParams, Truth
from ..terrain import Terrain
from .params import MAX_PHYSICS_DT, MujocoParams
from .robots import MujocoRobots
from .worlds import Member


class MujocoPlant:
    """The robot in MuJoCo on a friction field; implements :class:`wmr_mj.types.Plant`.

    After editing :attr:`data` directly, call :meth:`refresh` before :meth:`measure`,
    :meth:`truth` or :meth:`problem` (:meth:`advance` reads it anew).

    Attributes:
        model, data: the compiled MuJoCo model and its data.
        body_ids: ids of the bodies ``chassis``, ``wheel_L``, ``wheel_R``.
        qpos_adr, dof_adr: ``qpos`` and ``qvel`` addresses of the free joint ``root`` (7 and 6
            entries) and of the wheel hinges ``wheel_L``, ``wheel_R``.
        batch: the robot as a batch of one on floats, which builds, settles and steps it.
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
        member = Member(robot, terrain, params, initial or Pose())
        self.batch = b = MujocoRobots([member], physics_dt, lone=True)
        self.robot, self.terrain, self.params = robot, terrain, params
        self.physics_dt = physics_dt
        self.model: mujoco.MjModel = b.models[0]
        self.data: mujoco.MjData = b.datas[0]
        self.body_ids, self.qpos_adr, self.dof_adr = b.body_ids, b.qpos_adr, b.dof_adr
        self.worlds, self.friction = b.worlds, b.friction
        self.counts = b.counts
        for key in self.counts:  # counted from the end of settling
            self.counts[key] = 0
        self._ids = [0]
        self._acts = [self.model.actuator(f"motor_{s}").id for s in "LR"]

    @property
    def caution(self) -> float:
        """As :attr:`MujocoRobots.caution <.robots.MujocoRobots.caution>`."""
        return self.batch.caution

    @caution.setter
    def caution(self, value: float) -> None:
        self.batch.caution = value

    @property
    def time(self) -> float:
        """Simulated time since the end of settling, s."""
        return self.batch.steps * self.physics_dt

    @property
    def physics_steps(self) -> int:
        """Physics steps taken so far (settling excluded)."""
        return int(self.batch.steps)

    @property
    def torques(self) -> tuple[float, float]:
        """``(tau_L, tau_R)`` the motors apply during the current control period, N m."""
        ctrl = self.data.ctrl
        return float(ctrl[self._acts[0]]), float(ctrl[self._acts[1]])

    def apply(self, tau_L: float, tau_R: float) -> None:
        """Command wheel torques (N m) for the next :meth:`advance`, saturated at the limit.

        A non-finite command is replaced by 0 and reported by :meth:`problem`.
        """
        self.batch.command(tau_L, tau_R)

    def advance(self, dt: float) -> None:
        """Integrate ``dt`` seconds, a positive whole number of physics steps (else ParamError)."""
        b = self.batch
        b.step_period(b.substeps(dt), self._ids)

    def refresh(self) -> None:
        """Read the state from :attr:`data` again, after editing it directly."""
        self.batch.refresh()

    def measure(self) -> Measurement:
        """Ideal sensor readings now: pose, axle-centre velocity (world), gyro, encoders."""
        return Measurement(*self.batch.readings())

    def truth(self) -> Truth:
        """Ground truth now (see :class:`wmr_mj.types.Truth` and ``docs/physics.md``)."""
        return Truth(*self.batch.truth_values())

    def problem(self) -> str | None:
        """Why the run should stop (bad command, non-finite state, MuJoCo warning), or None."""
        return self.batch.problems().get(0)

    @property
    def patch_deformation(self) -> tuple[list[float], list[float]]:
        """Under a tyre model: the patches' deformation ``([ux_L, ux_R], [uy_L, uy_R])``, m."""
        contact = self.batch.contact
        if contact is None:
            return [0.0, 0.0], [0.0, 0.0]
        return list(contact.ux), list(contact.uy)
