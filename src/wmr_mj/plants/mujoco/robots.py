"""MuJoCo robots of one model structure: built, settled and stepped once, over lanes.

Each member has its own ``MjModel`` and ``MjData`` (its robot's mass and inertia, its
terrain's patch geoms), so a member's numbers never depend on the batch: MuJoCo steps it
exactly as it would alone, and every law the plant adds (friction sampling, tyre forces,
motor limit, normal-load averaging) is element-wise over the members. :class:`MujocoRobots`
holds B members on arrays or one on floats (:mod:`.lanes`), with the same code and the same
bits; :class:`~.batch.BatchMujocoPlant` and :class:`~.plant.MujocoPlant` give it the batch's
and the lone robot's interface. :mod:`.stepping` takes the members through a period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from ... import ops
from ...errors import ParamError
from ..ground import ground_of
from ..timing import whole_steps
from .contact import ContactLaw, TireContact, check_stiffness
from .float_lanes import FloatLanes
from .friction import FrictionSampler
from .lanes import ArrayLanes, Lanes, col
from .motor import saturate, torque_speed_limit
from .stepping import PeriodStepper
from .truth import truth_fields
from .worlds import Member, Worlds


class MujocoRobots:
    """Robots in MuJoCo, each on its own friction field (see the module's docstring).

    Each member is placed and settled as ``docs/physics.md`` describes (at rest for
    ``settle_time``, then ``x``, ``y``, heading, velocities and encoders reset exactly).

    Attributes:
        models, datas: each member's compiled model and data (a batch's data holds its member
            as it was settled; the member then steps as a row of ``worlds.rows``).
        physics_dt: physics step, s (one for all members).
        body_ids, qpos_adr, dof_adr: ids and addresses, the same in every member.
        lanes: how per-member and per-wheel values are held (arrays, or floats for ``lone``).
        steps: physics steps each member has taken (settling excluded): (B,) int64, or an
            int for ``lone``.

    Args:
        members: the robots to build.
        physics_dt: physics step, s, in (0, 0.001].
        textures: keep the models' textures (False for a batch nobody renders: 1.4 MB a
            member less, the same physics).
        lone: one member on Python floats (:class:`~.float_lanes.FloatLanes`).

    Raises:
        ParamError: for a physics step out of range, solver time constants shorter than two
            physics steps, a tyre too stiff for the step, or robot parameters the model cannot
            take; or :class:`ValueError` if the members' tyre kinds differ.
    """

    def __init__(
        self,
        members: Sequence[Member],
        physics_dt: float,
        textures: bool = True,
        lone: bool = False,
    ) -> None:
        if not members:
            raise ValueError("a batch needs at least one member")
        if lone and len(members) != 1:
            raise ValueError(f"a lone plant has one member, got {len(members)}")
        kinds = {m.params.tire for m in members}
        if len(kinds) != 1:
            raise ValueError(f"one tyre kind per batch, got {sorted(kinds)}")
        self.physics_dt = physics_dt
        self.members = tuple(members)
        self.worlds = w = Worlds(members, physics_dt, textures, as_rows=not lone)
        self.models, self.datas = w.models, w.datas
        self.body_ids, self.qpos_adr, self.dof_adr = w.body_ids, w.qpos_adr, w.dof_adr
        self.tire = members[0].params.tire
        self.grounds = [ground_of(m.terrain) for m in members]
        if len(set(self.grounds)) != 1:
            raise ValueError(f"one ground per batch, got {sorted(map(str, set(self.grounds)))}")
        L: Lanes = FloatLanes(w) if lone else ArrayLanes(w)
        self.lanes = L
        n = len(members)
        self._r_each = L.members([m.robot.r for m in members])  # m
        self._b_each = L.members([m.robot.b for m in members])  # m
        self._r = col(self._r_each)
        self._limit_each = L.members([m.robot.torque_limit for m in members])  # N m
        self._limit = col(self._limit_each)
        self._psi0 = col(L.members([m.params.motor_no_load_speed for m in members]))  # rad/s
        spin = np.array([w.spin_mass(i, m.robot.r) for i, m in enumerate(members)])
        self.contact: TireContact | None = None
        if self.tire != "coulomb":
            for mem, s in zip(members, spin, strict=True):
                why = check_stiffness(mem.params, float(s), mem.robot.m, physics_dt)
                if why:
                    raise ParamError("tire_relaxation_x", why, mem.params.tire_relaxation_x)
            mass = np.array([mem.robot.m for mem in members])
            law = ContactLaw(self.tire, [mem.params for mem in members], spin, mass)
            self.contact = TireContact(law.member(0) if lone else law, L, self.grounds[0])
        self.friction = FrictionSampler([m.terrain for m in members])
        self.stepper = PeriodStepper(w, L, self.friction, self.contact, physics_dt, self._r)
        self._all, self._size = list(range(n)), n
        self._cmd = L.zeros()
        self._bad: list[str | None] = [None] * n
        self.steps: Any = 0 if lone else np.zeros(n, dtype=np.int64)
        self._theta = L.members([m.initial.theta for m in members])
        self._yaw: Any = 0.0
        self._sub_dt, self._sub_n = math.nan, 0
        self._settle()
        if not lone:
            w.start_rows()  # a batch steps as rows of one mujoco.batch.Batch from here on

    # ---------------------------------------------------------------- setup

    def _settle(self) -> None:
        """Place every member, let it settle at rest, then restart its clock at its pose.

        All members settle together (a tyre model's forces are computed for the batch each
        step; settling members one at a time cost B times that): each member's own data
        sees the same operations in the same order as it would alone.
        """
        L, everyone = self.lanes, self._all
        pristine = [self._place(i, member) for i, member in enumerate(self.members)]
        self.stepper.resample(everyone)
        steps = [round(m.params.settle_time / self.physics_dt) for m in self.members]
        for n in sorted(set(steps) - {0}):
            self.stepper.run(n, [i for i, k in enumerate(steps) if k == n])
        for i, member in enumerate(self.members):
            self._restore_pose(i, member)
        L.gather(everyone)
        self._yaw = L.body().yaw
        self.stepper.resample(everyone)
        for m, d, ring in zip(self.models, self.datas, pristine, strict=True):
            mujoco.mj_forward(m, d)
            # The clock restarts at 0: empty the sensor histories so the ring starts over too.
            d.history[:] = ring
        L.gather(everyone)
        self.stepper.normal = L.touch()
        self.stepper.hit = [f > 0.0 for f in self.stepper.normal]

    def _place(self, i: int, member: Member) -> np.ndarray:
        """Put member ``i`` at its initial pose, wheels on the ground; its empty history ring."""
        m, d, initial = self.models[i], self.datas[i], member.initial
        q, a = d.qpos, self.qpos_adr["root"]
        mujoco.mj_resetData(m, d)
        pristine = d.history.copy()  # an empty ring, its newest entry the last
        place = self.grounds[i].place
        q[a : a + 7] = place(initial.x, initial.y, initial.theta, member.robot.r)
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
            self.contact.relax(i)
        d.time = 0.0
        mujoco.mj_forward(m, d)

    # ---------------------------------------------------------------- one period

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

    def command(self, tau_L: Any, tau_R: Any) -> None:
        """Command wheel torques (N m, one a member); saturated, a non-finite one replaced by 0."""
        L, limit = self.lanes, self._limit_each
        c_L, bad_L = saturate(tau_L, limit)
        c_R, bad_R = saturate(tau_R, limit)
        self._cmd = L.pair(c_L, c_R)
        if ops.any_true(bad_L | bad_R):
            given = zip(L.each(bad_L), L.each(bad_R), L.each(tau_L), L.each(tau_R), strict=True)
            for i, (left, right, t_L, t_R) in enumerate(given):
                if (left or right) and self._bad[i] is None:
                    name, tau = ("tau_L", t_L) if left else ("tau_R", t_R)
                    self._bad[i] = f"non-finite torque command {name}={tau}"

    def substeps(self, dt: float) -> int:
        """Physics steps in ``dt`` seconds; ParamError unless a positive whole number."""
        if dt != self._sub_dt:  # every period asks with the same dt: check it once
            self._sub_n, self._sub_dt = whole_steps(dt, self.physics_dt), dt
        return self._sub_n

    def step_period(self, n: int, ids: list[int]) -> None:
        """Take ``n`` physics steps of the members ``ids``; the motor limit at the start."""
        L = self.lanes
        limit, psi0 = self._limit, self._psi0
        tau = []
        for c, psi in zip(self._cmd, L.start_speeds(), strict=True):
            tau.append(torque_speed_limit(c, psi, limit, psi0))
        L.set_torques(ids, tau)
        self.stepper.run(n, ids)
        yaw = L.body().yaw
        turn = ops.angle_step(yaw, self._yaw)
        on: Any = True if len(ids) == self._size else L.mask(ids)
        if on is True:
            self.steps += n
            self._theta, self._yaw = self._theta + turn, yaw
        else:
            self.steps[ids] += n
            self._theta = np.where(on, self._theta + turn, self._theta)
            self._yaw = np.where(on, yaw, self._yaw)

    def refresh(self) -> None:
        """Read every member's state again (a lone plant's ``MjData`` after a direct edit)."""
        self.lanes.gather(self._all)

    # ---------------------------------------------------------------- readings

    def measure(self) -> Any:
        """Ideal sensors: pose, axle-centre velocity (world), gyro, encoders.

        A :class:`~wmr_mj.types.Measurement` of floats, or a
        :class:`~wmr_mj.types.BatchMeasurement` (``t`` the latest member's).
        """
        L, steps = self.lanes, self.steps
        latest = steps.max() if isinstance(steps, np.ndarray) else steps
        return L.measurement(float(latest) * self.physics_dt, L.body(), self._theta)

    def truth_inputs(self) -> tuple[Any, ...]:
        """What the truth needs now, :data:`~.truth.INPUTS` in order (floats, or (B,) each)."""
        L, st = self.lanes, self.stepper
        body, fr = L.body(), self.friction
        mu = L.of(fr.mu_below(*L.hub_arrays())) if st.patchy else L.of(fr.mu)
        # Coulomb: the floor's force on each wheel, world axes; else the tyre model's means
        coulomb = self.contact is None
        forces = L.contact_forces() if coulomb else L.columns(st.forces_x, st.forces_y)
        return (
            body.x, body.y, self._theta, body.vx, body.vy, body.ox, body.oy, body.oz,
            body.r01, body.r11, body.r21,
            *L.columns(L.wheel_speeds(), mu, st.normal, st.hit), *forces,
        )  # fmt: skip

    def truth(self) -> Any:
        """Ground truth (``docs/physics.md``): a :class:`~wmr_mj.types.Truth` or a batch's."""
        fields = truth_fields(self.truth_inputs(), self._r_each, self._b_each, self.contact is None)
        return self.lanes.record(*fields)

    def truth_block(self, inputs: np.ndarray) -> tuple[np.ndarray, ...]:
        """The truth of many periods at once from their :meth:`truth_inputs`.

        Args:
            inputs: (inputs, periods) for a lone member, (inputs, periods, B) for a batch.

        Returns:
            The fields of :class:`~wmr_mj.types.Truth` in order, (periods,) or (periods, B)
            each (``contact_*`` 1.0 / 0.0): the bits :meth:`truth` gives period by period.
        """
        with np.errstate(all="ignore"):  # members that diverged carry NaN; they stopped
            return truth_fields(tuple(inputs), self._r_each, self._b_each, self.contact is None)

    def problems(self) -> dict[int, str]:
        """Members that must stop: a bad command, a non-finite state, a MuJoCo warning."""
        finite, warned, bad = self.lanes.finite(), self.worlds.warned(), self._bad
        suspects = [i for i in range(self.size) if not finite[i] or warned[i] or bad[i]]
        if not suspects:
            return {}
        steps = self.lanes.each(self.steps)
        reasons = {i: self.stop_reason(i, finite[i], steps[i]) for i in suspects}
        return {i: why for i, why in reasons.items() if why is not None}

    def stop_reason(self, i: int, finite: bool, steps: int) -> str | None:
        """Why member ``i`` (its state ``finite`` or not, ``steps`` taken) must stop, or None."""
        bad = self._bad[i]
        if bad is not None:
            return bad
        if not finite:
            return f"non-finite MuJoCo state at t = {float(steps) * self.physics_dt:.4f} s"
        warning = self.worlds.warning(i)
        if warning is None:
            return None
        return f"{warning} by t = {float(steps) * self.physics_dt:.4f} s"
