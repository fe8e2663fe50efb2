"""The paper's controller, composed; configured as ``paper``, ``uncompensated``, ``no_dob``.

Built for all three and ``paper_tc`` by one factory,
:func:`~wmr_mj.control.traction.paper_family`.

Slip compensation (16)-(17), kinematic law (15), adaptive law (20), disturbance observer
(22) and torque law (23).

Every control period ``dt`` (the factory's ``control_dt``):

1. Slip: update ``s_hat`` from the measurement (:mod:`~wmr_mj.control.slip`). It always
   runs, so the trace shows it, but only ``compensate_slip = true`` uses it.
2. Velocity: ``z = A(s_use) (r psi_L, r psi_R)`` with ``s_use = s_hat`` (compensated) or 0
   (``A(0)``, uncompensated). Commanding ``z -> z_c`` through ``A(s_hat)`` is the same as
   commanding the wheel speeds ``A(s_hat)^-1 z_c`` of (16).
3. Kinematics: error (13), ``z_c`` (15), ``Y = diag(dv_c/dt, domega_c/dt)`` analytically
   from (14) along the controller's ``z`` and the reference's derivatives.
4. ``e_v = z - z_c``; ``d_hat = beta + L z`` (0 with ``use_observer = false``).
5. Torque (23), clipped at ``robot.torque_limit``.
6. States advance over the period by explicit Euler: the observer (fed the clipped torque
   and the current ``Mhat``; Euler is its matched discretisation, see
   :mod:`~wmr_mj.control.observer`), then the adaptive law (with its projection guards).

Initial state at :meth:`PaperController.reset`: ``s_hat = 0``, ``Phi_hat(0) = (m_hat0_rel m,
I_hat0_rel I)`` of the nominal robot, ``d_hat(0) = 0``.

The three registered names differ only in their parameter defaults: ``paper`` (all on),
``uncompensated`` (``compensate_slip = false``: feeds back the encoder velocity ``A(0)``)
and ``no_dob`` (``use_observer = false``). Variants are configurations, not subclasses: a
:class:`SlipFeedback` policy decides which slip degrees the velocity feedback uses (step 2)
and a :class:`TorqueLimiter` may limit the torques after (23) (step 5; the observer is fed
what it leaves), as ``paper_tc`` does (:mod:`~wmr_mj.control.traction`).

One controller runs a batch: every gain, switch and state is a float (one member) or a
(B,) array (see :mod:`wmr_mj.ops`); members may differ in every parameter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

from .. import ops
from ..errors import require
from ..kinematics import body_to_wheel, torques_to_wrench, tracking_error, wheel_to_body
from ..ops import Value, gather
from ..types import RobotParams
from .adaptive import AdaptiveLaw
from .observer import DisturbanceObserver
from .paper_params import PaperParams
from .slip import SlipEstimator
from .torque import torque_law
from .tracking_law import kinematic_law, kinematic_law_rates


class SlipFeedback(Protocol):
    """Which slip degrees the velocity feedback ``z = A(s) (r psi_L, r psi_R)`` uses."""

    def reset(self) -> None:
        """Start a run."""
        ...

    def feedback_slip(self, s_L: Value, s_R: Value, meas: Any) -> tuple[Value, Value]:
        """Return ``(s_L, s_R)`` to use, given the estimates and the measurement."""
        ...


class TorqueLimiter(Protocol):
    """Limits the torques of (23) further (a traction controller, for instance)."""

    def reset(self) -> None:
        """Start a run."""
        ...

    def limit_torques(self, tau_L: Value, tau_R: Value, meas: Any) -> tuple[Value, Value]:
        """Return the torques (N m) to apply, given those of (23) and the measurement."""
        ...


class CompensateSlip:
    """The paper's policy: the estimate where ``compensate_slip``, ``A(0)`` (zero) elsewhere.

    Args:
        compensate: ``compensate_slip`` of each member (bool or (B,) bool array).
    """

    def __init__(self, compensate: Value) -> None:
        self._compensate = compensate

    def reset(self) -> None:
        """Nothing to reset: the policy has no state."""

    def feedback_slip(self, s_L: Value, s_R: Value, meas: Any) -> tuple[Value, Value]:
        """``s_hat`` where compensating, else 0."""
        c = self._compensate
        return ops.where(c, s_L, 0.0), ops.where(c, s_R, 0.0)


def _member_checks(params: Sequence[PaperParams], robots: Sequence[RobotParams], dt: float) -> None:
    require(isinstance(dt, float | int) and dt > 0, "control_dt", "a number > 0 (s)", dt)
    require(len(params) == len(robots) > 0, "params", "one per robot, at least one", len(params))
    for p, robot in zip(params, robots, strict=True):
        p.check(robot, dt)


class PaperController:
    """The composed controller of the paper for a batch (see the module docstring).

    Args:
        params: gains, estimates, safeguards and switches, one a member.
        robots: nominal robot of each member (``r``, ``b``, ``m``, ``I``, ``torque_limit``).
        control_dt: control period, s; the controller's states advance by it each step.
        feedback: the slip-feedback policy (default :class:`CompensateSlip` of
            ``compensate_slip``).
        limiter: a further torque limiter, or None.

    Attributes:
        slip: the slip estimator.
        adaptation: the adaptive law's state (``m_hat``, ``I_hat``).
        observer: the disturbance observer (its estimate is used where ``use_observer``).
        internals: the :data:`~wmr_mj.types.INTERNAL_CHANNELS` after the last step.

    """

    def __init__(
        self,
        params: Sequence[PaperParams],
        robots: Sequence[RobotParams],
        control_dt: float,
        *,
        feedback: SlipFeedback | None = None,
        limiter: TorqueLimiter | None = None,
    ) -> None:
        _member_checks(params, robots, control_dt)
        self.dt = control_dt

        def each(key: str) -> Value:
            return gather([getattr(p, key) for p in params])

        def robot(key: str) -> Value:
            return gather([getattr(rb, key) for rb in robots])

        self._r, self._b, self._limit = robot("r"), robot("b"), robot("torque_limit")
        m, inertia = robot("m"), robot("I")
        self._m_hat0 = each("m_hat0_rel") * m
        self._I_hat0 = each("I_hat0_rel") * inertia
        self.slip = SlipEstimator(
            [p.slip_estimator for p in params],
            r=self._r,
            b=self._b,
            dt=control_dt,
            min_speed=each("slip_min_speed"),
            bound=each("slip_bound"),
            filter_tau=each("slip_filter_tau"),
            rate_limit=each("slip_rate_limit"),
        )
        m_lo = gather([p.m_bounds_rel[0] for p in params]) * m
        m_hi = gather([p.m_bounds_rel[1] for p in params]) * m
        I_lo = gather([p.I_bounds_rel[0] for p in params]) * inertia
        I_hi = gather([p.I_bounds_rel[1] for p in params]) * inertia
        self.adaptation = AdaptiveLaw(
            gamma=each("gamma"), m_bounds=(m_lo, m_hi), I_bounds=(I_lo, I_hi), dt=control_dt
        )

        # members without the observer get gain 0 (state and estimate stay 0): their own
        # gains were never checked, and in a batch with observer members it runs for all
        def gain(key: str) -> Value:
            return gather([getattr(p, key) if p.use_observer else 0.0 for p in params])

        self.observer = DisturbanceObserver(l1=gain("l1"), l2=gain("l2"), dt=control_dt)
        self._use_observer = each("use_observer")
        self._any_observer = any(p.use_observer for p in params)
        self._adapt = each("use_adaptation")
        self._any_adapt = any(p.use_adaptation for p in params)
        self._e_c = gather([p.adaptation_error == "e_c" for p in params])
        self._any_e_c = any(p.adaptation_error == "e_c" for p in params)
        self._kx, self._ky = each("kx"), each("ky")
        self._k1, self._k2 = each("k1"), each("k2")
        kinds = [p.switching for p in params]
        self._switching: str | list[str] = kinds[0] if len(set(kinds)) == 1 else kinds
        self._width = each("boundary_layer")
        self.feedback: SlipFeedback = feedback or CompensateSlip(each("compensate_slip"))
        self.limiter = limiter
        nan = math.nan
        self.internals: dict[str, Value] = dict.fromkeys(
            ("v_c", "omega_c", "slip_L_hat", "slip_R_hat", "d_hat_v", "d_hat_omega"), nan
        )
        self.internals["m_hat"] = nan
        self.internals["I_hat"] = nan

    def reset(self, meas: Any, ref: Any) -> None:
        """Start a run: ``s_hat = 0``, ``Phi_hat = Phi_hat(0)``, ``d_hat = 0``."""
        self.slip.reset(0.0, 0.0)
        self.adaptation.reset(self._m_hat0, self._I_hat0)
        v, omega = wheel_to_body(self._r * meas.psi_L, self._r * meas.psi_R, b=self._b)
        self.observer.reset(v, omega)
        self.feedback.reset()
        if self.limiter is not None:
            self.limiter.reset()
        e_x, e_y, e_theta = tracking_error(
            meas.x, meas.y, meas.theta, ref.x_r, ref.y_r, ref.theta_r
        )
        v_c, omega_c = kinematic_law(
            e_x, e_y, e_theta, ref.v_r, ref.omega_r, kx=self._kx, ky=self._ky
        )
        self._publish(v_c, omega_c, 0.0, 0.0)

    def step(self, meas: Any, ref: Any) -> tuple[Value, Value]:
        """One control period: return ``(tau_L, tau_R)`` in N m, clipped at the limit."""
        s_L, s_R = self.slip.update(meas)
        su_L, su_R = self.feedback.feedback_slip(s_L, s_R, meas)
        r, b = self._r, self._b
        v, omega = wheel_to_body(r * meas.psi_L, r * meas.psi_R, b=b, s_L=su_L, s_R=su_R)

        e_x, e_y, e_theta = tracking_error(
            meas.x, meas.y, meas.theta, ref.x_r, ref.y_r, ref.theta_r
        )
        kx, ky = self._kx, self._ky
        v_c, omega_c = kinematic_law(e_x, e_y, e_theta, ref.v_r, ref.omega_r, kx=kx, ky=ky)
        dv_c, domega_c = kinematic_law_rates(
            e_x, e_y, e_theta, v, omega, ref.v_r, ref.omega_r, ref.dv_r, ref.domega_r, kx=kx, ky=ky
        )
        e_v = v - v_c
        e_omega = omega - omega_c

        observer = self.observer
        use_obs = self._use_observer
        if self._any_observer:
            d_v, d_omega = observer.estimate(v, omega)
            if use_obs is not True:  # some members without the observer
                d_v, d_omega = ops.where(use_obs, d_v, 0.0), ops.where(use_obs, d_omega, 0.0)
        else:
            d_v = d_omega = 0.0

        adaptation = self.adaptation
        m_hat, I_hat = adaptation.m_hat, adaptation.I_hat
        tau_L, tau_R, F, M = torque_law(
            dv_c,
            domega_c,
            e_v,
            e_omega,
            d_v,
            d_omega,
            m_hat=m_hat,
            I_hat=I_hat,
            k1=self._k1,
            k2=self._k2,
            switching=self._switching,
            width=self._width,
            r=r,
            b=b,
            limit=self._limit,
        )
        if self.limiter is not None:
            tau_L, tau_R = self.limiter.limit_torques(tau_L, tau_R, meas)
            F, M = torques_to_wrench(tau_L, tau_R, r=r, b=b)

        if self._any_observer:
            observer.update(v, omega, F, M, m_hat, I_hat)
        if self._any_adapt:
            e_1, e_2 = e_v, e_omega
            if self._any_e_c:
                c_1, c_2 = body_to_wheel(e_v, e_omega, b=b, s_L=su_L, s_R=su_R)
                e_1, e_2 = ops.where(self._e_c, c_1, e_1), ops.where(self._e_c, c_2, e_2)
            adaptation.update(dv_c, domega_c, e_1, e_2, active=self._adapt)

        if use_obs is not True:
            nan = math.nan
            d_v, d_omega = ops.where(use_obs, d_v, nan), ops.where(use_obs, d_omega, nan)
        self._publish(v_c, omega_c, d_v, d_omega)
        return tau_L, tau_R

    def _publish(self, v_c: Value, omega_c: Value, d_v: Value, d_omega: Value) -> None:
        out = self.internals
        out["v_c"] = v_c
        out["omega_c"] = omega_c
        out["slip_L_hat"] = self.slip.s_L
        out["slip_R_hat"] = self.slip.s_R
        out["d_hat_v"] = d_v
        out["d_hat_omega"] = d_omega
        out["m_hat"] = self.adaptation.m_hat
        out["I_hat"] = self.adaptation.I_hat
