"""B MuJoCo robots of one model structure, stepped together: :class:`wmr_mj.types.BatchPlant`.

Each member has its own ``MjModel`` and ``MjData`` (its robot's mass and inertia, its
terrain's patch geoms), so a member's numbers never depend on the batch: MuJoCo steps it
exactly as it would alone, and every law the plant adds (friction sampling, tyre forces,
motor limit, normal-load averaging) is element-wise over the batch axis. This module places
and settles the members and reads them out; :mod:`.stepping` takes them through a period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from ... import ops
from ...errors import ParamError
from ...types import BatchMeasurement, BatchTruth
from ..timing import whole_steps
from ..tire import slip_angle
from .contact import TireContact, TyreLaw, check_stiffness
from .friction import FrictionSampler
from .motor import saturate, torque_speed_limit
from .params import SLIP_GUARD
from .state import SIDES, wheel_slip
from .stepping import PeriodStepper
from .worlds import Member, Worlds


class BatchMujocoPlant:
    """B robots in MuJoCo, each on its own friction field (see the module's docstring).

    Each member is placed and settled as ``docs/physics.md`` describes (at rest for
    ``settle_time``, then ``x``, ``y``, heading, velocities and encoders reset exactly).

    Attributes:
        models, datas: each member's compiled model and data.
        physics_dt: physics step, s (one for the batch).
        body_ids, qpos_adr, dof_adr: ids and addresses, the same in every member.

    Args:
        members: the robots to build.
        physics_dt: physics step, s, in (0, 0.001].
        textures: keep the models' textures (False for a batch nobody renders: 1.4 MB a
            member less, the same physics).

    Raises:
        ParamError: for a physics step out of range, solver time constants shorter than two
            physics steps, a tyre too stiff for the step, or robot parameters the model cannot
            take; or :class:`ValueError` if the members' tyre kinds differ.
    """

    def __init__(self, members: Sequence[Member], physics_dt: float, textures: bool = True) -> None:
        if not members:
            raise ValueError("a batch needs at least one member")
        kinds = {m.params.tire for m in members}
        if len(kinds) != 1:
            raise ValueError(f"one tyre kind per batch, got {sorted(kinds)}")
        self.physics_dt = physics_dt
        self.members = tuple(members)
        self.worlds = w = Worlds(members, physics_dt, textures)
        self.models, self.datas = w.models, w.datas
        self.body_ids, self.qpos_adr, self.dof_adr = w.body_ids, w.qpos_adr, w.dof_adr
        self.tire = members[0].params.tire
        n = len(members)
        self._r = np.array([m.robot.r for m in members])
        self._limit = np.array([[m.robot.torque_limit] for m in members])  # (B, 1) N m
        self._psi0 = np.array([[m.params.motor_no_load_speed] for m in members])  # rad/s
        spin = np.array([w.spin_mass(i, m.robot.r) for i, m in enumerate(members)])
        self.contact: TireContact | None = None
        if self.tire != "coulomb":
            for mem, s in zip(members, spin, strict=True):
                why = check_stiffness(mem.params, float(s), mem.robot.m, physics_dt)
                if why:
                    raise ParamError("tire_relaxation_x", why, mem.params.tire_relaxation_x)
            mass = np.array([mem.robot.m for mem in members])
            law = TyreLaw(self.tire, [mem.params for mem in members], spin, mass)
            self.contact = TireContact(law)
        self.friction = FrictionSampler([m.terrain for m in members])
        f = w.force
        self._force_cols = [f[0], f[1], f[0] + 1, f[1] + 1] if f else []

        self.stepper = PeriodStepper(w, self.friction, self.contact, physics_dt, self._r)
        self._cmd = np.zeros((n, 2))
        self._bad: list[str | None] = [None] * n
        self._steps = np.zeros(n, dtype=np.int64)
        self._theta = np.zeros(n)
        self._yaw = np.zeros(n)
        self._settle()

    # ---------------------------------------------------------------- setup

    def _settle(self) -> None:
        """Place every member, let it settle at rest, then restart its clock at its pose.

        All members settle together (a tyre model's forces are computed for the batch each
        step; settling members one at a time cost B times that): each member's own data
        sees the same operations in the same order as it would alone.
        """
        w, everyone = self.worlds, np.ones(self.size, dtype=bool)
        pristine = [self._place(i, member) for i, member in enumerate(self.members)]
        self.stepper.resample(everyone)
        steps = [round(m.params.settle_time / self.physics_dt) for m in self.members]
        for n in sorted(set(steps) - {0}):
            self.stepper.run(n, np.array([k == n for k in steps]))
        for i, member in enumerate(self.members):
            self._restore_pose(i, member)
        w.gather(range(self.size))
        self._yaw = np.array(w.body().yaw, dtype=float)
        self.stepper.resample(everyone)
        for m, d, ring in zip(self.models, self.datas, pristine, strict=True):
            mujoco.mj_forward(m, d)
            # The clock restarts at 0: empty the sensor histories so the ring starts over too.
            d.history[:] = ring
        w.gather(range(self.size))
        self.stepper.normal = w.S[:, w.touch].copy()
        self.stepper.hit = self.stepper.normal > 0.0
        self._steps[:] = 0

    def _place(self, i: int, member: Member) -> np.ndarray:
        """Put member ``i`` at its initial pose, wheels on the floor; its empty history ring."""
        m, d, initial = self.models[i], self.datas[i], member.initial
        q, a = d.qpos, self.qpos_adr["root"]
        mujoco.mj_resetData(m, d)
        pristine = d.history.copy()  # an empty ring, its newest entry the last
        half = 0.5 * initial.theta
        q[a : a + 7] = [initial.x, initial.y, member.robot.r, math.cos(half), 0, 0, math.sin(half)]
        mujoco.mj_forward(m, d)
        return pristine

    def _restore_pose(self, i: int, member: Member) -> None:
        """Keep member ``i``'s settled height and tilt; restore x, y, heading; zero the rest."""
        m, d, initial, w = self.models[i], self.datas[i], member.initial, self.worlds
        q, a = d.qpos, self.qpos_adr["root"]
        qw, qx, qy, qz = q[a + 3 : a + 7].tolist()
        yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        half = 0.5 * (initial.theta - yaw)
        turn = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, turn, np.array([qw, qx, qy, qz]))
        q[a : a + 2] = [initial.x, initial.y]
        q[a + 3 : a + 7] = quat
        q[w.wheel_q] = 0.0
        d.qvel[:] = 0.0
        d.qacc_warmstart[:] = 0.0
        d.xfrc_applied[:] = 0.0
        if self.contact is not None:
            self.contact.ux[i] = 0.0
            self.contact.uy[i] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._theta[i] = initial.theta

    # ---------------------------------------------------------------- BatchPlant protocol

    @property
    def caution(self) -> float:
        """See :attr:`PeriodStepper.caution` (whole periods on patchy ground)."""
        return self.stepper.caution

    @caution.setter
    def caution(self, value: float) -> None:
        self.stepper.caution = value

    @property
    def counts(self) -> dict[str, int]:
        """Periods taken whole, whole but rolled back, and step by step (diagnostics)."""
        return self.stepper.counts

    @property
    def size(self) -> int:
        """B, the number of members."""
        return len(self.members)

    @property
    def physics_steps(self) -> np.ndarray:
        """Physics steps each member has taken (settling excluded), (B,) int64."""
        return self._steps.copy()

    @property
    def torques(self) -> np.ndarray:
        """``(tau_L, tau_R)`` each member's motors apply this control period, (B, 2) N m."""
        return self.worlds.torques()

    def apply(self, tau_L: np.ndarray, tau_R: np.ndarray) -> None:
        """Command wheel torques, (B,) N m each; saturated, a non-finite one replaced by 0."""
        cmd, bad = saturate(np.array((tau_L, tau_R), dtype=float).T, self._limit)
        if bad.any():
            for i in np.flatnonzero(bad.any(axis=1)).tolist():
                if self._bad[i] is None:
                    name, tau = ("tau_L", tau_L[i]) if bad[i, 0] else ("tau_R", tau_R[i])
                    self._bad[i] = f"non-finite torque command {name}={tau}"
        self._cmd = cmd

    def substeps(self, dt: float) -> int:
        """Physics steps in ``dt`` seconds; ParamError unless a positive whole number."""
        return whole_steps(dt, self.physics_dt)

    def advance(self, dt: float, active: np.ndarray) -> None:
        """Integrate ``dt`` s for the ``active`` (B,) members; the motor limit at the start."""
        n = self.substeps(dt)
        members = np.array(active, dtype=bool)
        ids = np.flatnonzero(members).tolist()
        if not ids:
            return
        w = self.worlds  # gathered at the end of the last period (or by refresh)
        tau = torque_speed_limit(self._cmd, w.V[:, w.wheel_v], self._limit, self._psi0)
        for i in ids:
            w.set_torques(i, tau[i])
        self.stepper.run(n, members)
        yaw = self.worlds.body().yaw
        turn = ops.angle_step(yaw, self._yaw)
        if len(ids) == self.size:
            self._steps += n
            self._theta, self._yaw = self._theta + turn, yaw
        else:
            self._steps[ids] += n
            self._theta = np.where(members, self._theta + turn, self._theta)
            self._yaw = np.where(members, yaw, self._yaw)

    def refresh(self) -> None:
        """Read every member's state from its ``MjData`` again (after it was edited directly)."""
        self.worlds.gather(range(self.size))

    def measure(self) -> BatchMeasurement:
        """Ideal sensors of every member: pose, axle-centre velocity (world), gyro, encoders."""
        body, w = self.worlds.body(), self.worlds
        phi, psi = w.Q[:, w.wheel_q], w.V[:, w.wheel_v]  # copies (fancy indexing)
        return BatchMeasurement(
            t=float(self._steps.max()) * self.physics_dt,
            x=body.x,
            y=body.y,
            theta=self._theta,
            xdot=body.vx,
            ydot=body.vy,
            yaw_rate=body.oz,
            phi_L=phi[:, 0],
            phi_R=phi[:, 1],
            psi_L=psi[:, 0],
            psi_R=psi[:, 1],
        )

    def truth(self) -> BatchTruth:
        """Ground truth of every member (definitions in ``docs/physics.md``)."""
        body, w = self.worlds.body(), self.worlds
        c, s = np.cos(self._theta), np.sin(self._theta)
        V_x, V_y = body.hub_velocity(c, s, SIDES)
        slip = wheel_slip(self._r[:, None] * w.V[:, w.wheel_v], V_x, SLIP_GUARD)
        mu = (
            self.friction.mu_below(*body.hubs(SIDES))
            if self.stepper.patchy
            else self.friction.mu.copy()
        )
        if self.contact is None:
            # The sensor gives the wheel's force on the floor; the floor's on the wheel is minus it.
            fw = -w.S[:, self._force_cols]  # (B, 4): x_L, x_R, y_L, y_R
            fwx, fwy = fw[:, :2], fw[:, 2:]
            F_x, F_y = fwx * c[:, None] + fwy * s[:, None], fwy * c[:, None] - fwx * s[:, None]
        else:
            forces = self.stepper.forces.copy()
            F_x, F_y = forces[:, :, 0], forces[:, :, 1]
        angle = slip_angle(V_y, V_x, SLIP_GUARD)
        normal, hit = self.stepper.normal.copy(), self.stepper.hit.astype(float)
        return BatchTruth(
            x=body.x,
            y=body.y,
            theta=self._theta,
            v=body.vx * c + body.vy * s,
            omega=body.oz,
            skid_u=-body.vx * s + body.vy * c,
            slip_L=slip[:, 0],
            slip_R=slip[:, 1],
            mu_L=mu[:, 0],
            mu_R=mu[:, 1],
            normal_L=normal[:, 0],
            normal_R=normal[:, 1],
            contact_L=hit[:, 0],
            contact_R=hit[:, 1],
            Fx_L=F_x[:, 0],
            Fx_R=F_x[:, 1],
            Fy_L=F_y[:, 0],
            Fy_R=F_y[:, 1],
            slip_angle_L=angle[:, 0],
            slip_angle_R=angle[:, 1],
        )

    def problems(self) -> dict[int, str]:
        """Members that must stop: a bad command, a non-finite state, a MuJoCo warning."""
        out: dict[int, str] = {}
        w = self.worlds
        finite = np.asarray(np.isfinite(w.Q).all(axis=1) & np.isfinite(w.V).all(axis=1))
        dt = self.physics_dt
        for i, ok in enumerate(finite.tolist()):
            if self._bad[i] is not None:
                out[i] = str(self._bad[i])
            elif not ok:
                out[i] = f"non-finite MuJoCo state at t = {float(self._steps[i]) * dt:.4f} s"
            else:
                warning = w.warning(i)
                if warning is not None:
                    out[i] = f"{warning} by t = {float(self._steps[i]) * dt:.4f} s"
        return out
