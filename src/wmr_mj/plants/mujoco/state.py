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


# Rotation entries r_IJ = BASE + COEF (q_a q_b + SIGN q_c q_d), row-major, quaternion (w, x, y, z):
# the textbook formulas, with the same operations in the same order for every entry.
_A = np.array([10, 6, 7, 6, 5, 11, 7, 11, 5])  # q_a q_b as an index into the (4, 4) products
_B = np.array([15, 3, 2, 3, 15, 1, 2, 1, 10])  # q_c q_d
_SIGN = np.array([1.0, -1.0, 1.0, 1.0, 1.0, -1.0, -1.0, 1.0, 1.0])
_BASE = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
_COEF = np.array([-2.0, 2.0, 2.0, 2.0, -2.0, 2.0, 2.0, 2.0, -2.0])


@dataclass(frozen=True, slots=True)
class BodyState:
    """Pose and velocity of the chassis of B members, from ``qpos`` and ``qvel`` of its joint.

    Attributes:
        pos: axle centre, (B, 3) m.
        R: rotation world-from-body of the quaternion, (B, 3, 3).
        vel: world velocity of the axle centre, (B, 3) m/s.
        omega: world angular velocity, (B, 3) rad/s.
        b: half track, (B,) m.
    """

    pos: np.ndarray
    R: np.ndarray
    vel: np.ndarray
    omega: np.ndarray
    b: np.ndarray

    @property
    def x(self) -> np.ndarray:
        """Axle centre x, (B,) m."""
        return self.pos[:, 0]

    @property
    def y(self) -> np.ndarray:
        """Axle centre y, (B,) m."""
        return self.pos[:, 1]

    @property
    def z(self) -> np.ndarray:
        """Axle centre height, (B,) m."""
        return self.pos[:, 2]

    @property
    def vx(self) -> np.ndarray:
        """World x velocity of the axle centre, (B,) m/s."""
        return self.vel[:, 0]

    @property
    def vy(self) -> np.ndarray:
        """World y velocity of the axle centre, (B,) m/s."""
        return self.vel[:, 1]

    @property
    def oz(self) -> np.ndarray:
        """Yaw rate (world z of the angular velocity), (B,) rad/s."""
        return self.omega[:, 2]

    @property
    def e(self) -> np.ndarray:
        """The left hub's offset from the axle centre, ``b R[:, 1]``, (B, 3) m (right: minus)."""
        return self.b[:, None] * self.R[:, :, 1]

    @property
    def hubs(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs, ``(hx, hy)``, (B, 2) each, m."""
        e = self.e
        return hub_points(self.x, self.y, e[:, 0], e[:, 1])

    @property
    def spin(self) -> np.ndarray:
        """The chassis' rotation rate about the axle (body ``y``), rad/s, (B,)."""
        o, R = self.omega, self.R
        return o[:, 0] * R[:, 0, 1] + o[:, 1] * R[:, 1, 1] + o[:, 2] * R[:, 2, 1]

    @property
    def yaw(self) -> np.ndarray:
        """Heading of the body ``x`` axis on the floor, in (-pi, pi], rad, (B,)."""
        # math.atan2 member by member, not np.arctan2: the two differ in the last bit for
        # about 8 % of arguments, and the heading feeds back into every controller.
        sines, cosines = self.R[:, 1, 0].tolist(), self.R[:, 0, 0].tolist()
        return np.array([math.atan2(s, c) for s, c in zip(sines, cosines, strict=True)])

    def floor_heading(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vector ``(fx, fy)`` along the wheels' heading on the floor (normal to the axle)."""
        r01, r11 = self.R[:, 0, 1], self.R[:, 1, 1]
        norm = np.hypot(r01, r11)
        return r11 / norm, -r01 / norm

    def hub_velocity(self, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each hub's ground velocity along ``(c, s)`` and across it (left positive), m/s.

        Hub velocity = axle-centre velocity +- omega x (b R[:, 1]) (left +, right -).

        Args:
            c: x component of a unit heading, (B,).
            s: y component of it, (B,).

        Returns:
            ``(V_x, V_y)``, (B, 2) each.
        """
        o, R, b = self.omega, self.R, self.b
        rx = b * (o[:, 1] * R[:, 2, 1] - o[:, 2] * R[:, 1, 1])
        ry = b * (o[:, 2] * R[:, 0, 1] - o[:, 0] * R[:, 2, 1])
        along, across = rx * c + ry * s, ry * c - rx * s
        vx, vy = self.vel[:, 0], self.vel[:, 1]
        v_fwd, v_lat = vx * c + vy * s, -vx * s + vy * c
        return (
            v_fwd[:, None] + SIDES * along[:, None],
            v_lat[:, None] + SIDES * across[:, None],
        )


def rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrices world-from-body of unit quaternions ``q`` (B, 4), w first: (B, 3, 3)."""
    products = (q[:, :, None] * q[:, None, :]).reshape(len(q), 16)
    inner = products[:, _A] + _SIGN * products[:, _B]
    return (_BASE + _COEF * inner).reshape(len(q), 3, 3)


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
    terms = R * root_v[:, None, 3:6]
    omega = terms[:, :, 0] + terms[:, :, 1] + terms[:, :, 2]
    pos, vel = root_q[:, 0:3].copy(), root_v[:, 0:3].copy()  # the inputs get overwritten
    return BodyState(pos=pos, R=R, vel=vel, omega=omega, b=b)
