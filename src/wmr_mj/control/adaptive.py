"""Adaptive law (20): ``dPhi_hat/dt = psi(e)`` with the paper's smooth projection.

``Phi_hat = (m_hat, I_hat)``, ``psi = -Gamma Y^T e`` with ``Gamma = gamma I`` and
``Y = diag(dv_c/dt, domega_c/dt)``, so ``psi_1 = -gamma dv_c/dt e_1`` and
``psi_2 = -gamma domega_c/dt e_2``. Per component, with bounds ``0 < Phi_min < Phi_max``:

- inside ``(Phi_min, Phi_max)``: ``dPhi_hat/dt = psi``;
- at or below ``Phi_min``: ``psi + (1 - Phi_hat/Phi_min)^2 (1 + psi^2)``;
- at or above ``Phi_max``: ``psi - (1 - Phi_hat/Phi_max)^2 (1 + psi^2)``.

In continuous time this keeps ``Phi_hat`` in ``[(2 - sqrt 2)/2 Phi_min, (2 + sqrt 2)/2 Phi_max]``
(condition (ii)): at the outer bounds the correction ``c^2 (1 + psi^2) >= 2 c^2 |psi| = |psi|``
with ``c^2 = 1/2`` outweighs any ``psi`` (:func:`projected_rate` implements exactly that).

Which error. The paper writes ``Y^T e_c`` (wheel space, ``e_c = A^-1 e_v``), but its
Lyapunov step (26) cancels the ``Phi_tilde`` term only with ``Y^T e_v``; the two differ by
``A^-1``, which is near the identity for small slip but not equal to it. Both are offered;
the controller's default is ``e_v`` because that is the one the stability proof needs.

Discretisation (explicit Euler at the control period ``dt``, with two guards that only act
where Euler would leave the region the continuous law cannot leave):

1. ``tent = Phi_hat + dt psi``; outside ``(Phi_min, Phi_max)`` the projection correction is
   added but may not carry ``Phi_hat`` past the nominal bound it points to (in continuous
   time the correction vanishes at that bound, so it cannot cross it). With a large
   ``psi`` the ``psi^2`` term would otherwise throw the estimate across the whole interval
   in one step.
2. The result is clamped to the invariant set ``[(2 - sqrt 2)/2 Phi_min, (2 + sqrt 2)/2 Phi_max]``,
   and :attr:`AdaptiveLaw.clamps` counts how often that was needed (a large ``dt psi``).

For small steps neither guard is active and the update is the literal Euler step of (20).
"""

from __future__ import annotations

import math

from .. import ops
from ..ops import Value

_SQRT2_HALF = 0.5 * math.sqrt(2.0)
ADAPTATION_ERRORS = ("e_v", "e_c")


def outer_bounds(phi_min: float, phi_max: float) -> tuple[float, float]:
    """Return the invariant set of (20): ``((2 - sqrt 2)/2 phi_min, (2 + sqrt 2)/2 phi_max)``."""
    return (1.0 - _SQRT2_HALF) * phi_min, (1.0 + _SQRT2_HALF) * phi_max


def projected_rate(phi_hat: Value, psi: Value, phi_min: Value, phi_max: Value) -> Value:
    """Evaluate the right-hand side of (20) for one component (floats or (B,) arrays).

    Args:
        phi_hat: current estimate (kg or kg m^2).
        psi: unprojected rate ``-gamma Y_ii e_i`` (same unit per second).
        phi_min: nominal bounds, ``0 < phi_min < phi_max``.
        phi_max: nominal bounds, ``0 < phi_min < phi_max``.

    Returns:
        ``dphi_hat/dt``.

    """
    c_lo = 1.0 - phi_hat / phi_min
    c_hi = 1.0 - phi_hat / phi_max
    up = psi + c_lo * c_lo * (1.0 + psi * psi)
    down = psi - c_hi * c_hi * (1.0 + psi * psi)
    return ops.where(phi_hat <= phi_min, up, ops.where(phi_hat >= phi_max, down, psi))


def projected_step(
    phi_hat: Value, psi: Value, dt: float, phi_min: Value, phi_max: Value
) -> tuple[Value, Value]:
    """One guarded Euler step of (20) (see the module docstring), floats or (B,) arrays.

    Args:
        phi_hat: current estimate.
        psi: unprojected rate ``-gamma Y_ii e_i``.
        dt: step, s.
        phi_min: nominal bounds.
        phi_max: nominal bounds.

    Returns:
        ``(new estimate, whether the final clamp to the invariant set acted)``.

    """
    tent = phi_hat + dt * psi
    new = tent
    # The corrections act only at the bounds; computed only when a member is there (the
    # result is the same: ``where`` with no member selected keeps ``tent``).
    at_min = phi_hat <= phi_min
    if ops.any_true(at_min):
        c_lo = 1.0 - phi_hat / phi_min
        up = tent + dt * c_lo * c_lo * (1.0 + psi * psi)
        up = ops.where(phi_min < up, phi_min, up)  # min(up, phi_min)
        up = ops.where(up > tent, up, tent)  # max(tent, up)
        new = ops.where(at_min, up, new)
    at_max = (phi_hat >= phi_max) & ops.logical_not(at_min)
    if ops.any_true(at_max):
        c_hi = 1.0 - phi_hat / phi_max
        down = tent - dt * c_hi * c_hi * (1.0 + psi * psi)
        down = ops.where(phi_max > down, phi_max, down)  # max(down, phi_max)
        down = ops.where(down < tent, down, tent)  # min(tent, down)
        new = ops.where(at_max, down, new)
    lo = (1.0 - _SQRT2_HALF) * phi_min
    hi = (1.0 + _SQRT2_HALF) * phi_max
    below, above = new < lo, new > hi
    bad = ops.logical_not(ops.isfinite(new))
    hit = below | above | bad
    if not ops.any_true(hit):
        return new, hit
    # nan psi: keep the estimate rather than poison it
    out = ops.where(below, lo, ops.where(above, hi, ops.where(bad, phi_hat, new)))
    return out, hit


class AdaptiveLaw:
    """State of (20) for ``Phi_hat = (m_hat, I_hat)``, of one robot or a batch.

    Gains and bounds are floats or (B,) arrays (one value a member).

    Args:
        gamma: adaptation gain ``gamma > 0`` (``Gamma = gamma I``).
        m_bounds: ``(m_min, m_max)``, kg.
        I_bounds: ``(I_min, I_max)``, kg m^2.
        dt: update period, s.

    Attributes:
        m_hat: mass estimate, kg.
        I_hat: inertia estimate, kg m^2.
        clamps: how many component updates hit the invariant-set clamp (per member).

    """

    def __init__(
        self,
        *,
        gamma: Value,
        m_bounds: tuple[Value, Value],
        I_bounds: tuple[Value, Value],
        dt: float,
    ) -> None:
        self._gamma = gamma
        self._m_min, self._m_max = m_bounds
        self._I_min, self._I_max = I_bounds
        self._dt = dt
        self.m_hat: Value = 0.5 * (self._m_min + self._m_max)
        self.I_hat: Value = 0.5 * (self._I_min + self._I_max)
        self.clamps: Value = 0

    def reset(self, m_hat: Value, I_hat: Value) -> None:
        """Set the estimates (kg, kg m^2) and zero the clamp counter."""
        self.m_hat = m_hat
        self.I_hat = I_hat
        self.clamps = 0

    def update(
        self, dv_c: Value, domega_c: Value, e_1: Value, e_2: Value, active: Value = True
    ) -> None:
        """Advance one period with ``Y = diag(dv_c, domega_c)`` and error ``(e_1, e_2)``.

        Args:
            dv_c: ``Y``'s diagonal, m/s^2 and rad/s^2.
            domega_c: ``Y``'s diagonal, m/s^2 and rad/s^2.
            e_1: the adaptation error (``e_v`` in m/s, rad/s; or ``e_c`` in m/s).
            e_2: the adaptation error (``e_v`` in m/s, rad/s; or ``e_c`` in m/s).
            active: members that adapt (bool or (B,) bool); the others keep their estimate.

        """
        g = self._gamma
        dt = self._dt
        m_hat, hit_m = projected_step(self.m_hat, -g * dv_c * e_1, dt, self._m_min, self._m_max)
        I_hat, hit_I = projected_step(self.I_hat, -g * domega_c * e_2, dt, self._I_min, self._I_max)
        if active is True:
            self.m_hat, self.I_hat = m_hat, I_hat
            self.clamps = self.clamps + hit_m + hit_I
            return
        self.m_hat = ops.where(active, m_hat, self.m_hat)
        self.I_hat = ops.where(active, I_hat, self.I_hat)
        self.clamps = self.clamps + ops.where(active, hit_m + hit_I, 0)
