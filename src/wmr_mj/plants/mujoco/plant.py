"""One MuJoCo robot: a batch of one of :class:`BatchMujocoPlant`, on the scalar Plant protocol."""

from __future__ import annotations

import mujoco
import numpy as np

from ...types import Measurement, Pose, RobotParams, Truth
from ..terrain import Terrain
from .batch import BatchMujocoPlant
from .params import MAX_PHYSICS_DT, MujocoParams
from .worlds import Member

_ONE = np.ones(1, dtype=bool)


class MujocoPlant:
    """The robot in MuJoCo on a friction field; implements :class:`wmr_mj.types.Plant`.

    The same code as a batch (:class:`BatchMujocoPlant`), so a run alone and a run inside a
    batch give the same numbers. After editing :attr:`data` directly, call :meth:`refresh`
    before :meth:`measure`, :meth:`truth` or :meth:`problem` (:meth:`advance` reads it
    anew). Conventions (settling, unwrapped heading, friction below the hubs, period means of
    loads and forces) are in ``docs/physics.md``.

    Attributes:
        model, data: the compiled MuJoCo model and its data.
        body_ids: ids of the bodies ``chassis``, ``wheel_L``, ``wheel_R``.
        qpos_adr, dof_adr: ``qpos`` and ``qvel`` addresses of the free joint ``root`` (7 and 6
            entries) and of the wheel hinges ``wheel_L``, ``wheel_R``.
        batch: the batch of one behind this plant.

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
        self.batch = BatchMujocoPlant([member], physics_dt)
        self.robot, self.terrain, self.params = robot, terrain, params
        self.physics_dt = physics_dt
        self.model: mujoco.MjModel = self.batch.models[0]
        self.data: mujoco.MjData = self.batch.datas[0]
        self.body_ids = self.batch.body_ids
        self.qpos_adr = self.batch.qpos_adr
        self.dof_adr = self.batch.dof_adr

    @property
    def time(self) -> float:
        """Simulated time since the end of settling, s."""
        return int(self.batch.physics_steps[0]) * self.physics_dt

    @property
    def physics_steps(self) -> int:
        """Physics steps taken so far (settling excluded)."""
        return int(self.batch.physics_steps[0])

    @property
    def torques(self) -> tuple[float, float]:
        """``(tau_L, tau_R)`` the motors apply during the current control period, N m."""
        tau = self.batch.torques[0]
        return float(tau[0]), float(tau[1])

    def apply(self, tau_L: float, tau_R: float) -> None:
        """Command wheel torques (N m) for the next :meth:`advance`, saturated at the limit.

        A non-finite command is replaced by 0 and reported by :meth:`problem`.
        """
        self.batch.apply(np.array([tau_L], dtype=float), np.array([tau_R], dtype=float))

    def advance(self, dt: float) -> None:
        """Integrate ``dt`` seconds, a positive whole number of physics steps (else ParamError)."""
        self.batch.advance(dt, _ONE)

    def refresh(self) -> None:
        """Read the state from :attr:`data` again, after editing it directly."""
        self.batch.refresh()

    def measure(self) -> Measurement:
        """Ideal sensor readings now (see :meth:`BatchMujocoPlant.measure`)."""
        m = self.batch.measure()
        return Measurement(
            m.t,
            float(m.x[0]),
            float(m.y[0]),
            float(m.theta[0]),
            float(m.xdot[0]),
            float(m.ydot[0]),
            float(m.yaw_rate[0]),
            float(m.phi_L[0]),
            float(m.phi_R[0]),
            float(m.psi_L[0]),
            float(m.psi_R[0]),
        )

    def truth(self) -> Truth:
        """Ground truth now (see :class:`wmr_mj.types.Truth` and ``docs/physics.md``)."""
        t = self.batch.truth()
        return Truth(
            float(t.x[0]),
            float(t.y[0]),
            float(t.theta[0]),
            float(t.v[0]),
            float(t.omega[0]),
            float(t.skid_u[0]),
            float(t.slip_L[0]),
            float(t.slip_R[0]),
            float(t.mu_L[0]),
            float(t.mu_R[0]),
            float(t.normal_L[0]),
            float(t.normal_R[0]),
            bool(t.contact_L[0]),
            bool(t.contact_R[0]),
            float(t.Fx_L[0]),
            float(t.Fx_R[0]),
            float(t.Fy_L[0]),
            float(t.Fy_R[0]),
            float(t.slip_angle_L[0]),
            float(t.slip_angle_R[0]),
        )

    def problem(self) -> str | None:
        """Why the run should stop (bad command, non-finite state, MuJoCo warning), or None."""
        return self.batch.problems().get(0)
