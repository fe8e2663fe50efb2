"""Disturbance observer, eq. (22), in one sign convention.

Convention: the lumped disturbance ``d = (d_v, d_omega)`` is defined by the controller's
model ``Mhat dz/dt = Bbar tau + d`` with ``Mhat = diag(m_hat, I_hat)`` and ``z = (v, omega)``
the controller's velocity (encoders through ``A(s_hat)``). ``d`` therefore collects
everything that model leaves out: the plant's ``-Fbar``, the mass and inertia error
``(Mhat - Mbar) dz/dt``, slip-estimate errors, ground forces.

Observer (exactly the printed (22), whose output we call ``d_hat``):
``dbeta/dt = -L Mhat^-1 (beta + L z + Bbar tau)``, ``d_hat = beta + L z``, so that
``dd_hat/dt = L Mhat^-1 (d - d_hat)``: each channel is a first-order lag towards ``d``
with time constant ``m_hat / l_1`` (``I_hat / l_2``). The paper names this output
``eta_hat`` although its (21) defines ``eta = -d``; the torque law must *subtract*
``d_hat`` (:mod:`wmr_mj.control.torque`), which cancels the disturbance instead of
doubling it.

Discretisation: explicit Euler at the control period ``dt``,
``beta_{k+1} = beta_k - dt L Mhat^-1 (beta_k + L z_k + Bbar tau_k)``. This is the matched
discretisation, not an approximation to be apologised for: the plant integrates
``Mhat (z_{k+1} - z_k) = dt (Bbar tau_k + dbar_k)`` over the period (torque held,
``dbar_k`` the period's mean disturbance), so per channel
``d_hat_{k+1} = (1 - lam) d_hat_k + lam dbar_k`` with ``lam = l dt / m_hat``: the torque
cancels exactly and a constant ``d`` is estimated without bias. (An "exact" zero-order
hold of ``beta`` that treats ``z`` as constant over the period leaves a bias of about
``lam / 2``: 0.3 % at the paper's gains and 1 kHz.) The discrete pole ``1 - lam`` matches
``exp(-lam)`` to ``O(lam^2)``; the controller requires ``lam < 1`` for every ``m_hat`` the
adaptive law can reach. Feed the observer the torque that was actually applied (after
saturation), or it absorbs the saturation as a fictitious disturbance.
"""

from __future__ import annotations

from ..ops import Value


class DisturbanceObserver:
    """Eq. (22) for the two channels ``v`` (force, N) and ``omega`` (moment, N m).

    Floats or (B,) arrays (gains may differ between members).

    Args:
        l1: observer gains ``L = diag(l1, l2)``, in kg/s and kg m^2/s (rate ``l/m_hat``).
        l2: observer gains ``L = diag(l1, l2)``, in kg/s and kg m^2/s (rate ``l/m_hat``).
        dt: update period, s.

    Attributes:
        beta_v, beta_omega: observer state, N and N m.

    """

    def __init__(self, *, l1: Value, l2: Value, dt: Value) -> None:
        self._l1 = l1
        self._l2 = l2
        self._dt = dt
        self.beta_v: Value = 0.0
        self.beta_omega: Value = 0.0

    def reset(self, v: Value, omega: Value, d_v: Value = 0.0, d_omega: Value = 0.0) -> None:
        """Start so that ``d_hat`` equals ``(d_v, d_omega)`` at velocity ``(v, omega)``."""
        self.beta_v = d_v - self._l1 * v
        self.beta_omega = d_omega - self._l2 * omega

    def estimate(self, v: Value, omega: Value) -> tuple[Value, Value]:
        """``d_hat = beta + L z`` at the current velocity: ``(d_v, d_omega)`` in N, N m."""
        return self.beta_v + self._l1 * v, self.beta_omega + self._l2 * omega

    def update(
        self, v: Value, omega: Value, F: Value, M: Value, m_hat: Value, I_hat: Value
    ) -> None:
        """Advance one period.

        Args:
            v: the controller's velocity now, m/s and rad/s.
            omega: the controller's velocity now, m/s and rad/s.
            F: the applied generalised force ``Bbar tau`` over the period, N and N m.
            M: the applied generalised force ``Bbar tau`` over the period, N and N m.
            m_hat: current ``Mhat`` diagonal, kg and kg m^2.
            I_hat: current ``Mhat`` diagonal, kg and kg m^2.

        """
        dt = self._dt
        self.beta_v -= dt * self._l1 / m_hat * (self.beta_v + self._l1 * v + F)
        self.beta_omega -= dt * self._l2 / I_hat * (self.beta_omega + self._l2 * omega + M)
