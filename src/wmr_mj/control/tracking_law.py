"""The kinematic law (15), its analytic time derivative, and the Lyapunov function (29).

(15): ``v_c = v_r cos(e_theta) + k_x e_x``,
``omega_c = omega_r + k_y sin(e_theta / 2) + 2 e_y v_r cos(e_theta / 2)``.

The torque law (23) needs ``Y = diag(dv_c/dt, domega_c/dt)``. :func:`kinematic_law_rates`
differentiates (15) along the error dynamics (14), with the reference's own derivatives
``dv_r``, ``domega_r``; no finite differences.

Under perfect velocity tracking (``v = v_c``, ``omega = omega_c``) the function
``V2 = (e_x^2 + e_y^2) / 2 + 2 (1 - cos(e_theta / 2))`` of (29) satisfies
``dV2/dt = -k_x e_x^2 - k_y sin^2(e_theta / 2)`` exactly (:func:`lyapunov_rate`). The
printed (30), ``-k_x e_x^2 - k_y e_y^2 - sin^2(e_theta / 2)``, is a typo (the tests show
it is not the derivative).
"""

from __future__ import annotations

from .. import ops
from ..kinematics import error_rates
from ..ops import Value


def kinematic_law(
    e_x: Value,
    e_y: Value,
    e_theta: Value,
    v_r: Value,
    omega_r: Value,
    *,
    kx: Value,
    ky: Value,
) -> tuple[Value, Value]:
    """Eq. (15): the auxiliary velocity command.

    Args:
        e_x: tracking error (13), m and rad.
        e_y: tracking error (13), m and rad.
        e_theta: tracking error (13), m and rad.
        v_r: reference velocities, m/s and rad/s.
        omega_r: reference velocities, m/s and rad/s.
        kx: forward gain, 1/s.
        ky: heading gain, rad/s.

    Returns:
        ``(v_c, omega_c)`` in m/s and rad/s.

    """
    half = 0.5 * e_theta
    return (
        v_r * ops.cos(e_theta) + kx * e_x,
        omega_r + ky * ops.sin(half) + 2.0 * e_y * v_r * ops.cos(half),
    )


def kinematic_law_rates(
    e_x: Value,
    e_y: Value,
    e_theta: Value,
    v: Value,
    omega: Value,
    v_r: Value,
    omega_r: Value,
    dv_r: Value,
    domega_r: Value,
    *,
    kx: Value,
    ky: Value,
) -> tuple[Value, Value]:
    """Time derivative of (15) along the error dynamics (14).

    Args:
        e_x: tracking error (13), m and rad.
        e_y: tracking error (13), m and rad.
        e_theta: tracking error (13), m and rad.
        v: the robot's velocity used in (14) (the controller's estimate), m/s, rad/s.
        omega: the robot's velocity used in (14) (the controller's estimate), m/s, rad/s.
        v_r: reference velocities, m/s and rad/s.
        omega_r: reference velocities, m/s and rad/s.
        dv_r: reference accelerations, m/s^2 and rad/s^2.
        domega_r: reference accelerations, m/s^2 and rad/s^2.
        kx: forward gain, 1/s.
        ky: heading gain, rad/s.

    Returns:
        ``(dv_c/dt, domega_c/dt)`` in m/s^2 and rad/s^2.

    """
    de_x, de_y, de_theta = error_rates(e_x, e_y, e_theta, v, omega, v_r, omega_r)
    half = 0.5 * e_theta
    c_half = ops.cos(half)
    s_half = ops.sin(half)
    dv_c = dv_r * ops.cos(e_theta) - v_r * ops.sin(e_theta) * de_theta + kx * de_x
    domega_c = (
        domega_r
        + 0.5 * ky * c_half * de_theta
        + 2.0 * c_half * (de_y * v_r + e_y * dv_r)
        - e_y * v_r * s_half * de_theta
    )
    return dv_c, domega_c


def lyapunov_v2(e_x: Value, e_y: Value, e_theta: Value) -> Value:
    """Eq. (29): ``V2 = (e_x^2 + e_y^2) / 2 + 2 (1 - cos(e_theta / 2))`` (m^2 and rad^2 mixed)."""
    return 0.5 * (e_x * e_x + e_y * e_y) + 2.0 * (1.0 - ops.cos(0.5 * e_theta))


def lyapunov_rate(e_x: Value, e_theta: Value, *, kx: Value, ky: Value) -> Value:
    """Evaluate the corrected (30), ``dV2/dt`` under perfect velocity tracking ``z = z_c``.

    Args:
        e_x: forward tracking error, m.
        e_theta: heading error, rad.
        kx: forward gain, 1/s.
        ky: heading gain, rad/s.

    Returns:
        ``-k_x e_x^2 - k_y sin^2(e_theta / 2)``.

    """
    s = ops.sin(0.5 * e_theta)
    return -kx * e_x * e_x - ky * s * s
