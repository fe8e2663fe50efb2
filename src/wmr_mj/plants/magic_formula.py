"""Pacejka's Magic Formula with combined slip, the second tyre law of :mod:`.tire`.

The conventions (slips, load-normalised stiffnesses, the peak at ``mu F_z``) are
:mod:`.tire`'s, and like its laws these take scalars or numpy arrays (broadcast together), or
Python floats only and then compute on floats with an array element's bits. Source: H. B.
Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., 2012, Chapter 4; Bakker, Nyborg & Pacejka,
"Tyre modelling for use in vehicle dynamics studies", SAE 870421, 1987 (the normalised-slip
combination used in :func:`magic_formula`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import ops

Array = np.ndarray | float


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
    if not ops.all_floats(slip, B, C, D, E):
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
    if not ops.all_floats(kappa, alpha, fz, mu, c_kappa, c_alpha):
        mu = np.asarray(mu, dtype=float)
    D = mu * fz
    live = D > 0.0
    mu_s = ops.denominator(mu, live)
    B_x = c_kappa / (C_x * mu_s)
    B_y = c_alpha / (C_y * mu_s)
    k_m, a_m = mf_peak_slips(mu_s, c_kappa, c_alpha, C_x, E_x, C_y, E_y, peak_args)
    n_x, n_y = kappa / k_m, alpha / a_m
    rho = ops.hypot(n_x, n_y)
    ok = live & (rho != 0.0)
    rho_s = ops.denominator(rho, ok)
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
    if not ops.all_floats(kappa, alpha, mu, c_kappa, c_alpha):
        mu = np.asarray(mu, dtype=float)
        kappa, alpha = np.asarray(kappa, dtype=float), np.asarray(alpha, dtype=float)
    ok = mu > 0.0
    k_m, a_m = mf_peak_slips(
        ops.denominator(mu, ok), c_kappa, c_alpha, C_x, E_x, C_y, E_y, peak_args
    )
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
    if not ops.all_floats(kappa, alpha, rho):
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
