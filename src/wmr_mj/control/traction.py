"""``paper_tc``: the paper's controller with traction-aware safeguards (our extension).

A configuration of :class:`~wmr_mj.control.paper.PaperController`: the slip estimator's
bound and rate limit (its parameters), and :class:`TractionControl` as both its slip-feedback
policy (the trust gate) and its torque limiter (the cap). ``compensate_slip = false`` keeps
the cap and feeds back ``A(0)``.

The paper assumes slip is "extremely small" (Assumption 1). On Coulomb contact it is not:
once the demanded traction exceeds ``mu N`` the wheel spins, the slip estimate grows, the
compensated loop ``A(s_hat)^-1 z_c`` asks for still more wheel speed, and the wheel spins
more; the literal compensation feeds the spin. ``paper_tc`` keeps the compensation where it
is meant to work (moderate slip) and stops it from feeding a spin:

1. **Bounded, rate-limited estimate** (:class:`~wmr_mj.control.slip.SlipEstimator`
   options): ``|s_hat| <= slip_bound`` (0.5) and at most ``slip_rate_limit`` (25 /s, 0.05 a
   period at 500 Hz) so one bad sample cannot swing the wheel-speed command. No low-pass by
   default: measured on ``icy_patch`` and ``wet_start``, a 0.05 s filter with a 2 /s rate
   limit made the compensation lag the slip and cost 20-30 % RMS error.
2. **Trust gate**: a wheel whose instantaneous slip ``1 - v'/v_wheel`` (robust form, no
   filter) exceeds ``spin_threshold`` in magnitude is spinning away (or locked); its feedback falls
   back to ``A(0)`` (``s = 0``) until ``hold_time`` after the spin ends. Feeding back the
   encoder speed of a spinning wheel makes the loop see the wheel's speed, so the velocity
   loop itself pulls the wheel back toward the ground speed.
   While the body skids sideways (lateral skid angle beyond ``skid_threshold``) neither
   wheel is trusted: the friction budget is spent on cornering, and compensating
   longitudinal slip would take more of it. Trust changes move the slip the feedback uses
   at ``blend_rate`` (0.5 /s), never in a jump. A blend is itself a signal the velocity
   loop acts on: moving ``s`` at ``ds/dt`` shifts the fed-back speed ``(1 - s) v_wheel`` as
   an acceleration of ``v_wheel ds/dt`` the body never had. At 0.5 /s that is 0.5-1 m/s^2
   at the scenarios' 1-2 m/s, the order of the traction a slick patch gives (0.4 m/s^2 on
   ``icy_patch``'s ice); at the former 2 /s it was 2-4 m/s^2, and on ``icy_patch`` two
   members of 16 lost 3 cm to it (+4.0 mm [0.4, 11] against ``uncompensated``; +0.2 mm
   [0.0, 0.4] at 0.5 /s). The threshold 0.15 lies past the force peak of
   typical tyre curves (slip 0.1-0.15; under Coulomb contact any slip beyond about 1 % is
   already sliding): beyond it more wheel speed buys no more traction. With 0.3, a wheel
   of ``figure_eight_wet`` sat at 0.17 slip, trusted, and the compensation drove it to 0.8.
   ``spin_confirm`` (10 ms, 5 periods at 500 Hz) debounces the test: on ``noisy_circle`` a
   quantised encoder difference alone reaches 8 % slip, and without the debounce false
   spins capped the torques and lost the path.
3. **Traction control**: at the spin's onset the wheel's torque is capped at
   ``backoff`` times the torque it carried (its 50 ms average: the traction limit was just
   found to lie below it); the cap is held while the wheel spins and then relaxes toward
   the actuator limit at ``cap_recovery`` N m/s. The observer is fed the capped torque, so
   it does not mistake the cap for a disturbance to cancel.
   **A spin that begins while the body skids sets no cap** (``skid_lowers_cap = false``):
   the cap in force is kept, held while the wheel spins and recovered after, but not
   lowered. The rule: a spin's onset measures the longitudinal traction limit only when
   the drive torque is what broke the contact loose. In a lateral skid the contact already
   slides, sideways, because the cornering force has taken the friction budget; any torque
   then turns into wheel slip (on ``wet_patch`` the wheels spin at 0.2-0.5 N m), so the
   torque the wheel carried says nothing about what the ground gives once the skid ends.
   With the old rule (a cap at 0.8 of that torque, recovering at 5 N m/s) ``paper_tc`` left
   the patch held to about 1.8 N m where ``uncompensated`` used 2.9 N m, and lost
   +36 mm [20, 60] on ``wet_patch``. The skid gate of 2. already makes the feedback the
   encoders' during the skid, as ``uncompensated``'s; with this rule the torque is
   ``uncompensated``'s too, up to the cap found before the skid. A cap found outside a skid
   still holds during one: on Magic Formula tyres, whose grip falls past the peak, that
   bound is what keeps a sliding wheel from sliding further.
   **The onset cap is never below the traction the body shows** (``traction_floor``): the
   torque each wheel's share of ``m dv/dt`` and ``I domega/dt`` needs (pose rates, 50 ms),
   scaled by the share of the acceleration along the heading (in a turn a spinning wheel
   also takes the cornering force). The torque average lags a rising torque: on
   ``wet_start`` it capped at 0.65 N m where the body showed 1.0 N m (+3.2 mm against
   ``uncompensated``, -2.1 mm with the floor; docs/paper-tc.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from .. import ops
from ..errors import require
from ..ops import Value, gather
from ..types import RobotParams
from .paper import PaperController, PaperParams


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
        hold_time: time after a spin ends before the wheel's estimate is trusted again, s.
        backoff: torque cap at spin onset as a fraction of the torque then applied, in (0, 1].
        cap_recovery: rate at which the cap returns to the actuator limit, N m/s.
        cap_min: the cap never goes below this, N m.
        skid_lowers_cap: whether a spin that begins while the body skids lowers the cap
            (false: it does not, see the module docstring; true: the former rule).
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
    skid_lowers_cap: bool = False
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
        require(
            isinstance(self.skid_lowers_cap, bool),
            "skid_lowers_cap",
            "true or false",
            self.skid_lowers_cap,
        )
        require(
            isinstance(self.traction_floor, bool),
            "traction_floor",
            "true or false",
            self.traction_floor,
        )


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
        self._skid_lowers = each("skid_lowers_cap")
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
        measured = ops.logical_not(skidding) | self._skid_lowers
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


def paper_tc(
    params: Sequence[PaperTCParams], robots: Sequence[RobotParams], control_dt: float
) -> PaperController:
    """The ``paper_tc`` factory: the paper's controller with :class:`TractionControl`."""
    traction = TractionControl(params, robots, control_dt)
    return PaperController(
        params, robots, control_dt, feedback=traction, limiter=traction, name="paper_tc"
    )
