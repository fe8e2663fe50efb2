"""The paper's ideal model: (19) on the wheel velocity, (6) with slip and skid, RK4.

Dynamics (19) on the wheel-based velocity, kinematics (6) with slip and lateral skid,
integrated by fixed-step RK4.

Model (state ``x, y, theta, v_w, omega_w, phi_L, phi_R``):

- ``z_w = (v_w, omega_w) = A(0) (v_L, v_R)`` is the wheel-based velocity of the paper's
  (6) (``v = r (psi_1 + psi_2) / 2``, ``omega = r (psi_1 - psi_2) / 2b``); the wheels turn
  at ``v_L = v_w - b omega_w``, ``v_R = v_w + b omega_w`` and the encoders read
  ``psi = v_wheel / r``. It obeys (19): ``Mbar dz_w/dt + Fbar = Bbar tau``.
- ``disturbance = "paper"``: Section 5's ``Fbar = (0.3 dv/dt + omega + e^-t cos t,
  0.2 domega/dt + v + e^-t sin t)`` with the acceleration terms moved left, i.e. effective
  mass ``m + 0.3``, inertia ``I + 0.2``, and the remaining ``(omega_w + e^-t cos t,
  v_w + e^-t sin t)`` on the right (``t`` from the start of the run). ``"none"``: ``Fbar = 0``.
- The body moves with the slipped velocity of (10), ``(v, omega) = A(s) (v_L, v_R)``, plus
  the lateral skid ``u`` of (2)/(6): ``xdot = v cos(theta) - u sin(theta)``,
  ``ydot = v sin(theta) + u cos(theta)``, ``thetadot = omega``. So ``xi = z_w - A(s)(v_L, v_R)``
  in the paper's (6).

Choices the paper leaves open (each a field of :class:`IdealPlantParams`):

- Slip and skid profiles: the paper prints none. Here the slip degree of each wheel is a
  mean plus a sinusoid, ``s_L(t) = slip_L + slip_amp_L sin(slip_freq t)``,
  ``s_R(t) = slip_R + slip_amp_R sin(slip_freq t + slip_phase_R)``, and the skid is
  ``u(t) = skid_u + skid_amp sin(skid_freq t)`` (body +y positive). Defaults: no slip,
  no skid; the ``paper_ideal`` scenario sets small ones (Assumption 1).
- Initial velocity ``(v0, omega0)`` (of ``z_w``): the paper does not give it; default at rest.
- Integrator: classical RK4 with the step ``physics_dt`` of the constructor, torques held
  over each ``advance`` (zero-order hold), time ``t = k physics_dt`` (no drift).

Truth: slip degrees are the prescribed ``s(t)`` (exact, also where a wheel stops), skid the
prescribed ``u(t)``. The ideal model has no friction limit; ``mu_L``, ``mu_R`` report the
nominal ``mu`` field (it labels the trace, nothing depends on it). The normal load is
static, ``m g / 2`` per wheel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..errors import require
from ..types import BatchMeasurement, BatchTruth, Measurement, Pose, RobotParams, Truth
from .timing import whole_steps

DISTURBANCES = ("paper", "none")
GRAVITY = 9.81  # m/s^2, for the static normal load reported in the truth only

State = tuple[Any, Any, Any, Any, Any, Any, Any]
"""``(x, y, theta, v_w, omega_w, phi_L, phi_R)``: floats, or (B,) arrays for a batch."""


def _number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class IdealPlantParams:
    """The ideal plant's model options (the ``[plant.ideal]`` scenario table).

    Attributes:
        disturbance: ``"paper"`` (Section 5's ``Fbar``) or ``"none"``.
        slip_L, slip_R: mean slip degree of each wheel (dimensionless).
        slip_amp_L, slip_amp_R: amplitude of each wheel's sinusoidal slip variation.
        slip_freq: angular frequency of the slip variation, rad/s.
        slip_phase_R: phase of the right wheel's variation relative to the left, rad.
        skid_u: mean lateral skid velocity, m/s (body +y positive).
        skid_amp: amplitude of the sinusoidal skid variation, m/s.
        skid_freq: angular frequency of the skid variation, rad/s.
        v0: initial wheel-based forward velocity, m/s.
        omega0: initial wheel-based yaw rate, rad/s.
        mu: friction coefficient reported in the truth; the model has no friction limit.

    """

    disturbance: str = "paper"
    slip_L: float = 0.0
    slip_R: float = 0.0
    slip_amp_L: float = 0.0
    slip_amp_R: float = 0.0
    slip_freq: float = 0.0
    slip_phase_R: float = 0.0
    skid_u: float = 0.0
    skid_amp: float = 0.0
    skid_freq: float = 0.0
    v0: float = 0.0
    omega0: float = 0.0
    mu: float = 1.0

    def __post_init__(self) -> None:
        require(
            self.disturbance in DISTURBANCES,
            "disturbance",
            f"one of {', '.join(DISTURBANCES)}",
            self.disturbance,
        )
        for key in (
            "slip_L",
            "slip_R",
            "slip_amp_L",
            "slip_amp_R",
            "slip_freq",
            "slip_phase_R",
            "skid_u",
            "skid_amp",
            "skid_freq",
            "v0",
            "omega0",
            "mu",
        ):
            value = getattr(self, key)
            require(_number(value), key, "a finite number", value)
        require(self.mu >= 0, "mu", "a number >= 0", self.mu)
        for side in ("L", "R"):
            mean = getattr(self, f"slip_{side}")
            amp = getattr(self, f"slip_amp_{side}")
            require(
                abs(mean) + abs(amp) < 1.0,
                f"slip_amp_{side}",
                f"|slip_{side}| + |slip_amp_{side}| < 1 (A(s) must stay invertible)",
                amp,
            )


def slip_profile(t: Any, p: Any) -> tuple[Any, Any, Any]:
    """Return the prescribed ``(s_L, s_R, u)`` at time ``t`` (s); ``u`` in m/s.

    ``t`` and the fields of ``p`` (an :class:`IdealPlantParams`, or the same fields as (B,)
    arrays) broadcast together.
    """
    wt = p.slip_freq * t
    return (
        p.slip_L + p.slip_amp_L * np.sin(wt),
        p.slip_R + p.slip_amp_R * np.sin(wt + p.slip_phase_R),
        p.skid_u + p.skid_amp * np.sin(p.skid_freq * t),
    )


def ideal_dynamics(t: Any, state: Any, tau_L: Any, tau_R: Any, robot: Any, params: Any) -> State:
    """Time derivative of the ideal model's state.

    Args:
        t: time, s.
        state: ``(x, y, theta, v_w, omega_w, phi_L, phi_R)`` in m, rad, m/s, rad/s, rad.
        tau_L: wheel torques, N m.
        tau_R: wheel torques, N m.
        robot: the true robot (or its fields ``r, b, m, I`` as (B,) arrays).
        params: model options (or their fields as (B,) arrays).

    Returns:
        The derivative, same layout (m/s, rad/s, m/s^2, rad/s^2, rad/s).

    """
    _, _, theta, v_w, omega_w, _, _ = state
    b, r = robot.b, robot.r
    s_L, s_R, u = slip_profile(t, params)
    v_L = v_w - b * omega_w
    v_R = v_w + b * omega_w
    g_L = (1.0 - s_L) * v_L
    g_R = (1.0 - s_R) * v_R
    v = 0.5 * (g_L + g_R)
    omega = (g_R - g_L) / (2.0 * b)
    c, s = np.cos(theta), np.sin(theta)
    F = (tau_R + tau_L) / r
    M = b * (tau_R - tau_L) / r
    paper = np.asarray(params.disturbance) == "paper"
    decay = np.exp(-t)
    dv = np.where(paper, (F - omega_w - decay * np.cos(t)) / (robot.m + 0.3), F / robot.m)
    domega = np.where(paper, (M - v_w - decay * np.sin(t)) / (robot.I + 0.2), M / robot.I)
    return (v * c - u * s, v * s + u * c, omega, dv[()], domega[()], v_L / r, v_R / r)


def _fields(items: Sequence[Any], names: Sequence[str]) -> SimpleNamespace:
    """The named fields of ``items`` as (B,) arrays (strings stay strings)."""
    return SimpleNamespace(**{k: np.array([getattr(x, k) for x in items]) for k in names})


_PARAM_FIELDS = (
    "disturbance", "slip_L", "slip_R", "slip_amp_L", "slip_amp_R", "slip_freq", "slip_phase_R",
    "skid_u", "skid_amp", "skid_freq", "mu",
)  # fmt: skip


class BatchIdealPlant:
    """B copies of the paper's ideal model, integrated together by RK4 over (B,) arrays.

    Implements :class:`wmr_mj.types.Plant`; each member has its own robot, options and
    initial pose, one RK4 step ``physics_dt`` for all. Torques are held over each advance.

    Args:
        robots: each member's true robot.
        params: each member's model options.
        physics_dt: RK4 step, s.
        initials: each member's initial pose.
    """

    def __init__(
        self,
        robots: Sequence[RobotParams],
        params: Sequence[IdealPlantParams],
        physics_dt: float,
        initials: Sequence[Pose],
    ) -> None:
        require(
            _number(physics_dt) and physics_dt > 0, "physics_dt", "a number > 0 (s)", physics_dt
        )
        self.robots, self.params = tuple(robots), tuple(params)
        self._robot = _fields(robots, ("r", "b", "m", "I", "torque_limit"))
        self._p = _fields(params, _PARAM_FIELDS)
        self._h = physics_dt
        n = len(robots)
        self._steps = np.zeros(n, dtype=np.int64)
        self._y = np.array(
            [
                [s.x, s.y, s.theta, p.v0, p.omega0, 0.0, 0.0]
                for s, p in zip(initials, params, strict=True)
            ]
        ).T.copy()  # (7, B)
        self._tau = np.zeros((2, n))

    @property
    def size(self) -> int:
        """B, the number of members."""
        return self._y.shape[1]

    @property
    def physics_steps(self) -> np.ndarray:
        """RK4 steps each member has taken, (B,) int64."""
        return self._steps.copy()

    @property
    def state(self) -> np.ndarray:
        """``(x, y, theta, v_w, omega_w, phi_L, phi_R)`` of every member, (7, B)."""
        return self._y.copy()

    @property
    def applied(self) -> np.ndarray:
        """The clipped torques ``(tau_L, tau_R)`` being applied, (2, B) N m."""
        return self._tau.copy()

    def apply(self, tau_L: np.ndarray, tau_R: np.ndarray) -> None:
        """Hold wheel torques (B,) N m, clipped at each member's limit (NaN stays NaN)."""
        lim = self._robot.torque_limit
        tau = np.array([tau_L, tau_R], dtype=float)
        # comparisons, not clip: a NaN torque must stay NaN so problems() reports it
        self._tau = np.where(tau > lim, lim, np.where(tau < -lim, -lim, tau))

    def advance(self, dt: float, active: np.ndarray) -> None:
        """Integrate ``dt`` seconds, a whole number of RK4 steps, for the ``active`` members."""
        h = self._h
        n = whole_steps(dt, h)
        on = np.asarray(active, dtype=bool)
        tau_L, tau_R = self._tau
        robot, p = self._robot, self._p
        f = ideal_dynamics
        y, k = self._y, self._steps.copy()
        half, sixth = 0.5 * h, h / 6.0
        for _ in range(n):
            t = k * h
            k1 = np.array(f(t, y, tau_L, tau_R, robot, p))
            k2 = np.array(f(t + half, y + half * k1, tau_L, tau_R, robot, p))
            k3 = np.array(f(t + half, y + half * k2, tau_L, tau_R, robot, p))
            k4 = np.array(f(t + h, y + h * k3, tau_L, tau_R, robot, p))
            y = np.where(on, y + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4), y)
            k = k + on
        self._y, self._steps = y, k

    def _rates(self) -> State:
        zero = np.zeros(self.size)
        return ideal_dynamics(self._steps * self._h, self._y, zero, zero, self._robot, self._p)

    def measure(self) -> BatchMeasurement:
        """Ideal sensors of every member: pose, pose rates, gyro, encoder angles and rates."""
        x, y, theta, _, _, phi_L, phi_R = self._y
        dx, dy, dth, _, _, psi_L, psi_R = self._rates()
        t = float(self._steps.max()) * self._h
        return BatchMeasurement(t, x.copy(), y.copy(), theta.copy(), dx, dy, dth, phi_L.copy(),
                                phi_R.copy(), psi_L, psi_R)  # fmt: skip

    def truth(self) -> BatchTruth:
        """Ground truth: pose, body velocity, prescribed slip and skid; static normal load."""
        x, y, theta = self._y[:3]
        dx, dy, dth, _, _, _, _ = self._rates()
        s_L, s_R, u = slip_profile(self._steps * self._h, self._p)
        c, s = np.cos(theta), np.sin(theta)
        normal = 0.5 * self._robot.m * GRAVITY
        mu, one, zero = self._p.mu.astype(float), np.ones(self.size), np.zeros(self.size)
        return BatchTruth(
            x=x.copy(), y=y.copy(), theta=theta.copy(), v=dx * c + dy * s, omega=dth, skid_u=u,
            slip_L=s_L, slip_R=s_R, mu_L=mu, mu_R=mu.copy(), normal_L=normal,
            normal_R=normal.copy(), contact_L=one, contact_R=one.copy(), Fx_L=zero,
            Fx_R=zero.copy(), Fy_L=zero.copy(), Fy_R=zero.copy(), slip_angle_L=zero.copy(),
            slip_angle_R=zero.copy(),
        )  # fmt: skip

    def problems(self) -> dict[int, str]:
        """Members whose state is no longer finite."""
        bad = ~np.isfinite(self._y).all(axis=0)
        return {
            int(i): f"ideal plant: non-finite state at t = {self._steps[i] * self._h:.6g} s: "
            f"{tuple(self._y[:, i].tolist())}"
            for i in np.flatnonzero(bad)
        }


_ONE = np.ones(1, dtype=bool)


class IdealPlant:
    """The paper's ideal model as a :class:`~wmr_mj.types.Plant` of one, floats in and out.

    Args:
        robot: the true robot (``r``, ``b``, ``m``, ``I``, ``torque_limit``).
        params: model options.
        physics_dt: RK4 step, s.
        initial: initial pose.

    """

    def __init__(
        self, robot: RobotParams, params: IdealPlantParams, physics_dt: float, initial: Pose
    ) -> None:
        self.robot = robot
        self.params = params
        self.batch = BatchIdealPlant([robot], [params], physics_dt, [initial])
        self._h = physics_dt

    size = 1
    """The number of members."""

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self.physics_steps * self._h

    @property
    def physics_steps(self) -> int:
        """RK4 steps taken so far."""
        return int(self.batch.physics_steps[0])

    @property
    def state(self) -> tuple[float, ...]:
        """``(x, y, theta, v_w, omega_w, phi_L, phi_R)`` now."""
        return tuple(self.batch.state[:, 0].tolist())

    def apply(self, tau_L: float, tau_R: float) -> None:
        """Hold wheel torques (N m), clipped at ``robot.torque_limit``, for the next advance."""
        self.batch.apply(np.array([tau_L], dtype=float), np.array([tau_R], dtype=float))

    @property
    def applied(self) -> tuple[float, float]:
        """The clipped torques ``(tau_L, tau_R)`` being applied, N m."""
        tau = self.batch.applied[:, 0].tolist()
        return tau[0], tau[1]

    def advance(self, dt: float, active: bool = True) -> None:
        """Integrate ``dt`` seconds, a whole number of ``physics_dt`` steps, if ``active``."""
        if active:
            self.batch.advance(dt, _ONE)

    def measure(self) -> Measurement:
        """Ideal sensors: pose, pose rates, gyro, encoder angles and rates."""
        m = self.batch.measure()
        return Measurement(m.t, *(float(getattr(m, k)[0]) for k in _MEAS))

    def truth(self) -> Truth:
        """Ground truth: pose, body velocity, prescribed slip and skid."""
        t = self.batch.truth()
        v = {k: float(getattr(t, k)[0]) for k in Truth._fields if not k.startswith("contact")}
        return Truth(**v, contact_L=True, contact_R=True)

    def problems(self) -> dict[int, str]:
        """``{0: why}`` if the state is no longer finite, else empty."""
        return self.batch.problems()

    def problem(self) -> str | None:
        """Return a message if the state is no longer finite, else None."""
        return self.batch.problems().get(0)


_MEAS = ("x", "y", "theta", "xdot", "ydot", "yaw_rate", "phi_L", "phi_R", "psi_L", "psi_R")
