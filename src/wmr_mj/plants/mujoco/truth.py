"""Ground truth from a period's raw state: one law on floats, (B,) arrays or blocks of periods.

:meth:`~.robots.MujocoRobots.truth_inputs` reads what the truth needs (:class:`Inputs`: pose,
velocities, the axle's direction, wheel speeds, friction, normal loads, contact and tyre
forces); :func:`truth_fields` turns it into a :class:`wmr_mj.types.Truth`, field by field by
name, element by element (:mod:`wmr_mj.ops`), so a float, a (B,) array or a (periods, B)
block gives the same bits. A run's trace keeps the inputs every period and takes the fields a
block of periods at a time (a few dozen numpy calls for hundreds of periods instead of a
hundred Python calls every period); :meth:`~.robots.MujocoRobots.truth` takes them at once.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ... import ops
from ...ops import Value
from ...types import Truth
from ..tire import slip_angle
from .params import SLIP_GUARD
from .state import EACH_SIDE, hub_velocities_of, wheel_slip


class Inputs(NamedTuple):
    """What :func:`truth_fields` takes, by name (floats, or arrays of one shape).

    Attributes:
        x, y, theta: the axle centre's pose, m, m and unwrapped rad.
        vx, vy: its world velocity, m/s.
        ox, oy, oz: the body's world angular velocity, rad/s.
        r01, r11, r21: the body ``y`` axis in world axes, ``R[:, 1]``.
        psi_L, psi_R: wheel speeds, rad/s.
        mu_L, mu_R: friction below the hubs.
        normal_L, normal_R: the period means of the normal loads, N.
        contact_L, contact_R: the contact flags.
        force_1, force_2, force_3, force_4: under Coulomb contact the floor's force on the
            wheels in world axes ``(x_L, x_R, y_L, y_R)``, under a tyre model its period means
            along and across each wheel's heading ``(Fx_L, Fx_R, Fy_L, Fy_R)``, N.
    """

    x: Any
    y: Any
    theta: Any
    vx: Any
    vy: Any
    ox: Any
    oy: Any
    oz: Any
    r01: Any
    r11: Any
    r21: Any
    psi_L: Any
    psi_R: Any
    mu_L: Any
    mu_R: Any
    normal_L: Any
    normal_R: Any
    contact_L: Any
    contact_R: Any
    force_1: Any
    force_2: Any
    force_3: Any
    force_4: Any


INPUTS: tuple[str, ...] = Inputs._fields
"""The names of :class:`Inputs`, the order in which the plant reads them."""


def truth_fields(inputs: Any, r: Value, b: Value, coulomb: bool) -> Truth[Any]:
    """The :class:`wmr_mj.types.Truth` of :class:`Inputs` (each field a float or an array).

    Args:
        inputs: the values of :class:`Inputs` in order (floats, or arrays of one shape whose
            last axis is the members').
        r: wheel radius a member, m.
        b: half track a member, m.
        coulomb: whether the forces are the floor's in world axes (rotated here into each
            wheel's heading) rather than a tyre model's.
    """
    i = Inputs._make(inputs)
    c, s = ops.cos(i.theta), ops.sin(i.theta)
    (V_xL, V_yL), (V_xR, V_yR) = hub_velocities_of(
        i.vx, i.vy, (i.ox, i.oy, i.oz), (i.r01, i.r11, i.r21), b, c, s, EACH_SIDE
    )
    f_1, f_2, f_3, f_4 = i.force_1, i.force_2, i.force_3, i.force_4
    if coulomb:  # the floor's force on each wheel, world (x_L, x_R, y_L, y_R)
        f_1, f_2, f_3, f_4 = (
            f_1 * c + f_3 * s, f_2 * c + f_4 * s, f_3 * c - f_1 * s, f_4 * c - f_2 * s
        )  # fmt: skip
    return Truth(
        x=i.x,
        y=i.y,
        theta=i.theta,
        v=i.vx * c + i.vy * s,
        omega=i.oz,
        skid_u=-i.vx * s + i.vy * c,
        slip_L=wheel_slip(r * i.psi_L, V_xL, SLIP_GUARD),
        slip_R=wheel_slip(r * i.psi_R, V_xR, SLIP_GUARD),
        mu_L=i.mu_L,
        mu_R=i.mu_R,
        normal_L=i.normal_L,
        normal_R=i.normal_R,
        contact_L=i.contact_L,
        contact_R=i.contact_R,
        Fx_L=f_1,
        Fx_R=f_2,
        Fy_L=f_3,
        Fy_R=f_4,
        slip_angle_L=slip_angle(V_yL, V_xL, SLIP_GUARD),
        slip_angle_R=slip_angle(V_yR, V_xR, SLIP_GUARD),
    )
