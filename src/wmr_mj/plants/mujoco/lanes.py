"""The members' MuJoCo state read and written as lanes: arrays for a batch, floats for one.

The plant's period (:mod:`.stepping`), its tyre contact (:mod:`.contact`) and its readings
(:mod:`.robots`) are written once over lanes. A per-wheel quantity is a list with an entry
a lane: :class:`ArrayLanes` (B members) has one lane, a (B, 2) array with the left wheel in
column 0 (its ``side`` :data:`~.state.SIDES`); :class:`FloatLanes` (one member) has two, a
float a wheel (``side`` +1.0 and -1.0), since numpy on size-1 arrays costs a microsecond an
operation. A per-member quantity is a (B,) array or a float; :func:`col` lines it up with a
lane. The laws see either through :mod:`wmr_mj.ops` and give the same bits.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from contextlib import AbstractContextManager
from itertools import chain
from typing import Any

import numpy as np

from ...ops import Value
from ...types import BatchMeasurement, BatchTruth, Measurement, Truth
from .friction import FrictionSampler
from .state import SIDES, BodyState, body_state
from .worlds import Worlds

_CONTACT_FIELDS = [i for i, f in enumerate(Truth._fields) if f.startswith("contact_")]

Lane = list[Any]
"""A per-wheel quantity: ``[(B, 2) array]`` or ``[left, right]``."""


def col(x: Value) -> Value:
    """A per-member value lined up with a lane: ``x[:, None]`` for a (B,) array, else ``x``."""
    return x[:, None] if isinstance(x, np.ndarray) else x


class ArrayLanes:
    """B members' state as rows of the arrays :class:`~.worlds.Worlds` gathers.

    Attributes:
        sides: each lane's ``side`` (:data:`~.state.SIDES`).

    Args:
        worlds: the members' models and data.
    """

    sides: tuple[Value, ...] = (SIDES,)

    def __init__(self, worlds: Worlds) -> None:
        self.worlds = w = worlds
        self.size = len(w.models)
        f = w.force
        self._force_cols = [f[0], f[1], f[0] + 1, f[1] + 1] if f else []
        self._wrench = np.zeros((self.size, 2, 6))
        self._rows = [np.moveaxis(self._wrench, 2, 0)]  # (6, B, 2): row[c] is component c
        self._hubs: tuple[int, Any, Any] = (-1, None, None)  # (gather version, hx, hy)

    # ------------------------------------------------------------- shapes

    def members(self, values: Sequence[float]) -> Value:
        """One value a member, as a (B,) float array."""
        return np.array(values, dtype=float)

    def each(self, x: Value) -> list[Any]:
        """A per-member value as a list, one entry a member."""
        return list(np.asarray(x).tolist())

    def zeros(self) -> Lane:
        """A per-wheel quantity of zeros."""
        return [np.zeros((self.size, 2))]

    def falses(self) -> Lane:
        """A per-wheel flag, false everywhere."""
        return [np.zeros((self.size, 2), dtype=bool)]

    def of(self, array: np.ndarray) -> Lane:
        """A copy of a (B, 2) array as a per-wheel quantity."""
        return [array.copy()]

    def pair(self, left: Any, right: Any) -> Lane:
        """Per-member values of the left and the right wheel as a per-wheel quantity."""
        return [np.array((left, right), dtype=float).T]

    def columns(self, *lanes: Lane) -> list[Any]:
        """Each per-wheel quantity split into its left and right wheel's, (B,) each."""
        return [a[0][:, j] for a in lanes for j in (0, 1)]

    def clear(self, lane: Lane, i: int) -> None:
        """Zero member ``i``'s wheels of a per-wheel quantity, in place."""
        lane[0][i] = 0.0

    def mask(self, ids: Sequence[int]) -> Value:
        """True when ``ids`` are every member, else a (B,) bool array of them."""
        if len(ids) == self.size:
            return True
        on = np.zeros(self.size, dtype=bool)
        on[list(ids)] = True
        return on

    def quiet(self) -> AbstractContextManager[Any]:
        """Floating-point warnings off (members that diverged carry NaN; they stop anyway)."""
        return np.errstate(all="ignore")

    # ------------------------------------------------------------- reading

    def gather(self, ids: Sequence[int]) -> None:
        """Read the members ``ids`` anew from their data (after they stepped)."""
        self.worlds.gather(ids)

    def start_speeds(self) -> Lane:
        """Wheel speeds at the start of a period, rad/s (the rows, as last gathered)."""
        w = self.worlds
        return [w.V[:, w.wheel_v]]

    def body(self) -> BodyState:
        """The chassis state, as last gathered."""
        return self.worlds.body()

    def hub_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs, (B, 2) each, m (computed once a gather; read only)."""
        w = self.worlds
        if self._hubs[0] != w.version:
            self._hubs = (w.version, *w.body().hubs(SIDES))
        return self._hubs[1], self._hubs[2]

    def wheel_speeds(self) -> Lane:
        """Wheel speeds relative to the chassis, rad/s."""
        w = self.worlds
        return [w.V[:, w.wheel_v]]

    def touch(self) -> Lane:
        """Normal loads of the last step, N."""
        w = self.worlds
        return [w.S[:, w.touch]]

    def contact_forces(self) -> tuple[Any, Any, Any, Any]:
        """The floor's force on the wheels ``(x_L, x_R, y_L, y_R)``, world, (B,) each, N."""
        fw = -self.worlds.S[:, self._force_cols].T  # (4, B): rows x_L, x_R, y_L, y_R
        return fw[0], fw[1], fw[2], fw[3]

    def add_period_loads(
        self, k: int, ids: list[int], sums: Lane, hit: Lane, gathered: bool = False
    ) -> None:
        """Add the normal loads of the members ``ids``' last ``k`` steps to ``sums``, in place.

        Read from their sensor histories (already copied if ``gathered``) and added oldest
        first, as single steps add up; ``hit`` marks the wheels that touched. The other
        members' entries stay as they are.
        """
        if not ids:
            return
        w = self.worlds
        if not gathered:
            w.gather_history(ids)
        touch = w.touch_history(w.last_steps(k))  # (B, 2, k)
        on = None if len(ids) == self.size else self.mask(ids)[:, None]
        total, touched = sums[0], hit[0]
        for j in range(k):
            f = touch[:, :, j] if on is None else np.where(on, touch[:, :, j], 0.0)
            total = total + f
            touched = touched | (f > 0.0)
        sums[0], hit[0] = total, touched

    def measurement(self, t: float, body: BodyState, theta: Value) -> BatchMeasurement:
        """The members' readings: pose and velocities given, encoders read here."""
        w = self.worlds
        phi, psi = w.Q[:, w.wheel_q], w.V[:, w.wheel_v]  # copies (fancy indexing)
        return BatchMeasurement(
            t, body.x, body.y, theta, body.vx, body.vy, body.oz,
            phi[:, 0], phi[:, 1], psi[:, 0], psi[:, 1],
        )  # fmt: skip

    def record(self, *fields: Any) -> BatchTruth:
        """Ground truth from its fields in their order, (B,) each; contact flags to 1.0 / 0.0."""
        values = list(fields)
        for i in _CONTACT_FIELDS:
            values[i] = values[i].astype(float)
        return BatchTruth(*values)

    def finite(self) -> list[bool]:
        """Whether each member's ``qpos`` and ``qvel`` are finite."""
        w = self.worlds
        finite = np.asarray(np.isfinite(w.Q).all(axis=1) & np.isfinite(w.V).all(axis=1))
        return list(finite.tolist())

    def live_mu(self, friction: FrictionSampler) -> Lane:
        """The sampler's friction below each wheel, kept up to date by its ``sample``."""
        return [friction.mu]

    def sample_mu(self, friction: FrictionSampler, body: BodyState, ids: list[int]) -> Lane:
        """Friction below each hub of the members ``ids`` (sampled where a hub moved far)."""
        hx, hy = body.hubs(SIDES)
        friction.sample(hx, hy, ids)
        return [friction.mu]

    # ------------------------------------------------------------- writing

    def set_torques(self, ids: list[int], tau: Lane) -> None:
        """Write the motor commands of the members ``ids``, N m."""
        self.worlds.set_torques(ids, tau[0])

    def wrench_rows(self) -> Lane:
        """The wheels' world wrenches to write, a lane's ``row[c]`` its component ``c``."""
        return self._rows

    def step_wrenched(self, ids: list[int]) -> None:
        """Apply the wrenches of :meth:`wrench_rows` and take one physics step of ``ids``."""
        w = self.worlds
        w.set_wrenches(ids, self._wrench)
        w.step(ids, 1)


class FloatLanes:
    """One member's state as Python floats, read from its data on demand.

    Attributes:
        sides: each lane's ``side``: +1.0 (left), -1.0 (right).

    Args:
        worlds: the member's model and data (a batch of one).
    """

    sides: tuple[Value, ...] = (1.0, -1.0)
    size = 1

    def __init__(self, worlds: Worlds) -> None:
        self.worlds = w = worlds
        self._model, self._data = w.models[0], w.datas[0]
        d = self._data
        # MjData's arrays, read once: each attribute access builds a new view (pybind11)
        self._qpos, self._qvel, self._ctrl, self._sd = d.qpos, d.qvel, d.ctrl, d.sensordata
        self._qa, self._va = w.root_q.start, w.root_v.start
        self._wq, self._wv, self._touch = w.wheel_q, w.wheel_v, w.touch
        f = w.force
        self._force = [f[0], f[1], f[0] + 1, f[1] + 1] if f else []
        self._b = float(w.half_track[0])
        self._acts = [self._model.actuator(f"motor_{s}").id for s in "LR"]
        self._q: list[float] = []
        self._v: list[float] = []
        self._body: BodyState | None = None
        self._wrench = [[0.0] * 6, [0.0] * 6]

    # ------------------------------------------------------------- shapes

    def members(self, values: Sequence[float]) -> Value:
        """The member's value as a float."""
        return float(values[0])

    def each(self, x: Value) -> list[Any]:
        """A per-member value as a list of one."""
        return [x]

    def zeros(self) -> Lane:
        """A per-wheel quantity of zeros."""
        return [0.0, 0.0]

    def falses(self) -> Lane:
        """A per-wheel flag, false at both wheels."""
        return [False, False]

    def of(self, array: np.ndarray) -> Lane:
        """A (1, 2) array as a per-wheel quantity."""
        return array[0].tolist()

    def pair(self, left: Any, right: Any) -> Lane:
        """The left and the right wheel's values as a per-wheel quantity."""
        return [float(left), float(right)]

    def columns(self, *lanes: Lane) -> list[Any]:
        """Each per-wheel quantity as its left and right wheel's values."""
        return list(chain.from_iterable(lanes))

    def clear(self, lane: Lane, i: int) -> None:
        """Zero both wheels of a per-wheel quantity, in place."""
        lane[:] = [0.0, 0.0]

    def mask(self, ids: Sequence[int]) -> Value:
        """True (the member steps whenever the plant does)."""
        return True

    def quiet(self) -> AbstractContextManager[Any]:
        """Nothing to silence: float arithmetic does not warn."""
        return contextlib.nullcontext()

    # ------------------------------------------------------------- reading

    def gather(self, ids: Sequence[int]) -> None:
        """Read the data anew at the next access (after a step)."""
        self._body = None

    def start_speeds(self) -> Lane:
        """Wheel speeds at the start of a period, rad/s, from the data (it may have been edited).

        The rest of the state is read anew at its next access too.
        """
        self._body = None
        qvel, (left, right) = self._qvel, self._wv
        return [float(qvel[left]), float(qvel[right])]

    def body(self) -> BodyState:
        """The chassis state now (read once after each change)."""
        body = self._body
        if body is None:
            q, v = self._q, self._v
            q[:], v[:] = self._qpos.tolist(), self._qvel.tolist()
            a, va = self._qa, self._va
            body = self._body = body_state(
                (q[a], q[a + 1], q[a + 2]),
                (q[a + 3], q[a + 4], q[a + 5], q[a + 6]),
                (v[va], v[va + 1]),
                (v[va + 3], v[va + 4], v[va + 5]),
                self._b,
            )
        return body

    def hub_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs as the friction sampler takes them, (1, 2) each, m."""
        body = self.body()
        (lx, ly), (rx, ry) = body.hubs(1.0), body.hubs(-1.0)
        return np.array([[lx, rx]]), np.array([[ly, ry]])

    def wheel_speeds(self) -> Lane:
        """Wheel speeds relative to the chassis, rad/s."""
        self.body()
        left, right = self._wv
        v = self._v
        return [v[left], v[right]]

    def touch(self) -> Lane:
        """Normal loads of the last step, N."""
        sd, (left, right) = self._sd, self._touch
        return [float(sd[left]), float(sd[right])]

    def contact_forces(self) -> tuple[float, float, float, float]:
        """The floor's force on the wheels ``(x_L, x_R, y_L, y_R)``, world axes, N."""
        sd, f = self._sd.tolist(), self._force
        return -sd[f[0]], -sd[f[1]], -sd[f[2]], -sd[f[3]]

    def add_period_loads(
        self, k: int, ids: list[int], sums: Lane, hit: Lane, gathered: bool = False
    ) -> None:
        """Add the normal loads of the last ``k`` steps to ``sums``, oldest first, in place.

        Read from the data itself (``gathered`` does not matter); ``hit`` marks the wheels
        that touched; nothing happens if ``ids`` is empty.
        """
        if not ids:
            return
        s_L, s_R = sums
        h_L, h_R = hit
        for f_L, f_R in zip(*self.worlds.touch_loads(0, k), strict=True):
            s_L += f_L
            s_R += f_R
            h_L = h_L or f_L > 0.0
            h_R = h_R or f_R > 0.0
        sums[:] = s_L, s_R
        hit[:] = h_L, h_R

    def measurement(self, t: float, body: BodyState, theta: Value) -> Measurement:
        """The member's readings: pose and velocities given, encoders read here."""
        q, v, (p_L, p_R), (w_L, w_R) = self._q, self._v, self._wq, self._wv
        return Measurement(
            t, body.x, body.y, theta, body.vx, body.vy, body.oz, q[p_L], q[p_R], v[w_L], v[w_R]
        )

    record = Truth
    """Ground truth from its fields in their order, floats (``contact_*`` bools)."""

    def finite(self) -> list[bool]:
        """Whether the member's ``qpos`` and ``qvel`` are finite."""
        self.body()
        q, v = self._q, self._v
        # a sum of finite floats is finite unless it overflows (then the entries are asked)
        if math.isfinite(sum(q) + sum(v)):
            return [True]
        return [all(map(math.isfinite, q)) and all(map(math.isfinite, v))]

    def live_mu(self, friction: FrictionSampler) -> Lane:
        """The sampler's friction below each wheel now."""
        return list(friction.mu[0].tolist())

    def sample_mu(self, friction: FrictionSampler, body: BodyState, ids: list[int]) -> Lane:
        """Friction below each hub (sampled where a hub moved far)."""
        return [friction.sample_wheel(0, j, *body.hubs(side)) for j, side in ((0, 1.0), (1, -1.0))]

    # ------------------------------------------------------------- writing

    def set_torques(self, ids: list[int], tau: Lane) -> None:
        """Write the motor commands, N m."""
        ctrl, (left, right) = self._ctrl, self._acts
        ctrl[left], ctrl[right] = tau

    def wrench_rows(self) -> Lane:
        """The wheels' world wrenches to write, a lane's ``row[c]`` its component ``c``."""
        return self._wrench

    def step_wrenched(self, ids: list[int]) -> None:
        """Apply the wrenches of :meth:`wrench_rows` and take one physics step."""
        self.worlds.set_wrench(0, self._wrench)
        self.worlds.step(ids, 1)
