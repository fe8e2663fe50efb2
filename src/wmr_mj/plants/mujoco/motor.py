"""The wheel motors: saturation, and the torque-speed line of a DC motor at its voltage limit.

Written once over floats (one wheel of one robot) or broadcasting arrays (a batch: (B, 2)
torques against (B, 1) limits), with the same bits either way (:mod:`wmr_mj.ops`).
"""

from __future__ import annotations

from ... import ops
from ...ops import Value


def _smaller(a: Value, b: Value) -> Value:
    if type(a) is float and type(b) is float:  # the pick ops.where makes, a call less
        return b if b < a else a
    return ops.where(b < a, b, a)


def _larger(a: Value, b: Value) -> Value:
    if type(a) is float and type(b) is float:
        return b if a < b else a
    return ops.where(a < b, b, a)


def saturate(tau: Value, limit: Value) -> tuple[Value, Value]:
    """Clip commanded torques at ``+-limit``; a non-finite command becomes 0.

    Args:
        tau: commanded torque, N m.
        limit: torque limit, N m.

    Returns:
        The saturated torque and whether the command was not finite.
    """
    bad = ops.logical_not(ops.isfinite(tau))
    return ops.clip(ops.where(bad, 0.0, tau), -limit, limit), bad


def torque_speed_limit(tau: Value, psi: Value, limit: Value, no_load_speed: Value) -> Value:
    """Torque the motor can deliver at wheel speed ``psi``, N m.

    Along the rotation the ceiling is ``limit (1 - |psi| / no_load_speed)``; against it
    (braking) the full limit. A motor with ``no_load_speed`` 0 is an ideal torque source.

    Args:
        tau: commanded, saturated torque, N m.
        psi: wheel speed, rad/s.
        limit: torque limit, N m.
        no_load_speed: no-load speed, rad/s (0 = no limit).
    """
    on = no_load_speed > 0
    f = psi / ops.where(on, no_load_speed, 1.0)
    ceiling = limit * _smaller(1.0, 1.0 - f)
    floor = -limit * _smaller(1.0, 1.0 + f)
    return ops.where(on, _smaller(ceiling, _larger(floor, tau)), tau)
