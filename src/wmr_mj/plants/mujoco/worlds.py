"""The MuJoCo side of a batch: one ``MjModel`` per member, its state in an ``MjData`` or a row.

Ids and addresses are resolved once, from the first member (every member has the same
structure); each member's ``qpos``, ``qvel``, ``sensordata`` and sensor ``history`` are copied
into rows of (B, n) arrays on demand, and written back only through the named methods.

A member is built and settled in its own ``MjData``. A batch's plant then moves the members'
states into the rows of one :class:`mujoco.batch.Batch` (:meth:`Worlds.start_rows`), which
steps them all in one call, each on its own model, bit-identical to ``mj_step`` on each
member's own ``MjData`` (``tests/test_physics_batch.py`` checks it); a lone plant keeps its
``MjData``. Once a batch's members are rows, their ``MjData`` are not read or written again.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco.batch import Batch

from ...errors import require
from ...types import Pose, RobotParams
from ..terrain import Terrain
from .model import HISTORY, build_model
from .params import MujocoParams, check_step, check_time_constants
from .state import BodyState, batch_body_state

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
"""What a rollback restores: everything the next step depends on."""


@dataclass(frozen=True)
class Member:
    """One robot of a batch: what it is built from.

    Attributes:
        robot: the physical robot (the scenario's ``plant_robot``).
        terrain: its friction field.
        params: its ``[plant.mujoco]`` settings.
        initial: its initial pose.
    """

    robot: RobotParams
    terrain: Terrain
    params: MujocoParams
    initial: Pose


def check_member(member: Member, physics_dt: float) -> None:
    """Raise ParamError for a step the member's contacts cannot resolve or a bad pose."""
    check_step(physics_dt)
    check_time_constants(member.params, physics_dt)
    initial = member.initial
    for key in ("x", "y", "theta"):
        value = getattr(initial, key)
        require(math.isfinite(value), key, "a finite initial pose", value)


class Worlds:
    """B compiled robots and their data.

    Args:
        members: the robots.
        physics_dt: physics step, s.
        textures: keep the models' textures.
        as_rows: the members will step as rows (:meth:`start_rows`): their models leave out
            the patches' visual geoms, so that their data share one layout whatever their
            terrains; else the patches are drawn as :func:`~.model.build_spec` decides.

    Attributes:
        models, datas: each member's model and data (once :meth:`start_rows` ran, the data
            holds the member as it was then; its state lives in a row of :attr:`rows`).
        rows: the members' states as rows of one batch, stepped together, or None.
        body_ids, qpos_adr, dof_adr: ids and ``qpos`` / ``qvel`` addresses by name.
        Q, V, S, H: the members' ``qpos``, ``qvel``, ``sensordata`` and ``history`` rows, as
            last copied by :meth:`gather` / :meth:`gather_history`.
        root_q, root_v, wheel_q, wheel_v, touch, force: column indices into them.
    """

    def __init__(
        self,
        members: Sequence[Member],
        physics_dt: float,
        textures: bool = True,
        as_rows: bool = False,
    ) -> None:
        for member in members:
            check_member(member, physics_dt)
        patch_geoms = False if as_rows else None
        self._as_rows = as_rows
        self.models = [
            build_model(m.robot, m.terrain, m.params, physics_dt, textures, patch_geoms)
            for m in members
        ]
        self.datas = [mujoco.MjData(m) for m in self.models]
        m0 = self.models[0]
        self.body_ids = {name: m0.body(name).id for name in ("chassis", "wheel_L", "wheel_R")}
        root = m0.joint("root").id
        self.qpos_adr = {"root": int(m0.jnt_qposadr[root])}
        self.dof_adr = {"root": int(m0.jnt_dofadr[root])}
        for side in ("wheel_L", "wheel_R"):
            self.qpos_adr[side] = int(m0.jnt_qposadr[m0.joint(side).id])
            self.dof_adr[side] = int(m0.jnt_dofadr[m0.joint(side).id])
        self.root_q = slice(self.qpos_adr["root"], self.qpos_adr["root"] + 7)
        self.root_v = slice(self.dof_adr["root"], self.dof_adr["root"] + 6)
        self.wheel_q = [self.qpos_adr["wheel_L"], self.qpos_adr["wheel_R"]]
        self.wheel_v = [self.dof_adr["wheel_L"], self.dof_adr["wheel_R"]]
        self._acts = [m0.actuator("motor_L").id, m0.actuator("motor_R").id]
        self._pairs = [m0.pair("wheel_L_floor").id, m0.pair("wheel_R_floor").id]
        left, right = self.body_ids["wheel_L"], self.body_ids["wheel_R"]
        # adjacent bodies: a slice writes the wrenches in 0.5 us, a fancy index in 2
        self._wheel_bodies = slice(left, left + 2) if right == left + 1 else [left, right]

        def adr(name: str) -> int:
            return int(m0.sensor_adr[m0.sensor(name).id])

        def hist(name: str) -> int:
            return int(m0.sensor_historyadr[m0.sensor(name).id])

        self.touch = [adr("touch_L"), adr("touch_R")]
        names = [m0.sensor(i).name for i in range(m0.nsensor)]
        self.force = (
            [adr("contact_force_L"), adr("contact_force_R")] if "contact_force_L" in names else []
        )
        # History layout of a sensor of dimension d: 2 header values (the second the ring's
        # newest index), nsample times, then nsample * d values (tests/test_model.py checks
        # it against single steps). All sensors here share one ring position.
        self._h_cursor = hist("touch_L") + 1
        self._h_touch = np.array([hist(f"touch_{s}") + 2 + HISTORY for s in "LR"])
        self._h_hub = np.array([hist(f"hub_{s}") + 2 + HISTORY for s in "LR"])

        n, d0 = len(members), self.datas[0]
        self.Q = np.zeros((n, d0.qpos.size))
        self.V = np.zeros((n, d0.qvel.size))
        self.S = np.zeros((n, d0.sensordata.size))
        self.H = np.zeros((n, d0.history.size))
        self._views = [(d.qpos, d.qvel, d.sensordata) for d in self.datas]
        self._xfrc = [d.xfrc_applied for d in self.datas]
        self._ctrl = [d.ctrl for d in self.datas]
        self._hist = [d.history for d in self.datas]
        self._t_L, self._t_R = self._h_touch.tolist()
        # both motors in actuator order 0, 1: a slice write (0.6 us) instead of a fancy one (1.8)
        self._ctrl_all = self._acts == [0, 1] and m0.nu == 2
        self._warnings = [d.warning.number for d in self.datas]  # views into each MjData
        self._no_warning = bytes(self._warnings[0].nbytes)
        self.version = 0  # counts gathers: a cache of Q, V, S is stale once it moves
        self.half_track = np.array([m.robot.b for m in members])
        self._body: tuple[int, BodyState] | None = None
        self._saved = [np.empty(mujoco.mj_stateSize(m, _STATE)) for m in self.models]
        self.rows: Batch | None = None

    def start_rows(self) -> None:
        """From now on keep the members' states as rows of one batch, stepped in one call.

        Each row starts as its member's integration state and warning counters in its data
        now; the copies :meth:`gather` makes come from the rows from here on (a member's
        sensor readings keep their last gathered values until its first step as a row).
        """
        if not self._as_rows:
            raise ValueError("Worlds.start_rows: built with as_rows=False (its patches are drawn)")
        n = len(self.models)
        rows = Batch(self.models[0], nsim=n, nthread=1)  # parallel work runs in processes
        rows.set_models(self.models)
        for i, (m, d) in enumerate(zip(self.models, self.datas, strict=True)):
            mujoco.mj_getState(m, d, rows.state[i], _STATE)
            rows.warning[i] = [(s.lastinfo, s.number) for s in d.warning]  # settling's too
        self.rows = rows
        self._row_q, self._row_v = rows.bind("qpos"), rows.bind("qvel")
        self._row_s, self._row_h = rows.bind("sensordata"), rows.bind("history")
        self._row_ctrl, self._row_xfrc = rows.bind("ctrl"), rows.bind("xfrc_applied")
        self._row_saved = np.empty_like(rows.state)
        self._stepped = np.zeros(n, dtype=bool)  # rows whose sensordata MuJoCo has written
        self._all_stepped = False

    def _pick(self, ids: Sequence[int]) -> slice | list[int]:
        """The rows of the members ``ids`` (sorted, unique): all as a slice, else the list."""
        return slice(None) if len(ids) == len(self.models) else list(ids)

    def spin_mass(self, i: int, r: float) -> float:
        """Member ``i``'s wheel spin inertia (armature included) at its rim ``r`` (m), kg."""
        m = self.models[i]
        inertia = float(m.body_inertia[self.body_ids["wheel_L"], 1])
        return (inertia + float(m.dof_armature[self.wheel_v[0]])) / r**2

    def gather(self, ids: Sequence[int]) -> None:
        """Copy the members' ``ids`` ``qpos``, ``qvel`` and ``sensordata`` into Q, V, S."""
        self.version += 1
        Q, V, S = self.Q, self.V, self.S
        if self.rows is not None:
            pick = self._pick(ids)
            Q[pick] = self._row_q[pick]
            V[pick] = self._row_v[pick]
            if not self._all_stepped:
                pick = [i for i in ids if self._stepped[i]]
            S[pick] = self._row_s[pick]
            return
        views = self._views
        for i in ids:
            q, v, s = views[i]
            Q[i] = q
            V[i] = v
            S[i] = s

    def body(self) -> BodyState:
        """The members' chassis state as last gathered (computed once per gather)."""
        if self._body is None or self._body[0] != self.version:
            q, v = self.Q[:, self.root_q], self.V[:, self.root_v]
            self._body = (self.version, batch_body_state(q, v, self.half_track))
        return self._body[1]

    def gather_history(self, ids: Sequence[int]) -> None:
        """Copy the members' ``ids`` sensor histories into H."""
        if self.rows is not None:
            pick = self._pick(ids)
            self.H[pick] = self._row_h[pick]
            return
        for i in ids:
            self.H[i] = self.datas[i].history

    def last_steps(self, k: int) -> np.ndarray:
        """Ring positions of the last ``k`` steps in H, oldest first, (B, k)."""
        newest = self.H[:, self._h_cursor].astype(np.int64)
        return (newest[:, None] + np.arange(1 - k, 1)) % HISTORY

    def touch_history(self, order: np.ndarray) -> np.ndarray:
        """Both wheels' normal loads at the ring positions ``order`` (B, k): (B, 2, k) N."""
        rows = np.arange(len(order))[:, None, None]
        return self.H[rows, self._h_touch[None, :, None] + order[:, None, :]]

    def hub_history(self, ids: list[int], order: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Members' ``ids`` hub positions ``(x, y)`` at ring positions ``order`` (n, k), m.

        Returns:
            ``(x, y)``, (n, k, 2) each.
        """
        cols = self._h_hub[None, None, :] + 3 * order[:, :, None]
        rows = np.array(ids)[:, None, None]
        return self.H[rows, cols], self.H[rows, cols + 1]

    def set_torques(self, ids: Sequence[int], tau: np.ndarray) -> None:
        """Write the motor commands of the members ``ids``: row ``i`` of ``tau`` (B, 2), N m."""
        if self.rows is not None:
            pick = self._pick(ids)
            if self._ctrl_all:
                self._row_ctrl[pick] = tau[pick]
            else:
                self._row_ctrl[np.ix_(np.arange(len(self.models))[pick], self._acts)] = tau[pick]
            return
        rows, ctrl = tau.tolist(), self._ctrl
        if self._ctrl_all:
            for i in ids:
                ctrl[i][:] = rows[i]
        else:
            acts = self._acts
            for i in ids:
                ctrl[i][acts] = rows[i]

    def touch_loads(self, i: int, k: int) -> tuple[list[float], list[float]]:
        """Member ``i``'s normal loads (left, right) of its last ``k`` steps, oldest first, N.

        Read from the member's sensor history itself (no copy into H), for a lone member.
        """
        h = self._hist[i]
        newest = int(h[self._h_cursor])
        t_L, t_R = self._t_L, self._t_R
        first = newest + 1 - k
        if first >= 0:  # the k steps lie in one piece of the ring
            last = newest + 1
            return h[t_L + first : t_L + last].tolist(), h[t_R + first : t_R + last].tolist()
        pos = (newest + np.arange(1 - k, 1)) % HISTORY
        return h[t_L + pos].tolist(), h[t_R + pos].tolist()

    def torques(self) -> np.ndarray:
        """Every member's motor commands, (B, 2) N m."""
        if self.rows is not None:
            return self._row_ctrl[:, self._acts]
        return np.array([d.ctrl[self._acts] for d in self.datas])

    def set_mu(self, i: int, side: int, mu: float) -> None:
        """Write ``mu`` into member ``i``'s wheel-floor pair ``side`` (0 left, 1 right)."""
        pf = self.models[i].pair_friction
        pf[self._pairs[side], 0] = mu
        pf[self._pairs[side], 1] = mu

    def set_wrench(self, i: int, wrench: np.ndarray | Sequence[Sequence[float]]) -> None:
        """Apply world wrenches (2, 6; N, N m) to member ``i``'s wheel bodies for the next step."""
        if self.rows is not None:
            self._row_xfrc[i, self._wheel_bodies] = wrench
            return
        self._xfrc[i][self._wheel_bodies] = wrench

    def set_wrenches(self, ids: Sequence[int], wrench: np.ndarray) -> None:
        """Apply world wrenches (B, 2, 6; N, N m) to the wheel bodies of the members ``ids``."""
        if self.rows is None or not isinstance(self._wheel_bodies, slice):
            for i in ids:
                self.set_wrench(i, wrench[i])
            return
        pick = self._pick(ids)
        self._row_xfrc[pick, self._wheel_bodies] = wrench[pick]

    def step(self, ids: Sequence[int], k: int) -> None:
        """Take ``k`` physics steps of the members ``ids`` (sorted, unique)."""
        rows = self.rows
        if rows is not None:
            if ids:
                rows.step(None if len(ids) == len(self.models) else ids, k)
                if not self._all_stepped:
                    self._stepped[list(ids)] = True
                    self._all_stepped = bool(self._stepped.all())
            return
        step, models, datas = mujoco.mj_step, self.models, self.datas
        for i in ids:
            step(models[i], datas[i], k)

    def save(self, ids: Sequence[int]) -> None:
        """Keep the members' ``ids`` (sorted, unique) integration states for :meth:`restore`."""
        if self.rows is not None:
            pick = self._pick(ids)
            self._row_saved[pick] = self.rows.state[pick]
            return
        for i in ids:
            mujoco.mj_getState(self.models[i], self.datas[i], self._saved[i], _STATE)

    def restore(self, ids: Sequence[int]) -> None:
        """Put the members ``ids`` back to their states at the last :meth:`save`."""
        if self.rows is not None:
            pick = list(ids)
            self.rows.state[pick] = self._row_saved[pick]
            return
        for i in ids:
            mujoco.mj_setState(self.models[i], self.datas[i], self._saved[i], _STATE)

    def warned(self) -> list[bool]:
        """Whether each member has a MuJoCo warning (see :meth:`warning` for which)."""
        if self.rows is not None:
            return self.rows.warning[:, :, 1].any(axis=1).tolist()  # type: ignore[no-any-return]
        none = self._no_warning
        return [w.tobytes() != none for w in self._warnings]

    def warning(self, i: int) -> str | None:
        """Member ``i``'s first MuJoCo warning, or None."""
        if self.rows is not None:
            stats = self.rows.warning[i].tolist()  # (lastinfo, number) per warning
        else:
            if self._warnings[i].tobytes() == self._no_warning:  # 0.4 us; .any() 2 us
                return None
            stats = [(s.lastinfo, s.number) for s in self.datas[i].warning]
        for w, (lastinfo, number) in enumerate(stats):
            if number:
                name = mujoco.mjtWarning(w).name
                return f"MuJoCo warning {name} ({number} times, last info {lastinfo})"
        return None
