"""The robot's state as MuJoCo holds it: rotation, hubs and their velocities, written once.

One implementation of the rotation of a free body from its ``qpos`` quaternion and of the
wheel hubs' positions and ground velocities. Every field and law works on a Python float (one
robot, :class:`~wmr_mj.plants.mujoco.float_lanes.FloatLanes`) or on a (B,) array (B
members, :class:`~wmr_mj.plants.mujoco.lanes.ArrayLanes`) with the same bits, as
:mod:`wmr_mj.ops` has it. Per-wheel laws take ``side``: ``+1.0`` (left) or ``-1.0`` (right)
for a float, :data:`SIDES` for a batch (the result is then (B, 2), the left wheel in column 0).
The plant's friction sampling, tyre contact, measurement and truth all read the state here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ... import ops
from ...ops import Value

SIDES = np.array([1.0, -1.0])
"""Sign of each wheel's hub offset along the body ``y`` axis: left ``+b``, right ``-b``."""

EACH_SIDE = (1.0, -1.0)
"""The same signs one wheel at a time: per-wheel results shaped as the per-member values."""


def per_wheel(centre: Value, side: Value, offset: Value) -> Value:
    """``centre + side offset``: a float for a float ``side``, (B, 2) for ``side = SIDES``."""
    if isinstance(centre, np.ndarray):
        return centre[:, None] + side * offset[:, None]
    return centre + side * offset


@dataclass(slots=True)  # not frozen: a frozen init costs 6 us on floats, read every period
class BodyState:
    """Pose and velocity of the chassis, from ``qpos`` and ``qvel`` of its free joint.

    Each field is a float or a (B,) array.

    Attributes:
        x, y, z: axle centre, m.
        r00, r01, r02, r10, r11, r12, r20, r21, r22: rotation world-from-body, row-major.
        vx, vy: world velocity of the axle centre, m/s.
        ox, oy, oz: world angular velocity, rad/s (``oz`` is the yaw rate).
        b: half track, m.
    """

    x: Value
    y: Value
    z: Value
    r00: Value
    r01: Value
    r02: Value
    r10: Value
    r11: Value
    r12: Value
    r20: Value
    r21: Value
    r22: Value
    vx: Value
    vy: Value
    ox: Value
    oy: Value
    oz: Value
    b: Value

    def hubs(self, side: Value) -> tuple[Value, Value]:
        """Floor points ``(hx, hy)`` below the hubs of ``side``, m (the offset ``b R[:, 1]``)."""
        return (
            per_wheel(self.x, side, self.b * self.r01),
            per_wheel(self.y, side, self.b * self.r11),
        )

    def hub_height(self, side: Value) -> Value:
        """Height of the hubs of ``side`` above the floor, m."""
        return per_wheel(self.z, side, self.b * self.r21)

    @property
    def spin(self) -> Value:
        """The chassis' rotation rate about the axle (body ``y``), rad/s."""
        return (self.ox * self.r01 + self.oy * self.r11) + self.oz * self.r21

    @property
    def yaw(self) -> Value:
        """Heading of the body ``x`` axis on the floor, in (-pi, pi], rad."""
        # math.atan2 member by member, not np.arctan2: the two differ in the last bit for
        # about 8 % of arguments, and the heading feeds back into every controller.
        if not isinstance(self.r10, np.ndarray):
            return math.atan2(self.r10, self.r00)
        sines, cosines = self.r10.tolist(), self.r00.tolist()
        return np.array([math.atan2(s, c) for s, c in zip(sines, cosines, strict=True)])

    def floor_heading(self) -> tuple[Value, Value]:
        """Unit vector ``(fx, fy)`` along the wheels' heading on the floor (normal to the axle)."""
        r01, r11 = self.r01, self.r11
        norm = np.hypot(r01, r11)
        if not isinstance(norm, np.ndarray):
            norm = float(norm)
        return r11 / norm, -r01 / norm

    def hub_velocities(
        self, c: Value, s: Value, sides: Sequence[Value]
    ) -> list[tuple[Value, Value]]:
        """Each of ``sides``' hub ground velocity along the unit heading ``(c, s)`` and across it.

        See :func:`hub_velocities_of` (this state's velocities and rotation), m/s.
        """
        return hub_velocities_of(
            self.vx, self.vy, (self.ox, self.oy, self.oz), (self.r01, self.r11, self.r21),
            self.b, c, s, sides,
        )  # fmt: skip


def hub_velocities_of(
    vx: Value,
    vy: Value,
    rate: tuple[Value, Value, Value],
    axle: tuple[Value, Value, Value],
    b: Value,
    c: Value,
    s: Value,
    sides: Sequence[Value],
) -> list[tuple[Value, Value]]:
    """Each of ``sides``' hub ground velocity along the unit heading ``(c, s)`` and across it.

    Hub velocity = axle-centre velocity +- omega x (b R[:, 1]) (left +, right -); the across
    component is positive to the left, m/s. The terms common to the sides are computed once.

    Args:
        vx: world velocity of the axle centre along x, m/s.
        vy: world velocity of the axle centre along y, m/s.
        rate: world angular velocity ``(ox, oy, oz)``, rad/s.
        axle: the body ``y`` axis in the world, ``(r01, r11, r21)``.
        b: half track, m.
        c: the unit heading's x component.
        s: the unit heading's y component.
        sides: :data:`EACH_SIDE` (results shaped as the values), or ``(SIDES,)`` with (B,)
            values ((B, 2) results).
    """
    ox, oy, oz = rate
    r01, r11, r21 = axle
    rx = b * (oy * r21 - oz * r11)
    ry = b * (oz * r01 - ox * r21)
    along, across = rx * c + ry * s, ry * c - rx * s
    v_fwd, v_lat = vx * c + vy * s, -vx * s + vy * c
    if isinstance(sides[0], np.ndarray):  # (B,) columns against SIDES: (B, 2)
        v_fwd, v_lat = v_fwd[:, None], v_lat[:, None]
        along, across = along[:, None], across[:, None]
    # per_wheel's sum written out, and a loop, not a comprehension (its frame costs more
    # than the sums on floats): this runs every period and every tyre step
    out = []
    for side in sides:
        out.append((v_fwd + side * along, v_lat + side * across))
    return out


# Rotation entries r_IJ = BASE + COEF (q_a q_b + SIGN q_c q_d), row-major, quaternion (w, x, y, z):
# the textbook formulas as one table, evaluated on floats or on (4, B) at once (a few numpy
# operations instead of some fifty), with the same operations in the same order either way.
_A = np.array([10, 6, 7, 6, 5, 11, 7, 11, 5])  # q_a q_b as an index into the 16 products
_B = np.array([15, 3, 2, 3, 15, 1, 2, 1, 10])  # q_c q_d
_SIGN = np.array([1.0, -1.0, 1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0])
_BASE = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
_COEF = np.array([-2.0, 2.0, 2.0, 2.0, -2.0, 2.0, 2.0, 2.0, -2.0])


def rotation(quat: Any) -> Any:
    """The nine entries (row-major) of the rotation world-from-body of a unit quaternion.

    ``quat`` is ``(w, x, y, z)`` as floats (a list of nine floats back) or as a (4, B) array
    (a (9, B) array back).
    """
    if isinstance(quat, np.ndarray):
        p = (quat[:, None, :] * quat[None, :, :]).reshape(16, -1)
        return _BASE[:, None] + _COEF[:, None] * (p[_A] + _SIGN[:, None] * p[_B])
    # The table's entries written out for floats (a loop over it costs 5 us, this 1): the
    # same products and sums; "0.0 +" keeps a zero entry's sign as the table has it.
    qw, qx, qy, qz = quat
    return [
        1.0 - 2.0 * (qy * qy + qz * qz),
        0.0 + 2.0 * (qx * qy - qw * qz),
        0.0 + 2.0 * (qx * qz + qw * qy),
        0.0 + 2.0 * (qx * qy + qw * qz),
        1.0 - 2.0 * (qx * qx + qz * qz),
        0.0 + 2.0 * (qy * qz - qw * qx),
        0.0 + 2.0 * (qx * qz - qw * qy),
        0.0 + 2.0 * (qy * qz + qw * qx),
        1.0 - 2.0 * (qx * qx + qy * qy),
    ]


def world_rate(r: Any, rate: Any) -> Any:
    """``R w``: the body-frame angular velocity ``rate`` (rad/s) in the world frame.

    ``r`` as :func:`rotation` gives it; ``rate`` three floats or a (3, B) array.
    """
    if isinstance(r, np.ndarray):
        terms = r.reshape(3, 3, -1) * rate[None, :, :]
        return terms[:, 0] + terms[:, 1] + terms[:, 2]
    wx, wy, wz = rate
    return [
        (r[0] * wx + r[1] * wy) + r[2] * wz,
        (r[3] * wx + r[4] * wy) + r[5] * wz,
        (r[6] * wx + r[7] * wy) + r[8] * wz,
    ]


def body_state(pos: Any, quat: Any, vel: Any, rate: Any, b: Value) -> BodyState:
    """The chassis state from its free joint: floats for one robot, rows of (n, B) for B.

    Args:
        pos: ``qpos`` position ``(x, y, z)``, m.
        quat: ``qpos`` unit quaternion ``(w, x, y, z)`` (four floats or a (4, B) array).
        vel: ``qvel`` world linear velocity ``(vx, vy)``, m/s.
        rate: ``qvel`` body-frame angular velocity, rad/s (MuJoCo's free-joint convention;
            three floats or a (3, B) array).
        b: half track, m.
    """
    r = rotation(quat)
    ox, oy, oz = world_rate(r, rate)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return BodyState(
        pos[0], pos[1], pos[2], r00, r01, r02, r10, r11, r12, r20, r21, r22,
        vel[0], vel[1], ox, oy, oz, b,
    )  # fmt: skip


def batch_body_state(root_q: np.ndarray, root_v: np.ndarray, b: np.ndarray) -> BodyState:
    """B members' chassis state from their free joints' ``qpos`` (B, 7) and ``qvel`` (B, 6)."""
    q = root_q.T.copy()  # (7, B): rows are contiguous, and the input gets overwritten
    v = root_v.T.copy()
    return body_state(q[0:3], q[3:7], v[0:2], v[3:6], b)


def wheel_slip(surface: Value, v_x: Value, guard: float) -> Value:
    """Slip of a wheel, ``(r psi - V_x) / (r psi)``, clipped to [-1, 1].

    The paper's slip degree (``docs/physics.md``); the denominator is kept at least ``guard``
    m/s in magnitude. ``surface`` is ``r psi`` and ``v_x`` the hub's ground speed, m/s.
    """
    den = ops.where(ops.absolute(surface) >= guard, surface, _copysign(guard, surface))
    return ops.clip((surface - v_x) / den, -1.0, 1.0)


def _copysign(a: float, b: Value) -> Value:
    return np.copysign(a, b) if isinstance(b, np.ndarray) else math.copysign(a, b)
