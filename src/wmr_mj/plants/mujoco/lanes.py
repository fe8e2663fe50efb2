"""The members' MuJoCo state read and written as lanes: arrays for a batch, floats for one.

The plant's period (:mod:`.stepping`), its tyre contact (:mod:`.contact`) and its readings
(:mod:`.robots`) are written once over lanes (:class:`Lanes`). A per-wheel quantity is a list
with an entry a lane: :class:`ArrayLanes` (B members) has one lane, a (B, 2) array with the
left wheel in column 0 (its ``side`` :data:`~.state.SIDES`);
:class:`~.float_lanes.FloatLanes` (one member) has two, a float a wheel (``side`` +1.0 and
-1.0), since numpy on size-1 arrays costs a microsecond an operation. A per-member quantity
is a (B,) array or a float; :func:`col` lines it up with a lane. The laws see either through
:mod:`wmr_mj.ops` and give the same bits.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from typing import Any, Protocol

import numpy as np

from ...ops import Value
from ...types import BatchMeasurement, BatchTruth, Truth
from .friction import FrictionSampler
from .state import SIDES, BodyState
from .worlds import Worlds

_CONTACT_FIELDS = [i for i, f in enumerate(Truth._fields) if f.startswith("contact_")]

Lane = list[Any]
"""A per-wheel quantity: ``[(B, 2) array]`` or ``[left, right]``."""


def col(x: Value) -> Value:
    """A per-member value lined up with a lane: ``x[:, None]`` for a (B,) array, else ``x``."""
    return x[:, None] if isinstance(x, np.ndarray) else x


class Lanes(Protocol):
    """How the plant's code holds its members' state: the one interface of both lane kinds.

    :class:`ArrayLanes` (B members, a (B, 2) array a lane) and
    :class:`~.float_lanes.FloatLanes` (one member, a float a wheel) implement it with the
    same bits; ``tests/test_lanes.py`` runs every method on both.

    Attributes:
        sides: each lane's ``side`` (:data:`~.state.SIDES`, or +1.0 and -1.0).
        size: B, the number of members.
        worlds: the members' models and data.
    """

    sides: tuple[Value, ...]
    size: int
    worlds: Worlds

    def members(self, values: Sequence[float]) -> Value:
        """One value a member: a (B,) float array, or a float."""
        ...

    def each(self, x: Value) -> list[Any]:
        """A per-member value as a list, one entry a member."""
        ...

    def zeros(self) -> Lane:
        """A per-wheel quantity of zeros."""
        ...

    def falses(self) -> Lane:
        """A per-wheel flag, false everywhere."""
        ...

    def of(self, array: np.ndarray) -> Lane:
        """A copy of a (B, 2) array as a per-wheel quantity."""
        ...

    def pair(self, left: Any, right: Any) -> Lane:
        """Per-member values of the left and the right wheel as a per-wheel quantity."""
        ...

    def columns(self, *lanes: Lane) -> list[Any]:
        """Each per-wheel quantity split into its left and right wheel's values."""
        ...

    def clear(self, lane: Lane, i: int) -> None:
        """Zero member ``i``'s wheels of a per-wheel quantity, in place."""
        ...

    def mask(self, ids: Sequence[int]) -> Value:
        """True when ``ids`` are every member, else a (B,) bool array of them."""
        ...

    def quiet(self) -> AbstractContextManager[Any]:
        """A context in which floating-point warnings are off."""
        ...

    def gather(self, ids: Sequence[int]) -> None:
        """Read the members ``ids`` anew from their data (after they stepped)."""
        ...

    def start_speeds(self) -> Lane:
        """Wheel speeds at the start of a period, rad/s."""
        ...

    def body(self) -> BodyState:
        """The chassis state, as last gathered."""
        ...

    def hub_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs, (B, 2) each, m (read only)."""
        ...

    def wheel_speeds(self) -> Lane:
        """Wheel speeds relative to the chassis, rad/s."""
        ...

    def touch(self) -> Lane:
        """Normal loads of the last step, N."""
        ...

    def contact_forces(self) -> tuple[Any, Any, Any, Any]:
        """The floor's force on the wheels ``(x_L, x_R, y_L, y_R)``, world axes, N."""
        ...

    def add_period_loads(
        self, k: int, ids: list[int], sums: Lane, hit: Lane, gathered: bool = False
    ) -> None:
        """Add the normal loads of the members ``ids``' last ``k`` steps to ``sums``, in place."""
        ...

    def measurement(self, t: float, body: BodyState, theta: Value) -> Any:
        """The members' readings: pose and velocities given, encoders read here."""
        ...

    def record(self, *fields: Any) -> Any:
        """Ground truth from its fields in their order."""
        ...

    def finite(self) -> list[bool]:
        """Whether each member's ``qpos`` and ``qvel`` are finite."""
        ...

    def live_mu(self, friction: FrictionSampler) -> Lane:
        """The sampler's friction below each wheel, kept up to date by its ``sample``."""
        ...

    def sample_mu(self, friction: FrictionSampler, body: BodyState, ids: list[int]) -> Lane:
        """Friction below each hub of the members ``ids`` (sampled where a hub moved far)."""
        ...

    def set_torques(self, ids: list[int], tau: Lane) -> None:
        """Write the motor commands of the members ``ids``, N m."""
        ...

    def wrench_rows(self) -> Lane:
        """The wheels' world wrenches to write, a lane's ``row[c]`` its component ``c``."""
        ...

    def step_wrenched(self, ids: list[int]) -> None:
        """Apply the wrenches of :meth:`wrench_rows` and take one physics step of ``ids``."""
        ...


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
