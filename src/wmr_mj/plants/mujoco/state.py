"""The robot's state as MuJoCo holds it, read for a batch: rotation, hubs and their velocities.

One implementation of the rotation of a free body from its ``qpos`` quaternion and of the
wheel hubs' positions and ground velocities, over arrays with a leading batch axis (B
members, the left wheel in column 0 of every ``(B, 2)`` array, the right in column 1). The
plant's friction sampling, tyre contact, measurement and truth all read the state through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SIDES = np.array([1.0, -1.0])
"""Sign of each wheel's hub offset along the body ``y`` axis: left ``+b``, right ``-b``."""


@dataclass(frozen=True, slots=True)
class BodyState:
    """Pose and velocity of the chassis of B members, from ``qpos`` and ``qvel`` of its joint.

    Every attribute is a (B,) array. ``R`` is the rotation world-from-body of the quaternion
    ``(qw, qx, qy, qz)``; its entries are named ``rIJ`` (row I, column J).

    Attributes:
        x, y, z: axle centre, m.
        r00, r01, r02, r10, r11, r12, r20, r21, r22: rotation entries.
        vx, vy: world velocity of the axle centre, m/s.
        ox, oy, oz: world angular velocity, rad/s (``oz`` the yaw rate).
        ex, ey, ez: the left hub's offset from the axle centre, ``b R[:, 1]``, m (the right
            hub's is minus it).
        b: half track, m.
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    r00: np.ndarray
    r01: np.ndarray
    r02: np.ndarray
    r10: np.ndarray
    r11: np.ndarray
    r12: np.ndarray
    r20: np.ndarray
    r21: np.ndarray
    r22: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    ox: np.ndarray
    oy: np.ndarray
    oz: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    ez: np.ndarray
    b: np.ndarray

    @property
    def hubs(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs, ``(hx, hy)``, (B, 2) each, m."""
        return hub_points(self.x, self.y, self.ex, self.ey)

    @property
    def spin(self) -> np.ndarray:
        """The chassis' rotation rate about the axle (body ``y``), rad/s, (B,)."""
        return self.ox * self.r01 + self.oy * self.r11 + self.oz * self.r21

    @property
    def yaw(self) -> np.ndarray:
        """Heading of the body ``x`` axis on the floor, in (-pi, pi], rad, (B,)."""
        # math.atan2 member by member, not np.arctan2: the two differ in the last bit for
        # about 8 % of arguments, and the heading feeds back into every controller.
        sines, cosines = self.r10.tolist(), self.r00.tolist()
        return np.array([math.atan2(s, c) for s, c in zip(sines, cosines, strict=True)])

    def floor_heading(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vector ``(fx, fy)`` along the wheels' heading on the floor (normal to the axle)."""
        norm = np.hypot(self.r01, self.r11)
        return self.r11 / norm, -self.r01 / norm

    def hub_velocity(self, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each hub's ground velocity along ``(c, s)`` and across it (left positive), m/s.

        Hub velocity = axle-centre velocity +- omega x e (left +, right -).

        Args:
            c: x component of a unit heading, (B,).
            s: y component of it, (B,).

        Returns:
            ``(V_x, V_y)``, (B, 2) each.
        """
        # omega x (b R[:, 1]), the rotational part of the left hub's velocity.
        rx = self.b * (self.oy * self.r21 - self.oz * self.r11)
        ry = self.b * (self.oz * self.r01 - self.ox * self.r21)
        along, across = rx * c + ry * s, ry * c - rx * s
        v_fwd, v_lat = self.vx * c + self.vy * s, -self.vx * s + self.vy * c
        return (
            v_fwd[:, None] + SIDES * along[:, None],
            v_lat[:, None] + SIDES * across[:, None],
        )


def rotation(q: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rotation entries ``(r00, r01, ..., r22)`` of unit quaternions ``q`` (B, 4), w first."""
    qw, qx, qy, qz = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return (
        1 - 2 * (qy * qy + qz * qz),
        2 * (qx * qy - qw * qz),
        2 * (qx * qz + qw * qy),
        2 * (qx * qy + qw * qz),
        1 - 2 * (qx * qx + qz * qz),
        2 * (qy * qz - qw * qx),
        2 * (qx * qz - qw * qy),
        2 * (qy * qz + qw * qx),
        1 - 2 * (qx * qx + qy * qy),
    )


def hub_points(
    x: np.ndarray, y: np.ndarray, ex: np.ndarray, ey: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Floor points below both hubs, ``(hx, hy)`` (B, 2), from the axle centre and ``e``, m."""
    return x[:, None] + SIDES * ex[:, None], y[:, None] + SIDES * ey[:, None]


def body_state(root_q: np.ndarray, root_v: np.ndarray, b: np.ndarray) -> BodyState:
    """Read B members' chassis state.

    Args:
        root_q: ``qpos`` of the free joint, (B, 7): position (m) and quaternion.
        root_v: ``qvel`` of the free joint, (B, 6): world linear velocity (m/s) and body-frame
            angular velocity (rad/s), MuJoCo's convention for a free joint.
        b: half track of each member, (B,) m.

    Returns:
        The :class:`BodyState`.
    """
    R = rotation(root_q[:, 3:7])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    wx, wy, wz = root_v[:, 3], root_v[:, 4], root_v[:, 5]
    return BodyState(
        x=root_q[:, 0],
        y=root_q[:, 1],
        z=root_q[:, 2],
        r00=r00,
        r01=r01,
        r02=r02,
        r10=r10,
        r11=r11,
        r12=r12,
        r20=r20,
        r21=r21,
        r22=r22,
        vx=root_v[:, 0],
        vy=root_v[:, 1],
        ox=r00 * wx + r01 * wy + r02 * wz,
        oy=r10 * wx + r11 * wy + r12 * wz,
        oz=r20 * wx + r21 * wy + r22 * wz,
        ex=b * r01,
        ey=b * r11,
        ez=b * r21,
        b=b,
    )
