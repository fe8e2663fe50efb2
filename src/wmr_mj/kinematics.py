"""The paper's algebra: A(s), Bbar, the tracking error and its dynamics, angle wrapping.

Slip kinematics ``A(s)`` (10) and its inverse (12), the input map ``Bbar`` (19) and its
inverse, the tracking error (13), its dynamics (14), and angle wrapping to (-pi, pi].

Public functions take and return wheel quantities by name (``_L`` / ``_R`` keywords and
``(left, right)`` tuples). The paper orders torque vectors right first, ``tau = (tau_R,
tau_L)``; that order appears only inside :func:`bbar_matrix`, which exists for tests and
documentation. The per-step functions take floats (one robot) or (B,) arrays (a batch)
alike, through :mod:`wmr_mj.ops`, with the same bits either way.

Conventions: ``v`` forward velocity of the axle centre (m/s), ``omega`` yaw rate (rad/s,
counter-clockwise positive, so the right wheel faster turns left), ``v_L = r psi_L`` and
``v_R = r psi_R`` wheel surface speeds (m/s), ``s_L``, ``s_R`` slip degrees of eq. (9)
(dimensionless, ``s != 1``), ``b`` half the track (m), ``r`` wheel radius (m).
"""

from __future__ import annotations

import numpy as np

from . import ops
from .ops import Value


def wrap_angle(angle: Value) -> Value:
    """Wrap an angle to the half-open interval (-pi, pi].

    Args:
        angle: any finite angle, rad.

    Returns:
        The equivalent angle in (-pi, pi], rad. ``pi`` stays ``pi``; ``-pi`` maps to ``pi``.

    """
    return ops.wrap_angle(angle)


def wheel_to_body(
    v_L: Value, v_R: Value, *, b: Value, s_L: Value = 0.0, s_R: Value = 0.0
) -> tuple[Value, Value]:
    """Eq. (10): body velocity ``z = A(s) (v_L, v_R)`` from wheel surface speeds.

    Args:
        v_L: wheel surface speeds ``r psi``, m/s.
        v_R: wheel surface speeds ``r psi``, m/s.
        b: half the wheel separation, m.
        s_L: slip degrees (dimensionless); 0 gives the no-slip map ``A(0)``.
        s_R: slip degrees (dimensionless); 0 gives the no-slip map ``A(0)``.

    Returns:
        ``(v, omega)``: forward velocity (m/s) and yaw rate (rad/s).

    """
    g_L = (1.0 - s_L) * v_L
    g_R = (1.0 - s_R) * v_R
    return 0.5 * (g_L + g_R), (g_R - g_L) / (2.0 * b)


def body_to_wheel(
    v: Value, omega: Value, *, b: Value, s_L: Value = 0.0, s_R: Value = 0.0
) -> tuple[Value, Value]:
    """Eq. (12): wheel surface speeds ``(v_L, v_R) = A(s)^-1 (v, omega)``.

    Args:
        v: forward velocity, m/s.
        omega: yaw rate, rad/s.
        b: half the wheel separation, m.
        s_L: slip degrees, each ``!= 1``.
        s_R: slip degrees, each ``!= 1``.

    Returns:
        ``(v_L, v_R)``: the wheel surface speeds that give ``(v, omega)`` under slip ``s``, m/s.

    """
    return (v - b * omega) / (1.0 - s_L), (v + b * omega) / (1.0 - s_R)


def slip_matrix(s_L: float, s_R: float, b: float) -> np.ndarray:
    """Build the matrix ``A(s)`` of eq. (10), acting on ``(v_L, v_R)`` (left first, as printed).

    Args:
        s_L: slip degrees.
        s_R: slip degrees.
        b: half the wheel separation, m.

    Returns:
        2x2 array mapping ``(v_L, v_R)`` (m/s) to ``(v, omega)`` (m/s, rad/s).

    """
    return 0.5 * np.array([[1.0 - s_L, 1.0 - s_R], [(s_L - 1.0) / b, (1.0 - s_R) / b]])


def slip_matrix_inv(s_L: float, s_R: float, b: float) -> np.ndarray:
    """Build the matrix ``A(s)^-1`` of eq. (12), acting on ``(v, omega)``.

    Args:
        s_L: slip degrees, each ``!= 1``.
        s_R: slip degrees, each ``!= 1``.
        b: half the wheel separation, m.

    Returns:
        2x2 array mapping ``(v, omega)`` to ``(v_L, v_R)``.

    """
    return np.array([[1.0 / (1.0 - s_L), -b / (1.0 - s_L)], [1.0 / (1.0 - s_R), b / (1.0 - s_R)]])


def torques_to_wrench(tau_L: Value, tau_R: Value, *, r: Value, b: Value) -> tuple[Value, Value]:
    """Eq. (19)'s ``Bbar tau``: the generalised force on ``z = (v, omega)``.

    Args:
        tau_L: wheel torques, N m.
        tau_R: wheel torques, N m.
        r: wheel radius, m.
        b: half the wheel separation, m.

    Returns:
        ``(F, M)``: forward force (N) and yaw moment (N m).

    """
    return (tau_R + tau_L) / r, b * (tau_R - tau_L) / r


def wrench_to_torques(F: Value, M: Value, *, r: Value, b: Value) -> tuple[Value, Value]:
    """``Bbar^-1``: the wheel torques that produce a forward force and a yaw moment.

    Args:
        F: forward force, N.
        M: yaw moment, N m.
        r: wheel radius, m.
        b: half the wheel separation, m.

    Returns:
        ``(tau_L, tau_R)``, N m.

    """
    half_r = 0.5 * r
    m_over_b = M / b
    return half_r * (F - m_over_b), half_r * (F + m_over_b)


def bbar_matrix(r: float, b: float) -> np.ndarray:
    """``Bbar`` of eq. (19) in the paper's order: acts on ``(tau_R, tau_L)`` (right first).

    Args:
        r: wheel radius, m.
        b: half the wheel separation, m.

    Returns:
        2x2 array mapping ``(tau_R, tau_L)`` (N m) to ``(F, M)`` (N, N m).

    """
    return np.array([[1.0, 1.0], [b, -b]]) / r


def bbar_matrix_inv(r: float, b: float) -> np.ndarray:
    """``Bbar^-1`` in the paper's order: maps ``(F, M)`` to ``(tau_R, tau_L)``.

    Args:
        r: wheel radius, m.
        b: half the wheel separation, m.

    Returns:
        2x2 array.

    """
    return 0.5 * r * np.array([[1.0, 1.0 / b], [1.0, -1.0 / b]])


def tracking_error(
    x: Value, y: Value, theta: Value, x_r: Value, y_r: Value, theta_r: Value
) -> tuple[Value, Value, Value]:
    """Eq. (13): the reference pose's offset in the robot's body frame.

    Args:
        x: robot pose, m and rad.
        y: robot pose, m and rad.
        theta: robot pose, m and rad.
        x_r: reference pose, m and rad.
        y_r: reference pose, m and rad.
        theta_r: reference pose, m and rad.

    Returns:
        ``(e_x, e_y, e_theta)``: forward and leftward offset (m) and heading error wrapped
        to (-pi, pi] (rad).

    """
    dx = x_r - x
    dy = y_r - y
    c = ops.cos(theta)
    s = ops.sin(theta)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(theta_r - theta)


def error_rates(
    e_x: Value,
    e_y: Value,
    e_theta: Value,
    v: Value,
    omega: Value,
    v_r: Value,
    omega_r: Value,
) -> tuple[Value, Value, Value]:
    """Eq. (14): time derivative of the tracking error for the no-skid kinematics (7).

    Args:
        e_x: tracking error (13), m and rad.
        e_y: tracking error (13), m and rad.
        e_theta: tracking error (13), m and rad.
        v: robot forward velocity (m/s) and yaw rate (rad/s).
        omega: robot forward velocity (m/s) and yaw rate (rad/s).
        v_r: reference forward velocity (m/s) and yaw rate (rad/s).
        omega_r: reference forward velocity (m/s) and yaw rate (rad/s).

    Returns:
        ``(de_x, de_y, de_theta)`` in m/s and rad/s.

    """
    return (
        omega * e_y + v_r * ops.cos(e_theta) - v,
        -omega * e_x + v_r * ops.sin(e_theta),
        omega_r - omega,
    )
