"""One member's MuJoCo state as Python floats: the lanes of a lone robot.

numpy on size-1 arrays costs a microsecond an operation, so a lone member's per-wheel
quantities are two floats (a wheel a lane) instead of a (1, 2) array; the laws see them
through :mod:`wmr_mj.ops` with the bits :class:`~.lanes.ArrayLanes` gives.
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
from ...types import Measurement, Truth
from .friction import FrictionSampler
from .lanes import Lane
from .state import BodyState, body_state
from .worlds import Worlds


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
