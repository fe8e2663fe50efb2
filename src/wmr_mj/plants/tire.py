"""Tire force laws: the Fiala brush model and Pacejka's Magic Formula, with combined slip.

Plain functions of slip, normal load and friction coefficient, so they can be tested as
mathematics; the MuJoCo plant evaluates them every physics step over a whole batch.
Every law takes
scalars or numpy arrays (broadcast together) and returns numpy values of their shape; given
Python floats only, it computes on floats (one wheel of a lone run, a few microseconds instead
of one a numpy operation) and returns floats, with the bits an array's element would have
(``wmr_mj.ops`` picks libm or numpy where they agree, ``tests/test_tire.py`` checks).

Conventions (one wheel, its own ground frame: ``x`` forward along the wheel's heading, ``y`` to
its left, ``z`` up):

* Slip ratio ``kappa = (V_r - V_x) / max(|V_r|, |V_x|)`` with ``V_r = r Omega`` the rolling
  speed and ``V_x`` the hub's ground speed along the heading; 0 when both vanish. It lies in
  [-1, 1], is positive when driving (and equals the paper's slip degree (9), ``(r psi - v') /
  (r psi)``, there) and negative when braking.
* Slip angle ``alpha = atan(V_y / |V_x|)``, ``V_y`` the hub's lateral ground speed (left
  positive): positive when the wheel slides to its left. The lateral force opposes it:
  ``F_y = -C_alpha alpha`` for small angles.
* Stiffnesses are *normalised by the normal load*: the longitudinal slip stiffness is
  ``C_kappa = c_kappa F_z`` (N per unit slip) and the cornering stiffness
  ``C_alpha = c_alpha F_z`` (N/rad), as a tire's are, roughly, at moderate load. They do not
  depend on ``mu``: the tread is as stiff on ice as on tarmac, the peak comes at a smaller slip.
* Both models peak at exactly ``mu F_z`` and never leave the friction circle of that radius.

Sources: H. B. Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann 2012:
the brush model with a parabolic pressure distribution (Section 3.2; E. Fiala, "Seitenkraefte am
rollenden Luftreifen", VDI-Z 96, 1954), the Magic Formula (Chapter 4; Bakker, Nyborg & Pacejka,
"Tyre modelling for use in vehicle dynamics studies", SAE 870421, 1987, which also gives the
normalised-slip combination used in :func:`magic_formula`), and the relaxation-length transient
model (Chapter 7) that :func:`relax` discretises.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import ops

TIRE_MODELS: tuple[str, ...] = ("coulomb", "fiala", "magic_formula")
"""Names a scenario may give ``plant.mujoco.tire``; ``coulomb`` is MuJoCo's own contact."""

Array = np.ndarray | float


def _safe(den: Array, ok: Array) -> Array:
    """``den`` where ``ok``, 1 elsewhere: a denominator whose unused lanes cannot warn."""
    return ops.where(ok, den, 1.0)


def _floats(*values: object) -> bool:
    """Whether every value is a Python float: the law then runs on floats."""
    for v in values:  # noqa: SIM110 (a loop: all() of a generator costs twice as much)
        if type(v) is not float:
            return False
    return True


# --------------------------------------------------------------------------- slips


def slip_ratio(v_roll: Array, v_x: Array, guard: float = 0.0) -> np.ndarray:
    """Longitudinal slip ratio ``(V_r - V_x) / max(|V_r|, |V_x|, guard)``, in [-1, 1].

    Args:
        v_roll: rolling speed ``r Omega`` of the wheel surface, m/s.
        v_x: ground speed of the hub along the wheel's heading, m/s.
        guard: smallest denominator, m/s (0: none).

    Returns:
        The slip ratio; 0 where the denominator is 0.

    """
    if not _floats(v_roll, v_x):
        v_roll, v_x = np.asarray(v_roll, dtype=float), np.asarray(v_x, dtype=float)
    den = ops.maximum(ops.maximum(ops.absolute(v_roll), ops.absolute(v_x)), float(guard))
    ok = den != 0.0
    return ops.scalar(ops.where(ok, (v_roll - v_x) / _safe(den, ok), 0.0))


def slip_angle(v_y: Array, v_x: Array, guard: float = 1e-2) -> ops.Value:
    """Slip angle ``atan(V_y / max(|V_x|, guard))``, rad.

    Args:
        v_y: lateral ground speed of the hub, left positive, m/s.
        v_x: ground speed of the hub along the heading, m/s.
        guard: smallest ``|V_x|`` used as the denominator, m/s (at rest the angle is
            undefined; the guard keeps it finite and small).

    Returns:
        The slip angle in (-pi/2, pi/2).

    """
    if type(v_y) is not float or type(v_x) is not float:  # floats: the lone plant, at once
        if isinstance(v_y, np.ndarray) or isinstance(v_x, np.ndarray):
            return np.arctan(np.asarray(v_y, dtype=float) / np.maximum(np.abs(v_x), guard))
        v_y, v_x = float(v_y), float(v_x)
    # one wheel on floats: the same bits as an element of an array (ops.arctan is math.atan)
    return math.atan(ops.div(v_y, max(abs(v_x), guard)))


def relax(u: Array, v_slip: Array, v_ref: Array, sigma: Array, dt: float) -> np.ndarray:
    """One implicit-Euler step of the relaxation-length model ``du/dt = V_s - |V_ref| u / sigma``.

    ``u`` is the contact patch's deformation (m); the transient slip is ``u / sigma``. In a
    steady state it equals ``V_s / |V_ref|``, the slip itself; at a standstill (``V_ref = 0``)
    ``u`` integrates the slip velocity, so the tire acts as a spring (static friction) instead
    of dividing by zero. Implicit in the relaxation term: stable for any ``dt``.

    Args:
        u: deformation at the start of the step, m.
        v_slip: slip velocity over the step (``V_r - V_x`` or ``V_y``), m/s.
        v_ref: reference speed of the slip's denominator, m/s.
        sigma: relaxation length, m (> 0).
        dt: time step, s.

    Returns:
        The deformation at the end of the step, m.

    """
    if type(v_slip) is not float:
        v_slip = np.asarray(v_slip, dtype=float)
    return (u + dt * v_slip) / (1.0 + dt * ops.absolute(v_ref) / sigma)


# --------------------------------------------------------------------------- Fiala


def fiala_pure(stiffness_slip: Array, f_max: Array) -> np.ndarray:
    """The brush model's force for one slip direction, N (odd in the slip).

    ``F = s - s^2 / (3 F_max) + s^3 / (27 F_max^2)`` below full sliding ``|s| < 3 F_max``, and
    ``F_max`` beyond, where ``s`` is the stiffness times the slip (the force a tire that never
    slid would give). The curve starts with slope 1 and reaches ``F_max`` with zero slope.

    Args:
        stiffness_slip: ``C kappa`` or ``C_alpha tan(alpha)``, N.
        f_max: ``mu F_z``, N (>= 0).

    Returns:
        The force, N, with the sign of ``stiffness_slip``.

    """
    s = stiffness_slip
    if not _floats(s, f_max):
        s, f_max = np.asarray(s, dtype=float), np.asarray(f_max, dtype=float)
    ok = f_max > 0.0
    x = ops.absolute(s) / (3.0 * _safe(f_max, ok))
    mag = ops.where(x >= 1.0, f_max, f_max * (1.0 - (1.0 - ops.minimum(x, 1.0)) ** 3))
    return ops.scalar(ops.where(ok, ops.copysign(mag, s), 0.0))


def fiala_pure_inverse(force: float, f_max: float) -> float:
    """Stiffness times slip giving ``force`` in :func:`fiala_pure`, N; needs ``|force| < f_max``.

    Args:
        force: the force, N.
        f_max: ``mu F_z``, N (> 0).

    Returns:
        ``s`` with ``fiala_pure(s, f_max) == force``.

    Raises:
        ValueError: for ``|force| >= f_max`` (the force is reached by every larger slip).

    """
    if not abs(force) < f_max:
        raise ValueError(f"|force| = {abs(force)} N must be below the peak {f_max} N")
    return math.copysign(3.0 * f_max * (1.0 - (1.0 - abs(force) / f_max) ** (1.0 / 3.0)), force)


def fiala(
    kappa: Array,
    alpha: Array,
    fz: Array,
    mu: Array,
    c_kappa: Array,
    c_alpha: Array,
) -> tuple[np.ndarray, np.ndarray]:
    """Fiala brush model with combined slip: ``(F_x, F_y)``, N.

    The two stiffness-weighted slips ``s_x = c_kappa F_z kappa`` and ``s_y = c_alpha F_z
    tan(alpha)`` form one slip vector; its length goes through :func:`fiala_pure` and the
    force points along it (lateral opposing the slide). So the force never exceeds ``mu F_z``
    in any direction, and each pure-slip curve is Fiala's.

    Args:
        kappa: slip ratio (see the module's conventions).
        alpha: slip angle, rad, in (-pi/2, pi/2).
        fz: normal load, N (<= 0 gives no force).
        mu: friction coefficient (>= 0).
        c_kappa: longitudinal slip stiffness per unit load, 1 (N per N per unit slip).
        c_alpha: cornering stiffness per unit load, 1/rad.

    Returns:
        ``(F_x, F_y)`` in the wheel's ground frame, N.

    """
    if not _floats(kappa, alpha, fz, mu, c_kappa, c_alpha):
        fz = np.asarray(fz, dtype=float)
    f_max = mu * fz
    s_x = c_kappa * fz * kappa
    s_y = c_alpha * fz * ops.tan(alpha)
    s = ops.hypot(s_x, s_y)
    ok = (f_max > 0.0) & (s != 0.0)
    scale = ops.where(ok, fiala_pure(s, f_max) / _safe(s, ok), 0.0)
    return ops.scalar(scale * s_x), ops.scalar(-scale * s_y)


def fiala_utilisation(
    kappa: Array, alpha: Array, mu: Array, c_kappa: Array, c_alpha: Array
) -> np.ndarray:
    """Combined slip of :func:`fiala` relative to full sliding: 1 where the force peaks.

    ``hypot(c_kappa kappa, c_alpha tan(alpha)) / (3 mu)``; the local slope of the force curve
    is ``(1 - rho)^2`` of the initial one below 1, and 0 beyond.

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        mu: friction coefficient.
        c_kappa: longitudinal slip stiffness per unit load, 1.
        c_alpha: cornering stiffness per unit load, 1/rad.

    Returns:
        ``rho >= 0`` (``inf`` on a frictionless floor with any slip).

    """
    if not _floats(kappa, alpha, mu, c_kappa, c_alpha):
        mu, kappa = np.asarray(mu, dtype=float), np.asarray(kappa, dtype=float)
    s = ops.hypot(c_kappa * kappa, c_alpha * ops.tan(alpha))
    ok = mu > 0.0
    return ops.scalar(ops.where(s == 0.0, 0.0, ops.where(ok, s / (3.0 * _safe(mu, ok)), math.inf)))


def fiala_hold(kappa: Array, alpha: Array, rho: Array) -> tuple[Array, Array]:
    """The slip ``(kappa', alpha')`` in the direction of ``(kappa, alpha)`` where Fiala peaks.

    :func:`fiala_utilisation` is proportional to the length of ``(kappa, tan alpha)``, so
    both divided by ``rho`` have a utilisation of exactly 1 (rounding aside).

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        rho: their :func:`fiala_utilisation` (> 0).

    Returns:
        ``(kappa / rho, atan(tan(alpha) / rho))``.

    """
    if not _floats(kappa, alpha, rho):
        kappa = np.asarray(kappa, dtype=float)
    return kappa / rho, ops.arctan(ops.tan(alpha) / rho)


# --------------------------------------------------------------------------- Magic Formula


def mf_pure(slip: Array, B: Array, C: Array, D: Array, E: Array) -> np.ndarray:
    """Pacejka's Magic Formula ``D sin(C atan(B k - E (B k - atan(B k))))`` (odd in ``k``).

    Args:
        slip: slip ratio, or slip angle in rad.
        B: stiffness factor, 1/unit slip.
        C: shape factor, in (1, 2) for a curve with a peak.
        D: peak value, N.
        E: curvature factor, <= 1.

    Returns:
        The force, N.

    """
    if not _floats(slip, B, C, D, E):
        slip = np.asarray(slip, dtype=float)
    bk = B * slip
    return D * ops.sin(C * ops.arctan(bk - E * (bk - ops.arctan(bk))))


@functools.lru_cache(maxsize=64)
def mf_peak_argument(C: float, E: float) -> float:
    """``B k`` at the Magic Formula's peak: the root of ``y - E (y - atan y) = tan(pi / (2C))``.

    Args:
        C: shape factor, in (1, 2).
        E: curvature factor, < 1 (the left side is then increasing in ``y``).

    Returns:
        ``y > 0``, so that the pure-slip curve peaks at the slip ``y / B``.

    """
    target = math.tan(math.pi / (2.0 * C))
    y = target
    for _ in range(60):  # Newton from the E = 0 root; g is increasing and concave or convex
        g = y - E * (y - math.atan(y)) - target
        dg = 1.0 - E + E / (1.0 + y * y)
        step = g / dg
        y -= step
        if abs(step) < 1e-15 * max(1.0, y):
            break
    return y


def mf_peak_args(C_x: Array, E_x: Array, C_y: Array, E_y: Array) -> tuple[np.ndarray, np.ndarray]:
    """:func:`mf_peak_argument` of both directions, element by element (arrays allowed)."""
    peak = np.frompyfunc(mf_peak_argument, 2, 1)
    return np.asarray(peak(C_x, E_x), dtype=float), np.asarray(peak(C_y, E_y), dtype=float)


def mf_peak_slips(
    mu: Array,
    c_kappa: Array,
    c_alpha: Array,
    C_x: Array,
    E_x: Array,
    C_y: Array,
    E_y: Array,
    peak_args: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Peak slips ``(kappa_m, alpha_m)`` of the Magic Formula's pure curves (``B = c / (C mu)``).

    Args:
        mu: friction coefficient (> 0).
        c_kappa: longitudinal slip stiffness per unit load, 1.
        c_alpha: cornering stiffness per unit load, 1/rad.
        C_x: longitudinal shape factor.
        E_x: longitudinal curvature factor.
        C_y: lateral shape factor.
        E_y: lateral curvature factor.
        peak_args: :func:`mf_peak_args` of the shape factors, if already known.

    Returns:
        ``kappa_m`` and ``alpha_m`` (rad), the slips where ``B k`` is :func:`mf_peak_argument`.

    """
    y_x, y_y = mf_peak_args(C_x, E_x, C_y, E_y) if peak_args is None else peak_args
    return y_x * C_x * mu / c_kappa, y_y * C_y * mu / c_alpha


def magic_formula(
    kappa: Array,
    alpha: Array,
    fz: Array,
    mu: Array,
    c_kappa: Array,
    c_alpha: Array,
    C_x: Array = 1.65,
    E_x: Array = 0.5,
    C_y: Array = 1.3,
    E_y: Array = -0.35,
    peak_args: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Magic Formula for each direction, combined by normalised slip: ``(F_x, F_y)``, N.

    Pure slip: ``D = mu F_z`` and ``B C D`` equal to the slip stiffness (``c_kappa F_z``
    longitudinally, ``c_alpha F_z`` laterally), so ``B = c / (C mu)``. Combined slip (Bakker,
    Nyborg & Pacejka 1987): with the peak slips ``kappa_m``, ``alpha_m`` of the pure curves,
    ``rho = hypot(kappa / kappa_m, alpha / alpha_m)``; then ``F_x = (kappa / kappa_m) / rho *
    F_x0(rho kappa_m)`` and ``F_y = -(alpha / alpha_m) / rho * F_y0(rho alpha_m)``. Each force
    is its pure curve when the other slip is zero, and ``(F_x / D)^2 + (F_y / D)^2 <= 1``: the
    friction circle (both peaks are ``mu F_z``).

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        fz: normal load, N (<= 0 gives no force).
        mu: friction coefficient (>= 0).
        c_kappa: longitudinal slip stiffness per unit load, 1.
        c_alpha: cornering stiffness per unit load, 1/rad.
        C_x: longitudinal shape factor, in (1, 2).
        E_x: longitudinal curvature factor, < 1.
        C_y: lateral shape factor, in (1, 2).
        E_y: lateral curvature factor, < 1.
        peak_args: :func:`mf_peak_args` of the shape factors, if already known.

    Returns:
        ``(F_x, F_y)`` in the wheel's ground frame, N.

    """
    if not _floats(kappa, alpha, fz, mu, c_kappa, c_alpha):
        mu = np.asarray(mu, dtype=float)
    D = mu * fz
    live = D > 0.0
    mu_s = _safe(mu, live)
    B_x = c_kappa / (C_x * mu_s)
    B_y = c_alpha / (C_y * mu_s)
    k_m, a_m = mf_peak_slips(mu_s, c_kappa, c_alpha, C_x, E_x, C_y, E_y, peak_args)
    n_x, n_y = kappa / k_m, alpha / a_m
    rho = ops.hypot(n_x, n_y)
    ok = live & (rho != 0.0)
    rho_s = _safe(rho, ok)
    f_x = mf_pure(rho_s * k_m, B_x, C_x, D, E_x) * n_x / rho_s
    f_y = -mf_pure(rho_s * a_m, B_y, C_y, D, E_y) * n_y / rho_s
    return ops.scalar(ops.where(ok, f_x, 0.0)), ops.scalar(ops.where(ok, f_y, 0.0))


def mf_utilisation(
    kappa: Array,
    alpha: Array,
    mu: Array,
    c_kappa: Array,
    c_alpha: Array,
    C_x: Array = 1.65,
    E_x: Array = 0.5,
    C_y: Array = 1.3,
    E_y: Array = -0.35,
    peak_args: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Normalised combined slip ``rho`` of :func:`magic_formula`: 1 at the peak.

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        mu: friction coefficient.
        c_kappa: longitudinal slip stiffness per unit load, 1.
        c_alpha: cornering stiffness per unit load, 1/rad.
        C_x: longitudinal shape factor.
        E_x: longitudinal curvature factor.
        C_y: lateral shape factor.
        E_y: lateral curvature factor.
        peak_args: :func:`mf_peak_args` of the shape factors, if already known.

    Returns:
        ``hypot(kappa / kappa_m, alpha / alpha_m) >= 0`` (``inf`` on a frictionless floor with
        any slip).

    """
    if not _floats(kappa, alpha, mu, c_kappa, c_alpha):
        mu = np.asarray(mu, dtype=float)
        kappa, alpha = np.asarray(kappa, dtype=float), np.asarray(alpha, dtype=float)
    ok = mu > 0.0
    k_m, a_m = mf_peak_slips(_safe(mu, ok), c_kappa, c_alpha, C_x, E_x, C_y, E_y, peak_args)
    rho = ops.hypot(kappa / k_m, alpha / a_m)
    return ops.scalar(ops.where(rho == 0.0, 0.0, ops.where(ok, rho, math.inf)))


def mf_hold(kappa: Array, alpha: Array, rho: Array) -> tuple[Array, Array]:
    """The slip ``(kappa', alpha')`` in the direction of ``(kappa, alpha)`` where the MF peaks.

    :func:`mf_utilisation` is proportional to the length of ``(kappa / kappa_m, alpha /
    alpha_m)``: dividing ``kappa`` and ``alpha`` (the angle, not its tangent) by ``rho``
    gives a utilisation of exactly 1 (rounding aside).

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        rho: their :func:`mf_utilisation` (> 0).

    Returns:
        ``(kappa / rho, alpha / rho)``.

    """
    if not _floats(kappa, alpha, rho):
        kappa, alpha = np.asarray(kappa, dtype=float), np.asarray(alpha, dtype=float)
    return kappa / rho, alpha / rho


def mf_pure_inverse(force: float, B: float, C: float, D: float, E: float) -> float:
    """Slip on the rising branch of :func:`mf_pure` that gives ``force``; needs ``|force| < D``.

    Args:
        force: the force, N.
        B: stiffness factor, 1/unit slip.
        C: shape factor.
        D: peak value, N (> 0).
        E: curvature factor.

    Returns:
        The slip between 0 and the peak slip, with the sign of ``force``.

    Raises:
        ValueError: for ``|force| >= D``.

    """
    if not abs(force) < D:
        raise ValueError(f"|force| = {abs(force)} N must be below the peak {D} N")
    lo, hi = 0.0, mf_peak_argument(C, E) / B
    for _ in range(200):  # bisection: the branch is increasing
        mid = 0.5 * (lo + hi)
        if mf_pure(mid, B, C, D, E) < abs(force):
            lo = mid
        else:
            hi = mid
    return math.copysign(0.5 * (lo + hi), force)
