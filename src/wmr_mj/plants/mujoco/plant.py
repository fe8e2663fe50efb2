"""One MuJoCo robot on the scalar Plant protocol: the batch's laws, on Python floats.

A run alone cannot afford numpy on size-1 arrays (a microsecond an operation, some 300 of
them a control period, and some 100 a physics step under a tyre model). This plant therefore
steps its member itself and evaluates the laws of :mod:`.state`, :mod:`.motor`, :mod:`.contact`
and :mod:`wmr_mj.plants.tire` on floats, in the order :class:`BatchMujocoPlant` does on
arrays, so a member alone gives the bits it gives inside any batch (``tests/test_batch.py``).
Building and settling are the batch's (a batch of one). Conventions (settling, unwrapped
heading, friction below the hubs, period means of loads and forces) are in
``docs/physics.md``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ... import ops
from ...types import Measurement, Pose, RobotParams, Truth
from ..terrain import Terrain
from ..tire import slip_angle
from .batch import BatchMujocoPlant
from .contact import patch_step, world_wrench
from .model import HISTORY
from .motor import saturate, torque_speed_limit
from .params import MAX_PHYSICS_DT, SLIP_GUARD, MujocoParams
from .state import BodyState, body_state, wheel_slip
from .worlds import Member

_WHEELS = ((0, 1.0), (1, -1.0))  # (column, side): left, right


class MujocoPlant:
    """The robot in MuJoCo on a friction field; implements :class:`wmr_mj.types.Plant`.

    After editing :attr:`data` directly, call :meth:`refresh` before :meth:`measure`,
    :meth:`truth` or :meth:`problem` (:meth:`advance` reads it anew).

    Attributes:
        model, data: the compiled MuJoCo model and its data.
        body_ids: ids of the bodies ``chassis``, ``wheel_L``, ``wheel_R``.
        qpos_adr, dof_adr: ``qpos`` and ``qvel`` addresses of the free joint ``root`` (7 and 6
            entries) and of the wheel hinges ``wheel_L``, ``wheel_R``.
        batch: the batch of one that built and settled the robot.
        caution: as :attr:`BatchMujocoPlant.caution` (whole periods on patchy ground).
        counts: periods taken whole, whole but rolled back, and step by step.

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
        initial = initial or Pose()
        self.batch = BatchMujocoPlant([Member(robot, terrain, params, initial)], physics_dt)
        self.robot, self.terrain, self.params = robot, terrain, params
        self.physics_dt = physics_dt
        b = self.batch
        self.model: mujoco.MjModel = b.models[0]
        self.data: mujoco.MjData = b.datas[0]
        self.body_ids, self.qpos_adr, self.dof_adr = b.body_ids, b.qpos_adr, b.dof_adr
        w = self.worlds = b.worlds
        self.friction = b.friction
        self._patchy = not bool(self.friction.uniform[0])
        self.caution = b.caution
        self.counts = {"whole": 0, "rolled_back": 0, "single": 0}
        self._qa, self._va = self.qpos_adr["root"], self.dof_adr["root"]
        self._wq, self._wv = w.wheel_q, w.wheel_v
        self._acts = [self.model.actuator(f"motor_{s}").id for s in "LR"]
        self._touch = w.touch
        f = w.force
        self._force = [f[0], f[1], f[0] + 1, f[1] + 1] if f else []
        self._r, self._b = robot.r, robot.b
        self._limit, self._psi0 = robot.torque_limit, params.motor_no_load_speed
        # The state the batch left after settling: heading as placed, loads of the last step.
        self._steps = 0
        self._cmd = (0.0, 0.0)
        self._bad: str | None = None
        self._moved = float(b.stepper.moved[0])  # from settling, as the batch has it
        self._stale = True
        self._q: list[float] = []
        self._v: list[float] = []
        self._body_state: BodyState | None = None
        self._theta = initial.theta
        self._yaw = self._body().yaw
        s = self.data.sensordata
        self._normal = (float(s[self._touch[0]]), float(s[self._touch[1]]))
        self._hit = (self._normal[0] > 0.0, self._normal[1] > 0.0)
        # Under a tyre model: the member's law on floats, its patches' deformation, the
        # friction below its hubs and the period means of its tyre forces, as settling left them.
        self._law = None if b.contact is None else b.contact.law.member(0)
        self._ux = [0.0, 0.0] if b.contact is None else b.contact.ux[0].tolist()
        self._uy = [0.0, 0.0] if b.contact is None else b.contact.uy[0].tolist()
        self._mu = self.friction.mu[0].tolist()
        forces = b.stepper.forces[0].tolist()
        self._forces = (forces[0][0], forces[1][0], forces[0][1], forces[1][1])  # x_L x_R y_L y_R

    # ---------------------------------------------------------------- state on floats

    def _body(self) -> BodyState:
        """The chassis state of ``data`` now (read once after each change)."""
        if self._stale or self._body_state is None:
            q, v = self._q, self._v
            q[:], v[:] = self.data.qpos.tolist(), self.data.qvel.tolist()
            a, va = self._qa, self._va
            self._body_state = body_state(
                (q[a], q[a + 1], q[a + 2]),
                (q[a + 3], q[a + 4], q[a + 5], q[a + 6]),
                (v[va], v[va + 1]),
                (v[va + 3], v[va + 4], v[va + 5]),
                self._b,
            )
            self._stale = False
        return self._body_state

    def _hub_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs as the friction sampler takes them, (1, 2) each, m."""
        body = self._body()
        (lx, ly), (rx, ry) = body.hubs(1.0), body.hubs(-1.0)
        return np.array([[lx, rx]]), np.array([[ly, ry]])

    # ---------------------------------------------------------------- Plant protocol

    @property
    def time(self) -> float:
        """Simulated time since the end of settling, s."""
        return self.physics_steps * self.physics_dt

    @property
    def physics_steps(self) -> int:
        """Physics steps taken so far (settling excluded)."""
        return self._steps

    @property
    def torques(self) -> tuple[float, float]:
        """``(tau_L, tau_R)`` the motors apply during the current control period, N m."""
        ctrl = self.data.ctrl
        return float(ctrl[self._acts[0]]), float(ctrl[self._acts[1]])

    def apply(self, tau_L: float, tau_R: float) -> None:
        """Command wheel torques (N m) for the next :meth:`advance`, saturated at the limit.

        A non-finite command is replaced by 0 and reported by :meth:`problem`.
        """
        left, bad_L = saturate(float(tau_L), self._limit)
        right, bad_R = saturate(float(tau_R), self._limit)
        if (bad_L or bad_R) and self._bad is None:
            name, tau = ("tau_L", tau_L) if bad_L else ("tau_R", tau_R)
            self._bad = f"non-finite torque command {name}={tau}"
        self._cmd = (left, right)

    def advance(self, dt: float) -> None:
        """Integrate ``dt`` seconds, a positive whole number of physics steps (else ParamError)."""
        n = self.batch.substeps(dt)
        self._stale = True
        v, ctrl = self.data.qvel, self.data.ctrl  # read anew: the data may have been edited
        for side in (0, 1):
            psi = float(v[self._wv[side]])
            ctrl[self._acts[side]] = torque_speed_limit(
                self._cmd[side], psi, self._limit, self._psi0
            )
        self._run(n)
        yaw = self._body().yaw
        turn = ops.angle_step(yaw, self._yaw)
        self._steps += n
        self._theta, self._yaw = self._theta + turn, yaw

    def refresh(self) -> None:
        """Read the state from :attr:`data` again, after editing it directly."""
        self._stale = True
        self.batch.refresh()

    def measure(self) -> Measurement:
        """Ideal sensor readings now: pose, axle-centre velocity (world), gyro, encoders."""
        body, q, v = self._body(), self._q, self._v
        (pL, pR), (wL, wR) = self._wq, self._wv
        return Measurement(
            float(self._steps) * self.physics_dt,
            body.x, body.y, self._theta, body.vx, body.vy, body.oz, q[pL], q[pR], v[wL], v[wR],
        )  # fmt: skip

    def truth(self) -> Truth:
        """Ground truth now (see :class:`wmr_mj.types.Truth` and ``docs/physics.md``)."""
        body, theta = self._body(), self._theta
        c, s = math.cos(theta), math.sin(theta)
        r, v = self._r, self._v
        V_xL, V_yL = body.hub_velocity(c, s, 1.0)
        V_xR, V_yR = body.hub_velocity(c, s, -1.0)
        slip_L = wheel_slip(r * v[self._wv[0]], V_xL, SLIP_GUARD)
        slip_R = wheel_slip(r * v[self._wv[1]], V_xR, SLIP_GUARD)
        if self._patchy:
            mu_L, mu_R = self.friction.mu_below(*self._hub_arrays())[0].tolist()
        else:
            mu_L, mu_R = self.friction.mu[0].tolist()
        if self._law is None:
            # The sensor gives the wheel's force on the floor; the floor's on the wheel is
            # minus it.
            sd = self.data.sensordata.tolist()
            f = self._force
            xL, xR, yL, yR = -sd[f[0]], -sd[f[1]], -sd[f[2]], -sd[f[3]]
            FxL, FxR, FyL, FyR = xL * c + yL * s, xR * c + yR * s, yL * c - xL * s, yR * c - xR * s
        else:
            FxL, FxR, FyL, FyR = self._forces  # the tyre model's, period means
        return Truth(  # positional, in the field order (keywords cost a microsecond more)
            body.x, body.y, theta, body.vx * c + body.vy * s, body.oz,
            -body.vx * s + body.vy * c, slip_L, slip_R, mu_L, mu_R,
            self._normal[0], self._normal[1], self._hit[0], self._hit[1],
            FxL, FxR, FyL, FyR,
            slip_angle(V_yL, V_xL, SLIP_GUARD), slip_angle(V_yR, V_xR, SLIP_GUARD),
        )  # fmt: skip

    def problem(self) -> str | None:
        """Why the run should stop (bad command, non-finite state, MuJoCo warning), or None."""
        t = float(self._steps) * self.physics_dt
        if self._bad is not None:
            return self._bad
        self._body()
        if not (all(map(math.isfinite, self._q)) and all(map(math.isfinite, self._v))):
            return f"non-finite MuJoCo state at t = {t:.4f} s"
        warning = self.worlds.warning(0)
        return None if warning is None else f"{warning} by t = {t:.4f} s"

    # ---------------------------------------------------------------- stepping on floats

    def _run(self, n: int) -> None:
        """Take ``n`` physics steps; the period means of the normal loads."""
        sums, hit = [0.0, 0.0], [False, False]
        whole_periods = self._patchy and self._law is None  # (a tyre model steps singly)
        if whole_periods:
            start = self._hub_arrays()
        if self._law is None:
            done = 0
            while done < n:
                k = min(HISTORY, n - done)
                self._chunk(k, sums, hit)
                done += k
        else:
            fsum = self._tire_steps(n, sums, hit)
            self._forces = (fsum[0] / n, fsum[1] / n, fsum[2] / n, fsum[3] / n)
        self._stale = True
        self._normal, self._hit = (sums[0] / n, sums[1] / n), (hit[0], hit[1])
        if whole_periods:
            end = self._hub_arrays()
            self._moved = float(np.hypot(end[0] - start[0], end[1] - start[1]).max()) / n

    def _chunk(self, k: int, sums: list[float], hit: list[bool]) -> None:
        """``k`` physics steps: whole unless a hub may reach a patch edge (see the batch)."""
        fr, w, m, d = self.friction, self.worlds, self.model, self.data
        whole = True
        if self._patchy:
            self._stale = True
            hx, hy = self._hub_arrays()
            room = fr.headroom(hx, hy).min(axis=1) > self.caution * (k * self._moved + 1e-4)
            whole = bool(room[0])
        if whole:
            if self._patchy:
                w.save(0)
            mujoco.mj_step(m, d, k)
            if self._patchy:
                w.gather_history([0])
                px, py = w.hub_history([0], w.last_steps(k))
                if not fr.stayed(px, py, [0])[0]:
                    w.restore(0)
                    whole = False
                    self.counts["rolled_back"] += 1
                else:
                    self.counts["whole"] += 1
        if whole:
            for f_L, f_R in w.touch_loads(0, k):  # in time order, as single steps add up
                sums[0] += f_L
                sums[1] += f_R
                hit[0] |= f_L > 0.0
                hit[1] |= f_R > 0.0
            return
        self.counts["single"] += 1
        t_L, t_R = self._touch
        for _ in range(k):
            self._stale = True
            hx, hy = self._hub_arrays()
            changed = fr.sample(hx, hy, [0])
            for side in (0, 1):
                if changed[0, side]:
                    w.set_mu(0, side, float(fr.mu[0, side]))
            mujoco.mj_step(m, d)
            sd = d.sensordata
            f_L, f_R = float(sd[t_L]), float(sd[t_R])
            sums[0] += f_L
            sums[1] += f_R
            hit[0] |= f_L > 0.0
            hit[1] |= f_R > 0.0

    def _tire_steps(self, n: int, sums: list[float], hit: list[bool]) -> list[float]:
        """``n`` physics steps with the tyre model's forces; their sums ``x_L x_R y_L y_R``.

        What :meth:`PeriodStepper._chunk_tire <.stepping.PeriodStepper>` does for a batch,
        on floats: friction below each hub (on patchy ground), the patch step, its wrench.
        """
        law, fr, m, d = self._law, self.friction, self.model, self.data
        assert law is not None
        sd, set_wrench = d.sensordata, self.worlds.set_wrench
        t_L, t_R = self._touch
        ux, uy, mu, wv = self._ux, self._uy, self._mu, self._wv
        r, dt, patchy = self._r, self.physics_dt, self._patchy
        fz = (float(sd[t_L]), float(sd[t_R]))
        fsum = [0.0, 0.0, 0.0, 0.0]
        wrench = [[0.0] * 6, [0.0] * 6]
        for _ in range(n):
            self._stale = True
            body, v = self._body(), self._v
            fx, fy = body.floor_heading()
            spin = body.spin
            for j, side in _WHEELS:
                if patchy:
                    px, py = body.hubs(side)
                    mu[j] = fr.sample_wheel(0, j, px, py)
                V_x, V_y = body.hub_velocity(fx, fy, side)
                V_r = r * (v[wv[j]] + spin)
                ux[j], uy[j], F_x, F_y = patch_step(
                    law, ux[j], uy[j], V_x, V_y, V_r, fz[j], mu[j], dt
                )
                row = wrench[j]
                row[0], row[1], row[3], row[4] = world_wrench(
                    F_x, F_y, fx, fy, body.hub_height(side)
                )
                fsum[j] += F_x
                fsum[2 + j] += F_y
            set_wrench(0, wrench)
            mujoco.mj_step(m, d)
            fz = (float(sd[t_L]), float(sd[t_R]))
            sums[0] += fz[0]
            sums[1] += fz[1]
            hit[0] |= fz[0] > 0.0
            hit[1] |= fz[1] > 0.0
        return fsum

    @property
    def patch_deformation(self) -> tuple[list[float], list[float]]:
        """Under a tyre model: the patches' deformation ``([ux_L, ux_R], [uy_L, uy_R])``, m."""
        return list(self._ux), list(self._uy)
