"""What a learned controller reads: the measurement, the reference and its last action, as a vector.

The Gymnasium environment (:mod:`wmr_mj.envs`) returns this vector as its observation and the
``policy`` controller (:mod:`wmr_mj.control.policy`) computes the same vector from the same
measurement, so a policy trained in the environment runs unchanged in ``simulate`` and
``compare``. Only what a controller may read goes in (the sensors' measurement, never truth),
expressed in the measured robot frame:

===  ===========  ======  ==============  ==================================================
 i   name         unit    bounds          meaning
===  ===========  ======  ==============  ==================================================
 0   e_x          m       (-inf, inf)     tracking error (13) of the measured pose, forward
 1   e_y          m       (-inf, inf)     the same, leftward
 2   e_theta      rad     [-pi, pi]       heading error ``theta_r - theta``, wrapped
 3   v            m/s     (-inf, inf)     measured velocity along the measured heading
 4   u            m/s     (-inf, inf)     measured velocity across it (left positive)
 5   yaw_rate     rad/s   (-inf, inf)     gyro
 6   psi_L        rad/s   (-inf, inf)     left encoder rate
 7   psi_R        rad/s   (-inf, inf)     right encoder rate
 8   v_r          m/s     (-inf, inf)     reference forward velocity (feed-forward)
 9   omega_r      rad/s   (-inf, inf)     reference yaw rate
10   dv_r         m/s^2   (-inf, inf)     its rate of change
11   domega_r     rad/s^2 (-inf, inf)     its rate of change
12   a_L          -       [-1, 1]         previous action, left (fraction of the torque limit)
13   a_R          -       [-1, 1]         previous action, right
===  ===========  ======  ==============  ==================================================

The physical terms are unbounded as Gymnasium's own MuJoCo environments declare theirs: a
run's error stays below the scenario's ``divergence_error`` only while it has not diverged,
and a noisy sensor's reading has no hard bound. Every term is element-wise over a batch, so
a member's vector does not depend on the batch it is computed in.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import ops
from ..kinematics import tracking_error

NAMES: tuple[str, ...] = (
    "e_x", "e_y", "e_theta", "v", "u", "yaw_rate", "psi_L", "psi_R",
    "v_r", "omega_r", "dv_r", "domega_r", "a_L", "a_R",
)  # fmt: skip
"""The observation's terms, in order (see the module's table)."""

UNITS: tuple[str, ...] = (
    "m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
    "m/s", "rad/s", "m/s^2", "rad/s^2", "-", "-",
)  # fmt: skip
"""Each term's unit."""

SIZE = len(NAMES)


def bounds() -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)``, float64 arrays of :data:`SIZE`: the table's bounds."""
    high = np.full(SIZE, np.inf)
    high[NAMES.index("e_theta")] = math.pi
    high[NAMES.index("a_L")] = high[NAMES.index("a_R")] = 1.0
    return -high, high


def observe(meas: Any, ref: Any, prev_L: Any, prev_R: Any) -> np.ndarray:
    """The observation of B members, ``(B, SIZE)`` float64.

    Args:
        meas: the measurement the controller reads (a
            :class:`~wmr_mj.types.BatchMeasurement`, or a scalar
            :class:`~wmr_mj.types.Measurement` for one member).
        ref: the reference sample now (:class:`~wmr_mj.types.BatchRef` or
            :class:`~wmr_mj.types.RefSample`).
        prev_L: previous action (fraction of the torque limit), left: (B,) or a float.
        prev_R: the same, right.

    Returns:
        One row a member, the columns of :data:`NAMES`.
    """

    def col(v: Any) -> np.ndarray:
        return np.asarray(v, dtype=np.float64).reshape(-1)

    x, y, th = col(meas.x), col(meas.y), col(meas.theta)
    e_x, e_y, e_th = tracking_error(x, y, th, col(ref.x_r), col(ref.y_r), col(ref.theta_r))
    c, s = ops.cos(th), ops.sin(th)
    xd, yd = col(meas.xdot), col(meas.ydot)
    B = x.shape[0]
    out = np.empty((B, SIZE))
    cols = (
        e_x, e_y, e_th, c * xd + s * yd, -s * xd + c * yd, col(meas.yaw_rate),
        col(meas.psi_L), col(meas.psi_R), col(ref.v_r), col(ref.omega_r), col(ref.dv_r),
        col(ref.domega_r), col(prev_L), col(prev_R),
    )  # fmt: skip
    for j, v in enumerate(cols):
        out[:, j] = v
    return out
