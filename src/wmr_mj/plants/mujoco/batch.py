"""B MuJoCo robots of one model structure, stepped together: :class:`wmr_mj.types.BatchPlant`.

Each member has its own ``MjModel`` and ``MjData`` (its robot's mass and inertia, its
terrain's patch geoms), so a member's numbers never depend on the batch: MuJoCo steps it
exactly as it would alone, and every law the plant adds (friction sampling, tyre forces,
motor limit, normal-load averaging) is element-wise over the batch axis. Where no Python is
needed between physics steps (Coulomb contact, and on patchy ground while no hub can reach a
patch edge) a member takes its whole control period in one ``mj_step(m, d, n)`` call and the
sensor histories of :func:`~wmr_mj.plants.mujoco.model.build_spec` give the per-step values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from ... import ops
from ...errors import ParamError
from ...types import BatchMeasurement, BatchTruth
from ..tire import slip_angle
from .contact import TireContact, check_stiffness
from .friction import FrictionSampler
from .model import HISTORY
from .motor import saturate, torque_speed_limit
from .params import SLIP_GUARD
from .state import SIDES, BodyState, batch_body_state, wheel_slip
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

    Raises:
        ParamError: for a physics step out of range, solver time constants shorter than two
            physics steps, a tyre too stiff for the step, or robot parameters the model cannot
            take; or :class:`ValueError` if the members' tyre kinds differ.
    """

    def __init__(self, members: Sequence[Member], physics_dt: float) -> None:
        if not members:
            raise ValueError("a batch needs at least one member")
        kinds = {m.params.tire for m in members}
        if len(kinds) != 1:
            raise ValueError(f"one tyre kind per batch, got {sorted(kinds)}")
        self.physics_dt = physics_dt
        self.members = tuple(members)
        self.worlds = w = Worlds(members, physics_dt)
        self.models, self.datas = w.models, w.datas
        self.body_ids, self.qpos_adr, self.dof_adr = w.body_ids, w.qpos_adr, w.dof_adr
        self.tire = members[0].params.tire
        n = len(members)
        self._r = np.array([m.robot.r for m in members])
        self._b = np.array([m.robot.b for m in members])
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
            self.contact = TireContact(self.tire, [mem.params for mem in members], spin, mass)
        self.friction = FrictionSampler([m.terrain for m in members])
        self._patchy = not bool(self.friction.uniform.all())
        f = w.force
        self._force_cols = [f[0], f[1], f[0] + 1, f[1] + 1] if f else []

        self._cmd = np.zeros((n, 2))
        self._bad: list[str | None] = [None] * n
        self._steps = np.zeros(n, dtype=np.int64)
        self._theta = np.zeros(n)
        self._yaw = np.zeros(n)
        self._normal = np.zeros((n, 2))
        self._hit = np.zeros((n, 2), dtype=bool)
        self._forces = np.zeros((n, 2, 2))  # period means of (F_x, F_y) of each wheel, N
        self._fz = np.zeros((n, 2))
        # Periods taken whole, whole but rolled back, and step by step (coulomb; diagnostics).
        self.counts = {"whole": 0, "rolled_back": 0, "single": 0}
        empty = batch_body_state(w.Q[:0, :7], w.V[:0, :6], self._b[:0])
        self._cache: tuple[int, BodyState] = (-1, empty)
        # A period is tried whole when a hub's headroom exceeds this many times its last
        # period's travel (plus 0.1 mm); 0 tries every period whole (tests force rollbacks).
        self.caution = 3.0
        self._moved = np.full(n, math.inf)  # hub displacement a step in the last period, m
        for i, member in enumerate(members):
            self._place(i, member)

    # ---------------------------------------------------------------- setup

    def _place(self, i: int, member: Member) -> None:
        m, d, initial, w = self.models[i], self.datas[i], member.initial, self.worlds
        q, a = d.qpos, self.qpos_adr["root"]
        mujoco.mj_resetData(m, d)
        pristine = d.history.copy()  # an empty ring, its newest entry the last
        half = 0.5 * initial.theta
        q[a : a + 7] = [initial.x, initial.y, member.robot.r, math.cos(half), 0, 0, math.sin(half)]
        mujoco.mj_forward(m, d)
        only = np.zeros(self.size, dtype=bool)
        only[i] = True
        self._resample(only)
        n = round(member.params.settle_time / self.physics_dt)
        if n:
            self._run(n, only)
        # Keep the settled height and tilt; restore x, y and heading exactly; zero the rest.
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
        w.gather([i])
        self._yaw[i] = self._body().yaw[i]
        self._resample(only)
        mujoco.mj_forward(m, d)
        # The clock restarts at 0: empty the sensor histories so the ring starts over too.
        d.history[:] = pristine
        w.gather([i])
        self._normal[i] = w.S[i, w.touch]
        self._hit[i] = self._normal[i] > 0.0
        self._steps[i] = 0

    # ---------------------------------------------------------------- state

    def _body(self) -> BodyState:
        """The chassis state of the last gather (computed once per gather)."""
        w = self.worlds
        if self._cache[0] != w.version:
            self._cache = (w.version, batch_body_state(w.Q[:, w.root_q], w.V[:, w.root_v], self._b))
        return self._cache[1]

    def _hubs_now(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs from the last gathered ``qpos``, (B, 2) each, m."""
        return self._body().hubs(SIDES)

    def _resample(self, members: np.ndarray) -> None:
        """Sample every wheel of ``members`` where its hub is now and write it into the model."""
        ids = np.flatnonzero(members).tolist()
        self.worlds.gather(ids)
        hx, hy = self._hubs_now()
        self.friction.forget(ids)
        self.friction.sample(hx, hy, ids)
        for i in ids:
            for side in (0, 1):
                self.worlds.set_mu(i, side, float(self.friction.mu[i, side]))

    # ---------------------------------------------------------------- stepping

    def _run(self, n: int, members: np.ndarray) -> None:
        """Take ``n`` physics steps for ``members`` (gathered); period means of loads, forces."""
        w = self.worlds
        ids = np.flatnonzero(members).tolist()
        full = len(ids) == self.size
        sums = np.zeros((self.size, 2))
        hit = np.zeros((self.size, 2), dtype=bool)
        fsum = np.zeros((self.size, 2, 2))
        patchy = self._patchy and bool((members & ~self.friction.uniform).any())
        if patchy:
            start_x, start_y = self._hubs_now()
        done = 0
        while done < n:
            k = min(HISTORY, n - done)
            if done:
                w.gather(ids)
            if self.contact is None:
                self._chunk_coulomb(k, members, ids, sums, hit, patchy)
            else:
                self._chunk_tire(k, members, ids, sums, hit, fsum)
            done += k
        w.gather(ids)
        if full:
            self._normal, self._hit, self._forces = sums / n, hit, fsum / n
        else:
            self._normal[ids] = sums[ids] / n
            self._hit[ids] = hit[ids]
            self._forces[ids] = fsum[ids] / n
        if patchy:
            end_x, end_y = self._hubs_now()
            moved = np.hypot(end_x - start_x, end_y - start_y).max(axis=1) / n
            self._moved[ids] = moved[ids]

    def _chunk_coulomb(
        self,
        k: int,
        members: np.ndarray,
        ids: list[int],
        sums: np.ndarray,
        hit: np.ndarray,
        patchy: bool,
    ) -> None:
        fr, w = self.friction, self.worlds
        fast, fast_ids, slow_ids = members, ids, []
        if patchy:
            # Whole periods where no hub can reach a patch edge: ground without patches, or
            # headroom well beyond the last period's travel (checked afterwards from the hub
            # histories, rolled back and redone step by step if a hub did get that far).
            hx, hy = self._hubs_now()
            room = fr.headroom(hx, hy).min(axis=1) > self.caution * (k * self._moved + 1e-4)
            fast = members & (fr.uniform | room)
            fast_ids = np.flatnonzero(fast).tolist()
            slow_ids = np.flatnonzero(members & ~fast).tolist()
        step = mujoco.mj_step
        uniform = fr.uniform
        for i in fast_ids:
            if not uniform[i]:
                w.save(i)
            step(self.models[i], self.datas[i], k)
        w.gather_history(fast_ids)
        order = w.last_steps(k)
        if patchy:
            rolled = 0
            for i in fast_ids:
                if uniform[i]:
                    continue
                px, py = w.hub_history(i, order[i])
                if not fr.stayed(px, py, i):
                    w.restore(i)
                    fast[i] = False
                    slow_ids.append(i)
                    rolled += 1
            self.counts["rolled_back"] += rolled
            self.counts["whole"] += len(fast_ids) - rolled
            self.counts["single"] += len(slow_ids)
        touch = w.touch_history(order)
        every = len(fast_ids) == self.size and not slow_ids
        for j in range(k):  # in time order, as the sums of single steps would add up
            f = touch[:, :, j] if every else np.where(fast[:, None], touch[:, :, j], 0.0)
            sums += f
            hit |= f > 0.0
        if slow_ids:
            slow = np.zeros(self.size, dtype=bool)
            slow[slow_ids] = True
            self._one_by_one(k, slow, sorted(slow_ids), sums, hit)

    def _one_by_one(
        self, k: int, members: np.ndarray, ids: list[int], sums: np.ndarray, hit: np.ndarray
    ) -> None:
        """``k`` single physics steps, friction sampled and written before each."""
        w = self.worlds
        step = mujoco.mj_step
        w.gather(ids)  # after a rollback
        on = members[:, None]
        for _ in range(k):
            hx, hy = self._hubs_now()
            changed = self.friction.sample(hx, hy, ids)
            for i in ids:
                for side in np.flatnonzero(changed[i]).tolist():
                    w.set_mu(i, side, float(self.friction.mu[i, side]))
                step(self.models[i], self.datas[i])
            w.gather(ids)
            f = np.where(on, w.S[:, w.touch], 0.0)
            sums += f
            hit |= f > 0.0

    def _chunk_tire(
        self,
        k: int,
        members: np.ndarray,
        ids: list[int],
        sums: np.ndarray,
        hit: np.ndarray,
        fsum: np.ndarray,
    ) -> None:
        """``k`` physics steps with the tyre model's forces, computed for the batch each step."""
        assert self.contact is not None
        w = self.worlds
        step = mujoco.mj_step
        on = members[:, None]
        fz = np.where(on, w.S[:, w.touch], self._fz)
        for _ in range(k):
            if self._patchy:
                hx, hy = self._hubs_now()
                self.friction.sample(hx, hy, ids)
            F_x, F_y, wrench = self.contact.step(
                self._body(), w.V[:, w.wheel_v], self._r, fz, self.friction.mu,
                self.physics_dt, members,
            )  # fmt: skip
            for i in ids:
                w.set_wrench(i, wrench[i])
                step(self.models[i], self.datas[i])
            w.gather(ids)
            fz = np.where(on, w.S[:, w.touch], fz)
            sums += fz
            hit |= fz > 0.0
            fsum[:, :, 0] += F_x
            fsum[:, :, 1] += F_y
        self._fz = fz

    # ---------------------------------------------------------------- BatchPlant protocol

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
        h = self.physics_dt
        n = round(dt / h) if math.isfinite(dt) else 0
        if n < 1 or abs(n * h - dt) > 1e-6 * h:
            raise ParamError("dt", f"a positive whole multiple of physics_dt = {h} s", dt)
        return n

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
        self._run(n, members)
        yaw = self._body().yaw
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
        body, w = self._body(), self.worlds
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
        body, w = self._body(), self.worlds
        c, s = np.cos(self._theta), np.sin(self._theta)
        V_x, V_y = body.hub_velocity(c, s, SIDES)
        slip = wheel_slip(self._r[:, None] * w.V[:, w.wheel_v], V_x, SLIP_GUARD)
        mu = self.friction.mu_below(*body.hubs(SIDES)) if self._patchy else self.friction.mu.copy()
        if self.contact is None:
            # The sensor gives the wheel's force on the floor; the floor's on the wheel is minus it.
            fw = -w.S[:, self._force_cols]  # (B, 4): x_L, x_R, y_L, y_R
            fwx, fwy = fw[:, :2], fw[:, 2:]
            F_x, F_y = fwx * c[:, None] + fwy * s[:, None], fwy * c[:, None] - fwx * s[:, None]
        else:
            forces = self._forces.copy()
            F_x, F_y = forces[:, :, 0], forces[:, :, 1]
        angle = slip_angle(V_y, V_x, SLIP_GUARD)
        normal, hit = self._normal.copy(), self._hit.astype(float)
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
