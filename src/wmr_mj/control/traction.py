"""``paper_tc``: the paper's controller with traction-aware safeguards (our extension).

Also the factory of the paper's four controllers (:func:`paper_family`), since it is the
one that decides where traction control runs. ``paper_tc`` is a configuration of
:class:`~wmr_mj.control.paper.PaperController`: the slip estimator's bound and rate limit
(its parameters), and :class:`TractionControl` as both its slip-feedback policy (the trust
gate) and its torque limiter (the cap). ``compensate_slip = false`` keeps the cap and feeds
back ``A(0)``.

The paper assumes slip is "extremely small" (Assumption 1). On Coulomb contact, once the
demanded traction exceeds ``mu N`` the wheel spins, and the compensated loop
``A(s_hat)^-1 z_c`` asks for still more wheel speed: the literal compensation feeds the spin.
``paper_tc`` keeps the compensation where slip is moderate and stops it feeding a spin:

1. **Bounded, rate-limited estimate** (:class:`~wmr_mj.control.slip.SlipEstimator`
   options): ``|s_hat| <= slip_bound``, changing by at most ``slip_rate_limit`` a second, so
   one bad sample cannot swing the wheel-speed command.
2. **Trust gate**: a wheel whose instantaneous slip ``1 - v'/v_wheel`` stays beyond
   ``spin_threshold`` for ``spin_confirm`` is spinning (or locked): past the force peak of
   typical tyre curves more wheel speed buys no traction, so its feedback falls back to its
   encoder, ``A(0)``, until ``hold_time`` after the spin. While the body skids sideways
   (skid angle beyond ``skid_threshold``) neither wheel is trusted: the cornering force has
   taken the friction budget. Trust moves the fed-back slip at ``blend_rate``, never in a
   jump, because a blend shifts the fed-back speed like an acceleration ``v_wheel ds/dt``
   the body never had; it must stay of the order of what a slick patch gives.
3. **Traction control**: at a spin's onset the wheel's torque is capped at ``backoff``
   times its 50 ms torque average, never below the torque that the traction the body shows
   needs (``traction_floor``: ``m dv/dt``, ``I domega/dt`` from the pose rates, along the
   heading); the cap is held while the wheel spins and recovers at ``cap_recovery`` after.
   A spin that begins while the body skids sets no cap (a contact already sliding sideways
   carries a torque that says nothing of the longitudinal limit); the cap in force is kept.
   The observer is fed the capped torque, so it does not cancel the cap as a disturbance.

The measurements behind each threshold and the alternatives rejected are in
``docs/paper-tc.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from .. import ops
from ..errors import require
from ..ops import Value, gather
from ..types import RobotParams
from .paper import CompensateSlip, PaperController
from .paper_params import PaperParams


@dataclass(frozen=True)
class PaperTCParams(PaperParams):
    """Parameters of ``paper_tc``: the paper's, plus the traction safeguards.

    Attributes:
        spin_threshold: instantaneous slip magnitude above which a wheel counts as spinning
            (or locked), dimensionless in (0, 1).
        spin_confirm: how long the slip must stay beyond ``spin_threshold`` before the wheel
            counts as spinning, s (debounces noisy encoder rates).
        skid_threshold: lateral skid angle ``|u| / max(|v|, 0.1 m/s)`` above which the body
            counts as skidding, rad: the friction budget is spent on cornering, so neither
            wheel's estimate is trusted (compensation would take more longitudinal force).
        blend_rate: rate at which the fed-back slip moves toward its trusted value (the
            estimate, or 0 for a wheel not trusted), 1/s.
        hold_time: time after a spin ends before the wheel's estimate is trusted again, s.
        backoff: torque cap at spin onset as a fraction of the torque then applied, in (0, 1].
        cap_recovery: rate at which the cap returns to the actuator limit, N m/s.
        cap_min: the cap never goes below this, N m.
        traction_floor: whether a spin's onset cap is never set below the torque that
            carried the traction the pose rates showed along the heading (see the module
            docstring); false: the cap is ``backoff`` times the torque average alone.
    """

    slip_bound: float = 0.5
    slip_filter_tau: float = 0.0
    slip_rate_limit: float = 25.0
    spin_threshold: float = 0.15
    spin_confirm: float = 0.01
    skid_threshold: float = 0.05
    blend_rate: float = 0.5
    hold_time: float = 0.3
    backoff: float = 0.8
    cap_recovery: float = 5.0
    cap_min: float = 0.1
    traction_floor: bool = True

    TUNABLE: ClassVar[dict[str, str]] = {
        **PaperParams.TUNABLE,
        "slip_rate_limit": "log:2.5:250",
        "spin_threshold": "0.05:0.5",
        "skid_threshold": "log:0.01:0.25",
        "blend_rate": "log:0.05:5",
        "hold_time": "0:1",
        "backoff": "0.3:1",
        "cap_recovery": "log:0.5:50",
    }
    """What ``wmr-mj tune`` searches by default: the paper's gains and the safeguards'
    thresholds, rates and cap (``wmr_mj.experiments.space`` SPECs)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            0 < self.spin_threshold < 1, "spin_threshold", "a number in (0, 1)", self.spin_threshold
        )
        require(self.spin_confirm >= 0, "spin_confirm", "a number >= 0 (s)", self.spin_confirm)
        require(
            self.skid_threshold > 0, "skid_threshold", "a number > 0 (rad)", self.skid_threshold
        )
        require(self.blend_rate > 0, "blend_rate", "a number > 0 (1/s)", self.blend_rate)
        require(self.hold_time >= 0, "hold_time", "a number >= 0 (s)", self.hold_time)
        require(0 < self.backoff <= 1, "backoff", "a number in (0, 1]", self.backoff)
        require(self.cap_recovery > 0, "cap_recovery", "a number > 0 (N m/s)", self.cap_recovery)
        require(self.cap_min >= 0, "cap_min", "a number >= 0 (N m)", self.cap_min)


class TractionGuard:
    """Per-wheel spin detection, trust gate and torque cap (safeguards 2 and 3), batched.

    Wheels are indexed 0 (left) and 1 (right); each state is a float (one member) or a
    (B,) array.

    Args:
        params: the thresholds, hold time, back-off and recovery rate, one a member (or one
            object for a single member).
        limit: the actuator torque limit, N m (float or (B,)).
        dt: control period, s.
        min_speed: below this wheel surface speed (m/s) a wheel is never called spinning.
    """

    def __init__(
        self,
        params: PaperTCParams | Sequence[PaperTCParams],
        limit: Value,
        dt: float,
        min_speed: Value,
    ) -> None:
        ps = [params] if isinstance(params, PaperTCParams) else list(params)

        def each(key: str) -> Value:
            return gather([getattr(p, key) for p in ps])

        self._threshold = each("spin_threshold")
        self._hold = gather([round(p.hold_time / dt) for p in ps])  # control periods
        self._confirm = gather([max(1, round(p.spin_confirm / dt)) for p in ps])  # periods
        self._tau_alpha = 1.0 - math.exp(-dt / 0.05)  # 50 ms average of the applied torque
        self._backoff = each("backoff")
        self._recover = each("cap_recovery") * dt
        cap_min = each("cap_min")
        self._cap_min = ops.where(cap_min < limit, cap_min, limit)  # min(cap_min, limit)
        self._floor = each("traction_floor")
        self._limit = limit
        self._min_speed = min_speed
        self.reset()

    def reset(self) -> None:
        """No wheel spinning, caps at the actuator limit."""
        self.spinning: list[Value] = [False, False]
        self.beyond: list[Value] = [0, 0]  # consecutive periods beyond the spin threshold
        self.since: list[Value] = [math.inf, math.inf]  # periods since each wheel last spun
        self.cap: list[Value] = [self._limit, self._limit]
        self.mean_tau: list[Value] = [0.0, 0.0]  # 50 ms average of |applied torque|, N m
        self.shown_tau: list[Value] = [0.0, 0.0]  # torque of the traction shown, N m (see feed)

    def observe(
        self, wheel: int, v_wheel: Value, v_ground: Value, skidding: Value = False
    ) -> Value:
        """Update wheel ``wheel`` (0 left, 1 right) from its surface and ground speeds (m/s).

        ``skidding``: whether the body skids sideways now (bool or (B,) bool).

        Returns:
            Whether the wheel's slip estimate may be trusted now (bool or (B,) bool).
        """
        thr, min_speed = self._threshold, self._min_speed
        moving = ops.absolute(v_wheel) >= min_speed
        slipping = ops.absolute(1.0 - ops.div(v_ground, v_wheel)) > thr
        # a wheel that barely turns while the hub moves is locked; one at rest is fine
        locked = ops.absolute(v_ground) > min_speed / (1.0 - thr)
        beyond = ops.where(moving, slipping, locked)
        count = ops.where(beyond, self.beyond[wheel] + 1, 0)
        self.beyond[wheel] = count
        spin = count >= self._confirm
        cap = self.cap[wheel]
        onset = self._backoff * self.mean_tau[wheel]
        shown = ops.where(self._floor, self.shown_tau[wheel], 0.0)
        onset = ops.where(shown > onset, shown, onset)  # never below what the ground took
        lowered = ops.where(onset < cap, onset, cap)  # min(cap, onset)
        lowered = ops.where(lowered > self._cap_min, lowered, self._cap_min)  # max(cap_min, .)
        # a spin's onset is a traction measurement only while the body does not skid
        measured = ops.logical_not(skidding)
        onset_now = spin & ops.logical_not(self.spinning[wheel]) & measured
        cap = ops.where(onset_now, lowered, cap)
        self.spinning[wheel] = spin
        since = ops.where(spin, 0, self.since[wheel] + 1)
        self.since[wheel] = since
        recovered = cap + self._recover
        recovered = ops.where(recovered < self._limit, recovered, self._limit)  # min(limit, .)
        self.cap[wheel] = ops.where(spin, cap, recovered)
        return ops.logical_not(spin) & (since > self._hold)

    def show_traction(self, tau_L: Value, tau_R: Value) -> None:
        """Set the torque (N m, >= 0) each wheel's traction, as the body shows it, needs."""
        self.shown_tau = [tau_L, tau_R]

    def limit(self, wheel: int, tau: Value) -> Value:
        """Clip ``tau`` (N m) at the wheel's cap and fold it into the wheel's torque average."""
        cap = self.cap[wheel]
        tau = ops.clip(tau, -cap, cap)
        mean = self.mean_tau[wheel]
        self.mean_tau[wheel] = mean + self._tau_alpha * (ops.absolute(tau) - mean)
        return tau


class TractionControl:
    """``paper_tc``'s slip-feedback policy (trust gate, blend) and torque limiter (cap).

    Args:
        params: one a member.
        robots: nominal robot of each member (``r``, ``b``, ``torque_limit``).
        control_dt: control period, s.

    Attributes:
        guard: the :class:`TractionGuard`.
    """

    def __init__(
        self, params: Sequence[PaperTCParams], robots: Sequence[RobotParams], control_dt: float
    ) -> None:
        def each(key: str) -> Value:
            return gather([getattr(p, key) for p in params])

        self._r = gather([rb.r for rb in robots])
        self._b = gather([rb.b for rb in robots])
        self._m = gather([rb.m for rb in robots])
        self._I = gather([rb.I for rb in robots])
        self._dt = control_dt
        self._alpha = 1.0 - math.exp(-control_dt / 0.05)  # 50 ms, as the torque average
        limit = gather([rb.torque_limit for rb in robots])
        self.guard = TractionGuard(params, limit, control_dt, each("slip_min_speed"))
        self._skid_threshold = each("skid_threshold")
        self._blend_step = each("blend_rate") * control_dt
        self._compensate = each("compensate_slip")
        self._s_use: list[Value] = [0.0, 0.0]
        self._last: tuple[Value, Value] | None = None  # last v_fwd (m/s), yaw rate (rad/s)
        self._rates: tuple[Value, Value] = (0.0, 0.0)  # their 50 ms filtered derivatives

    def reset(self) -> None:
        """Start a run; no wheel spinning."""
        self.guard.reset()
        self._s_use = [0.0, 0.0]
        self._last = None
        self._rates = (0.0, 0.0)

    def feedback_slip(self, s_L: Value, s_R: Value, meas: Any) -> tuple[Value, Value]:
        """The trust-gated, rate-blended slip of each wheel (0 where not compensating)."""
        r, b = self._r, self._b
        c, s = ops.cos(meas.theta), ops.sin(meas.theta)
        v_fwd = meas.xdot * c + meas.ydot * s
        u = -meas.xdot * s + meas.ydot * c
        bw = b * meas.yaw_rate
        speed = ops.absolute(v_fwd)
        self._show_traction(v_fwd, meas.yaw_rate)
        skidding = ops.absolute(u) > self._skid_threshold * ops.where(speed < 0.1, 0.1, speed)
        trust_L = self.guard.observe(0, r * meas.psi_L, v_fwd - bw, skidding)
        trust_R = self.guard.observe(1, r * meas.psi_R, v_fwd + bw, skidding)
        calm = ops.logical_not(skidding)
        use_L = self._blend(0, ops.where(trust_L & calm, s_L, 0.0))
        use_R = self._blend(1, ops.where(trust_R & calm, s_R, 0.0))
        comp = self._compensate
        return ops.where(comp, use_L, 0.0), ops.where(comp, use_R, 0.0)

    def _show_traction(self, v_fwd: Value, yaw_rate: Value) -> None:
        """Tell the guard the torque each wheel's traction needs, from the pose rates.

        The ground's forces on the wheels, ``F_L + F_R = m dv/dt`` and
        ``(F_R - F_L) b = I domega/dt`` (nominal ``m``, ``I``; derivatives over 50 ms, as
        the torque average), times ``r``, and times the share of the body's acceleration
        along its heading, ``|dv/dt| / |(dv/dt, v omega)|``: on a straight line all of the
        friction is the drive's, in a turn a spinning wheel also takes the cornering force.
        """
        if self._last is not None:
            k, a = self._alpha, self._alpha / self._dt
            dv, dw = self._rates
            last_v, last_w = self._last
            self._rates = (
                dv + a * (v_fwd - last_v) - k * dv,
                dw + a * (yaw_rate - last_w) - k * dw,
            )
        self._last = (v_fwd, yaw_rate)
        dv, dw = self._rates
        lateral = v_fwd * yaw_rate
        share = ops.absolute(dv) / ops.sqrt(dv * dv + lateral * lateral + 1e-12)
        drive, turn = 0.5 * self._m * dv, self._I * dw / (2.0 * self._b)
        scale = share * self._r
        self.guard.show_traction(
            scale * ops.absolute(drive - turn), scale * ops.absolute(drive + turn)
        )

    def _blend(self, wheel: int, target: Value) -> Value:
        """Move the used slip of ``wheel`` toward ``target`` by at most one blend step."""
        now = self._s_use[wheel]
        step = self._blend_step
        delta = target - now
        within = (-step <= delta) & (delta <= step)
        now = ops.where(within, target, now + ops.where(delta > 0, step, -step))
        self._s_use[wheel] = now
        return now

    def limit_torques(self, tau_L: Value, tau_R: Value, meas: Any) -> tuple[Value, Value]:
        """Each wheel's torque clipped at its traction cap, N m."""
        return self.guard.limit(0, tau_L), self.guard.limit(1, tau_R)


class OnSome:
    """Traction control on the members of ``mask``, the paper's own policy on the others.

    Both run on every member (a batch of several controllers); :func:`ops.where` gives each
    member the output of its own policy.

    Args:
        traction: the traction control, built for every member.
        plain: the policy of the members without it.
        mask: (B,) bool, True where a member has traction control.
    """

    def __init__(self, traction: TractionControl, plain: CompensateSlip, mask: Value) -> None:
        self.traction, self._plain, self._mask = traction, plain, mask

    def reset(self) -> None:
        """Start a run."""
        self.traction.reset()
        self._plain.reset()

    def feedback_slip(self, s_L: Value, s_R: Value, meas: Any) -> tuple[Value, Value]:
        """The trust-gated slip where traction control runs, the paper's elsewhere."""
        on = self._mask
        tc_L, tc_R = self.traction.feedback_slip(s_L, s_R, meas)
        p_L, p_R = self._plain.feedback_slip(s_L, s_R, meas)
        return ops.where(on, tc_L, p_L), ops.where(on, tc_R, p_R)

    def limit_torques(self, tau_L: Value, tau_R: Value, meas: Any) -> tuple[Value, Value]:
        """The capped torques where traction control runs, the given ones elsewhere, N m."""
        on = self._mask
        lim_L, lim_R = self.traction.limit_torques(tau_L, tau_R, meas)
        return ops.where(on, lim_L, tau_L), ops.where(on, lim_R, tau_R)


def paper_family(
    params: Sequence[PaperParams], robots: Sequence[RobotParams], control_dt: float
) -> PaperController:
    """The factory of ``paper``, ``uncompensated``, ``no_dob`` and ``paper_tc``, in any mix.

    Members whose parameters are :class:`PaperTCParams` get :class:`TractionControl` as
    their slip-feedback policy and torque limiter, the others the paper's
    :class:`~wmr_mj.control.paper.CompensateSlip`; slip compensation and the observer follow
    each member's ``compensate_slip`` and ``use_observer``. A comparison's chunk thus runs
    all four as one batched controller.

    Args:
        params: one parameter object a member (:class:`PaperParams` or
            :class:`PaperTCParams`).
        robots: each member's nominal robot.
        control_dt: the control period, s.
    """
    tc = [isinstance(p, PaperTCParams) for p in params]
    if not any(tc):
        return PaperController(params, robots, control_dt)
    # the members without it get the safeguards' defaults: computed, never used
    paper_fields = [f.name for f in fields(PaperParams)]
    as_tc = [
        p
        if isinstance(p, PaperTCParams)
        else PaperTCParams(**{k: getattr(p, k) for k in paper_fields})
        for p in params
    ]
    traction = TractionControl(as_tc, robots, control_dt)
    if all(tc):
        return PaperController(params, robots, control_dt, feedback=traction, limiter=traction)
    plain = CompensateSlip(gather([p.compensate_slip for p in params]))
    policy = OnSome(traction, plain, np.array(tc))
    return PaperController(params, robots, control_dt, feedback=policy, limiter=policy)
