"""Torque law (23): ``tau = Bbar^-1 (Y Phi_hat - k_1 e_v - k_2 sgn(e_v) - d_hat)``.

``Y Phi_hat = (m_hat dv_c/dt, I_hat domega_c/dt)`` is the feed-forward of the commanded
acceleration, ``e_v = z - z_c`` the velocity error, and ``d_hat`` the observer's estimate
of ``d`` in ``Mhat dz/dt = Bbar tau + d`` (:mod:`wmr_mj.control.observer`), subtracted so
that it cancels. The printed (23) shows ``+ eta-hat-dot``: a dotted symbol from the PDF
extraction and the opposite sign name of the same quantity; the law uses the estimate.

Switching term: ``"sign"`` is the literal ``sgn`` (it chatters at any finite control
rate: the term flips by ``2 k_2`` between periods); ``"sat"`` is the boundary layer
``sat(e / width)`` and ``"tanh"`` is ``tanh(e / width)``, both equal to ``sgn`` outside a
layer of ``width`` (m/s for ``v``, rad/s for ``omega``).

Each wheel torque is then clipped at ``limit`` (the actuators' limit), and the law returns
the generalised force that clipped torque actually produces, for the observer. Floats or
(B,) arrays (see :mod:`wmr_mj.ops`); a batch may mix switching kinds, one a member.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import ops
from ..kinematics import torques_to_wrench, wrench_to_torques
from ..ops import Value

SWITCHING = ("sign", "sat", "tanh")


def switching_function(e: Value, kind: str | Sequence[str], width: Value) -> Value:
    """``sgn(e)``, ``sat(e / width)`` or ``tanh(e / width)``.

    Args:
        e: error.
        kind: one of :data:`SWITCHING`, or a sequence of them (one a member of a batch).
        width: boundary-layer width, same unit as ``e`` (unused for ``"sign"``).

    Returns:
        A value in [-1, 1].

    """
    if not isinstance(kind, str):
        kinds = list(kind)
        if len(set(kinds)) == 1:
            return switching_function(e, kinds[0], width)
        names = np.array(kinds)
        out = np.zeros(np.shape(e))
        for k in set(kinds):
            out = np.where(names == k, switching_function(e, k, width), out)
        return out
    if kind == "sign":
        return ops.where(e > 0.0, 1.0, ops.where(e < 0.0, -1.0, 0.0))
    if kind == "sat":
        return ops.clip(e / width, -1.0, 1.0)
    if kind == "tanh":
        return ops.tanh(e / width)
    raise ValueError(f"switching must be one of {SWITCHING}, got {kind!r}")


def torque_law(
    dv_c: Value,
    domega_c: Value,
    e_v: Value,
    e_omega: Value,
    d_hat_v: Value,
    d_hat_omega: Value,
    *,
    m_hat: Value,
    I_hat: Value,
    k1: Value,
    k2: Value,
    switching: str | Sequence[str],
    width: Value,
    r: Value,
    b: Value,
    limit: Value,
) -> tuple[Value, Value, Value, Value]:
    """Eq. (23) with saturation.

    Args:
        dv_c: ``Y``'s diagonal, m/s^2 and rad/s^2.
        domega_c: ``Y``'s diagonal, m/s^2 and rad/s^2.
        e_v: velocity error ``z - z_c``, m/s and rad/s.
        e_omega: velocity error ``z - z_c``, m/s and rad/s.
        d_hat_v: disturbance estimate, N and N m (0 without an observer).
        d_hat_omega: disturbance estimate, N and N m (0 without an observer).
        m_hat: parameter estimates, kg and kg m^2.
        I_hat: parameter estimates, kg and kg m^2.
        k1: linear gain, N/(m/s) and N m/(rad/s).
        k2: switching gain, N and N m.
        switching: one of :data:`SWITCHING` (or one a member).
        width: boundary-layer width.
        r: wheel radius, m.
        b: half the wheel separation, m.
        limit: wheel torque limit, N m.

    Returns:
        ``(tau_L, tau_R, F, M)``: the saturated wheel torques (N m) and the force (N) and
        moment (N m) they produce, ``Bbar tau``.

    """
    F = m_hat * dv_c - k1 * e_v - k2 * switching_function(e_v, switching, width) - d_hat_v
    M = (
        I_hat * domega_c
        - k1 * e_omega
        - k2 * switching_function(e_omega, switching, width)
        - d_hat_omega
    )
    tau_L, tau_R = wrench_to_torques(F, M, r=r, b=b)
    tau_L = ops.clip(tau_L, -limit, limit)
    tau_R = ops.clip(tau_R, -limit, limit)
    F, M = torques_to_wrench(tau_L, tau_R, r=r, b=b)
    return tau_L, tau_R, F, M
