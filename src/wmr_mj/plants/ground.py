"""The ground's geometry: where the surface is below a floor point, and how the model holds it.

The friction field (:mod:`.terrain`) says how slippery the ground is at a floor point
``(x, y)``; a :class:`Ground` says where the surface is there (:meth:`~Ground.height`,
:meth:`~Ground.normal`), how it enters the MuJoCo model (:meth:`~Ground.emit`), and what the
plant's laws that depend on the surface's shape take from it: where a robot is put down
(:meth:`~Ground.place`), the frame a tyre model's force acts in and the hub velocities in it
(:meth:`~Ground.contact_frame`, :meth:`~Ground.hub_velocities`), and the wrench that force
puts on a wheel (:meth:`~Ground.wrench`). Queries take floats or arrays with a leading batch
axis, as :mod:`wmr_mj.ops` does, with the same bits either way.

:class:`FlatGround` is the plane ``z = 0`` of ``assets/wmr.xml``. Its queries are constants
or the flat laws themselves, with no added arithmetic: the contact queries run every physics
step under a tyre model, and on it every trace is the flat model's bit for bit.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..ops import Value

if TYPE_CHECKING:
    import mujoco

    from .terrain import Terrain


class Chassis(Protocol):
    """What a ground reads of the robot's state (:class:`~wmr_mj.plants.mujoco.state.BodyState`)."""

    def hub_height(self, side: Value) -> Value:
        """World ``z`` of the hubs of ``side``, m."""
        ...

    def floor_heading(self) -> tuple[Value, Value]:
        """Unit vector ``(fx, fy)`` normal to the axle in the ``z = 0`` plane."""
        ...

    def hub_velocities(
        self, c: Value, s: Value, sides: Sequence[Value]
    ) -> list[tuple[Value, Value]]:
        """Each hub's velocity along the unit heading ``(c, s)`` and across it, m/s."""
        ...


Frame = tuple[Value, ...]
"""A ground's contact frame of a robot's wheels, as its :meth:`Ground.contact_frame` gives it
and its other contact queries take it back."""


class Ground(ABC):
    """The surface the wheels roll on, ``z = height(x, y)`` (see the module's docstring)."""

    @abstractmethod
    def height(self, x: Value, y: Value) -> Value:
        """Height of the surface above the floor point ``(x, y)``, m."""

    @abstractmethod
    def normal(self, x: Value, y: Value) -> tuple[Value, Value, Value]:
        """Unit normal ``(nx, ny, nz)`` of the surface above ``(x, y)``, pointing up."""

    @abstractmethod
    def emit(self, spec: mujoco.MjSpec) -> None:
        """Give the model's ``floor`` geom (the wheels' contact partner) this surface."""

    @abstractmethod
    def place(self, x: float, y: float, theta: float, r: float) -> list[float]:
        """The free joint's ``qpos`` (position m, unit quaternion) of a robot put down here.

        Args:
            x: axle centre's floor point, m.
            y: axle centre's floor point, m.
            theta: heading, rad.
            r: wheel radius, m.
        """

    @abstractmethod
    def contact_frame(self, body: Chassis) -> Frame:
        """The frame the wheels' tyre forces act in: along each wheel's heading and across it."""

    @abstractmethod
    def hub_velocities(
        self, body: Chassis, frame: Frame, sides: Sequence[Value]
    ) -> list[tuple[Value, Value]]:
        """Each of ``sides``' hub velocity along and across ``frame``'s heading, m/s."""

    @abstractmethod
    def wrench(
        self, row: Any, frame: Frame, F_x: Value, F_y: Value, body: Chassis, side: Value
    ) -> None:
        """Write the world wrench of a tyre force on the wheels of ``side`` into ``row``.

        Args:
            row: the wheels' ``xfrc_applied`` (force, torque about the hub), ``row[c]`` its
                component ``c``; components this ground never sets stay as they are (0).
            frame: :meth:`contact_frame`, its entries lined up with ``F_x`` (a (B,) entry as
                (B, 1)).
            F_x: the force along the wheel's heading, N.
            F_y: the force across it, left positive, N.
            body: the chassis state.
            side: ``+1.0`` left, ``-1.0`` right, or ``SIDES`` (both, (B, 2)).
        """


def flat_wrench(
    F_x: Value, F_y: Value, fx: Value, fy: Value, h: Value
) -> tuple[Value, Value, Value, Value]:
    """A wheel's tyre force on flat ground as the world wrench on it: ``(w_x, w_y, m_x, m_y)``.

    The force ``(F_x, F_y)`` (N) along and across the heading ``(fx, fy)`` acts at the floor
    point below the hub, ``h`` m below it: on the hub, a force and the moment of that offset.
    """
    wx = F_x * fx - F_y * fy
    wy = F_x * fy + F_y * fx
    return wx, wy, h * wy, -h * wx


@dataclass(frozen=True)
class FlatGround(Ground):
    """The plane ``z = 0``: the floor of ``assets/wmr.xml`` as it is."""

    def height(self, x: Value, y: Value) -> Value:
        """0 m everywhere (an array of zeros for array arguments)."""
        return np.zeros(np.shape(x)) if isinstance(x, np.ndarray) else 0.0

    def normal(self, x: Value, y: Value) -> tuple[Value, Value, Value]:
        """``(0, 0, 1)`` everywhere (arrays of its entries for array arguments)."""
        if isinstance(x, np.ndarray):
            zero = np.zeros(x.shape)
            return zero, zero.copy(), np.ones(x.shape)
        return 0.0, 0.0, 1.0

    def emit(self, spec: mujoco.MjSpec) -> None:
        """The XML's floor is this plane already: a plane geom through the origin, level."""
        import mujoco

        floor = spec.geom("floor")
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.pos = [0.0, 0.0, 0.0]
        floor.quat = [1.0, 0.0, 0.0, 0.0]

    def place(self, x: float, y: float, theta: float, r: float) -> list[float]:
        """The axle ``r`` above the floor, level, turned by ``theta`` about ``z``."""
        half = 0.5 * theta
        return [x, y, r, math.cos(half), 0.0, 0.0, math.sin(half)]

    def contact_frame(self, body: Chassis) -> Frame:
        """``(fx, fy)``: the wheels' heading in the floor plane (normal to the axle)."""
        return body.floor_heading()

    def hub_velocities(
        self, body: Chassis, frame: Frame, sides: Sequence[Value]
    ) -> list[tuple[Value, Value]]:
        """The hubs' ground velocities along and across the heading, m/s."""
        return body.hub_velocities(frame[0], frame[1], sides)

    def wrench(
        self, row: Any, frame: Frame, F_x: Value, F_y: Value, body: Chassis, side: Value
    ) -> None:
        """A horizontal force at the floor point below the hub (:func:`flat_wrench`)."""
        row[0], row[1], row[3], row[4] = flat_wrench(
            F_x, F_y, frame[0], frame[1], body.hub_height(side)
        )


FLAT = FlatGround()
"""The flat ground."""


def ground_of(terrain: Terrain) -> Ground:
    """The ground a terrain lies on: :data:`FLAT` (a terrain has no geometry keys)."""
    return FLAT
