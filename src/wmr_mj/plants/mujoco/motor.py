"""The wheel motors: saturation, and the torque-speed line of a DC motor at its voltage limit."""

from __future__ import annotations

import numpy as np


def saturate(tau: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip commanded torques at ``+-limit``; a non-finite command becomes 0.

    Args:
        tau: commanded torques, (B, 2) N m.
        limit: each member's torque limit, (B,) N m.

    Returns:
        The saturated torques (B, 2) and a (B, 2) mask of the commands that were not finite.
    """
    bad = ~np.isfinite(tau)
    lim = limit[:, None]
    return np.minimum(lim, np.maximum(-lim, np.where(bad, 0.0, tau))), bad


def torque_speed_limit(
    tau: np.ndarray, psi: np.ndarray, limit: np.ndarray, no_load_speed: np.ndarray
) -> np.ndarray:
    """Torques the motors can deliver at wheel speeds ``psi``, N m, (B, 2).

    Along the rotation the ceiling is ``limit (1 - |psi| / no_load_speed)``; against it
    (braking) the full limit. A member with ``no_load_speed`` 0 is an ideal torque source.

    Args:
        tau: commanded, saturated torques, (B, 2) N m.
        psi: wheel speeds, (B, 2) rad/s.
        limit: torque limits, (B,) N m.
        no_load_speed: each member's no-load speed, (B,) rad/s (0 = no limit).
    """
    on = (no_load_speed > 0)[:, None]
    f = psi / np.where(on, no_load_speed[:, None], 1.0)
    lim = limit[:, None]
    capped = np.minimum(
        lim * np.minimum(1.0, 1.0 - f), np.maximum(-lim * np.minimum(1.0, 1.0 + f), tau)
    )
    return np.where(on, capped, tau)
