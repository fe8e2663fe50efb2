"""Ground truth from a period's raw state: one law on floats, (B,) arrays or blocks of periods.

:meth:`~.robots.MujocoRobots.truth_inputs` reads what the truth needs (:data:`INPUTS`: pose,
velocities, the axle's direction, wheel speeds, friction, normal loads, contact and tyre
forces); :func:`truth_fields` turns it into the fields of :class:`wmr_mj.types.Truth`
element by element (:mod:`wmr_mj.ops`), so a float, a (B,) array or a (periods, B) block
gives the same bits. A run's trace keeps the inputs every period and takes the fields a
block of periods at a time (a few dozen numpy calls for hundreds of periods instead of a
hundred Python calls every period); :meth:`~.robots.MujocoRobots.truth` takes them at once.
"""

from __future__ import annotations

from typing import Any

from ... import ops
from ...ops import Value
from ..tire import slip_angle
from .params import SLIP_GUARD
from .state import EACH_SIDE, hub_velocities_of, wheel_slip

INPUTS = (
    "x", "y", "theta", "vx", "vy", "ox", "oy", "oz", "r01", "r11", "r21",
    "psi_L", "psi_R", "mu_L", "mu_R", "normal_L", "normal_R", "contact_L", "contact_R",
    "force_1", "force_2", "force_3", "force_4",
)  # fmt: skip
"""What :func:`truth_fields` takes, in order: the axle centre's pose (m, m, unwrapped rad) and
world velocity (m/s), the world angular velocity (rad/s), the body ``y`` axis ``R[:, 1]``,
wheel speeds (rad/s), friction below the hubs, the period means of the normal loads (N),
the contact flags, and four forces (N): under Coulomb contact the floor's on the wheels in
world axes ``(x_L, x_R, y_L, y_R)``, under a tyre model its period means along and across
each wheel's heading ``(Fx_L, Fx_R, Fy_L, Fy_R)``."""


def truth_fields(inputs: Any, r: Value, b: Value, coulomb: bool) -> tuple[Value, ...]:
    """The fields of :class:`wmr_mj.types.Truth`, in order, from :data:`INPUTS`.

    Args:
        inputs: the values of :data:`INPUTS` in order (floats, or arrays of one shape whose
            last axis is the members').
        r: wheel radius a member, m.
        b: half track a member, m.
        coulomb: whether the forces are the floor's in world axes (rotated here into each
            wheel's heading) rather than a tyre model's.

    Returns:
        ``x, y, theta, v, omega, skid_u, slip_L, slip_R, mu_L, mu_R, normal_L, normal_R,
        contact_L, contact_R, Fx_L, Fx_R, Fy_L, Fy_R, slip_angle_L, slip_angle_R``.
    """
    (x, y, theta, vx, vy, ox, oy, oz, r01, r11, r21,
     psi_L, psi_R, mu_L, mu_R, n_L, n_R, h_L, h_R, f_1, f_2, f_3, f_4) = inputs  # fmt: skip
    c, s = ops.cos(theta), ops.sin(theta)
    (V_xL, V_yL), (V_xR, V_yR) = hub_velocities_of(
        vx, vy, (ox, oy, oz), (r01, r11, r21), b, c, s, EACH_SIDE
    )
    if coulomb:  # the floor's force on each wheel, world (x_L, x_R, y_L, y_R)
        F = (f_1 * c + f_3 * s, f_2 * c + f_4 * s, f_3 * c - f_1 * s, f_4 * c - f_2 * s)
    else:
        F = (f_1, f_2, f_3, f_4)
    return (
        x, y, theta, vx * c + vy * s, oz, -vx * s + vy * c,
        wheel_slip(r * psi_L, V_xL, SLIP_GUARD), wheel_slip(r * psi_R, V_xR, SLIP_GUARD),
        mu_L, mu_R, n_L, n_R, h_L, h_R, *F,
        slip_angle(V_yL, V_xL, SLIP_GUARD), slip_angle(V_yR, V_xR, SLIP_GUARD),
    )  # fmt: skip
