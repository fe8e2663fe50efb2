"""Baseline controllers: Kanayama's kinematic law on wheel-speed PI loops (``kanayama_pi``).

This is how a ROS user typically deploys trajectory tracking on a differential-drive
base: a kinematic tracking law produces ``(v, omega)``, a ``diff_drive_controller``-like
layer turns it into wheel speeds with the no-slip kinematics, and each wheel has a PI
velocity loop on its encoder rate.

- Kanayama et al. (1990): ``v = v_r cos(e_theta) + K_x e_x``,
  ``omega = omega_r + v_r (K_y e_y + K_theta sin(e_theta))``, with the error (13).
- Wheel-speed targets ``psi* = A(0)^-1 (v, omega) / r``.
- PI per wheel: ``tau = k_p (psi* - psi) + I``, ``dI/dt = k_i (psi* - psi)``, clipped at the
  robot's torque limit. Anti-windup as ``ros_control``'s PID does it: the integral term is
  clamped to ``[-i_limit, i_limit]``, and it is frozen (conditional integration) while the
  output is saturated and the error would push it further into saturation.

The integral is advanced by explicit Euler at the control period. One controller runs a
batch (floats or (B,) arrays, see :mod:`wmr_mj.ops`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from .. import ops
from ..errors import require
from ..kinematics import body_to_wheel, tracking_error
from ..ops import Value, gather
from ..types import RobotParams


@dataclass(frozen=True)
class KanayamaPIParams:
    """Parameters of ``kanayama_pi``.

    The kinematic defaults give the linearised lateral loop
    ``s^2 + v_r K_theta s + v_r^2 K_y`` a double pole at ``-2 v_r`` (critical damping).

    Attributes:
        kx: gain on ``e_x``, 1/s.
        ky: gain on ``e_y``, rad/m^2 (``omega`` gets ``v_r K_y e_y``).
        ktheta: gain on ``sin(e_theta)``, rad/m.
        kp: wheel-speed proportional gain, N m/(rad/s).
        ki: wheel-speed integral gain, N m/rad.
        i_limit: clamp of the integral term, N m (0: the robot's torque limit).

    """

    kx: float = 2.0
    ky: float = 4.0
    ktheta: float = 4.0
    kp: float = 2.0
    ki: float = 10.0
    i_limit: float = 0.0

    TUNABLE: ClassVar[dict[str, str]] = {
        "kx": "log:0.2:20",
        "ky": "log:0.4:40",
        "ktheta": "log:0.4:40",
        "kp": "log:0.2:20",
        "ki": "log:1:100",
    }
    """What ``wmr-mj tune`` searches by default: the kinematic and wheel-loop gains, a decade
    either side of the defaults (``wmr_mj.experiments.space`` SPECs)."""

    def __post_init__(self) -> None:
        for key in ("kx", "ky", "ktheta", "kp", "ki", "i_limit"):
            value = getattr(self, key)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            require(ok and math.isfinite(value) and value >= 0, key, "a number >= 0", value)


def kanayama_law(
    e_x: Value,
    e_y: Value,
    e_theta: Value,
    v_r: Value,
    omega_r: Value,
    *,
    kx: Value,
    ky: Value,
    ktheta: Value,
) -> tuple[Value, Value]:
    """Kanayama's velocity command ``(v, omega)`` (m/s, rad/s) from the error (13)."""
    return (
        v_r * ops.cos(e_theta) + kx * e_x,
        omega_r + v_r * (ky * e_y + ktheta * ops.sin(e_theta)),
    )


def pi_step(
    err: Value, integral: Value, *, kp: Value, ki: Value, dt: float, limit: Value, i_limit: Value
) -> tuple[Value, Value]:
    """One period of a wheel's PI loop with anti-windup.

    Args:
        err: wheel-speed error ``psi* - psi``, rad/s.
        integral: the integral term, N m.
        kp: proportional gain, N m/(rad/s).
        ki: integral gain, N m/rad.
        dt: control period, s.
        limit: output limit, N m.
        i_limit: clamp of the integral term, N m.

    Returns:
        ``(torque, new integral)``, N m.
    """
    u = kp * err + integral
    sat = ops.clip(u, -limit, limit)
    # integrate unless saturated with the error pushing further into saturation
    free = (sat == u) | ((u > 0.0) != (err > 0.0))
    grown = ops.clip(integral + ki * err * dt, -i_limit, i_limit)
    return sat, ops.where(free, grown, integral)


class KanayamaPI:
    """Kanayama's tracking law feeding per-wheel PI speed loops, for a batch.

    Args:
        params: gains, one a member.
        robots: nominal robot of each member (``r``, ``b``, ``torque_limit``).
        control_dt: control period, s.

    """

    def __init__(
        self, params: Sequence[KanayamaPIParams], robots: Sequence[RobotParams], control_dt: float
    ) -> None:
        require(control_dt > 0, "control_dt", "a number > 0 (s)", control_dt)

        def each(key: str) -> Value:
            return gather([getattr(p, key) for p in params])

        self._kx, self._ky, self._ktheta = each("kx"), each("ky"), each("ktheta")
        self._kp, self._ki = each("kp"), each("ki")
        self._r = gather([rb.r for rb in robots])
        self._b = gather([rb.b for rb in robots])
        self._dt = control_dt
        self._limit = gather([rb.torque_limit for rb in robots])
        self._i_limit = gather(
            [
                p.i_limit if p.i_limit > 0 else rb.torque_limit
                for p, rb in zip(params, robots, strict=True)
            ]
        )
        self._i_L: Value = 0.0
        self._i_R: Value = 0.0
        self.internals: dict[str, Value] = {"v_c": math.nan, "omega_c": math.nan}

    def reset(self, meas: Any, ref: Any) -> None:
        """Zero the integrators."""
        self._i_L = 0.0
        self._i_R = 0.0
        self.internals["v_c"] = math.nan
        self.internals["omega_c"] = math.nan

    def step(self, meas: Any, ref: Any) -> tuple[Value, Value]:
        """One control period: return ``(tau_L, tau_R)`` in N m, clipped at the limit."""
        e_x, e_y, e_theta = tracking_error(
            meas.x, meas.y, meas.theta, ref.x_r, ref.y_r, ref.theta_r
        )
        v_c, omega_c = kanayama_law(
            e_x, e_y, e_theta, ref.v_r, ref.omega_r, kx=self._kx, ky=self._ky, ktheta=self._ktheta
        )
        vw_L, vw_R = body_to_wheel(v_c, omega_c, b=self._b)
        kw = {
            "kp": self._kp,
            "ki": self._ki,
            "dt": self._dt,
            "limit": self._limit,
            "i_limit": self._i_limit,
        }
        tau_L, self._i_L = pi_step(vw_L / self._r - meas.psi_L, self._i_L, **kw)
        tau_R, self._i_R = pi_step(vw_R / self._r - meas.psi_R, self._i_R, **kw)
        self.internals["v_c"] = v_c
        self.internals["omega_c"] = omega_c
        return tau_L, tau_R
